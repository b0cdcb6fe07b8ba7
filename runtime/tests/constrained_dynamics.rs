//! Reduced constrained dynamics against independent references: the KKT solve (itself checked by
//! the residuals of the original equations), closed-form cases, and energy / constraint
//! conservation in RK4 simulations of a planar 3R whose model is written out here in closed form.

#![allow(clippy::unwrap_used)]

use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::constrained::{
    Bordering, ConstrainedMotion, ConstrainedTerms, ConstraintError, CoordinatePartition,
    PartitionedModel, ReducedModel, kkt_solve, kkt_solve_static,
};

const G: f64 = 9.81;

// ---------------------------------------------------------------------------------------------
// A planar nR arm in closed form (absolute angles θ_i = q_1 + … + q_i, gravity along −y).

struct PlanarArm {
    length: Vec<f64>,
    com: Vec<f64>,
    mass: Vec<f64>,
    inertia: Vec<f64>,
}

impl PlanarArm {
    fn three_link() -> Self {
        let length = vec![1.0, 0.8, 0.6];
        let mass = vec![2.0, 1.5, 1.0];
        let inertia = length
            .iter()
            .zip(&mass)
            .map(|(l, m)| m * l * l / 12.0)
            .collect();
        Self {
            com: vec![0.5, 0.4, 0.3],
            length,
            mass,
            inertia,
        }
    }

    fn dof(&self) -> usize {
        self.length.len()
    }

    fn angles(&self, q: &DVector<f64>) -> Vec<f64> {
        q.iter()
            .scan(0.0, |acc, qi| {
                *acc += qi;
                Some(*acc)
            })
            .collect()
    }

