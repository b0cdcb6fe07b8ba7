//! Stacked line-chart panels written as one SVG file (plotters' SVG backend): the figures of
//! `robodyn identify --plot` (measured against predicted torque) and `robodyn excite --plot`
//! (joint trajectories).

use plotters::prelude::*;
use std::path::Path;

/// One curve: legend text, colour, points.
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// RGB colour.
    pub color: (u8, u8, u8),
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

/// One panel: title, y-axis label and curves (the x axis is time in seconds).
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// y-axis label with its unit.
    pub y_label: String,
    /// The curves.
    pub curves: Vec<Curve>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = (0.05 * (hi - lo)).max(1e-9);
    (lo - pad, hi + pad)
}

/// Writes `panels` one under the other to `path`.
pub fn write(path: &Path, title: &str, panels: &[Panel]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: cannot draw the plot: {e}", path.display());
    let height = 60 + 200 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| err(&e))?;
    for (area, panel) in root
        .split_evenly((panels.len().max(1), 1))
        .iter()
        .zip(panels)
    {
        let pts = || panel.curves.iter().flat_map(|c| c.points.iter());
        let (x0, x1) = range(pts().map(|p| p.0));
        let (y0, y1) = range(pts().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 14))
            .margin(6)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label.as_str())
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for c in &panel.curves {
            let color = RGBColor(c.color.0, c.color.1, c.color.2);
            chart
                .draw_series(LineSeries::new(
                    c.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(c.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
