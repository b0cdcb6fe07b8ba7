//! Generates no_std code: the seed's elastic 2R in f32, the seed's 4R in f64, and a floating
//! base carrying an elastic 2R (`tests/models/floating_2r_elastic.toml`) in f32.
fn main() {
    robodyn_codegen::Builder::new()
        .model("../../models/planar_2r_elastic.toml")
        .no_std()
        .scalar_f32()
        .compile_or_exit();
    robodyn_codegen::Builder::new()
        .model("../../models/planar_4r.toml")
        .no_std()
        .compile_or_exit();
    robodyn_codegen::Builder::new()
        .model("../models/floating_2r_elastic.toml")
        .no_std()
        .scalar_f32()
        .compile_or_exit();
}
