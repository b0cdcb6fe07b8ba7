//! The symbolic outputs of floating-base models ([`FloatingDerivation`]), evaluated as compiled
//! straight-line programs (`robodyn_codegen::numeric::FloatingEvaluator`, what `robodyn eval`
//! prints), against Pinocchio 4.1 on the fixtures of
//! `tests/fixtures/pinocchio/make_tree_fixtures.py` (`trees/solo12.json`): M, τ, g, c, the
//! forward dynamics of a random torque, every frame's pose, LOCAL_WORLD_ALIGNED Jacobian and
//! classical drift, A_g, Ȧ_g v, the centre of mass and its Jacobian, in Pinocchio's free-flyer
//! convention (q = position, quaternion x y z w, joints; v = base linear and angular velocity in
//! the base frame, joint rates). The model is `models/solo12.toml`, imported from the URDF with
//! `--floating`. Also: p equals the rank of Pinocchio's stacked regressor, with the URDF's
//! inertias symbolic so that no parameter is structurally zero.
//!
//! TALOS (38 velocity coordinates) is checked on its generated code in the tests crate, in
//! release mode; here it would make a debug test run crawl.

use robodyn_codegen::floating::FloatingDerivation;
use robodyn_codegen::model::urdf::{self, ImportOptions, UrdfSource};
use robodyn_codegen::numeric::FloatingEvaluator;
use serde_json::Value;
mod common;
use common::{floats, root};

fn fixture(name: &str) -> Value {
    let path = root().join(format!("tests/fixtures/pinocchio/trees/{name}.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json")
}

/// Worst entry error relative to the reference's largest magnitude (at least 1).
fn rel(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "sizes");
    let scale = want.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn solo12_matches_pinocchio() {
    let fx = fixture("solo12");
    let robot = robodyn_codegen::model::load(&root().join("models/solo12.toml")).expect("model");
    let d = FloatingDerivation::new(&robot).expect("derive");
    let nv = robot.dof() + 6;
    let e = FloatingEvaluator::new(&d, Vec::new());
    let mut worst: Vec<(&str, f64)> = Vec::new();
    let mut note = |what: &'static str, err: f64| match worst.iter_mut().find(|w| w.0 == what) {
        Some(w) => w.1 = w.1.max(err),
        None => worst.push((what, err)),
    };
    let states = fx["states"].as_array().expect("states");
    assert!(states.len() >= 10);
    for s in states {
        let (q, v, a) = (floats(&s["q"]), floats(&s["v"]), floats(&s["a"]));
        assert_eq!((q.len(), v.len()), (nv + 1, nv));
        let m = e.eval(&d.mass_matrix.concat(), false, &q, &v, &a, &[]);
        note("M", rel(&m, &floats(&s["M"])));
        note(
            "tau",
            rel(
                &e.eval(&d.inverse_dynamics, true, &q, &v, &a, &[]),
                &floats(&s["tau"]),
            ),
        );
        note(
            "g",
            rel(&e.eval(&d.gravity, true, &q, &v, &a, &[]), &floats(&s["g"])),
        );
        note(
            "c",
            rel(
                &e.eval(&d.coriolis, true, &q, &v, &a, &[]),
                &floats(&s["c"]),
            ),
        );
        let tau_r = floats(&s["tau_random"]);
        note(
            "forward dynamics",
            rel(
                &e.eval(&d.forward_dynamics, true, &q, &v, &[], &tau_r),
                &floats(&s["qdd_forward"]),
            ),
        );
        note(
            "A_g",
            rel(
                &e.eval(&d.centroidal_map.concat(), true, &q, &v, &a, &[]),
                &floats(&s["Ag"]),
            ),
        );
        note(
            "A_g drift",
            rel(
                &e.eval(&d.centroidal_drift, true, &q, &v, &[], &[]),
                &floats(&s["Ag_dot_v"]),
            ),
        );
        note(
            "com",
            rel(&e.eval(&d.com, true, &q, &v, &a, &[]), &floats(&s["com"])),
        );
        note(
            "Jcom",
            rel(
                &e.eval(&d.com_jacobian.concat(), true, &q, &v, &a, &[]),
                &floats(&s["Jcom"]),
            ),
        );
        // regressor times coefficients = τ
        let y = e.eval(&d.regressor.concat(), true, &q, &v, &a, &[]);
        let p = d.dynamic.len();
        let ya: Vec<f64> = (0..nv)
            .map(|r| (0..p).map(|c| y[r * p + c] * e.coefficients()[c]).sum())
            .collect();
        note("Y a", rel(&ya, &floats(&s["tau"])));
        for f in &d.frames {
            let want = &s["frames"][f.name.to_uppercase()];
            assert!(want.is_object(), "frame {} in the fixture", f.name);
            let pos = e.eval(&f.position, true, &q, &v, &a, &[]);
            note("frame position", rel(&pos, &floats(&want["position"])));
            let rot = e.eval(&f.rotation.concat(), true, &q, &v, &a, &[]);
            note("frame rotation", rel(&rot, &floats(&want["rotation"])));
            let jac = e.eval(&f.jacobian.concat(), true, &q, &v, &a, &[]);
            note("frame J", rel(&jac, &floats(&want["J"])));
            let jd = e.eval(&f.jdot_v, true, &q, &v, &[], &[]);
            note("frame Jdot v", rel(&jd, &floats(&want["Jdot_v"])));
        }
    }
    eprintln!("solo12 against Pinocchio, worst relative errors: {worst:?}");
    for (what, err) in &worst {
        assert!(*err <= 1e-9, "{what}: {err:e}");
    }
    assert_eq!(worst.len(), 14);
}

/// p with every inertia symbolic, against the rank of Pinocchio's stacked regressor (the same
/// with gravity off for p_M: M's coefficients).
#[test]
fn solo12_coefficient_count_is_pinocchio_rank() {
    let fx = fixture("solo12");
    let opts = ImportOptions {
        symbolic_inertia: true,
        name: Some("solo12".to_string()),
        floating: true,
        ..ImportOptions::default()
    };
    let path = root().join("tests/fixtures/urdf/solo12.urdf");
    let file = urdf::import_tree(UrdfSource::Path(&path), None, &[], &opts).expect("import");
    let text = toml::to_string(&file).expect("toml");
    let robot = robodyn_codegen::model::parse_str(&text, "solo12.urdf", "solo12").expect("model");
    let d = FloatingDerivation::new(&robot).expect("derive");
    let rank = &fx["regressor_rank"];
    assert_eq!(
        d.dynamic.len() as u64,
        rank["gravity_on"]["rank"].as_u64().expect("rank")
    );
    assert_eq!(
        d.inertial.len() as u64,
        rank["gravity_off"]["rank"].as_u64().expect("rank")
    );
}
