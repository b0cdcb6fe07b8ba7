//! The exact elastic inverse dynamics of floating-base models (`elastic_inverse_dynamics`):
//! the elastic floating hand (complete rotor model, jet up to `ä`) and a free body carrying an
//! elastic 2R arm whose second rotor rides on the first link (complete rotor model, up to
//! `a⁽⁴⁾`, the analogue of the seed's 2R that needs `q⁽⁶⁾`). Each output by an independent
//! route:
//!
//! - at random link-side jets, the full model's generated inverse dynamics at the state
//!   `(q, θ), (v, θ̇), (a, θ̈)` equals the base wrench, the actuator torques and zero on the link
//!   rows of the elastic joints (the springs balance them), and the generated forward dynamics
//!   under those forces gives back `(a, θ̈)`;
//! - `θ̇` and `θ̈` against fourth-order central differences of `θ` and `θ̇` along a curve whose
//!   derivatives at `t = 0` are the jet's;
//! - open loop: the full model integrated (RK4 on the configuration's coordinates) under the
//!   base wrench and the motor torques of the reference follows the reference motion of the base
//!   and the links (itself integrated from its velocity) to 1e-8 over 2 s.

use nalgebra::{Quaternion, SVector, UnitQuaternion, Vector3};
use rand::Rng;
use robodyn::elastic::{FloatingElasticInverseJet, FloatingElasticReference};
use robodyn::floating::integrate;
use robodyn::model::FloatingBase;
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::rng;

/// The full model's vectors from the link-side ones and the motors' (last).
fn stack<const A: usize, const E: usize, const N: usize>(
    link: &SVector<f64, A>,
    motor: &SVector<f64, E>,
) -> SVector<f64, N> {
    assert_eq!(N, A + E);
    let mut v = SVector::<f64, N>::zeros();
    v.fixed_rows_mut::<A>(0).copy_from(link);
    v.fixed_rows_mut::<E>(A).copy_from(motor);
    v
}

fn random<const N: usize>(r: &mut impl Rng, s: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| r.gen_range(-s..s))
}

/// A configuration with a unit quaternion.
fn configuration<const N: usize>(r: &mut impl Rng) -> SVector<f64, N> {
    let mut q = random::<N>(r, 1.0);
    let n = q.fixed_rows::<4>(3).norm();
    for k in 3..7 {
        q[k] /= n;
    }
    q
}

/// `dq/dt` for velocity `v` in coordinates: `ṗ = R v_lin`, `quat' = ½ quat ⊗ (ω, 0)`, `q̇_j`.
fn configuration_rate<const Q: usize, const V: usize>(
    q: &SVector<f64, Q>,
    v: &SVector<f64, V>,
) -> SVector<f64, Q> {
    let quat = Quaternion::new(q[6], q[3], q[4], q[5]);
    let rot = UnitQuaternion::from_quaternion(quat);
    let p_dot = rot * Vector3::new(v[0], v[1], v[2]);
    let q_dot = quat * Quaternion::new(0.0, v[3], v[4], v[5]) * 0.5;
    let mut out = SVector::<f64, Q>::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&p_dot);
    out[3] = q_dot.i;
    out[4] = q_dot.j;
    out[5] = q_dot.k;
    out[6] = q_dot.w;
    for j in 7..Q {
        out[j] = v[j - 1];
    }
    out
}

fn rel<const N: usize>(got: &SVector<f64, N>, want: &SVector<f64, N>) -> f64 {
    (got - want).amax() / want.amax().max(1.0)
}

fn check<
    R,
    const NQ: usize,
    const NV: usize,
    const QL: usize,
    const VL: usize,
    const L: usize,
    const E: usize,
    const J: usize,