    /// Position, Jacobian and velocity-product acceleration `J̇ q̇` of the point at distance `d`
    /// along link `i`.
    fn point(
        &self,
        i: usize,
        d: f64,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> (Vector2<f64>, DMatrix<f64>, Vector2<f64>) {
        let th = self.angles(q);
        let om = self.angles(qd);
        let n = self.dof();
        let seg = |m: usize| if m == i { d } else { self.length[m] };
        let mut p = Vector2::zeros();
        let mut acc = Vector2::zeros();
        for m in 0..=i {
            p += seg(m) * Vector2::new(th[m].cos(), th[m].sin());
            acc -= seg(m) * om[m] * om[m] * Vector2::new(th[m].cos(), th[m].sin());
        }
        let mut jac = DMatrix::zeros(2, n);
        for j in 0..=i {
            for (m, angle) in th.iter().enumerate().take(i + 1).skip(j) {
                jac[(0, j)] -= seg(m) * angle.sin();
                jac[(1, j)] += seg(m) * angle.cos();
            }
        }
        (p, jac, acc)
    }

    fn tip(
        &self,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> (Vector2<f64>, DMatrix<f64>, Vector2<f64>) {
        let last = self.dof() - 1;
        self.point(last, self.length[last], q, qd)
    }

    /// `M(q) = Σ m_i J_ciᵀ J_ci + I_i J_ωiᵀ J_ωi` and `n(q, q̇) = Σ J_ciᵀ m_i (J̇_ci q̇ + (0, g))`.
    fn dynamics(&self, q: &DVector<f64>, qd: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.dof();
        let mut mass = DMatrix::zeros(n, n);
        let mut bias = DVector::zeros(n);
        for i in 0..n {
            let (_, jc, acc) = self.point(i, self.com[i], q, qd);
            let jw = DMatrix::from_fn(1, n, |_, j| if j <= i { 1.0 } else { 0.0 });
            mass += self.mass[i] * jc.transpose() * &jc + self.inertia[i] * jw.transpose() * &jw;
            bias += jc.transpose() * (self.mass[i] * (acc + Vector2::new(0.0, G)));
        }
        (mass, bias)
    }

    fn energy(&self, q: &DVector<f64>, qd: &DVector<f64>) -> f64 {
        let (mass, _) = self.dynamics(q, qd);
        let kinetic = 0.5 * qd.dot(&(&mass * qd));
        let potential: f64 = (0..self.dof())
            .map(|i| self.mass[i] * G * self.point(i, self.com[i], q, qd).0.y)
            .sum();
        kinetic + potential
    }
}

/// The tip constrained to the line through `origin` with unit normal `normal`:
/// `h = normalᵀ (p_tip − origin)`, `A = normalᵀ J_tip`, `Ȧq̇ = normalᵀ J̇_tip q̇`.
struct TipOnLine {
    origin: Vector2<f64>,
    normal: Vector2<f64>,
}

impl TipOnLine {
    fn eval(
        &self,
        arm: &PlanarArm,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> (f64, DMatrix<f64>, DVector<f64>) {
        let (p, j, acc) = arm.tip(q, qd);
        let a = DMatrix::from_row_slice(1, arm.dof(), (self.normal.transpose() * &j).as_slice());
        (
            self.normal.dot(&(p - self.origin)),
            a,
            DVector::from_vec(vec![self.normal.dot(&acc)]),
        )
    }
}

/// The tip pinned at a point: `h = p_tip − origin` (k = 2).
fn tip_at_point(
    arm: &PlanarArm,
    q: &DVector<f64>,
    qd: &DVector<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    let (_, j, acc) = arm.tip(q, qd);
    (j, DVector::from_column_slice(acc.as_slice()))
}

/// Projection of `w` on the null space of `A`: `(I − Aᵀ(AAᵀ)⁻¹A) w`.
fn admissible(a: &DMatrix<f64>, w: &DVector<f64>) -> DVector<f64> {
    let gram = (a * a.transpose()).try_inverse().unwrap();
    w - a.transpose() * (gram * (a * w))
}

fn random_vector(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.gen_range(-scale..scale))
}

fn random_matrix(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
}

/// A random (n−k)×n `D` with `cond(A; D) ≤ 1e3`. The reduced formulas multiply rounding errors
/// by up to `cond(A; D)` (through `E` and `F`), so the 1e-10 comparisons need a bounded condition.
fn random_bordering(rng: &mut ChaCha8Rng, a: &DMatrix<f64>) -> DMatrix<f64> {
    let (k, n) = a.shape();
    loop {
        let d = random_matrix(rng, n - k, n);
        let mut bordered = DMatrix::zeros(n, n);
        bordered.view_mut((0, 0), (k, n)).copy_from(a);
        bordered.view_mut((k, 0), (n - k, n)).copy_from(&d);
        let sv = bordered.singular_values();
        if sv.max() < 1e3 * sv.min() {
            return d;
        }
    }
}

fn random_spd(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let b = random_matrix(rng, n, n);
    &b * b.transpose() + DMatrix::identity(n, n) * 0.5
}

/// max|a − b| / (1 + max|b|).
fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

/// The KKT solution, after checking that it satisfies the original equations.
fn checked_kkt(terms: &ConstrainedTerms<'_>, tau: &DVector<f64>) -> ConstrainedMotion {
    let sol = kkt_solve(terms, tau).unwrap();
    let dyn_residual =
        terms.mass() * &sol.qdd + terms.bias() - tau - terms.jacobian().transpose() * &sol.lambda;
    let con_residual = terms.jacobian() * &sol.qdd + terms.a_dot_qdot();
    let scale = 1.0 + terms.mass().amax() * sol.qdd.amax() + tau.amax() + terms.bias().amax();
    assert!(
        dyn_residual.amax() < 1e-12 * scale,
        "dynamics residual {dyn_residual}"
    );
    assert!(
        con_residual.amax() < 1e-12 * scale,
        "constraint residual {con_residual}"
    );
    sol
}

// ---------------------------------------------------------------------------------------------
// (0) The fixture itself: the closed-form arm conserves energy when unconstrained.

fn rk4<F: Fn(&DVector<f64>, &DVector<f64>) -> DVector<f64>>(
    q: &DVector<f64>,
    qd: &DVector<f64>,
    dt: f64,
    accel: F,
) -> (DVector<f64>, DVector<f64>) {
    let k1q = qd.clone();
    let k1v = accel(q, qd);
    let k2q = qd + &k1v * (dt / 2.0);
    let k2v = accel(&(q + &k1q * (dt / 2.0)), &k2q);
    let k3q = qd + &k2v * (dt / 2.0);
    let k3v = accel(&(q + &k2q * (dt / 2.0)), &k3q);
    let k4q = qd + &k3v * dt;
    let k4v = accel(&(q + &k3q * dt), &k4q);
    (
        q + (k1q + &k2q * 2.0 + &k3q * 2.0 + k4q) * (dt / 6.0),
        qd + (k1v + &k2v * 2.0 + &k3v * 2.0 + k4v) * (dt / 6.0),
    )
}

/// Largest relative energy drift of the unconstrained arm over 2 s with step `dt`.
fn unconstrained_drift(dt: f64) -> f64 {
    let arm = PlanarArm::three_link();
    let mut q = DVector::from_vec(vec![-std::f64::consts::FRAC_PI_2 + 0.4, -0.3, 0.5]);
    let mut qd = DVector::from_vec(vec![0.8, -0.5, 1.0]);
    let e0 = arm.energy(&q, &qd);
    let mut worst: f64 = 0.0;
    for _ in 0..(2.0 / dt).round() as usize {
        (q, qd) = rk4(&q, &qd, dt, |q, qd| {
            let (m, n) = arm.dynamics(q, qd);
            m.cholesky().unwrap().solve(&(-n))
        });
        worst = worst.max((arm.energy(&q, &qd) - e0).abs() / e0.abs());
    }
    worst
}

#[test]
fn fixture_arm_conserves_energy_unconstrained() {
    // If n(q, q̇) were inconsistent with M(q) and the potential, energy would drift at O(1)
    // instead of at the integrator's O(dt⁴).
    let (coarse, fine) = (unconstrained_drift(1e-3), unconstrained_drift(5e-4));
    eprintln!("unconstrained energy drift: dt 1e-3 {coarse:e}, dt 5e-4 {fine:e}");
    assert!(fine < 1e-10, "unconstrained energy drift {fine:e}");
    assert!(coarse / fine > 8.0);
}

// ---------------------------------------------------------------------------------------------
// (1) Reduced models equal the KKT solution.

#[test]
fn partition_model_matches_kkt_at_random_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for trial in 0..200 {
        let n = rng.gen_range(2..7);
        // A random split of 0..n into non-empty free and locked sets.
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, rng.gen_range(0..=i));
        }
        let nb = rng.gen_range(1..n);
        let (locked, free) = order.split_at(nb);
        let partition = CoordinatePartition::new(free, locked).unwrap();
        let mass = random_spd(&mut rng, n);
        let bias = random_vector(&mut rng, n, 5.0);
        let tau = random_vector(&mut rng, n, 5.0);

