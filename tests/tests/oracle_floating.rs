//! A floating-base model with motors and elastic joints on two branches
//! (`tests/models/floating_hand_elastic.toml`: the rotor of the root joint carried by the free
//! base, complete rotor model) against the independent multibody oracle, which only knows fixed
//! bases.
//!
//! The route: at any instant a free base moves like the last body of six virtual joints on a
//! fixed base, prismatic along x, y, z then revolute about x, y, z, taken at zero rotation
//! angles, with the base body's mass on the last one and the world axes aligned with the base's
//! at that instant (so gravity becomes `Rᵀ g`). At zero angles the virtual rates are the base's
//! body twist (`ṗ = v_b`, `φ̇ = ω_b`), so `M` is the same matrix, and the virtual generalized
//! forces are the base wrench in the base frame; the accelerations differ by the rates of the
//! frames: `p̈ = v̇_b + ω_b × v_b` and, for `R = Rx(φ1) Ry(φ2) Rz(φ3)`,
//! `φ̈ = ω̇_b + (−ω2 ω3, ω1 ω3, −ω1 ω2)`. The virtual model file is written here from the floating
//! one (`robodyn_codegen::model::file`), and the oracle reads it.
//!
//! Checked at random states, each against the oracle to 1e-10 relative: `M`, `τ`, `g`, `c`, and
//! the elastic forces, every frame's world position and Jacobian (the oracle's, rotated by `R`,
//! moved by the base position), and the forward dynamics undoes `τ`.

use nalgebra::{DMatrix, Matrix3, SVector, UnitQuaternion, Vector3};
use rand::Rng;
use robodyn_codegen::model::file::{JointSpec, LinkSpec, ModelFile, OriginSpec, Scalar};
use robodyn_tests::floating_hand_elastic::{FloatingHandElastic, NQ, NV};
use robodyn_tests::oracle::Oracle;
use robodyn_tests::sampling::rng;
use toml::Spanned;

const TOL: f64 = 1e-10;

fn model_text() -> String {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/floating_hand_elastic.toml"
    );
    std::fs::read_to_string(path).expect("model file")
}

fn s<T>(x: T) -> Spanned<T> {
    Spanned::new(0..0, x)
}

fn num(x: f64) -> Spanned<Scalar> {
    s(Scalar::Float(x))
}

/// The fixed-base model of six virtual joints carrying the base body, then the floating model's
/// joints (those on the base now on `rz`), with gravity `g_base`.
fn virtual_model(text: &str, g_base: &Vector3<f64>) -> robodyn_codegen::model::Robot {
    let mut file: ModelFile = toml::from_str(text).expect("model file parses");
    let base = file.base.take().expect("a floating base").into_inner();
    let base_link = base.link.expect("base link").into_inner();
    let massless = || LinkSpec {
        mass: Some(num(0.0)),
        com: None,
        inertia: None,
    };
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut joints = Vec::new();
    for (k, name) in ["px", "py", "pz", "rx", "ry", "rz"].iter().enumerate() {
        joints.push(s(JointSpec {
            name: s(name.to_string()),
            kind: s(if k < 3 { "prismatic" } else { "revolute" }.to_string()),
            parent: None,
            dh: None,
            mdh: None,
            origin: Some(s(OriginSpec {
                xyz: None,
                rpy: None,
            })),
            axis: Some(s(axes[k % 3].iter().map(|&x| num(x)).collect())),
            stiffness: None,
            friction: None,
            limits: None,
            link: s(if k == 5 {
                base_link.clone()
            } else {
                massless()
            }),
            motor: None,
        }));
    }
    for mut j in std::mem::take(&mut file.joints) {
        let spec = j.get_mut();
        if spec.parent.as_ref().is_some_and(|p| p.get_ref() == "base") {
            spec.parent = Some(s("rz".to_string()));
        }
        joints.push(j);
    }
    file.joints = joints;
    for f in &mut file.frames {
        let spec = f.get_mut();
        if spec.parent.get_ref() == "base" {
            spec.parent = s("rz".to_string());
        }
    }
    file.model.name = Some(s("virtual_joints".to_string()));
    file.model.gravity = Some(s(g_base.iter().map(|&x| num(x)).collect()));
    let text = toml::to_string(&file).expect("serializes");
    robodyn_codegen::model::parse_str(&text, "virtual_joints.toml", "virtual_joints")
        .expect("virtual model")
}

fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    (got - want).norm() / want.norm().max(1e-300)
}

fn dm<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

