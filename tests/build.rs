//! Generates every model of `models/` with the real build-script API, as a user crate would.
fn main() {
    robodyn_codegen::Builder::new()
        .model_dir("../models")
        .index("models.rs")
        .compile_or_exit();
}