        // Reference: KKT with A built here as unit rows on the locked coordinates, Ȧ = 0.
        let mut a = DMatrix::zeros(nb, n);
        for (row, &col) in locked.iter().enumerate() {
            a[(row, col)] = 1.0;
        }
        let zero = DVector::zeros(nb);
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &zero).unwrap();
        let kkt = checked_kkt(&terms, &tau);

        let model = PartitionedModel::new(&partition, &mass, &bias).unwrap();
        let motion = model.forward_dynamics(&tau).unwrap();
        let qdd = model.full_acceleration(&motion.qdd_free).unwrap();
        assert!(
            rel(&qdd, &kkt.qdd) < 1e-10,
            "trial {trial}: {qdd} vs {}",
            kkt.qdd
        );
        assert!(rel(&motion.lambda, &kkt.lambda) < 1e-10, "trial {trial}");

        // The seed's bordering D = (I 0) (rows selecting the free coordinates) in the general
        // reduced model gives the same motion, E selects the locked and F the free coordinates.
        let mut d = DMatrix::zeros(n - nb, n);
        for (row, &col) in free.iter().enumerate() {
            d[(row, col)] = 1.0;
        }
        let reduced = ReducedModel::new(&terms, Bordering::Constant(&d)).unwrap();
        assert!((reduced.f() - d.transpose()).amax() < 1e-12);
        assert!((reduced.e() - a.transpose()).amax() < 1e-12);
        assert!((reduced.reduced_mass() - model.reduced_mass()).amax() < 1e-12);
        let r = reduced.forward_dynamics(&tau).unwrap();
        assert!(rel(&r.vdot, &motion.qdd_free) < 1e-10);
        assert!(rel(&r.lambda, &motion.lambda) < 1e-10);
    }
}

