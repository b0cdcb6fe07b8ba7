//! The floating-base configuration space (`robodyn::floating`) against Pinocchio 4.1 on the
//! fixtures of solo12 and TALOS (`tests/fixtures/pinocchio/trees/`): at every recorded state,
//! `integrate(q, dv, dt)` equals Pinocchio's `integrate(q, dv dt)` (base position, orientation as
//! a rotation matrix, so that the quaternion's sign does not matter, and joints) and
//! `difference(q, q_next)` equals Pinocchio's `difference`, both to 1e-12; `neutral` equals
//! Pinocchio's `neutral`.

use nalgebra::UnitQuaternion;
use robodyn::floating::{difference, integrate, neutral, orientation};

// the shared fixture readers; `matrix` is not needed here
#[allow(dead_code)]
mod common;
use common::{pinocchio_fixture, vector};

fn rotation(q: &[f64]) -> nalgebra::Matrix3<f64> {
    let r: UnitQuaternion<f64> = orientation(q).expect("unit quaternion");
    r.to_rotation_matrix().into_inner()
}

#[test]
fn integrate_and_difference_match_pinocchio() {
    for key in ["solo12", "talos_reduced"] {
        let fx = pinocchio_fixture(&format!("trees/{key}"));
        let nv = fx["nv"].as_u64().expect("nv") as usize;
        assert_eq!(
            neutral(nv),
            vector(&fx["neutral"]).as_slice().to_vec(),
            "{key}"
        );
        let states = fx["states"].as_array().expect("states");
        assert!(!states.is_empty());
        let mut worst = 0.0f64;
        for (k, st) in states.iter().enumerate() {
            let q = vector(&st["q"]);
            let dv = vector(&st["dv"]);
            let dt = st["dt"].as_f64().expect("dt");
            let want = vector(&st["q_next"]);
            let got = integrate(q.as_slice(), dv.as_slice(), dt).expect("valid");
            let e_p = (0..3).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max);
            let e_r = (rotation(&got) - rotation(want.as_slice())).amax();
            let e_j = (7..got.len())
                .map(|i| (got[i] - want[i]).abs())
                .fold(0.0, f64::max);
            let d = difference(q.as_slice(), want.as_slice()).expect("valid");
            let d_want = vector(&st["difference"]);
            let e_d = (0..nv)
                .map(|i| (d[i] - d_want[i]).abs())
                .fold(0.0, f64::max);
            for (what, e) in [
                ("position", e_p),
                ("rotation", e_r),
                ("joints", e_j),
                ("difference", e_d),
            ] {
                assert!(e < 1e-12, "{key} state {k}: {what} error {e:e}");
                worst = worst.max(e);
            }
        }
        eprintln!("{key}: integrate/difference worst error against Pinocchio {worst:.1e}");
    }
}
