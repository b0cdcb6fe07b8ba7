//! Time derivatives of the generated dynamics (every model) and the exact elastic inverse
//! dynamics (elastic models with the reduced rotor model), by independent routes:
//! - `Ṁ = C + Cᵀ` with the generated `C` (an identity of the Christoffel factorization), and
//!   `Ṁ`, `M̈`, `ġ`, `g̈`, `τ̇_r`, `τ̈_r` against fourth-order central differences of the
//!   generated values along a random quartic trajectory `q(t)` (h = 1e-3 in time), at 1e-7 of
//!   the scale;
//! - `τ_r` of the jet against `τ − τ_j` (inverse dynamics minus joint forces), and `τ̇_r` against
//!   `(∂τ/∂q − ∂τ_j/∂q) q̇ + (∂τ/∂q̇ − ∂τ_j/∂q̇) q̈ + M q⁽³⁾` with the generated derivatives;
//! - simulation (both rotor models): under the open-loop torques of `elastic_inverse_dynamics`, the generated
//!   forward dynamics integrated by RK4 from the reference's initial state keeps the links on a
//!   smooth trajectory to 1e-8 rad over 2 s, where the rigid feedforward `(M + B) q̈ + n` leaves
//!   an error orders of magnitude larger; the link rows of `τ` at the reference state vanish.

use nalgebra::SVector;
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{assert_components_close, assert_entries_close, dmat, dvec, svec};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{draw_parameters, draw_state, rng, seed_for};

const H: f64 = 1e-3;

/// A quartic trajectory `q(t) = Σ c_k t^k / k!` and its first four derivatives at `t`.
struct Quartic<const N: usize>([SVector<f64, N>; 5]);

impl<const N: usize> Quartic<N> {
    fn at(&self, t: f64) -> [SVector<f64, N>; 5] {
        let c = &self.0;
        let mut out = [SVector::<f64, N>::zeros(); 5];
        for (d, o) in out.iter_mut().enumerate() {
            // d-th derivative: Σ_{k ≥ d} c_k t^(k−d) / (k−d)!
            let mut f = 1.0;
            for (m, k) in (d..5).enumerate() {
                if m > 0 {
                    f *= t / m as f64;
                }
                *o += c[k] * f;
            }
        }
        out
    }
}