#[test]
fn partition_control_laws_give_zero_and_desired_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let arm = PlanarArm::three_link();
    // Lock the elbow (coordinate 1) at q_2,d; the caller evaluates M and n with q̇_2 = 0.
    let partition = CoordinatePartition::new(&[0, 2], &[1]).unwrap();
    let a = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 0.0]);
    let zero = DVector::from_vec(vec![0.0]);
    for _ in 0..50 {
        let q = random_vector(&mut rng, 3, 3.0);
        let qd = DVector::from_vec(vec![
            rng.gen_range(-2.0..2.0),
            0.0,
            rng.gen_range(-2.0..2.0),
        ]);
        let (mass, bias) = arm.dynamics(&q, &qd);
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &zero).unwrap();
        let model = PartitionedModel::new(&partition, &mass, &bias).unwrap();

        let tau_a = random_vector(&mut rng, 2, 10.0);
        let tau = model.zero_force_torque(&tau_a).unwrap();
        assert_eq!((tau[0], tau[2]), (tau_a[0], tau_a[1]));
        let kkt = checked_kkt(&terms, &tau);
        assert!(kkt.lambda.amax() < 1e-10, "λ = {}", kkt.lambda);

        let acc = random_vector(&mut rng, 2, 5.0);
        let lambda_d = random_vector(&mut rng, 1, 5.0);
        let tau = model.control_law(&acc, &lambda_d).unwrap();
        let kkt = checked_kkt(&terms, &tau);
        assert!(rel(&kkt.lambda, &lambda_d) < 1e-10);
        assert!(rel(&DVector::from_vec(vec![kkt.qdd[0], kkt.qdd[2]]), &acc) < 1e-10);
        assert!(kkt.qdd[1].abs() < 1e-10);
    }
}

/// Random admissible states of the 3R with its tip on a line (k = 1) or pinned (k = 2). Only
/// `A` and `Ȧq̇` matter for an instantaneous solve, so the line (or point) is taken through the
/// tip at the drawn `q`.
fn random_arm_terms(
    rng: &mut ChaCha8Rng,
    arm: &PlanarArm,
    pinned: bool,
) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>) {
    let line = TipOnLine {
        origin: Vector2::zeros(),
        normal: Vector2::new(0.3_f64.sin(), 0.3_f64.cos()),
    };
    let constraint = |q: &DVector<f64>, qd: &DVector<f64>| {
        if pinned {
            tip_at_point(arm, q, qd)
        } else {
            let (_, a, c) = line.eval(arm, q, qd);
            (a, c)
        }
    };
    let q = random_vector(rng, 3, 3.0);
    let (a0, _) = constraint(&q, &DVector::zeros(3));
    let qd = admissible(&a0, &random_vector(rng, 3, 2.0));
    let (mass, bias) = arm.dynamics(&q, &qd);
    let (a, c) = constraint(&q, &qd);
    assert!((&a * &qd).amax() < 1e-12);
    (mass, bias, a, c)
}

