//! Reading the committed Pinocchio fixtures (`tests/fixtures/pinocchio/`): shared by the test
//! files that compare against them.

use nalgebra::{DMatrix, DVector};
use serde_json::Value;

/// The fixture `tests/fixtures/pinocchio/<name>.json` (`name` may hold a folder).
pub fn pinocchio_fixture(name: &str) -> Value {
    let path = format!(
        "{}/fixtures/pinocchio/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A JSON array of numbers.
pub fn vector(v: &Value) -> DVector<f64> {
    let a = v.as_array().expect("array");
    DVector::from_iterator(a.len(), a.iter().map(|x| x.as_f64().expect("number")))
}

/// A JSON array of rows of numbers.
pub fn matrix(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().expect("array of rows");
    let m = rows[0].as_array().expect("row").len();
    DMatrix::from_fn(rows.len(), m, |i, j| rows[i][j].as_f64().expect("number"))
}

/// A tree fixture's coordinate names (`joint_names`) as the URDF importer turns them into
/// identifiers, to match the generated `COORDINATES` by name.
#[allow(dead_code)] // used by the tree and floating-base fixture tests only
pub fn joint_identifiers(fx: &Value) -> Vec<String> {
    fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|n| robodyn_codegen::model::urdf::names::identifier(n.as_str().expect("name")))
        .collect()
}
