//! Structural properties of the generated dynamics of every model:
//! - `M(q)` symmetric positive definite at 1000 random states (10 physical parameter draws ×
//!   100 states; Cholesky succeeds and the smallest eigenvalue is positive);
//! - `Ṁ − 2C` skew-symmetric, with `Ṁ = d/dt M(q + t q̇)` by fourth-order central differences
//!   (h = 1e-3: truncation and round-off ≈ 1e-12 relative), checked at 1e-8 of `|Ṁ| + 2|C|`;
//! - energy conservation of the free model (τ = 0, friction set to zero) integrated with RK4
//!   using the generated forward dynamics, the energy `T + U` computed by the oracle; the step is
//!   `0.03 / ω` over 0.2 s, with `ω` bounding the fastest motion (spring frequencies
//!   `sqrt(λmax(M⁻¹K))` and the largest joint rate met along the trajectory in a pilot run), so the
//!   RK4 energy error per step is ~ (0.03)⁶/72 ≈ 1e-11 relative, ~1e-9 over the run: the drift
//!   must be below 1e-7 of the energy exchanged, and halving the step must shrink it as a fourth-order method does (by
//!   more than 8×) unless it is already below 1e-10: the generated code of the URDF arms snaps
//!   near-right angles (sin/cos within 1e-10 of 0 or ±1), so it deviates from the literal model
//!   numbers, with which the oracle computes the energy, by up to 4e-11 relative (measured in
//!   `pinocchio_fixtures`); the energy of the literal model can only be conserved to that level.

use nalgebra::{DMatrix, SVector, SymmetricEigen};
use robodyn_tests::GeneratedModel;
use robodyn_tests::compare::{dmat, svec};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::{Oracle, load_robot};
use robodyn_tests::sampling::{draw_parameters, draw_state, friction_symbols, rng, seed_for};

fn spd<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0x5bd));
    for draw in 0..10 {
        let values = draw_parameters(&robot, &mut rng);
        let r = R::from_values(&values);
        for k in 0..100 {
            let s = draw_state(&robot, &mut rng);
            let m = r.mass_matrix(&svec::<N>(&s.q));
            let scale = m.amax();
            let asym = (m - m.transpose()).amax();
            assert!(
                asym <= 1e-14 * scale,
                "{}: M not symmetric ({asym:e}) at draw {draw} state {k}: q = {:?}",
                R::NAME,
                s.q
            );
            assert!(
                m.cholesky().is_some(),
                "{}: Cholesky of M failed at draw {draw} state {k}: q = {:?}\n{m}",
                R::NAME,
                s.q
            );
            let min = SymmetricEigen::new(dmat(&m)).eigenvalues.min();
            assert!(
                min > 0.0,
                "{}: M has eigenvalue {min:e} at q = {:?}",
                R::NAME,
                s.q
            );
        }
    }
}

fn skew<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0x5e3));
    for trial in 0..20 {
        let r = R::from_values(&draw_parameters(&robot, &mut rng));
        let s = draw_state(&robot, &mut rng);
        let (q, qd) = (svec::<N>(&s.q), svec::<N>(&s.qd));
        let md = derivative(|t| dmat(&r.mass_matrix(&(q + qd * t))), 1e-3);
        let c = dmat(&r.coriolis_matrix(&q, &qd));
        let n = &md - &c * 2.0;
        let sym = (&n + n.transpose()).amax();
        let scale = md.amax() + 2.0 * c.amax() + f64::MIN_POSITIVE;
        assert!(
            sym <= 1e-8 * scale,
            "{}: Mdot - 2C not skew-symmetric: |N + N^T| = {sym:e}, scale {scale:e}, trial {trial}, q = {:?}, qd = {:?}",
            R::NAME,
            s.q,
            s.qd
        );
    }
}

struct Run {
    drift: f64,
    exchanged: f64,
    max_rate: f64,
}

fn integrate<R, const N: usize, const P: usize, const PM: usize>(
    r: &R,
    oracle: &Oracle,
    q0: &[f64],
    v0: &[f64],
    dt: f64,
    steps: usize,
) -> Run
where
    R: GeneratedModel<N, P, PM>,
{
    let zero = SVector::<f64, N>::zeros();
    let accel = |q: &SVector<f64, N>, v: &SVector<f64, N>| match r.forward_dynamics(q, v, &zero) {
        Ok(a) => a,
        Err(e) => panic!(
            "{}: forward dynamics failed during integration: {e}",
            R::NAME
        ),
    };
    let energy = |q: &SVector<f64, N>, v: &SVector<f64, N>| {
        (
            oracle.kinetic_energy(q.as_slice(), v.as_slice()),
            oracle.potential_energy(q.as_slice()),
        )
    };
    let (mut q, mut v) = (svec::<N>(q0), svec::<N>(v0));
    let (t0, u0) = energy(&q, &v);
    let e0 = t0 + u0;
    let (mut drift, mut exchanged, mut max_rate) = (0.0f64, t0, v.amax());
    for step in 0..steps {
        let k1v = accel(&q, &v);
        let k1q = v;
        let k2v = accel(&(q + k1q * (dt / 2.0)), &(v + k1v * (dt / 2.0)));
        let k2q = v + k1v * (dt / 2.0);
        let k3v = accel(&(q + k2q * (dt / 2.0)), &(v + k2v * (dt / 2.0)));
        let k3q = v + k2v * (dt / 2.0);
        let k4v = accel(&(q + k3q * dt), &(v + k3v * dt));
        let k4q = v + k3v * dt;
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
        max_rate = max_rate.max(v.amax());
        if step % 10 == 9 || step + 1 == steps {
            let (t, u) = energy(&q, &v);
            drift = drift.max((t + u - e0).abs());
            exchanged = exchanged.max(t).max((u - u0).abs());
        }
    }
    Run {
        drift,
        exchanged,
        max_rate,
    }
}