#[test]
fn general_reduced_model_matches_kkt_for_any_bordering() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let arm = PlanarArm::three_link();
    let mut checked = 0;
    for trial in 0..300 {
        let pinned = trial % 2 == 1;
        let (mass, bias, a, c) = random_arm_terms(&mut rng, &arm, pinned);
        let k = a.nrows();
        // Skip the (measure-zero) singular arm configurations the random draw may come close to.
        let sv = a.singular_values();
        if sv.min() < 1e-3 * sv.max() {
            continue;
        }
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
        let tau = random_vector(&mut rng, 3, 20.0);
        let kkt = checked_kkt(&terms, &tau);

        let d_random = random_bordering(&mut rng, &a);
        let d_dot_qdot = random_vector(&mut rng, 3 - k, 3.0);
        let borderings = [
            Bordering::Orthonormal,
            Bordering::Constant(&d_random),
            Bordering::Varying {
                d: &d_random,
                d_dot_qdot: &d_dot_qdot,
            },
        ];
        for (b, bordering) in borderings.into_iter().enumerate() {
            let model = ReducedModel::new(&terms, bordering).unwrap();
            let r = model.forward_dynamics(&tau).unwrap();
            assert!(
                rel(&r.qdd, &kkt.qdd) < 1e-10,
                "trial {trial}, bordering {b}"
            );
            assert!(
                rel(&r.lambda, &kkt.lambda) < 1e-10,
                "trial {trial}, bordering {b}"
            );
            // v̇ is the derivative of v = D q̇: D q̈ + Ḋ q̇.
            let expected_vdot = model.d() * &kkt.qdd
                + if b == 2 {
                    d_dot_qdot.clone()
                } else {
                    DVector::zeros(3 - k)
                };
            assert!(
                rel(&r.vdot, &expected_vdot) < 1e-10,
                "trial {trial}, bordering {b}"
            );
            assert!(rel(&model.multipliers(&r.vdot, &tau).unwrap(), &kkt.lambda) < 1e-10);
            checked += 1;
        }
    }
    assert!(checked > 850, "only {checked} cases checked");
}

#[test]
fn orthonormal_bordering_satisfies_the_inverse_identities() {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    for _ in 0..100 {
        let n = rng.gen_range(2..8);
        let k = rng.gen_range(1..n);
        let a = random_matrix(&mut rng, k, n);
        let mass = random_spd(&mut rng, n);
        let (bias, c) = (DVector::zeros(n), DVector::zeros(k));
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
        let model = ReducedModel::new(&terms, Bordering::Orthonormal).unwrap();
        let (d, e, f) = (model.d(), model.e(), model.f());
        let close = |x: DMatrix<f64>, y: DMatrix<f64>| (x - y).amax() < 1e-12;
        assert!(close(&a * e, DMatrix::identity(k, k)));
        assert!(close(&a * f, DMatrix::zeros(k, n - k)));
        assert!(close(d * e, DMatrix::zeros(n - k, k)));
        assert!(close(d * f, DMatrix::identity(n - k, n - k)));
        assert!(close(e * &a + f * d, DMatrix::identity(n, n)));
        assert!(close(d * d.transpose(), DMatrix::identity(n - k, n - k)));
        assert!(close(f.clone(), d.transpose()));
    }
}

#[test]
fn general_control_laws_give_desired_pseudo_acceleration_and_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(25);
    let arm = PlanarArm::three_link();
    for trial in 0..100 {
        let (mass, bias, a, c) = random_arm_terms(&mut rng, &arm, trial % 2 == 1);
        let sv = a.singular_values();
        if sv.min() < 1e-3 * sv.max() {
            continue;
        }
        let k = a.nrows();
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
        let d = random_bordering(&mut rng, &a);
        let d_dot_qdot = random_vector(&mut rng, 3 - k, 2.0);
        let model = ReducedModel::new(
            &terms,
            Bordering::Varying {
                d: &d,
                d_dot_qdot: &d_dot_qdot,
            },
        )
        .unwrap();
        let vdot_d = random_vector(&mut rng, 3 - k, 5.0);
        for lambda_d in [DVector::zeros(k), random_vector(&mut rng, k, 10.0)] {
            let tau = model.control_law(&vdot_d, &lambda_d).unwrap();
            let kkt = checked_kkt(&terms, &tau);
            assert!(
                rel(&kkt.lambda, &lambda_d) < 1e-10,
                "λ {} vs {lambda_d}",
                kkt.lambda
            );
            // The realized pseudo-acceleration d/dt(D q̇) = D q̈ + Ḋ q̇ is the desired one.
            assert!(rel(&(&d * &kkt.qdd + &d_dot_qdot), &vdot_d) < 1e-10);
        }
        // Re-targeting the force of an arbitrary torque keeps the motion.
        let tau = random_vector(&mut rng, 3, 10.0);
        let lambda_d = random_vector(&mut rng, k, 10.0);
        let retargeted = model.torque_for_force(&tau, &lambda_d).unwrap();
        let (before, after) = (checked_kkt(&terms, &tau), checked_kkt(&terms, &retargeted));
        assert!(rel(&after.qdd, &before.qdd) < 1e-10);
        assert!(rel(&after.lambda, &lambda_d) < 1e-10);
    }
}