fn time_derivatives<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0x7e7));
    for trial in 0..4 {
        let r = R::from_values(&draw_parameters(&robot, &mut rng));
        let s0 = draw_state(&robot, &mut rng);
        let s1 = draw_state(&robot, &mut rng);
        let mut qd = svec::<N>(&s0.qd);
        for v in qd.iter_mut() {
            if v.abs() < 0.1 {
                *v = if *v < 0.0 { -0.1 } else { 0.1 };
            }
        }
        let traj = Quartic([
            svec::<N>(&s0.q),
            qd,
            svec::<N>(&s0.qdd),
            svec::<N>(&s1.qd),
            svec::<N>(&s1.qdd),
        ]);
        let [q, qd, qdd, q3, q4] = traj.at(0.0);
        let at = format!("{} trial {trial}", R::NAME);

        let md = r.mass_matrix_dot(&q, &qd);
        let c = r.coriolis_matrix(&q, &qd);
        assert_entries_close(
            &dmat(&md),
            &dmat(&(c + c.transpose())),
            1e-12,
            &format!("Mdot = C + C^T, {at}"),
        );
        let fd = derivative(|t| dmat(&r.mass_matrix(&traj.at(t)[0])), H);
        assert_entries_close(&dmat(&md), &fd, 1e-7, &format!("Mdot, {at}"));
        let fd = derivative(
            |t| {
                let [q, qd, ..] = traj.at(t);
                dmat(&r.mass_matrix_dot(&q, &qd))
            },
            H,
        );
        assert_entries_close(
            &dmat(&r.mass_matrix_ddot(&q, &qd, &qdd)),
            &fd,
            1e-7,
            &format!("Mddot, {at}"),
        );
        let fd = derivative(|t| dvec(&r.gravity(&traj.at(t)[0])), H);
        assert_components_close(
            &dvec(&r.gravity_dot(&q, &qd)),
            &fd,
            1e-7,
            &format!("gdot, {at}"),
        );
        let fd = derivative(
            |t| {
                let [q, qd, ..] = traj.at(t);
                dvec(&r.gravity_dot(&q, &qd))
            },
            H,
        );
        assert_components_close(
            &dvec(&r.gravity_ddot(&q, &qd, &qdd)),
            &fd,
            1e-7,
            &format!("gddot, {at}"),
        );

        let rigid = |t: f64| {
            let [q, qd, qdd, ..] = traj.at(t);
            dvec(&(r.inverse_dynamics(&q, &qd, &qdd) - r.joint_forces(&q, &qd)))
        };
        let (tau, tau_d, tau_dd) = r.inverse_dynamics_jet(&q, &qd, &qdd, &q3, &q4);
        assert_components_close(&dvec(&tau), &rigid(0.0), 1e-13, &format!("jet tau, {at}"));
        assert_components_close(
            &dvec(&tau_d),
            &derivative(rigid, H),
            1e-7,
            &format!("jet tau_dot, {at}"),
        );
        let fd = derivative(
            |t| {
                let [q, qd, qdd, q3, q4] = traj.at(t);
                dvec(&r.inverse_dynamics_jet(&q, &qd, &qdd, &q3, &q4).1)
            },
            H,
        );
        assert_components_close(&dvec(&tau_dd), &fd, 1e-7, &format!("jet tau_ddot, {at}"));
        // chain rule with the generated partial derivatives. The joint forces are affine in q
        // (springs), so a unit step along q̇ gives ∂τ_j/∂q q̇ exactly (the friction part, equal
        // in both terms, cancels bit for bit); in q̇ they are affine plus a sign that is constant
        // within 0.1 of the state, so a step of 1e-3 along q̈ is exact up to round-off of the
        // friction terms alone (the springs, equal in both terms, cancel).
        let (dq, dqd) = r.inverse_dynamics_derivatives(&q, &qd, &qdd);
        let jf_q = dvec(&(r.joint_forces(&(q + qd), &qd) - r.joint_forces(&q, &qd)));
        let s = 1e-3 / qdd.amax().max(1.0);
        let jf_qd = dvec(&(r.joint_forces(&q, &(qd + qdd * s)) - r.joint_forces(&q, &qd))) / s;
        let chain = dvec(&(dq * qd + dqd * qdd + r.mass_matrix(&q) * q3)) - jf_q - jf_qd;
        assert_components_close(
            &dvec(&tau_d),
            &chain,
            1e-9,
            &format!("jet tau_dot chain rule, {at}"),
        );
    }
}

/// Open-loop tracking of a smooth link trajectory by the elastic inverse dynamics, from the
/// link jet `[q, q̇, …, q⁽ᴶ⁻¹⁾]` the model needs.
fn simulate<
    R,
    const N: usize,
    const P: usize,
    const PM: usize,
    const L: usize,
    const E: usize,
    const J: usize,
