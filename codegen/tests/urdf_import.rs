//! The URDF importer against Pinocchio: for each arm with a fixture in tests/fixtures/pinocchio,
//! the imported model's merged link mass properties and joint placements must match the bodies
//! Pinocchio built from the same URDF (after its own fixed-joint merging and joint locking), and
//! forward kinematics computed here from the model's numbers must reproduce Pinocchio's tool
//! pose at all 20 fixture states. The committed models/*.toml must be exactly what the importer
//! produces with the command written in their header.

use std::path::{Path, PathBuf};

use robodyn_codegen::model::file::{ModelFile, SScalar, Scalar};
use robodyn_codegen::model::urdf::{self, ImportOptions, UrdfSource};
use serde_json::Value;

type M3 = [[f64; 3]; 3];

struct Arm {
    key: &'static str,
    base: &'static str,
    tip: &'static str,
    locks: &'static [(&'static str, f64)],
}

const ARMS: &[Arm] = &[
    Arm {
        key: "panda",
        base: "panda_link0",
        tip: "panda_hand",
        locks: &[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)],
    },
    Arm {
        key: "ur5",
        base: "base_link",
        tip: "tool0",
        locks: &[],
    },
    Arm {
        key: "xarm7",
        base: "link_base",
        tip: "link7",
        locks: &[],
    },
    Arm {
        key: "kinova_j2s6s200",
        base: "base",
        tip: "j2s6s200_end_effector",
        locks: &[],
    },
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fixture(key: &str) -> Value {
    let path = repo().join(format!("tests/fixtures/pinocchio/{key}.json"));
    let text = std::fs::read_to_string(&path).expect("fixture");
    serde_json::from_str(&text).expect("fixture JSON")
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

fn vec3(v: &Value) -> [f64; 3] {
    [num(&v[0]), num(&v[1]), num(&v[2])]
}

fn mat3(v: &Value) -> M3 {
    [vec3(&v[0]), vec3(&v[1]), vec3(&v[2])]
}

fn scalar(s: &SScalar) -> f64 {
    match s.get_ref() {
        Scalar::Float(x) => *x,
        Scalar::Int(i) => *i as f64,
        Scalar::Expr(e) => panic!("unexpected expression {e}"),
    }
}

fn triple(v: &Option<toml::Spanned<Vec<SScalar>>>) -> [f64; 3] {
    let v = v.as_ref().expect("vector").get_ref();
    assert_eq!(v.len(), 3);
    [scalar(&v[0]), scalar(&v[1]), scalar(&v[2])]
}

// ---- independent rigid-body arithmetic for the check ----

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn apply(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

fn rot_x(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

fn rot_y(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

fn rot_z(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// URDF roll-pitch-yaw: Rz(yaw) Ry(pitch) Rx(roll).
fn rpy(r: &[f64; 3]) -> M3 {
    mul(&mul(&rot_z(r[2]), &rot_y(r[1])), &rot_x(r[0]))
}

/// Rotation about a unit axis, as exp([a]× t) through the Rodrigues formula.
fn about(a: &[f64; 3], t: f64) -> M3 {
    let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let k2 = mul(&k, &k);
    let (s, c) = t.sin_cos();
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = if i == j { 1.0 } else { 0.0 } + s * k[i][j] + (1.0 - c) * k2[i][j];
        }
    }
    r
}

#[derive(Clone, Copy)]
struct Tf {
    r: M3,
    p: [f64; 3],
}

impl Tf {
    fn then(&self, o: &Tf) -> Tf {
        let q = apply(&self.r, &o.p);
        Tf {
            r: mul(&self.r, &o.r),
            p: [q[0] + self.p[0], q[1] + self.p[1], q[2] + self.p[2]],
        }
    }
}

/// Tool pose in the base frame: Π (origin_i · motion_i(q_i)) · tool.
fn forward_kinematics(model: &ModelFile, q: &[f64]) -> Tf {
    let mut t = Tf {
        r: rpy(&[0.0; 3]),
        p: [0.0; 3],
    };
    for (joint, &qi) in model.joints.iter().zip(q) {
        let j = joint.get_ref();
        let o = j.origin.as_ref().expect("origin").get_ref();
        t = t.then(&Tf {
            r: rpy(&triple(&o.rpy)),
            p: triple(&o.xyz),
        });
        let axis = triple(&j.axis);
        let motion = match j.kind.get_ref().as_str() {
            "revolute" => Tf {
                r: about(&axis, qi),
                p: [0.0; 3],
            },
            "prismatic" => Tf {
                r: rpy(&[0.0; 3]),
                p: axis.map(|a| a * qi),
            },
            other => panic!("joint type {other}"),
        };
        t = t.then(&motion);
    }
    let tool = model
        .frames
        .iter()
        .map(|f| f.get_ref())
        .find(|f| f.name.get_ref() == "tool")
        .expect("tool frame");
    let last = model
        .joints
        .last()
        .expect("joints")
        .get_ref()
        .name
        .get_ref();
    assert_eq!(tool.parent.get_ref(), last);
    t.then(&Tf {
        r: rpy(&triple(&tool.rpy)),
        p: triple(&tool.xyz),
    })
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn flat(m: &M3) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

fn import_arm(arm: &Arm) -> ModelFile {
    let path = repo().join(format!("tests/fixtures/urdf/{}.urdf", arm.key));
    let locks: Vec<(String, f64)> = arm.locks.iter().map(|(j, v)| (j.to_string(), *v)).collect();
    let options = ImportOptions {
        name: Some(arm.key.to_string()),
        ..ImportOptions::default()
    };
    urdf::import(UrdfSource::Path(&path), arm.base, arm.tip, &locks, &options).expect("import")
}

fn check_fixture_chain(arm: &Arm, fx: &Value) {
    assert_eq!(fx["base"], arm.base);
    assert_eq!(fx["tip"], arm.tip);
    let locked = fx["locked_joints"].as_object().expect("locks");
    assert_eq!(locked.len(), arm.locks.len());
    for (j, v) in arm.locks {
        assert_eq!(num(&locked[*j]), *v, "{j}");
    }
}

#[test]
fn merged_links_match_pinocchio_bodies() {
    for arm in ARMS {
        let fx = fixture(arm.key);
        check_fixture_chain(arm, &fx);
        let model = import_arm(arm);
        let bodies = fx["bodies"].as_array().expect("bodies");
        assert_eq!(model.joints.len(), bodies.len(), "{}", arm.key);
        for (joint, body) in model.joints.iter().zip(bodies) {
            let j = joint.get_ref();
            let name = j.name.get_ref();
            assert_eq!(name, body["joint"].as_str().expect("name"), "{}", arm.key);
            let link = j.link.get_ref();
            let mass = scalar(link.mass.as_ref().expect("mass"));
            assert!(
                (mass - num(&body["mass"])).abs() <= 1e-12,
                "{name}: mass {mass} vs {}",
                body["mass"]
            );
            let com = triple(&link.com);
            let d = max_abs_diff(&com, &vec3(&body["com"]));
            assert!(d <= 1e-12, "{}/{name}: com differs by {d}", arm.key);
            let i = link.inertia.as_ref().expect("inertia").get_ref();
            let g = |s: &Option<SScalar>| scalar(s.as_ref().expect("entry"));
            let tensor = [
                [g(&i.ixx), g(&i.ixy), g(&i.ixz)],
                [g(&i.ixy), g(&i.iyy), g(&i.iyz)],
                [g(&i.ixz), g(&i.iyz), g(&i.izz)],
            ];
            let d = max_abs_diff(&flat(&tensor), &flat(&mat3(&body["inertia"])));
            assert!(d <= 1e-12, "{}/{name}: inertia differs by {d}", arm.key);

            // The joint placement in the previous joint's frame.
            let o = j.origin.as_ref().expect("origin").get_ref();
            let placement = &body["placement"];
            let d = max_abs_diff(&triple(&o.xyz), &vec3(&placement["translation"]));
            assert!(d <= 1e-12, "{}/{name}: origin xyz differs by {d}", arm.key);
            let d = max_abs_diff(
                &flat(&rpy(&triple(&o.rpy))),
                &flat(&mat3(&placement["rotation"])),
            );
            assert!(
                d <= 1e-12,
                "{}/{name}: origin rotation differs by {d}",
                arm.key
            );

            // Pinocchio's joint type names the axis for axis-aligned joints.
            let axis = triple(&j.axis);
            let expected = match body["joint_type"].as_str().expect("type") {
                "JointModelRX" | "JointModelRUBX" | "JointModelPX" => Some([1.0, 0.0, 0.0]),
                "JointModelRY" | "JointModelRUBY" | "JointModelPY" => Some([0.0, 1.0, 0.0]),
                "JointModelRZ" | "JointModelRUBZ" | "JointModelPZ" => Some([0.0, 0.0, 1.0]),
                _ => None,
            };
            if let Some(e) = expected {
                assert_eq!(axis, e, "{}/{name}", arm.key);
            }
        }
    }
}

#[test]
fn tool_pose_from_model_origins_matches_pinocchio() {
    for arm in ARMS {
        let fx = fixture(arm.key);
        let model = import_arm(arm);
        let g = triple(&model.model.gravity);
        assert_eq!(
            g.to_vec(),
            fx["gravity"]
                .as_array()
                .expect("g")
                .iter()
                .map(num)
                .collect::<Vec<_>>()
        );
        let states = fx["states"].as_array().expect("states");
        assert_eq!(states.len(), 20);
        for (k, state) in states.iter().enumerate() {
            let q: Vec<f64> = state["q"].as_array().expect("q").iter().map(num).collect();
            assert_eq!(q.len(), model.joints.len());
            let t = forward_kinematics(&model, &q);
            let dp = max_abs_diff(&t.p, &vec3(&state["tool_position"]));
            let dr = max_abs_diff(&flat(&t.r), &flat(&mat3(&state["tool_rotation"])));
            assert!(
                dp <= 1e-9 && dr <= 1e-9,
                "{} state {k}: position {dp}, rotation {dr}",
                arm.key
            );
        }
    }
}

#[test]
fn committed_models_are_the_importer_output() {
    for arm in ARMS {
        let path = repo().join(format!("models/{}.toml", arm.key));
        let committed = std::fs::read_to_string(&path).expect("model file");
        let command = committed
            .lines()
            .find_map(|l| l.strip_prefix("# Command: "))
            .expect("command line in header");
        let mut expected_command = format!(
            "robodyn import tests/fixtures/urdf/{}.urdf --base {} --tip {}",
            arm.key, arm.base, arm.tip
        );
        for (j, v) in arm.locks {
            expected_command.push_str(&format!(" --lock {j}={v}"));
        }
        expected_command.push_str(&format!(" --name {} -o models/{}.toml", arm.key, arm.key));
        assert_eq!(command, expected_command);
        // Import with the relative path of the header (run from the repository root).
        let urdf_rel = format!("tests/fixtures/urdf/{}.urdf", arm.key);
        let text = std::fs::read_to_string(repo().join(&urdf_rel)).expect("urdf");
        let locks: Vec<(String, f64)> =
            arm.locks.iter().map(|(j, v)| (j.to_string(), *v)).collect();
        let options = ImportOptions {
            name: Some(arm.key.to_string()),
            ..ImportOptions::default()
        };
        let model = urdf::import(
            UrdfSource::Text {
                text: &text,
                name: &urdf_rel,
            },
            arm.base,
            arm.tip,
            &locks,
            &options,
        )
        .expect("import");
        let regenerated = urdf::to_toml(&model, &urdf_rel, command).expect("toml");
        assert_eq!(
            committed, regenerated,
            "models/{}.toml is out of date",
            arm.key
        );
        // The committed file parses and gives the same kinematics as the fixture.
        let parsed: ModelFile = toml::from_str(&committed).expect("parse");
        let fx = fixture(arm.key);
        let state = &fx["states"][0];
        let q: Vec<f64> = state["q"].as_array().expect("q").iter().map(num).collect();
        let t = forward_kinematics(&parsed, &q);
        assert!(max_abs_diff(&t.p, &vec3(&state["tool_position"])) <= 1e-9);
    }
}