#[test]
fn static_kkt_matches_dynamic_kkt() {
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let arm = PlanarArm::three_link();
    for _ in 0..100 {
        let (mass, bias, a, c) = random_arm_terms(&mut rng, &arm, false);
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
        let tau = random_vector(&mut rng, 3, 10.0);
        let kkt = checked_kkt(&terms, &tau);
        let (qdd, lambda) = kkt_solve_static(
            &SMatrix::<f64, 3, 3>::from_column_slice(mass.as_slice()),
            &SVector::<f64, 3>::from_column_slice(bias.as_slice()),
            &SMatrix::<f64, 1, 3>::from_column_slice(a.as_slice()),
            &SVector::<f64, 1>::from_column_slice(c.as_slice()),
            &SVector::<f64, 3>::from_column_slice(tau.as_slice()),
        )
        .unwrap();
        assert!(rel(&DVector::from_column_slice(qdd.as_slice()), &kkt.qdd) < 1e-10);
        assert!(rel(&DVector::from_column_slice(lambda.as_slice()), &kkt.lambda) < 1e-10);
    }
}

// ---------------------------------------------------------------------------------------------
// (2) RK4 simulation of the 3R with its tip on a line.

struct Run {
    max_violation: f64,
    final_violation: f64,
    max_energy_drift: f64,
    max_abs_lambda_zero_force: f64,
}

/// Simulates the 3R hanging below its base with the tip on a line, from admissible
/// initial velocities: `τ = 0`, or (`zero_force`) a fixed torque re-targeted to zero constraint
/// force. Optional Baumgarte gains `(α, β)`; `offset` starts the tip that far off the line.
fn simulate(
    dt: f64,
    duration: f64,
    baumgarte: Option<(f64, f64)>,
    offset: f64,
    zero_force: bool,
) -> Run {
    let arm = PlanarArm::three_link();
    // Hanging below the base, swinging with a moderate amplitude.
    let q0 = DVector::from_vec(vec![-std::f64::consts::FRAC_PI_2 + 0.4, -0.3, 0.5]);
    let (p0, _, _) = arm.tip(&q0, &DVector::zeros(3));
    let angle = 70.0_f64.to_radians();
    let normal = Vector2::new(-angle.sin(), angle.cos());
    let line = TipOnLine {
        origin: p0 - offset * normal,
        normal,
    };
    let (_, a0, _) = line.eval(&arm, &q0, &DVector::zeros(3));
    let qd0 = admissible(&a0, &DVector::from_vec(vec![0.8, -0.5, 1.0]));
    let accel = |q: &DVector<f64>, qd: &DVector<f64>| -> DVector<f64> {
        let (mass, bias) = arm.dynamics(q, qd);
        let (h, a, mut c) = line.eval(&arm, q, qd);
        if let Some((alpha, beta)) = baumgarte {
            c += (&a * qd) * (2.0 * alpha) + DVector::from_vec(vec![beta * beta * h]);
        }
        let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
        let model = ReducedModel::new(&terms, Bordering::Orthonormal).unwrap();
        let tau = if zero_force {
            // A non-trivial torque whose constraint force has been removed.
            model
                .torque_for_force(
                    &DVector::from_vec(vec![2.0, -1.0, 0.5]),
                    &DVector::from_vec(vec![0.0]),
                )
                .unwrap()
        } else {
            DVector::zeros(3)
        };
        model.forward_dynamics(&tau).unwrap().qdd
    };
    let (mut q, mut qd) = (q0, qd0);
    let e0 = arm.energy(&q, &qd);
    let steps = (duration / dt).round() as usize;
    let mut run = Run {
        max_violation: 0.0,
        final_violation: 0.0,
        max_energy_drift: 0.0,
        max_abs_lambda_zero_force: 0.0,
    };
    for _ in 0..steps {
        (q, qd) = rk4(&q, &qd, dt, accel);
        let (h, a, c) = line.eval(&arm, &q, &qd);
        run.max_violation = run.max_violation.max(h.abs());
        run.final_violation = h.abs();
        run.max_energy_drift = run
            .max_energy_drift
            .max((arm.energy(&q, &qd) - e0).abs() / e0.abs());
        if zero_force {
            // Independent check of the zero-force torque at the visited states: KKT gives λ = 0.
            let (mass, bias) = arm.dynamics(&q, &qd);
            let terms = ConstrainedTerms::new(&mass, &bias, &a, &c).unwrap();
            let model = ReducedModel::new(&terms, Bordering::Orthonormal).unwrap();
            let tau = model
                .torque_for_force(
                    &DVector::from_vec(vec![2.0, -1.0, 0.5]),
                    &DVector::from_vec(vec![0.0]),
                )
                .unwrap();
            let lambda = checked_kkt(&terms, &tau).lambda[0];
            run.max_abs_lambda_zero_force = run.max_abs_lambda_zero_force.max(lambda.abs());
        }
    }
    run
}

