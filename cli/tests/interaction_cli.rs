//! `robodyn interaction` run as a user would: the built binary, its JSON on stdout, its errors on
//! stderr. Expected matrices are worked out by hand from the point-feature formula
//! `[−λ/Z, 0, u/Z, uv/λ, −(λ²+u²)/λ, v; 0, −λ/Z, v/Z, (λ²+v²)/λ, −uv/λ, −u]`.

#![allow(clippy::unwrap_used)]

use std::process::{Command, Output};

use serde_json::Value;

fn robodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .output()
        .unwrap()
}

fn json_of(args: &[&str]) -> Value {
    let out = robodyn(args);
    assert!(
        out.status.success(),
        "robodyn {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn matrix(value: &Value) -> Vec<Vec<f64>> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            let row: Vec<f64> = row
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(row.len(), 6);
            row
        })
        .collect()
}

fn assert_matrix(value: &Value, expected: [[f64; 6]; 2]) {
    let m = matrix(value);
    assert_eq!(m.len(), 2);
    for (r, (got, want)) in m.iter().zip(expected.iter()).enumerate() {
        for (c, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-9, "entry ({r}, {c}): {g} vs {w}");
        }
    }
}

// λ = 500, (u, v, Z) = (−30, 40, 1.5):
// −λ/Z = −333.33…, u/Z = −20, uv/λ = −2.4, −(λ²+u²)/λ = −501.8, v/Z = 26.66…, (λ²+v²)/λ = 503.2.
const P1: [[f64; 6]; 2] = [
    [-1000.0 / 3.0, 0.0, -20.0, -2.4, -501.8, 40.0],
    [0.0, -1000.0 / 3.0, 80.0 / 3.0, 503.2, 2.4, 30.0],
];
// λ = 500, (u, v, Z) = (20, −10, 3):
// −λ/Z = −166.66…, u/Z = 6.66…, uv/λ = −0.4, −(λ²+u²)/λ = −500.8, v/Z = −3.33…, (λ²+v²)/λ = 500.2.
const P2: [[f64; 6]; 2] = [
    [-500.0 / 3.0, 0.0, 20.0 / 3.0, -0.4, -500.8, -10.0],
    [0.0, -500.0 / 3.0, -10.0 / 3.0, 500.2, 0.4, -20.0],
];

#[test]
fn pixel_points_and_their_centroid() {
    let doc = json_of(&[
        "interaction",
        "--focal",
        "500",
        "--point=-30,40,1.5",
        "--point",
        "20,-10,3",
    ]);
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert_matrix(&points[0], P1);
    assert_matrix(&points[1], P2);
    // Centroid: the entry-wise mean of the two matrices above, worked out by hand
    // (−λ⟨1/Z⟩ = −250, ⟨u/Z⟩ = −20/3, ⟨uv⟩/λ = −1.4, −λ − ⟨u²⟩/λ = −501.3, v̄ = 15, …).
    assert_matrix(
        &doc["centroid"],
        [
            [-250.0, 0.0, -20.0 / 3.0, -1.4, -501.3, 15.0],
            [0.0, -250.0, 35.0 / 3.0, 501.7, 1.4, 5.0],
        ],
    );
    assert_eq!(doc["coordinates"], "pixel");
    assert_eq!(doc["focal"].as_f64(), Some(500.0));
    assert_eq!(doc["twist_order"][0], "vx");
    assert_eq!(doc["twist_order"][5], "wz");
}

#[test]
fn negative_values_also_parse_as_a_separate_argument() {
    let doc = json_of(&["interaction", "--focal", "500", "--point", "-30,40,1.5"]);
    assert_matrix(&doc["points"][0], P1);
    // One point: the centroid is the point itself.
    assert_matrix(&doc["centroid"], P1);
}

#[test]
fn normalized_coordinates() {
    // (x, y, Z) = (0.1, −0.2, 2): −1/Z = −0.5, x/Z = 0.05, xy = −0.02, −(1+x²) = −1.01, y = −0.2,
    // y/Z = −0.1, 1 + y² = 1.04, −xy = 0.02, −x = −0.1.
    let doc = json_of(&["interaction", "--normalized", "--point", "0.1,-0.2,2"]);
    assert_matrix(
        &doc["points"][0],
        [
            [-0.5, 0.0, 0.05, -0.02, -1.01, -0.2],
            [0.0, -0.5, -0.1, 1.04, 0.02, -0.1],
        ],
    );
    assert_eq!(doc["coordinates"], "normalized");
    assert!(doc.get("focal").is_none());
}

#[test]
fn principal_point_prints_plain_zeros() {
    let out = robodyn(&["interaction", "--focal", "500", "--point", "0,0,2"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("-0.0"), "{text}");
}

fn failure(args: &[&str]) -> String {
    let out = robodyn(args);
    assert!(
        !out.status.success(),
        "robodyn {args:?} unexpectedly succeeded"
    );
    assert!(out.stdout.is_empty(), "no JSON on failure");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn bad_input_gives_a_clear_message_and_non_zero_exit() {
    let msg = failure(&[
        "interaction",
        "--focal",
        "500",
        "--point",
        "1,2,3",
        "--point",
        "1,2,-1",
    ]);
    assert!(
        msg.contains("--point #2") && msg.contains("depth Z = -1"),
        "{msg}"
    );
    let msg = failure(&["interaction", "--focal", "500", "--point", "1,2,0"]);
    assert!(msg.contains("depth Z = 0"), "{msg}");
    let msg = failure(&["interaction", "--focal", "500", "--point", "NaN,2,1"]);
    assert!(msg.contains("u = NaN"), "{msg}");
    let msg = failure(&["interaction", "--focal", "500", "--point", "1,2"]);
    assert!(msg.contains("three comma-separated numbers"), "{msg}");
    let msg = failure(&["interaction", "--focal", "500", "--point", "1,x,3"]);
    assert!(msg.contains("v = \"x\" is not a number"), "{msg}");
    let msg = failure(&["interaction", "--focal", "-5", "--point", "1,2,3"]);
    assert!(msg.contains("focal length -5"), "{msg}");
    let msg = failure(&["interaction", "--point", "1,2,3"]);
    assert!(msg.contains("--focal"), "{msg}");
    let msg = failure(&["interaction", "--focal", "500"]);
    assert!(msg.contains("--point"), "{msg}");
    let msg = failure(&[
        "interaction",
        "--normalized",
        "--focal",
        "500",
        "--point",
        "1,2,3",
    ]);
    assert!(msg.contains("cannot be used with"), "{msg}");
}
