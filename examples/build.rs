//! Generates the robots the examples use, exactly as a user crate would: the seed's elastic 2R
//! and 4R from the workspace's `models/`, the 2R's reduced rotor model from `tests/models/`, and
//! this package's own robot from `models/`, and the floating-base quadruped solo12.
fn main() {
    robodyn_codegen::Builder::new()
        .model("../models/planar_2r_elastic.toml")
        .model("../models/planar_4r.toml")
        .model("../tests/models/planar_2r_elastic_simplified.toml")
        .model("models/scara_elastic.toml")
        .model("../models/solo12.toml")
        .compile_or_exit();
}