>(
    r: &R,
) where
    R: GeneratedModel<N, P, PM> + robodyn::elastic::ElasticInverseJet<L, E, J>,
{
    assert_eq!(N, L + E);
    let robot = load_robot(R::MODEL_FILE);
    let elastic = robot.elastic();
    // q_d,i(t) = c_i + a_i sin(w_i t + p_i): the k-th derivative is a_i w_i^k sin(w_i t + p_i + k π/2)
    let c: Vec<f64> = (0..L).map(|i| 0.4 * (1.3 * i as f64 + 0.5).sin()).collect();
    let amp: Vec<f64> = (0..L).map(|i| 0.25 + 0.05 * (i % 3) as f64).collect();
    let w: Vec<f64> = (0..L).map(|i| 2.0 + 0.37 * i as f64).collect();
    let ph: Vec<f64> = (0..L).map(|i| 0.1 + 0.6 * i as f64).collect();
    let desired = |t: f64| -> [SVector<f64, L>; J] {
        let mut out = [SVector::<f64, L>::zeros(); J];
        for (k, o) in out.iter_mut().enumerate() {
            for i in 0..L {
                let arg = w[i] * t + ph[i] + k as f64 * std::f64::consts::FRAC_PI_2;
                o[i] = amp[i] * w[i].powi(k as i32) * arg.sin() + if k == 0 { c[i] } else { 0.0 };
            }
        }
        out
    };
    let reference = |t: f64| r.elastic_inverse_jet(&desired(t));
    let full = |link: &SVector<f64, L>, motor: &SVector<f64, E>| -> SVector<f64, N> {
        let mut v = SVector::<f64, N>::zeros();
        v.fixed_rows_mut::<L>(0).copy_from(link);
        v.fixed_rows_mut::<E>(L).copy_from(motor);
        v
    };
    let torque = |u: &SVector<f64, L>| -> SVector<f64, N> {
        let mut tau = SVector::<f64, N>::zeros();
        for j in 0..L {
            match elastic.iter().position(|&e| e == j) {
                Some(k) => tau[L + k] = u[j],
                None => tau[j] = u[j],
            }
        }
        tau
    };
    // the reference state solves the link equations: link rows of the elastic joints vanish
    let d0 = desired(0.0);
    let (q0, qd0, qdd0) = (d0[0], d0[1], d0[2]);
    let r0 = reference(0.0);
    let tau0 = r.inverse_dynamics(
        &full(&q0, &r0.theta),
        &full(&qd0, &r0.theta_dot),
        &full(&qdd0, &r0.theta_ddot),
    );
    let want = torque(&r0.u);
    assert_eq!(
        R::ELASTIC_JOINTS.to_vec(),
        elastic,
        "{}: ELASTIC_JOINTS",
        R::NAME
    );
    assert_eq!(
        r0.generalized_forces::<N>(&R::ELASTIC_JOINTS),
        Some(want),
        "{}: generalized_forces",
        R::NAME
    );
    for i in 0..N {
        assert!(
            (tau0[i] - want[i]).abs() <= 1e-10 * (1.0 + want.amax()),
            "{}: tau at the reference state row {i}: {} vs {}",
            R::NAME,
            tau0[i],
            want[i]
        );
    }
    let run = |feed: &dyn Fn(f64) -> SVector<f64, N>| -> f64 {
        let dt = 2e-4;
        let steps = (2.0 / dt) as usize;
        let mut x = full(&q0, &r0.theta);
        let mut v = full(&qd0, &r0.theta_dot);
        let f = |t: f64, x: &SVector<f64, N>, v: &SVector<f64, N>| {
            r.forward_dynamics(x, v, &feed(t))
                .expect("forward dynamics")
        };
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            let t = k as f64 * dt;
            let a1 = f(t, &x, &v);
            let (x2, v2) = (x + v * (dt / 2.0), v + a1 * (dt / 2.0));
            let a2 = f(t + dt / 2.0, &x2, &v2);
            let (x3, v3) = (x + v2 * (dt / 2.0), v + a2 * (dt / 2.0));
            let a3 = f(t + dt / 2.0, &x3, &v3);
            let (x4, v4) = (x + v3 * dt, v + a3 * dt);
            let a4 = f(t + dt, &x4, &v4);
            x += (v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
            let qd = desired(t + dt)[0];
            worst = worst.max((x.fixed_rows::<L>(0) - qd).amax());
        }
        worst
    };
    let exact = run(&|t| torque(&reference(t).u));
    // rigid feedforward: the motors at the link angles, u = (M + B) q̈ + n
    let rigid = run(&|t| {
        let d = desired(t);
        let (q, qd, qdd) = (d[0], d[1], d[2]);
        let tau = r.inverse_dynamics(
            &full(&q, &q_motor(&q, &elastic)),
            &full(&qd, &q_motor(&qd, &elastic)),
            &full(&qdd, &q_motor(&qdd, &elastic)),
        );
        let mut u = SVector::<f64, L>::zeros();
        for j in 0..L {
            u[j] = tau[j]
                + elastic
                    .iter()
                    .position(|&e| e == j)
                    .map_or(0.0, |k| tau[L + k]);
        }
        torque(&u)
    });
    eprintln!(
        "{}: worst link error over 2 s: elastic inverse dynamics {exact:.2e} rad, rigid feedforward {rigid:.2e} rad",
        R::NAME
    );
    assert!(exact < 1e-8, "{}: link error {exact:e} rad", R::NAME);
    assert!(
        rigid > 1e3 * exact,
        "{}: rigid feedforward error {rigid:e}",
        R::NAME
    );
}