>(
    r: &R,
    file: &str,
) where
    R: FloatingBase<NQ, NV> + FloatingElasticInverseJet<QL, VL, L, E, J>,
{
    assert_eq!((QL, VL, NV), (L + 7, L + 6, L + E + 6));
    // the generated motor order against the model file's
    let elastic = load_robot(file).elastic();
    assert_eq!(
        R::ELASTIC_JOINTS.to_vec(),
        elastic,
        "{file}: ELASTIC_JOINTS"
    );
    let forces = |reference: &FloatingElasticReference<L, E>| -> SVector<f64, NV> {
        reference
            .generalized_forces(&R::ELASTIC_JOINTS)
            .expect("NV = 6 + L + E")
    };
    let mut g = rng(77);
    let mut worst = [0.0f64; 4];
    for _ in 0..3 {
        let q = configuration::<QL>(&mut g);
        let v = random::<VL>(&mut g, 1.2);
        let accel: [SVector<f64, VL>; J] = std::array::from_fn(|_| random::<VL>(&mut g, 2.0));
        let ref0 = r.elastic_inverse_jet(&q, &v, &accel);
        // the full model at the reference state
        let qf: SVector<f64, NQ> = stack(&q, &ref0.theta);
        let vf: SVector<f64, NV> = stack(&v, &ref0.theta_dot);
        let af: SVector<f64, NV> = stack(&accel[0], &ref0.theta_ddot);
        let want = forces(&ref0);
        // the rows by hand: base wrench, rigid joints on their rows, elastic on their motors'
        for j in 0..L {
            let row = match elastic.iter().position(|&e| e == j) {
                Some(k) => 6 + L + k,
                None => 6 + j,
            };
            assert_eq!(want[row], ref0.u[j]);
        }
        assert_eq!(want.fixed_rows::<6>(0), ref0.base_wrench);
        for &j in &elastic {
            assert_eq!(want[6 + j], 0.0, "link row of elastic joint {j}");
        }
        let tau = r.inverse_dynamics(&qf, &vf, &af);
        let e0 = rel(&tau, &want);
        assert!(
            e0 < 1e-12,
            "{file}: inverse dynamics at the reference state against the base wrench and torques: {e0:.2e}\n{tau}\n{want}"
        );
        let acc = r
            .forward_dynamics(&qf, &vf, &want)
            .expect("forward dynamics");
        let e1 = rel(&acc, &af);
        assert!(
            e1 < 1e-10,
            "{file}: forward dynamics under the reference forces: {e1:.2e}"
        );
        // θ̇, θ̈ along a curve with this jet at t = 0
        let at = |t: f64| {
            let qt = SVector::<f64, QL>::from_column_slice(
                &integrate(q.as_slice(), v.as_slice(), t).expect("unit quaternion"),
            );
            let vt = v + accel[0] * t;
            let acc_t: [SVector<f64, VL>; J] = std::array::from_fn(|m| {
                accel[m] + accel.get(m + 1).map_or(SVector::zeros(), |x| x * t)
            });
            r.elastic_inverse_jet(&qt, &vt, &acc_t)
        };
        let h = 1e-3;
        let fd = derivative(|t| at(t).theta, h);
        let e2 = rel(&ref0.theta_dot, &fd);
        assert!(e2 < 1e-8, "{file}: θ̇ against a difference of θ: {e2:.2e}");
        let fd = derivative(|t| at(t).theta_dot, h);
        let e3 = rel(&ref0.theta_ddot, &fd);
        assert!(e3 < 1e-8, "{file}: θ̈ against a difference of θ̇: {e3:.2e}");
        for (w, e) in worst.iter_mut().zip([e0, e1, e2, e3]) {
            *w = w.max(e);
        }
    }
    let exact = open_loop::<R, NQ, NV, QL, VL, L, E, J>(r, &|q, v, accel| {
        forces(&r.elastic_inverse_jet(q, v, accel))
    });
    // rigid feedforward: the motors at the link angles, each elastic joint's torque the sum of
    // its link and motor rows
    let rigid = open_loop::<R, NQ, NV, QL, VL, L, E, J>(r, &|q, v, accel| {
        let motors = |x: &[f64], base: usize| -> SVector<f64, E> {
            SVector::from_iterator(elastic.iter().map(|&j| x[base + j]))
        };
        let tau = r.inverse_dynamics(
            &stack(q, &motors(q.as_slice(), 7)),
            &stack(v, &motors(v.as_slice(), 6)),
            &stack(&accel[0], &motors(accel[0].as_slice(), 6)),
        );
        let mut out = SVector::<f64, NV>::zeros();
        out.fixed_rows_mut::<6>(0)
            .copy_from(&tau.fixed_rows::<6>(0));
        for j in 0..L {
            match elastic.iter().position(|&e| e == j) {
                Some(k) => out[6 + L + k] = tau[6 + j] + tau[6 + L + k],
                None => out[6 + j] = tau[6 + j],
            }
        }
        out
    });
    assert!(
        exact < 1e-8,
        "{file}: open-loop tracking error {exact:.2e} over 2 s"
    );
    assert!(
        rigid > 1e3 * exact,
        "{file}: rigid feedforward error {rigid:.2e} against {exact:.2e}"
    );
    eprintln!(
        "{file}: τ at the reference {:.1e}, forward dynamics {:.1e}, θ̇ {:.1e}, θ̈ {:.1e}; open-loop error over 2 s {exact:.1e} (rigid feedforward {rigid:.1e})",
        worst[0], worst[1], worst[2], worst[3]
    );
}

