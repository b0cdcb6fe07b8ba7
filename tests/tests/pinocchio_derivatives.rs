//! The generated derivatives of the URDF-imported arms against Pinocchio 4.1's analytic ones
//! (fixtures in `tests/fixtures/pinocchio/derivatives/`, written by `make_derivatives.py`): at
//! 8 recorded states, `∂τ/∂q`, `∂τ/∂q̇` (computeRNEADerivatives), `∂g/∂q`
//! (computeGeneralizedGravityDerivatives), `M⁻¹` (computeMinverse), the forward dynamics and
//! its derivatives (aba, computeABADerivatives), the tool frame's `J̇`
//! (getFrameJacobianTimeVariation) and the derivatives of its classical acceleration
//! (getFrameAccelerationDerivatives, converted by the script to the moving origin and checked
//! there against differences of Pinocchio's classical acceleration), and `Ṁ` and `C + Cᵀ` against
//! Pinocchio's `C + Cᵀ` and `c` against its `C q̇` (computeCoriolisMatrix): relative error
//! (Frobenius) at most 1e-9 each.

use nalgebra::{DMatrix, DVector};
use robodyn::model::MassMatrix;
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{dmat, dvec, svec};
mod common;

use common::{matrix, pinocchio_fixture, vector};

const TOL: f64 = 1e-9;

fn check<R, const N: usize, const P: usize, const PM: usize>(tool: R::Frame)
where
    R: GeneratedModel<N, P, PM>,
{
    let fx = pinocchio_fixture(&format!("derivatives/{}", R::NAME));
    let names: Vec<&str> = fx["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    assert_eq!(<R as MassMatrix<N>>::COORDINATES.to_vec(), names);
    let r = R::from_values(&[]);
    let states = fx["states"].as_array().expect("states");
    assert_eq!(states.len(), 8);
    let mut worst: Vec<(&str, f64)> = Vec::new();
    for (k, st) in states.iter().enumerate() {
        let q = svec::<N>(vector(&st["q"]).as_slice());
        let qd = svec::<N>(vector(&st["qd"]).as_slice());
        let qdd = svec::<N>(vector(&st["qdd"]).as_slice());
        let tau = svec::<N>(vector(&st["tau"]).as_slice());
        let (dq, dqd) = r.inverse_dynamics_derivatives(&q, &qd, &qdd);
        let fd = r.forward_dynamics(&q, &qd, &tau).expect("forward dynamics");
        let (aq, aqd, atau) = r
            .forward_dynamics_derivatives(&q, &qd, &tau)
            .expect("forward dynamics derivatives");
        let (a_q, a_qd, a_qdd) = r.acceleration_derivatives(tool, &q, &qd, &qdd);
        let col = |v: DVector<f64>| DMatrix::from_column_slice(v.len(), 1, v.as_slice());
        let pairs: Vec<(&str, DMatrix<f64>, DMatrix<f64>)> = vec![
            ("dtau_dq", dmat(&dq), matrix(&st["dtau_dq"])),
            ("dtau_dqd", dmat(&dqd), matrix(&st["dtau_dqd"])),
            (
                "dg_dq",
                dmat(&r.gravity_derivative(&q)),
                matrix(&st["dg_dq"]),
            ),
            (
                "Minv",
                dmat(&r.mass_matrix_inverse(&q)),
                matrix(&st["Minv"]),
            ),
            (
                "qdd_forward",
                col(dvec(&fd)),
                col(vector(&st["qdd_forward"])),
            ),
            ("dqdd_dq", dmat(&aq), matrix(&st["dqdd_dq"])),
            ("dqdd_dqd", dmat(&aqd), matrix(&st["dqdd_dqd"])),
            ("dqdd_dtau", dmat(&atau), matrix(&st["dqdd_dtau"])),
            (
                "Jdot",
                dmat(&r.jacobian_dot(tool, &q, &qd)),
                matrix(&st["Jdot"]),
            ),
            // Ṁ (generated) and the generated C + Cᵀ against Pinocchio's C + Cᵀ
            // (computeCoriolisMatrix); factorizations C differ, C + Cᵀ = Ṁ does not
            (
                "Mdot",
                dmat(&r.mass_matrix_dot(&q, &qd)),
                matrix(&st["Mdot"]),
            ),
            (
                "C + C^T",
                {
                    let c = dmat(&r.coriolis_matrix(&q, &qd));
                    &c + c.transpose()
                },
                matrix(&st["Mdot"]),
            ),
            (
                "C qd",
                col(dvec(&r.coriolis(&q, &qd))),
                &matrix(&st["C"]) * col(dvec(&qd)),
            ),
            ("da_dq", dmat(&a_q), matrix(&st["da_dq"])),
            ("da_dqd", dmat(&a_qd), matrix(&st["da_dqd"])),
            ("da_dqdd", dmat(&a_qdd), matrix(&st["da_dqdd"])),
        ];
        for (name, got, want) in pairs {
            let e = (&got - &want).norm() / want.norm();
            assert!(
                e <= TOL,
                "{} state {k}: {name} relative error {e:.3e} > {TOL:.0e}\ngot {got}\nPinocchio {want}",
                R::NAME
            );
            match worst.iter_mut().find(|(n, _)| *n == name) {
                Some((_, w)) => *w = w.max(e),
                None => worst.push((name, e)),
            }
        }
    }
    let summary: Vec<String> = worst.iter().map(|(n, e)| format!("{n} {e:.1e}")).collect();
    eprintln!(
        "{}: worst relative error vs Pinocchio: {}",
        R::NAME,
        summary.join(", ")
    );
}

#[test]
fn panda() {
    use robodyn_tests::panda as m;
    check::<m::Panda, 7, { m::P }, { m::P_INERTIAL }>(m::Frame::Tool);
}

#[test]
fn ur5() {
    use robodyn_tests::ur5 as m;
    check::<m::Ur5, 6, { m::P }, { m::P_INERTIAL }>(m::Frame::Tool);
}

#[test]
fn xarm7() {
    use robodyn_tests::xarm7 as m;
    check::<m::Xarm7, 7, { m::P }, { m::P_INERTIAL }>(m::Frame::Tool);
}

#[test]
fn kinova_j2s6s200() {
    use robodyn_tests::kinova_j2s6s200 as m;
    check::<m::KinovaJ2s6s200, 6, { m::P }, { m::P_INERTIAL }>(m::Frame::Tool);
}
