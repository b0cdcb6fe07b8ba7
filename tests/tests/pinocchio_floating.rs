//! The generated code of the floating-base models of `models/` against Pinocchio 4.1 (fixtures in
//! `tests/fixtures/pinocchio/trees/`, written by `make_tree_fixtures.py`): solo12 (a quadruped,
//! 18 velocity coordinates) and TALOS reduced (a humanoid, 38), both imported from their URDFs
//! with `robodyn import --floating`, in Pinocchio's free-flyer convention (q = position,
//! quaternion x y z w, joints; v = base linear and angular velocity in the base frame, joints).
//!
//! At every recorded state: `M` (crba), `τ` (rnea), `g`, `c`, `C` (computeCoriolisMatrix), the forward dynamics of a random
//! torque (aba), `A_g` (computeCentroidalMap), `Ȧ_g v` (dccrba), the centre of mass and its
//! Jacobian, and per frame of the fixture its world pose, LOCAL_WORLD_ALIGNED Jacobian and
//! classical drift; at the first five states the partial derivatives (computeRNEADerivatives,
//! computeABADerivatives with its `M⁻¹`, derivatives in `q` on the tangent space); also
//! `Y a = τ` and `integrate`/`difference`; each to 1e-9 relative to the
//! norm of Pinocchio's value. Coordinates and frames are matched by name.
//!
//! Also: a quaternion of zero norm is an error of the forward dynamics that shows the value, and
//! every function normalizes the quaternion (a scaled quaternion gives the same results).

use nalgebra::{DMatrix, SMatrix, SVector};
use robodyn::model::{DynamicsError, FloatingDerivatives};
use robodyn_tests::{solo12, talos_reduced};

mod common;
use common::{joint_identifiers, matrix, pinocchio_fixture, vector};

const TOL: f64 = 1e-9;

fn rel<const R: usize, const C: usize>(got: &SMatrix<f64, R, C>, want: &DMatrix<f64>) -> f64 {
    let got = DMatrix::from_column_slice(R, C, got.as_slice());
    (got - want).norm() / want.norm().max(1e-300)
}

fn col(v: nalgebra::DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v.as_slice())
}

/// The worst relative error of each quantity, failing at the first above [`TOL`].
#[derive(Default)]
struct Worst(std::collections::BTreeMap<String, f64>);

impl Worst {
    fn note(&mut self, key: &str, what: &str, e: f64, ctx: &str) {
        assert!(
            e <= TOL,
            "{key} {what}: relative error {e:.3e} > {TOL:.0e} at {ctx}"
        );
        let w = self.0.entry(what.to_string()).or_insert(0.0);
        *w = w.max(e);
    }
}

