//! Generates every model of `models/` with the real build-script API, as a user crate would,
//! plus the reduced model of the seed's 4R with its last two joints held fixed.
fn main() {
    robodyn_codegen::Builder::new()
        .model_dir("../models")
        .reduced_of("planar_4r", "planar_4r_fixed", &["q3", "q4"])
        .index("models.rs")
        .compile_or_exit();
}