/// The motor coordinates at the link values (`θ = q` on every elastic joint).
fn q_motor<const L: usize, const E: usize>(
    q: &SVector<f64, L>,
    elastic: &[usize],
) -> SVector<f64, E> {
    SVector::<f64, E>::from_iterator(elastic.iter().map(|&j| q[j]))
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        mod time_derivatives {
            use super::*;
            $( #[test] fn $name() { time_derivatives::<$ty, $n, $p, $pm>(); } )*
        }
    };
}

robodyn_tests::for_each_model!(instantiate);

#[test]
fn elastic_planar_2r_tracks_exactly() {
    use robodyn_tests::planar_2r_elastic_simplified as m;
    simulate::<_, 4, { m::P }, { m::P_INERTIAL }, 2, 2, 5>(&m::Planar2rElasticSimplified::default());
}

#[test]
fn elastic_spatial_4r_tracks_exactly() {
    use robodyn_tests::mdh_4r_elastic_simplified as m;
    simulate::<_, 6, { m::P }, { m::P_INERTIAL }, 4, 2, 5>(&m::Mdh4rElasticSimplified::default());
}

#[test]
fn elastic_panda_tracks_exactly() {
    use robodyn_tests::panda_elastic as m;
    simulate::<_, 14, { m::P }, { m::P_INERTIAL }, 7, 7, 5>(&m::PandaElastic::default());
}

/// The complete rotor model of the seed's 2R: the acceleration of motor 2 enters the link
/// equation of joint 1, so `θ₁` needs `q⁽⁴⁾` and `u₁` the sixth derivative.
#[test]
fn elastic_planar_2r_complete_rotors_tracks_exactly() {
    use robodyn_tests::planar_2r_elastic as m;
    const { assert!(m::ELASTIC_INVERSE_ORDER == 6) };
    simulate::<_, 4, { m::P }, { m::P_INERTIAL }, 2, 2, { m::ELASTIC_INVERSE_ORDER + 1 }>(
        &m::Planar2rElastic::default(),
    );
}

/// Complete rotor model on a spatial chain with rigid and elastic joints: motor 3 enters the
/// link equations of joints 1 and 2, motor 2 that of joint 1.
#[test]
fn elastic_spatial_4r_complete_rotors_tracks_exactly() {
    use robodyn_tests::mdh_4r_elastic as m;
    simulate::<_, 6, { m::P }, { m::P_INERTIAL }, 4, 2, { m::ELASTIC_INVERSE_ORDER + 1 }>(
        &m::Mdh4rElastic::default(),
    );
}

/// The reduced rotor model needs the jet up to `q⁽⁴⁾` and keeps the five-argument form.
#[test]
fn the_reduced_rotor_model_needs_the_fourth_derivative() {
    const { assert!(robodyn_tests::planar_2r_elastic_simplified::ELASTIC_INVERSE_ORDER == 4) };
    const { assert!(robodyn_tests::mdh_4r_elastic_simplified::ELASTIC_INVERSE_ORDER == 4) };
    const { assert!(robodyn_tests::panda_elastic::ELASTIC_INVERSE_ORDER == 4) };
}