/// Generalized forces of the full model from a link-side motion `(q, v, [a, ȧ, …])`.
type Feed<'f, const QL: usize, const VL: usize, const NV: usize, const J: usize> =
    dyn Fn(&SVector<f64, QL>, &SVector<f64, VL>, &[SVector<f64, VL>; J]) -> SVector<f64, NV> + 'f;

/// The largest deviation (base position, base orientation angle, joints) of the full model
/// driven by the generalized forces `feed(q, v, [a, ȧ, …])` of the reference motion from that
/// motion over 2 s, starting at the exact elastic reference state. The reference: every
/// velocity coordinate `v_i(t) = A_i sin(w_i t + p_i)` (base in base coordinates), so that
/// `a⁽ᵐ⁾_i = A_i w_iᵐ⁺¹ sin(w_i t + p_i + (m + 1) π/2)`, from a fixed configuration.
fn open_loop<
    R,
    const NQ: usize,
    const NV: usize,
    const QL: usize,
    const VL: usize,
    const L: usize,
    const E: usize,
    const J: usize,
>(
    r: &R,
    feed: &Feed<'_, QL, VL, NV, J>,
) -> f64
where
    R: FloatingBase<NQ, NV> + FloatingElasticInverseJet<QL, VL, L, E, J>,
{
    let amp: Vec<f64> = (0..VL).map(|i| 0.3 + 0.05 * (i % 4) as f64).collect();
    let w: Vec<f64> = (0..VL).map(|i| 1.5 + 0.31 * i as f64).collect();
    let ph: Vec<f64> = (0..VL).map(|i| 0.2 + 0.7 * i as f64).collect();
    let wave = |t: f64, k: usize| -> SVector<f64, VL> {
        SVector::from_fn(|i, _| {
            amp[i]
                * w[i].powi(k as i32)
                * (w[i] * t + ph[i] + k as f64 * std::f64::consts::FRAC_PI_2).sin()
        })
    };
    let accel = |t: f64| -> [SVector<f64, VL>; J] { std::array::from_fn(|m| wave(t, m + 1)) };
    let mut q_ref = SVector::<f64, QL>::from_fn(|i, _| 0.3 * (0.7 * i as f64 + 0.2).cos());
    let n = q_ref.fixed_rows::<4>(3).norm();
    for k in 3..7 {
        q_ref[k] /= n;
    }
    let r0 = r.elastic_inverse_jet(&q_ref, &wave(0.0, 0), &accel(0.0));
    let mut x: SVector<f64, NQ> = stack(&q_ref, &r0.theta);
    let mut v: SVector<f64, NV> = stack(&wave(0.0, 0), &r0.theta_dot);
    // one ODE for the reference configuration and the simulated state, so that the forces at a
    // stage use the reference at that stage
    let f = |t: f64, q_ref: &SVector<f64, QL>, x: &SVector<f64, NQ>, v: &SVector<f64, NV>| {
        let tau = feed(q_ref, &wave(t, 0), &accel(t));
        let a = r.forward_dynamics(x, v, &tau).expect("forward dynamics");
        (
            configuration_rate(q_ref, &wave(t, 0)),
            configuration_rate(x, v),
            a,
        )
    };
    let dt = 2e-4;
    let steps = (2.0 / dt) as usize;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let t = k as f64 * dt;
        let (r1, x1, a1) = f(t, &q_ref, &x, &v);
        let h2 = dt / 2.0;
        let (r2, x2, a2) = f(t + h2, &(q_ref + r1 * h2), &(x + x1 * h2), &(v + a1 * h2));
        let (r3, x3, a3) = f(t + h2, &(q_ref + r2 * h2), &(x + x2 * h2), &(v + a2 * h2));
        let (r4, x4, a4) = f(t + dt, &(q_ref + r3 * dt), &(x + x3 * dt), &(v + a3 * dt));
        q_ref += (r1 + r2 * 2.0 + r3 * 2.0 + r4) * (dt / 6.0);
        x += (x1 + x2 * 2.0 + x3 * 2.0 + x4) * (dt / 6.0);
        v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
        let position = (x.fixed_rows::<3>(0) - q_ref.fixed_rows::<3>(0)).amax();
        let quat =
            |c: &[f64]| UnitQuaternion::from_quaternion(Quaternion::new(c[6], c[3], c[4], c[5]));
        let angle = quat(x.as_slice()).angle_to(&quat(q_ref.as_slice()));
        let joints = (x.fixed_rows::<L>(7) - q_ref.fixed_rows::<L>(7)).amax();
        worst = worst.max(position).max(angle).max(joints);
    }
    worst
}

