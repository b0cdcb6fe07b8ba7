//! `robodyn interaction`: interaction matrices of image point features, printed as JSON.
//!
//! Output (public contract): `{"points": [J_1, …, J_n], "centroid": J̄}` where each matrix is a list
//! of 2 rows of 6 numbers, columns ordered as the camera twist `(vx, vy, vz, ωx, ωy, ωz)` in the
//! camera frame. Extra keys: `"coordinates"` (`"pixel"` or `"normalized"`), `"focal"` (pixel
//! coordinates only) and `"twist_order"`.

use clap::Args;
use robodyn::visual::{
    ImagePlane, ImagePoint, InteractionMatrix, VisualError, centroid_interaction_matrix,
    point_interaction_matrix,
};
use serde_json::{Value, json};

/// Arguments of `robodyn interaction`.
#[derive(Args, Debug)]
pub struct InteractionArgs {
    /// Focal length λ in pixels (required for pixel coordinates).
    #[arg(
        long,
        required_unless_present = "normalized",
        conflicts_with = "normalized",
        allow_hyphen_values = true
    )]
    focal: Option<f64>,

    /// A point feature `u,v,Z`: image coordinates from the principal point and depth Z > 0.
    /// Repeat for several points; negative values also work as `--point=-30,40,1.5`.
    #[arg(
        long = "point",
        value_name = "U,V,Z",
        required = true,
        allow_hyphen_values = true,
        value_parser = parse_point
    )]
    points: Vec<ImagePoint>,

    /// The points are in normalized coordinates `x,y,Z` (x = X/Z, y = Y/Z); no focal length.
    #[arg(long)]
    normalized: bool,
}

/// Parses `u,v,Z` into a point; range checks are left to the library (which names the point).
fn parse_point(text: &str) -> Result<ImagePoint, String> {
    let fields: Vec<&str> = text.split(',').map(str::trim).collect();
    if fields.len() != 3 {
        return Err(format!(
            "expected three comma-separated numbers u,v,Z, got {} field(s) in {text:?}",
            fields.len()
        ));
    }
    let mut values = [0.0; 3];
    for (value, (field, name)) in values.iter_mut().zip(fields.iter().zip(["u", "v", "Z"])) {
        *value = field
            .parse::<f64>()
            .map_err(|_| format!("{name} = {field:?} is not a number (in {text:?})"))?;
    }
    Ok(ImagePoint::new(values[0], values[1], values[2]))
}

/// Runs the subcommand: prints the JSON document, or returns the error message.
pub fn run(args: &InteractionArgs) -> Result<(), String> {
    let document = interaction_json(args)?;
    let text = serde_json::to_string_pretty(&document).map_err(|e| e.to_string())?;
    crate::model_arg::emit(&format!("{text}\n"))?;
    Ok(())
}

fn interaction_json(args: &InteractionArgs) -> Result<Value, String> {
    let plane = match (args.normalized, args.focal) {
        (true, _) => ImagePlane::Normalized,
        (false, Some(focal)) => ImagePlane::Pixels { focal },
        (false, None) => return Err("--focal is required unless --normalized is given".into()),
    };
    let points = args
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            point_interaction_matrix(p, plane)
                .map(|j| matrix_json(&j))
                .map_err(|e| point_error(i + 1, e))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let centroid = centroid_interaction_matrix(&args.points, plane).map_err(|e| e.to_string())?;
    let mut document = json!({
        "coordinates": if args.normalized { "normalized" } else { "pixel" },
        "twist_order": ["vx", "vy", "vz", "wx", "wy", "wz"],
        "points": points,
        "centroid": matrix_json(&centroid),
    });
    if let ImagePlane::Pixels { focal } = plane {
        document["focal"] = json!(focal);
    }
    Ok(document)
}

/// The library's message for point `number` (1-based, in command-line order).
fn point_error(number: usize, error: VisualError) -> String {
    match error {
        VisualError::InvalidDepth { depth, .. } => format!(
            "--point #{number}: depth Z = {depth} is invalid: it must be finite and > 0 \
             (the point must lie in front of the camera)"
        ),
        VisualError::NonFiniteCoordinate {
            coordinate, value, ..
        } => format!("--point #{number}: coordinate {coordinate} = {value} is not finite"),
        VisualError::InvalidFocal { .. } => format!("--focal: {error}"),
        other => format!("--point #{number}: {other}"),
    }
}

/// Rows of a 2×6 matrix; `−0` is printed as `0`.
fn matrix_json(j: &InteractionMatrix) -> Value {
    let rows: Vec<Vec<f64>> = j
        .row_iter()
        .map(|row| row.iter().map(|x| x + 0.0).collect())
        .collect();
    json!(rows)
}
