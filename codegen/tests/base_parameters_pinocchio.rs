//! The number of minimal coefficients of the real arms against an independent route: the
//! numerical rank of Pinocchio's joint-torque regressor (10 standard parameters per body) stacked
//! over random states, recorded in the fixtures by `tests/fixtures/pinocchio/make_fixtures.py`.
//! The URDFs are imported with symbolic inertia, so no inertial parameter is structurally zero.

use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::model::urdf::{self, ImportOptions, UrdfSource};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

struct Rank {
    on: usize,
    off: usize,
    off_dropped: f64,
    on_dropped: f64,
}

fn fixture(name: &str) -> (serde_json::Value, Rank) {
    let path = root().join(format!("tests/fixtures/pinocchio/{name}.json"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("fixture")).expect("json");
    let r = &v["regressor_rank"];
    let rank = Rank {
        on: r["gravity_on"]["rank"].as_u64().expect("rank") as usize,
        off: r["gravity_off"]["rank"].as_u64().expect("rank") as usize,
        on_dropped: r["gravity_on"]["largest_dropped_sv_ratio"]
            .as_f64()
            .expect("ratio"),
        off_dropped: r["gravity_off"]["largest_dropped_sv_ratio"]
            .as_f64()
            .expect("ratio"),
    };
    (v, rank)
}

/// The fixture's `locked_joints` as `(joint, value)` pairs.
fn locks(fx: &serde_json::Value) -> Vec<(String, f64)> {
    fx["locked_joints"]
        .as_object()
        .map(|m| {
            m.iter()
                .map(|(k, v)| (k.clone(), v.as_f64().expect("lock value")))
                .collect()
        })
        .unwrap_or_default()
}

fn derive(name: &str) -> Derivation {
    let (fx, _) = fixture(name);
    if fx["bodies"][0].get("v_index").is_some() {
        return derive_tree(name, &fx);
    }
    let urdf_path = root().join(format!("tests/fixtures/urdf/{name}.urdf"));
    let locks = locks(&fx);
    let base = fx["base"].as_str().expect("base");
    let tip = fx["tip"].as_str().expect("tip");
    let opts = ImportOptions {
        symbolic_inertia: true,
        name: Some(name.to_string()),
        ..ImportOptions::default()
    };
    let file =
        urdf::import(UrdfSource::Path(&urdf_path), base, tip, &locks, &opts).expect("import");
    let text = toml::to_string(&file).expect("toml");
    let robot =
        robodyn_codegen::model::parse_str(&text, &format!("{name}.urdf"), name).expect("resolve");
    Derivation::new(&robot).expect("derive")
}

/// A whole-tree import (fixtures in `trees/`: no tip), checked for Pinocchio's coordinate order
/// and parents on the way.
fn derive_tree(name: &str, fx: &serde_json::Value) -> Derivation {
    let key = name.trim_start_matches("trees/");
    let urdf_path = root().join(format!("tests/fixtures/urdf/{key}.urdf"));
    let locks = locks(fx);
    // a <mimic> that Pinocchio did not apply is an independent coordinate on both sides
    let mimic = fx["mimic_ignored"]
        .as_array()
        .is_some_and(|m| !m.is_empty());
    let opts = ImportOptions {
        symbolic_inertia: true,
        name: Some(key.to_string()),
        independent_mimic: mimic,
        ..ImportOptions::default()
    };
    let file =
        urdf::import_tree(UrdfSource::Path(&urdf_path), None, &locks, &opts).expect("import");
    let text = toml::to_string(&file).expect("toml");
    let robot =
        robodyn_codegen::model::parse_str(&text, &format!("{key}.urdf"), key).expect("resolve");
    let id = urdf::names::identifier;
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|n| id(n.as_str().expect("name")))
        .collect();
    let got: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    assert_eq!(got, names, "{key}: coordinates in Pinocchio's order");
    for (j, body) in fx["bodies"].as_array().expect("bodies").iter().enumerate() {
        let parent = body["parent"].as_str().expect("parent");
        let want = names.iter().position(|n| *n == id(parent));
        assert_eq!(
            robot.joints[j].parent, want,
            "{key}: parent of {}",
            names[j]
        );
    }
    Derivation::new(&robot).expect("derive")
}

/// p (full model, gravity on) and p_M (inertial term = the model without gravity) against
/// Pinocchio's ranks. A coefficient the generator reports as *nearly* dependent (rounded angles in
/// the URDF) is one that a tolerance-based rank drops: Pinocchio must then have dropped a singular
/// value well above round-off, which the test also checks.
fn check(name: &str) {
    let (_, rank) = fixture(name);
    let d = derive(name);
    let near_on = d.dynamic.basis.near.len();
    let near_off = d.inertial.basis.near.len();
    assert_eq!(
        d.dynamic.len() - near_on,
        rank.on,
        "{name}: p = {} ({near_on} nearly dependent) vs Pinocchio {}",
        d.dynamic.len(),
        rank.on
    );
    assert_eq!(
        d.inertial.len() - near_off,
        rank.off,
        "{name}: p_M = {} ({near_off} nearly dependent) vs Pinocchio {}",
        d.inertial.len(),
        rank.off
    );
    if near_on > 0 {
        assert!(
            rank.on_dropped > 1e-10,
            "{name}: Pinocchio saw no near-dependency ({:e})",
            rank.on_dropped
        );
    }
    if near_off > 0 {
        assert!(
            rank.off_dropped > 1e-10,
            "{name}: Pinocchio saw no near-dependency ({:e})",
            rank.off_dropped
        );
    }
}

#[test]
fn panda_has_43_base_parameters() {
    check("panda");
}

#[test]
fn ur5_has_36_base_parameters() {
    check("ur5");
}

#[test]
fn xarm7_matches_pinocchio_up_to_rounded_angles() {
    check("xarm7");
}

#[test]
fn kinova_matches_pinocchio() {
    check("kinova_j2s6s200");
}

/// Trees: the Allegro hand (four fingers on a fixed palm, thumb included) and the Panda with
/// both fingers free (a chain ending in a branch).
#[test]
fn allegro_hand_has_94_base_parameters() {
    check("trees/allegro_hand");
}

#[test]
fn panda_with_free_fingers_has_51_base_parameters() {
    check("trees/panda_fingers");
}

#[test]
fn builder_takes_a_urdf_directly() {
    let out = robodyn_codegen::Builder::new()
        .model_urdf_with(
            root().join("tests/fixtures/urdf/ur5.urdf"),
            "base_link",
            "tool0",
            &[],
            ImportOptions {
                name: Some("ur5_direct".into()),
                ..ImportOptions::default()
            },
        )
        .generate()
        .expect("generates");
    assert_eq!(out.len(), 1);
    assert!(out[0].source.contains("pub mod ur5_direct {"));
    let err = robodyn_codegen::Builder::new()
        .model_urdf(
            root().join("tests/fixtures/urdf/ur5.urdf"),
            "base_link",
            "no_such_link",
        )
        .generate()
        .expect_err("bad tip");
    assert!(err.to_string().contains("no_such_link"), "{err}");
}