#[test]
fn floating_hand_elastic() {
    use robodyn_tests::floating_hand_elastic as m;
    assert_eq!(m::ELASTIC_INVERSE_ORDER, 4);
    check::<_, { m::NQ }, { m::NV }, { m::NQL }, { m::NVL }, { m::NL }, { m::NE }, 3>(
        &m::FloatingHandElastic::default(),
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/floating_hand_elastic.toml"
        ),
    );
}

#[test]
fn floating_2r_elastic_complete_rotors() {
    use robodyn_tests::floating_2r_elastic as m;
    assert_eq!(m::ELASTIC_INVERSE_ORDER, 6);
    check::<_, { m::NQ }, { m::NV }, { m::NQL }, { m::NVL }, { m::NL }, { m::NE }, 5>(
        &m::Floating2rElastic::default(),
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/floating_2r_elastic.toml"
        ),
    );
}

/// The five-argument form agrees with the jet form on a model that needs `ä`.
#[test]
fn five_argument_form_is_the_jet_form() {
    use robodyn::elastic::FloatingElasticInverseDynamics;
    use robodyn_tests::floating_hand_elastic as m;
    let r = m::FloatingHandElastic::default();
    let mut g = rng(5);
    let q = configuration::<{ m::NQL }>(&mut g);
    let [v, a, ad, add] = std::array::from_fn(|_| random::<{ m::NVL }>(&mut g, 1.0));
    let five = FloatingElasticInverseDynamics::elastic_inverse_dynamics(&r, &q, &v, &a, &ad, &add);
    let jet = r.elastic_inverse_jet(&q, &v, &[a, ad, add]);
    assert_eq!(five, jet);
    assert!(five.base_wrench.amax() > 0.0 && five.u.amax() > 0.0);
}