#[test]
fn floating_base_matches_the_oracle_through_virtual_joints() {
    let text = model_text();
    let model = FloatingHandElastic::default();
    let g_world = Vector3::new(0.3, -1.1, -9.7);
    let nj = NV - 6;
    let mut r = rng(41);
    let mut worst = std::collections::BTreeMap::<&str, f64>::new();
    let mut note = |what: &'static str, e: f64| {
        assert!(e <= TOL, "{what}: relative error {e:.3e}");
        let w = worst.entry(what).or_insert(0.0);
        *w = w.max(e);
    };
    for _ in 0..6 {
        let mut q = SVector::<f64, NQ>::zeros();
        for i in 0..3 {
            q[i] = r.gen_range(-1.0..1.0);
        }
        let quat: [f64; 4] = std::array::from_fn(|_| r.gen_range(-1.0..1.0));
        for i in 0..4 {
            q[3 + i] = quat[i];
        }
        for i in 0..nj {
            q[7 + i] = r.gen_range(-2.0..2.0);
        }
        let v = SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-2.0..2.0));
        let a = SVector::<f64, NV>::from_fn(|_, _| r.gen_range(-3.0..3.0));
        let rot: Matrix3<f64> = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            quat[3], quat[0], quat[1], quat[2],
        ))
        .to_rotation_matrix()
        .into_inner();
        let g_base = rot.transpose() * g_world;
        let vr = virtual_model(&text, &g_base);
        let oracle = Oracle::new(&vr, &[]);
        // the virtual state: p = base position, φ = 0, rates = the body twist
        let mut qv = vec![0.0; NV];
        qv[..3].copy_from_slice(&[q[0], q[1], q[2]]);
        qv[6..].copy_from_slice(&q.as_slice()[7..]);
        let qdv: Vec<f64> = v.iter().copied().collect();
        let (vb, w) = (
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        );
        let dvb = Vector3::new(a[0], a[1], a[2]) + w.cross(&vb);
        let dw =
            Vector3::new(a[3], a[4], a[5]) + Vector3::new(-w[1] * w[2], w[0] * w[2], -w[0] * w[1]);
        let mut qddv: Vec<f64> = a.iter().copied().collect();
        qddv[..3].copy_from_slice(dvb.as_slice());
        qddv[3..6].copy_from_slice(dw.as_slice());

        note(
            "M",
            rel(&dm(&model.mass_matrix(&q)), &oracle.mass_matrix(&qv)),
        );
        let tau = model.inverse_dynamics(&q, &v, &a);
        let want = oracle.inverse_dynamics(&qv, &qdv, &qddv);
        note(
            "tau",
            rel(
                &dm(&tau),
                &DMatrix::from_column_slice(NV, 1, want.as_slice()),
            ),
        );
        let g = oracle.gravity(&qv);
        note(
            "g",
            rel(
                &dm(&model.gravity(&q)),
                &DMatrix::from_column_slice(NV, 1, g.as_slice()),
            ),
        );
        // c: the base at zero body acceleration is a virtual motion with the rate terms above
        let mut qdd_c = vec![0.0; NV];
        qdd_c[..3].copy_from_slice(w.cross(&vb).as_slice());
        qdd_c[3..6].copy_from_slice(&[-w[1] * w[2], w[0] * w[2], -w[0] * w[1]]);
        let c = oracle.inverse_dynamics(&qv, &qdv, &qdd_c)
            - oracle.gravity(&qv)
            - oracle.joint_forces(&qv, &qdv);
        note(
            "c",
            rel(
                &dm(&model.coriolis(&q, &v)),
                &DMatrix::from_column_slice(NV, 1, c.as_slice()),
            ),
        );
        let jf = oracle.joint_forces(&qv, &qdv);
        note(
            "joint forces",
            rel(
                &dm(&model.joint_forces(&q, &v)),
                &DMatrix::from_column_slice(NV, 1, jf.as_slice()),
            ),
        );
        let fd = model
            .forward_dynamics(&q, &v, &tau)
            .expect("forward dynamics");
        note("forward dynamics", rel(&dm(&fd), &dm(&a)));
        // frames: the oracle's, in base-aligned axes at the base position, rotated by R
        let p_b = Vector3::new(q[0], q[1], q[2]);
        for (k, f) in robodyn_tests::floating_hand_elastic::Frame::ALL
            .iter()
            .enumerate()
        {
            let pose = oracle.frame_pose(k, &qv);
            let p_l = pose.p - p_b;
            let want = p_b + rot * p_l;
            note(
                "frame position",
                (model.pose(*f, &q).position - want).norm() / want.norm(),
            );
            let jv = oracle.frame_jacobian(k, &qv);
            let mut rr = DMatrix::zeros(6, 6);
            rr.view_mut((0, 0), (3, 3)).copy_from(&rot);
            rr.view_mut((3, 3), (3, 3)).copy_from(&rot);
            note("frame J", rel(&dm(&model.jacobian(*f, &q)), &(rr * jv)));
        }
    }
    eprintln!("floating_hand_elastic against the oracle: {worst:?}");
    assert_eq!(worst.len(), 8);
}
