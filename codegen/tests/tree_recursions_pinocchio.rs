//! TIAGo (a mobile manipulator: a prismatic torso lift carrying an arm, a five-finger hand and a
//! head; 46 coordinates, wheels locked) against Pinocchio 4.1 (`trees/tiago.json` of
//! `tests/fixtures/pinocchio/make_tree_fixtures.py`), through the generator's own symbolic
//! recursions over the tree (composite rigid bodies, Newton–Euler, the frame recursions and the
//! `LᵀDL` solve) evaluated as straight-line programs: M, τ, g, c, the forward dynamics of a random
//! torque and every fixture frame's pose, Jacobian and classical drift, to 1e-9 relative.
//!
//! The whole derivation of this model (minimal coefficients, partial and time derivatives of
//! everything) takes half a minute and close to a gigabyte, too much for every test run; the
//! recursions checked here are the ones every generated function is built from, and the
//! coefficient restriction and emission are checked on the other trees (`pinocchio_trees.rs`).
//! The model file is `tests/fixtures/models/tiago.toml`, imported from example-robot-data's URDF
//! (not redistributed) with the wheels locked.

use robodyn_codegen::expr::{Arena, Id, Var, eval::Program};
use robodyn_codegen::factor;
use robodyn_codegen::mechanics::rnea::{self, Terms};
use robodyn_codegen::mechanics::{bodies, chain::Chain, crba, kinematics};
use robodyn_codegen::model::urdf::names::identifier;
use serde_json::Value;
mod common;
use common::{floats, root};

fn rel(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "sizes");
    let d: f64 = got.iter().zip(want).map(|(g, w)| (g - w).powi(2)).sum();
    let n: f64 = want.iter().map(|w| w * w).sum();
    (d / n.max(1e-300)).sqrt()
}

#[test]
fn tiago_recursions_match_pinocchio() {
    let path = root().join("tests/fixtures/pinocchio/trees/tiago.json");
    let fx: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("json");
    let robot = robodyn_codegen::model::load(&root().join("tests/fixtures/models/tiago.toml"))
        .expect("model");
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|n| identifier(n.as_str().expect("name")))
        .collect();
    let got: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    assert_eq!(got, names, "coordinates in Pinocchio's order");
    let n = robot.dof();
    assert_eq!(n, 46);
    let mut a = Arena::new();
    let chain = Chain::new(&mut a, &robot);
    let phys = bodies::physical(&mut a, &robot, &chain);
    let qd: Vec<Id> = (0..n).map(|i| a.var(Var::Qd(i as u32))).collect();
    let qdd: Vec<Id> = (0..n).map(|i| a.var(Var::Qdd(i as u32))).collect();
    let zeros = vec![a.zero(); n];
    let m = crba::mass_matrix(&mut a, &chain, &phys);
    let tau = rnea::inverse_dynamics(&mut a, &chain, &phys, &qd, &qdd, Terms::ALL);
    let g = rnea::inverse_dynamics(&mut a, &chain, &phys, &zeros, &zeros, Terms::RIGID);
    let c = rnea::inverse_dynamics(&mut a, &chain, &phys, &qd, &zeros, Terms::INERTIAL);
    let rhs: Vec<Id> = (0..n)
        .map(|k| {
            let u = a.var(Var::Input(k as u32));
            let h = a.add2(c[k], g[k]);
            a.sub(u, h)
        })
        .collect();
    let fd = factor::ltdl(&mut a, &m).solve(&mut a, &rhs);
    let frames = kinematics::frames(&mut a, &robot, &chain);
    let mut worst = std::collections::BTreeMap::<String, f64>::new();
    let states = fx["states"].as_array().expect("states");
    assert!(states.len() >= 10);
    let programs = [
        ("M", Program::new(&a, &m.concat())),
        ("tau", Program::new(&a, &tau)),
        ("g", Program::new(&a, &g)),
        ("c", Program::new(&a, &c)),
        ("forward dynamics", Program::new(&a, &fd)),
    ];
    let keys = ["M", "tau", "g", "c", "qdd_forward"];
    for (k, st) in states.iter().enumerate() {
        let (q, v, acc) = (floats(&st["q"]), floats(&st["v"]), floats(&st["a"]));
        let tau_r = floats(&st["tau_random"]);
        let env = |var: Var| match var {
            Var::Q(i) => q[i as usize],
            Var::Qd(i) => v[i as usize],
            Var::Qdd(i) => acc[i as usize],
            Var::Input(i) => tau_r[i as usize],
            _ => f64::NAN,
        };
        let mut note = |what: &str, e: f64| {
            assert!(e <= 1e-9, "{what}: relative error {e:.3e} at state {k}");
            let w = worst.entry(what.to_string()).or_insert(0.0);
            *w = w.max(e);
        };
        for ((what, prog), key) in programs.iter().zip(keys) {
            note(what, rel(&prog.eval(&env), &floats(&st[key])));
        }
        for f in &frames {
            let want = &st["frames"][f.name.as_str()];
            if want.is_null() {
                continue;
            }
            let pos = Program::new(&a, &f.position).eval(&env);
            note("frame position", rel(&pos, &floats(&want["position"])));
            let rot = Program::new(&a, &f.rotation.concat()).eval(&env);
            note("frame rotation", rel(&rot, &floats(&want["rotation"])));
            let jac = Program::new(&a, &f.jacobian.concat()).eval(&env);
            note("frame J", rel(&jac, &floats(&want["J"])));
            let jd = Program::new(&a, &f.jdot_qd).eval(&env);
            note("frame Jdot", rel(&jd, &floats(&want["Jdot_v"])));
        }
    }
    eprintln!("TIAGo against Pinocchio: {worst:?}");
    assert_eq!(worst.len(), 9, "every quantity compared, frames included");
}