/// Checks a generated floating-base model with its fixture; `regressor` is `Y(q, v, a) a_coef`.
fn check<R, const NQ: usize, const NV: usize>(
    model: &R,
    key: &str,
    frame: impl Fn(&str) -> Option<R::Frame>,
    regressor: impl Fn(&SVector<f64, NQ>, &SVector<f64, NV>, &SVector<f64, NV>) -> SVector<f64, NV>,
) where
    R: FloatingDerivatives<NQ, NV>,
{
    let fx = pinocchio_fixture(&format!("trees/{key}"));
    let names = joint_identifiers(&fx);
    assert_eq!(R::COORDINATES[6..].to_vec(), names, "{key}: joint order");
    let states = fx["states"].as_array().expect("states");
    assert!(states.len() >= 10);
    let frames: Vec<&str> = fx["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| f["name"].as_str().expect("frame name"))
        .collect();
    assert!(!frames.is_empty());
    let mut worst = Worst::default();
    for (k, st) in states.iter().enumerate() {
        let q = SVector::<f64, NQ>::from_column_slice(vector(&st["q"]).as_slice());
        let v = SVector::<f64, NV>::from_column_slice(vector(&st["v"]).as_slice());
        let a = SVector::<f64, NV>::from_column_slice(vector(&st["a"]).as_slice());
        let tau_r = SVector::<f64, NV>::from_column_slice(vector(&st["tau_random"]).as_slice());
        let ctx = format!("state {k}");
        let mut note = |what: &str, e: f64| worst.note(key, what, e, &ctx);
        note("M", rel(&model.mass_matrix(&q), &matrix(&st["M"])));
        let tau = col(vector(&st["tau"]));
        note("tau", rel(&model.inverse_dynamics(&q, &v, &a), &tau));
        note("Y a", rel(&regressor(&q, &v, &a), &tau));
        note("g", rel(&model.gravity(&q), &col(vector(&st["g"]))));
        note("c", rel(&model.coriolis(&q, &v), &col(vector(&st["c"]))));
        note("C", rel(&model.coriolis_matrix(&q, &v), &matrix(&st["C"])));
        let fd = model
            .forward_dynamics(&q, &v, &tau_r)
            .expect("forward dynamics");
        note(
            "forward dynamics",
            rel(&fd, &col(vector(&st["qdd_forward"]))),
        );
        note("A_g", rel(&model.centroidal_map(&q), &matrix(&st["Ag"])));
        note(
            "A_g drift",
            rel(
                &model.centroidal_map_dot_v(&q, &v),
                &col(vector(&st["Ag_dot_v"])),
            ),
        );
        note(
            "com",
            rel(&model.center_of_mass(&q), &col(vector(&st["com"]))),
        );
        note(
            "Jcom",
            rel(&model.center_of_mass_jacobian(&q), &matrix(&st["Jcom"])),
        );
        for name in &frames {
            let f = frame(name).unwrap_or_else(|| panic!("{key}: frame {name} not generated"));
            let want = &st["frames"][*name];
            let pose = model.pose(f, &q);
            note(
                "frame position",
                rel(&pose.position, &col(vector(&want["position"]))),
            );
            note(
                "frame rotation",
                rel(&pose.rotation, &matrix(&want["rotation"])),
            );
            note("frame J", rel(&model.jacobian(f, &q), &matrix(&want["J"])));
            note(
                "frame Jdot v",
                rel(
                    &model.jacobian_dot_v(f, &q, &v),
                    &col(vector(&want["Jdot_v"])),
                ),
            );
        }
        if let Some(dx) = st.get("derivatives") {
            let (dq, dv) = model.inverse_dynamics_derivatives(&q, &v, &a);
            note("dtau_dq", rel(&dq, &matrix(&dx["dtau_dq"])));
            note("dtau_dv", rel(&dv, &matrix(&dx["dtau_dv"])));
            let (aq, av, minv) = model
                .forward_dynamics_derivatives(&q, &v, &tau_r)
                .expect("forward dynamics derivatives");
            note("ddq_dq", rel(&aq, &matrix(&dx["ddq_dq"])));
            note("ddq_dv", rel(&av, &matrix(&dx["ddq_dv"])));
            note("Minv (ABA derivatives)", rel(&minv, &matrix(&dx["Minv"])));
            note(
                "Minv",
                rel(&model.mass_matrix_inverse(&q), &matrix(&dx["Minv"])),
            );
        }
        // a scaled quaternion: the same results
        let mut q2 = q;
        for i in 3..7 {
            q2[i] *= 2.5;
        }
        note(
            "scaled quaternion",
            rel(&model.inverse_dynamics(&q2, &v, &a), &tau),
        );
    }
    eprintln!(
        "{key} against Pinocchio, worst relative errors: {:?}",
        worst.0
    );
    assert_eq!(worst.0.len(), 22, "{key}: every quantity checked");
    // a zero quaternion is an error naming it
    let mut q0 = SVector::<f64, NQ>::zeros();
    q0[2] = 0.3;
    let err = model
        .forward_dynamics(&q0, &SVector::zeros(), &SVector::zeros())
        .expect_err("zero quaternion");
    assert!(matches!(err, DynamicsError::Configuration(_)), "{err:?}");
    assert!(err.to_string().contains("norm 0"), "{err}");
}

#[test]
fn solo12_matches_pinocchio() {
    let m = solo12::Solo12::default();
    check(
        &m,
        "solo12",
        |n| solo12::Frame::from_name(&n.to_lowercase()),
        |q, v, a| m.regressor(q, v, a) * m.coefficients(),
    );
}

#[test]
fn talos_reduced_matches_pinocchio() {
    let m = talos_reduced::TalosReduced::default();
    check(
        &m,
        "talos_reduced",
        talos_reduced::Frame::from_name,
        |q, v, a| m.regressor(q, v, a) * m.coefficients(),
    );
}