#[test]
fn constrained_rk4_keeps_the_constraint_and_conserves_energy() {
    let coarse = simulate(1e-3, 2.0, None, 0.0, false);
    let fine = simulate(5e-4, 2.0, None, 0.0, false);
    eprintln!(
        "dt 1e-3: |h| {:e}, energy {:e}; dt 5e-4: |h| {:e}, energy {:e}",
        coarse.max_violation, coarse.max_energy_drift, fine.max_violation, fine.max_energy_drift
    );
    assert!(fine.max_violation < 1e-9, "|h| {:e}", fine.max_violation);
    assert!(
        fine.max_energy_drift < 1e-9,
        "energy {:e}",
        fine.max_energy_drift
    );
    // Integration-error level: halving the step shrinks both by about 2⁴ (RK4).
    assert!(coarse.max_violation / fine.max_violation > 8.0);
    assert!(coarse.max_energy_drift / fine.max_energy_drift > 8.0);
}

#[test]
fn baumgarte_stabilization_removes_an_initial_violation() {
    // Start 1 mm off the line with ḣ = 0: without stabilization ḧ = 0 keeps h at 1 mm; with
    // α = β = 10 the violation obeys ḧ + 20 ḣ + 100 h = 0 and decays as (1 + 10t) e^{−10t}.
    let plain = simulate(1e-3, 2.0, None, 1e-3, false);
    let stabilized = simulate(1e-3, 2.0, Some((10.0, 10.0)), 1e-3, false);
    eprintln!(
        "plain {:e} stabilized {:e}",
        plain.final_violation, stabilized.final_violation
    );
    // Unstabilized, h keeps its initial value up to the integration error of the nominal run at
    // this step (≈ 4e-9 over 2 s).
    assert!((plain.final_violation - 1e-3).abs() < 1e-8);
    let expected = 1e-3 * (1.0 + 20.0) * (-20.0_f64).exp(); // ≈ 4.3e-11
    assert!(
        (stabilized.final_violation - expected).abs() < 0.1 * expected,
        "{:e} vs {expected:e}",
        stabilized.final_violation
    );
}

