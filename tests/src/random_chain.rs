//! Seeded random serial chains with generic geometry, written as URDF: every joint revolute about
//! a random unit axis, placed by a random origin (translation and roll-pitch-yaw), every link with
//! a random mass, centre of mass and a physically valid inertia tensor in a random orientation.
//! No angle is a multiple of π/2 and no entry of a transform is zero, so nothing folds away: the
//! worst case for a code generator, and the same file goes to Pinocchio in
//! `benches/pinocchio` (`cargo run -p robodyn-tests --example random_chain -- N SEED`).

use std::fmt::Write as _;

/// (joints, seed) of the chains that the Pinocchio harness times (`benches/pinocchio`, module
/// `robodyn_tests::random_{joints}_{seed}` when `tests/build.rs` generates them).
pub const BENCH: [(usize, u64); 3] = [(6, 1), (12, 1), (24, 1)];

/// A small deterministic generator (SplitMix64), so that a seed gives the same chain everywhere.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    /// A unit vector, uniform on the sphere.
    fn unit(&mut self) -> [f64; 3] {
        loop {
            let v = [
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            ];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if (0.2..=1.0).contains(&n) {
                return [v[0] / n, v[1] / n, v[2] / n];
            }
        }
    }
}

/// Rotation `Rz(y) Ry(p) Rx(r)` (URDF's roll-pitch-yaw), row-major.
fn rpy_matrix(r: f64, p: f64, y: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// The URDF text of a random chain of `joints` revolute joints from link `base` to link
/// `l{joints}`, named `random_{joints}_{seed}`.
pub fn urdf(joints: usize, seed: u64) -> String {
    let mut rng = Rng(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ joints as u64);
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(s, r#"<robot name="random_{joints}_{seed}">"#);
    let _ = writeln!(s, r#"  <link name="base"/>"#);
    for j in 1..=joints {
        let m = rng.uniform(0.5, 3.0);
        let c = [
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
        ];
        // principal moments of a box with random sides: the triangle inequalities hold
        let sides = [
            rng.uniform(0.05, 0.3),
            rng.uniform(0.05, 0.3),
            rng.uniform(0.05, 0.3),
        ];
        let sq = sides.map(|x| x * x);
        let d = [
            m * (sq[1] + sq[2]) / 12.0,
            m * (sq[0] + sq[2]) / 12.0,
            m * (sq[0] + sq[1]) / 12.0,
        ];
        let r = rpy_matrix(
            rng.uniform(-3.1, 3.1),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.1, 3.1),
        );
        // I = R diag(d) Rᵀ
        let i = |a: usize, b: usize| (0..3).map(|k| r[a][k] * d[k] * r[b][k]).sum::<f64>();
        let _ = writeln!(s, r#"  <link name="l{j}">"#);
        let _ = writeln!(s, r#"    <inertial>"#);
        let _ = writeln!(
            s,
            r#"      <origin xyz="{} {} {}" rpy="0 0 0"/>"#,
            c[0], c[1], c[2]
        );
        let _ = writeln!(s, r#"      <mass value="{m}"/>"#);
        let _ = writeln!(
            s,
            r#"      <inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/>"#,
            i(0, 0),
            i(0, 1),
            i(0, 2),
            i(1, 1),
            i(1, 2),
            i(2, 2)
        );
        let _ = writeln!(s, r#"    </inertial>"#);
        let _ = writeln!(s, r#"  </link>"#);
        let xyz = [
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        ];
        let rpy = [
            rng.uniform(-3.1, 3.1),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.1, 3.1),
        ];
        let axis = rng.unit();
        let parent = if j == 1 {
            "base".to_string()
        } else {
            format!("l{}", j - 1)
        };
        let _ = writeln!(s, r#"  <joint name="j{j}" type="revolute">"#);
        let _ = writeln!(s, r#"    <parent link="{parent}"/>"#);
        let _ = writeln!(s, r#"    <child link="l{j}"/>"#);
        let _ = writeln!(
            s,
            r#"    <origin xyz="{} {} {}" rpy="{} {} {}"/>"#,
            xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
        );
        let _ = writeln!(
            s,
            r#"    <axis xyz="{} {} {}"/>"#,
            axis[0], axis[1], axis[2]
        );
        let _ = writeln!(
            s,
            r#"    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>"#
        );
        let _ = writeln!(s, r#"  </joint>"#);
    }
    let _ = writeln!(s, "</robot>");
    s
}

/// The chain as a robodyn model file, through the URDF importer (as `robodyn import` writes it).
pub fn toml(joints: usize, seed: u64) -> String {
    use robodyn_codegen::model::urdf::{ImportOptions, UrdfSource, import, to_toml};
    let text = urdf(joints, seed);
    let name = format!("random_{joints}_{seed}.urdf");
    let model = import(
        UrdfSource::Text {
            text: &text,
            name: &name,
        },
        "base",
        &format!("l{joints}"),
        &[],
        &ImportOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    to_toml(&model, &name, "random_chain").unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The chain as a validated robodyn model.
pub fn robot(joints: usize, seed: u64) -> robodyn_codegen::model::Robot {
    let name = format!("random_{joints}_{seed}.urdf");
    robodyn_codegen::model::resolve::parse_str(
        &toml(joints, seed),
        &name,
        &format!("random_{joints}_{seed}"),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}