fn energy<R, const N: usize, const P: usize, const PM: usize>()
where
    R: GeneratedModel<N, P, PM>,
{
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(seed_for(R::NAME, 0xe4e));
    let friction = friction_symbols(&robot);
    for trial in 0..2 {
        let mut values = draw_parameters(&robot, &mut rng);
        for (v, f) in values.iter_mut().zip(&friction) {
            if *f {
                *v = 0.0;
            }
        }
        let oracle = Oracle::new(&robot, &values);
        for j in &oracle.model.joints {
            assert!(
                j.viscous.unwrap_or(0.0) == 0.0 && j.coulomb.unwrap_or(0.0) == 0.0,
                "{}: friction of {} is numeric and cannot be switched off for the energy test",
                R::NAME,
                j.name
            );
        }
        let r = R::from_values(&values);
        let s = draw_state(&robot, &mut rng);
        // fastest motion: joint rates and spring frequencies sqrt(λmax(M⁻¹K))
        let m = oracle.mass_matrix(&s.q);
        let mut k = DMatrix::zeros(N, N);
        for (jidx, j) in oracle.model.joints.iter().enumerate() {
            if let (Some(kk), Some(mc)) = (j.stiffness, j.motor_coordinate) {
                k[(jidx, jidx)] += kk;
                k[(mc, mc)] += kk;
                k[(jidx, mc)] -= kk;
                k[(mc, jidx)] -= kk;
            }
        }
        let minv = m
            .clone()
            .try_inverse()
            .unwrap_or_else(|| panic!("{}: singular M", R::NAME));
        let spring = (minv * &k)
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
            .sqrt();
        // a pilot run over the test duration finds the fastest joint rate of the trajectory
        let duration = 0.2;
        let pilot_dt = (0.03 / spring.max(10.0)).min(2e-3);
        let pilot_steps = (duration / pilot_dt).ceil() as usize;
        let pilot = integrate::<R, N, P, PM>(&r, &oracle, &s.q, &s.qd, pilot_dt, pilot_steps);
        let omega = spring.max(pilot.max_rate).max(10.0);
        let dt = 0.03 / omega;
        let steps = (duration / dt).ceil() as usize;
        let coarse = integrate::<R, N, P, PM>(&r, &oracle, &s.q, &s.qd, dt, steps);
        let fine = integrate::<R, N, P, PM>(&r, &oracle, &s.q, &s.qd, dt / 2.0, 2 * steps);
        let rel = coarse.drift / coarse.exchanged;
        let rel_fine = fine.drift / fine.exchanged;
        eprintln!(
            "{} trial {trial}: omega {omega:.1}, dt {dt:.2e}, drift {rel:.2e} -> {rel_fine:.2e}",
            R::NAME
        );
        assert!(
            rel < 1e-7,
            "{}: energy drift {rel:e} (dt {dt:e}), q0 = {:?}, qd0 = {:?}",
            R::NAME,
            s.q,
            s.qd
        );
        assert!(
            rel_fine < rel / 8.0 || rel < 1e-10,
            "{}: energy drift does not converge with the step: {rel:e} at dt, {rel_fine:e} at dt/2; q0 = {:?}, qd0 = {:?}",
            R::NAME,
            s.q,
            s.qd
        );
    }
}

macro_rules! instantiate {
    ($($name:ident => $ty:ty [$n:expr, $p:expr, $pm:expr]),* $(,)?) => {
        mod positive_definite {
            use super::*;
            $( #[test] fn $name() { spd::<$ty, $n, $p, $pm>(); } )*
        }
        mod skew_symmetry {
            use super::*;
            $( #[test] fn $name() { skew::<$ty, $n, $p, $pm>(); } )*
        }
        mod energy_conservation {
            use super::*;
            $( #[test] fn $name() { robodyn_tests::known::run_check(stringify!($name), "energy_conservation", energy::<$ty, $n, $p, $pm>); } )*
        }
    };
}

robodyn_tests::for_each_model!(instantiate);