#[test]
fn zero_force_law_gives_zero_multiplier_along_a_trajectory() {
    let run = simulate(1e-3, 1.0, None, 0.0, true);
    assert!(
        run.max_abs_lambda_zero_force < 1e-10,
        "{:e}",
        run.max_abs_lambda_zero_force
    );
    assert!(run.max_violation < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// (3) Closed form: a unit point mass on a 45° incline.

#[test]
fn point_mass_on_an_incline() {
    // q = (x, y), h = x + y − c, A = (1 1), M = I, n = (0, g), τ = 0:
    // q̈ = −n + Aᵀλ = (λ, λ − g) and A q̈ = 0 give λ = g/2 = 4.905, q̈ = (4.905, −4.905).
    let (m, n) = (DMatrix::identity(2, 2), DVector::from_vec(vec![0.0, G]));
    let (a, c) = (
        DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        DVector::from_vec(vec![0.0]),
    );
    let tau = DVector::from_vec(vec![0.0, 0.0]);
    let terms = ConstrainedTerms::new(&m, &n, &a, &c).unwrap();
    let expected_qdd = DVector::from_vec(vec![4.905, -4.905]);
    let expected_lambda = DVector::from_vec(vec![4.905]);

    let kkt = kkt_solve(&terms, &tau).unwrap();
    assert!((&kkt.qdd - &expected_qdd).amax() < 1e-12);
    assert!((&kkt.lambda - &expected_lambda).amax() < 1e-12);

    let d_along = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
    let d_skew = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    for bordering in [
        Bordering::Orthonormal,
        Bordering::Constant(&d_along),
        Bordering::Constant(&d_skew),
    ] {
        let r = ReducedModel::new(&terms, bordering)
            .unwrap()
            .forward_dynamics(&tau)
            .unwrap();
        assert!((&r.qdd - &expected_qdd).amax() < 1e-12);
        assert!((&r.lambda - &expected_lambda).amax() < 1e-12);
    }
    // The normal reaction Aᵀλ has magnitude m g cos 45°.
    let normal_force = (a.transpose() * &kkt.lambda).norm();
    assert!((normal_force - G * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);

    let (qdd, lambda) = kkt_solve_static(
        &SMatrix::<f64, 2, 2>::identity(),
        &SVector::<f64, 2>::new(0.0, G),
        &SMatrix::<f64, 1, 2>::new(1.0, 1.0),
        &SVector::<f64, 1>::zeros(),
        &SVector::<f64, 2>::zeros(),
    )
    .unwrap();
    assert!((qdd[0] - 4.905).abs() < 1e-12 && (qdd[1] + 4.905).abs() < 1e-12);
    assert!((lambda[0] - 4.905).abs() < 1e-12);
}

#[test]
fn bordering_errors_are_reported() {
    let (m, n) = (
        DMatrix::identity(3, 3),
        DVector::from_vec(vec![0.0, 0.0, 0.0]),
    );
    let (a, c) = (
        DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 0.0]),
        DVector::from_vec(vec![0.0]),
    );
    let terms = ConstrainedTerms::new(&m, &n, &a, &c).unwrap();
    // D repeats A's row: (A; D) singular.
    let dependent = DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        ReducedModel::new(&terms, Bordering::Constant(&dependent)),
        Err(ConstraintError::SingularBordering { .. })
    ));
    let wrong_shape = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
    assert!(matches!(
        ReducedModel::new(&terms, Bordering::Constant(&wrong_shape)),
        Err(ConstraintError::DimensionMismatch {
            what: "D",
            expected: (2, 3),
            found: (1, 3)
        })
    ));
    let d = DMatrix::from_row_slice(2, 3, &[1.0, -1.0, 0.0, 0.0, 0.0, 1.0]);
    let bad_rate = DVector::from_vec(vec![0.0, f64::NAN]);
    assert!(matches!(
        ReducedModel::new(
            &terms,
            Bordering::Varying {
                d: &d,
                d_dot_qdot: &bad_rate
            }
        ),
        Err(ConstraintError::NonFinite {
            what: "Ḋq̇",
            row: 1,
            ..
        })
    ));
    // k = n leaves no pseudo-velocity.
    let full = DMatrix::identity(3, 3);
    let c3 = DVector::from_vec(vec![0.0, 0.0, 0.0]);
    let terms = ConstrainedTerms::new(&m, &n, &full, &c3).unwrap();
    assert!(matches!(
        ReducedModel::new(&terms, Bordering::Orthonormal),
        Err(ConstraintError::TooManyConstraints { .. })
    ));
    // ... but the KKT solve is still defined: q̈ = 0, λ = n − τ.
    let sol = kkt_solve(&terms, &DVector::from_vec(vec![1.0, 2.0, 3.0])).unwrap();
    assert!(sol.qdd.amax() < 1e-15);
    assert!((&sol.lambda - DVector::from_vec(vec![-1.0, -2.0, -3.0])).amax() < 1e-15);
    assert!(matches!(
        kkt_solve(&terms, &DVector::from_vec(vec![1.0, 2.0])),
        Err(ConstraintError::DimensionMismatch { what: "τ", .. })
    ));
}
