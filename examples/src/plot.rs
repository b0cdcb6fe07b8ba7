//! Figures of the examples: a grid of line-chart panels written as one SVG file with plotters'
//! SVG backend. Each panel has a title, axis labels with units, a legend, and solid or dashed
//! series.

use std::path::Path;

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::ExampleError;

/// Solid or dashed stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// A continuous line.
    Solid,
    /// A dashed line (bounds, references).
    Dashed,
}

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text (an empty label leaves the curve out of the legend).
    pub label: String,
    /// The points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Colour as RGB.
    pub color: (u8, u8, u8),
    /// Stroke.
    pub stroke: Stroke,
}

impl Series {
    /// A solid curve.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, color: (u8, u8, u8)) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            stroke: Stroke::Solid,
        }
    }
    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: (u8, u8, u8)) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            stroke: Stroke::Dashed,
        }
    }
}

/// Where a panel's legend sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Corner {
    /// Top right (the default).
    #[default]
    UpperRight,
    /// Top left.
    UpperLeft,
    /// Middle of the right side.
    MiddleRight,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

/// One chart of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// Where the legend sits.
    pub legend: Corner,
}

/// Blue, orange, green, red, purple, brown: a colour-blind-friendly palette.
pub const PALETTE: [(u8, u8, u8); 6] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
];

fn plot_err<E: std::fmt::Display>(e: E) -> ExampleError {
    ExampleError::Plot(e.to_string())
}

/// The smallest and largest finite values of `values`, widened by 5 % (and to a unit-free minimum
/// width of 1e-9 so that a constant curve still gets an axis).
fn fit_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = (0.05 * (hi - lo)).max(1e-9);
    (lo - pad, hi + pad)
}

/// Writes `panels` as a `rows × cols` grid (filled row by row) to the SVG file `path`, with a
/// figure title on top. `size` is the figure size in pixels.
pub fn write_svg(
    path: &Path,
    title: &str,
    size: (u32, u32),
    (rows, cols): (usize, usize),
    panels: &[Panel],
) -> Result<(), ExampleError> {
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(plot_err)?;
    let areas = root.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), ExampleError>
where
    DB::ErrorType: 'static,
{
    let points = || panel.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = fit_range(points().map(|p| p.0));
    let (y0, y1) = panel
        .y_range
        .unwrap_or_else(|| fit_range(points().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_err)?;
    for s in &panel.series {
        let color = RGBColor(s.color.0, s.color.1, s.color.2);
        let style = ShapeStyle::from(&color).stroke_width(2);
        let anno = match s.stroke {
            Stroke::Solid => chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(plot_err)?,
            Stroke::Dashed => chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
                .map_err(plot_err)?,
        };
        if s.label.is_empty() {
            continue;
        }
        let anno = anno.label(s.label.as_str());
        match s.stroke {
            Stroke::Solid => anno.legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            }),
            Stroke::Dashed => anno.legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 20, y)], 5, 3, color.stroke_width(2))
            }),
        };
    }
    chart
        .configure_series_labels()
        .position(match panel.legend {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::MiddleRight => SeriesLabelPosition::MiddleRight,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(plot_err)?;
    Ok(())
}
