//! Numerical evaluation of a [`Derivation`] without compiling generated code: what `robodyn eval`,
//! `robodyn reduce` and `robodyn sns MODEL` use. Each quantity is a compiled straight-line
//! [`Program`] over the same expressions the emitter writes, so the two agree by construction
//! (and the tests compare them anyway).

use crate::derivation::Derivation;
use crate::expr::{Id, Var, eval::Program};

/// Evaluates the quantities of one model at fixed parameter values.
pub struct Evaluator<'d> {
    d: &'d Derivation,
    params: Vec<f64>,
    inertial: Vec<f64>,
    dynamic: Vec<f64>,
    programs: Programs,
}

struct Programs {
    m: Program,
    tau: Program,
    g: Program,
    c: Program,
    y: Program,
    ym: Program,
}

/// Which coefficient values a quantity uses.
#[derive(Clone, Copy)]
enum Set {
    Inertial,
    Dynamic,
}

impl<'d> Evaluator<'d> {
    /// An evaluator for parameter values `params` (one per symbol, in model order).
    pub fn new(d: &'d Derivation, params: Vec<f64>) -> Self {
        let inertial = d.coefficient_values(&d.inertial, &params);
        let dynamic = d.coefficient_values(&d.dynamic, &params);
        let a = &d.arena;
        let programs = Programs {
            m: Program::new(a, &d.mass_matrix.concat()),
            tau: Program::new(a, &d.inverse_dynamics),
            g: Program::new(a, &d.gravity),
            c: Program::new(a, &d.coriolis),
            y: Program::new(a, &d.regressor.concat()),
            ym: Program::new(a, &d.inertial_regressor.concat()),
        };
        Evaluator {
            d,
            params,
            inertial,
            dynamic,
            programs,
        }
    }

    /// Inertial coefficient values `a_M`.
    pub fn inertial_coefficients(&self) -> &[f64] {
        &self.inertial
    }
    /// Dynamic coefficient values `a`.
    pub fn coefficients(&self) -> &[f64] {
        &self.dynamic
    }

    fn run(&self, p: &Program, set: Set, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.run_with(p, set, q, qd, qdd, &[])
    }

    /// [`run`](Self::run) with the extra inputs `Var::Input(i) = inputs[i]`.
    fn run_with(
        &self,
        p: &Program,
        set: Set,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        inputs: &[f64],
    ) -> Vec<f64> {
        let (coefs, s) = match set {
            Set::Inertial => (&self.inertial, &self.d.inertial),
            Set::Dynamic => (&self.dynamic, &self.d.dynamic),
        };
        p.eval(&|v| match v {
            Var::Param(i) => self.params[i as usize],
            Var::Q(i) => q[i as usize],
            Var::Qd(i) => qd[i as usize],
            Var::Qdd(i) => qdd[i as usize],
            Var::Coef(k) => s.position(k as usize).map_or(f64::NAN, |p| coefs[p]),
            Var::Input(i) => inputs.get(i as usize).copied().unwrap_or(f64::NAN),
            Var::Base(_) => f64::NAN,
        })
    }

    fn rows(v: Vec<f64>, n: usize) -> Vec<Vec<f64>> {
        if n == 0 {
            return vec![Vec::new(); v.len()];
        }
        v.chunks(n).map(|c| c.to_vec()).collect()
    }

    /// `M(q)`, row-major.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let n = self.d.robot.dof();
        Self::rows(self.run(&self.programs.m, Set::Inertial, q, &[], &[]), n)
    }
    /// `τ(q, q̇, q̈)`.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.run(&self.programs.tau, Set::Dynamic, q, qd, qdd)
    }
    /// `g(q)`.
    pub fn gravity(&self, q: &[f64]) -> Vec<f64> {
        self.run(&self.programs.g, Set::Dynamic, q, &[], &[])
    }
    /// `c(q, q̇)`.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        self.run(&self.programs.c, Set::Dynamic, q, qd, &[])
    }
    /// `Y(q, q̇, q̈)`, `nq × p`.
    pub fn regressor(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<Vec<f64>> {
        Self::rows(
            self.run(&self.programs.y, Set::Dynamic, q, qd, qdd),
            self.d.dynamic.len(),
        )
    }
    /// `Y_M(q, q̈)`, `nq × p_M`.
    pub fn inertial_regressor(&self, q: &[f64], qdd: &[f64]) -> Vec<Vec<f64>> {
        Self::rows(
            self.run(&self.programs.ym, Set::Inertial, q, &[], qdd),
            self.d.inertial.len(),
        )
    }
    /// Position (3), rotation (3×3, row-major) and Jacobian (6×nq) of frame `k`, and `J̇q̇` (6).
    pub fn frame(&self, k: usize, q: &[f64], qd: &[f64]) -> FrameValues {
        let f = &self.d.frames[k];
        let mut outs: Vec<Id> = f.position.to_vec();
        outs.extend(f.rotation.iter().flatten());
        outs.extend(f.jacobian.iter().flatten());
        outs.extend(&f.jdot_qd);
        let v = self.expressions(&outs, q, qd);
        let nq = self.d.robot.dof();
        FrameValues {
            position: v[0..3].to_vec(),
            rotation: v[3..12].chunks(3).map(|c| c.to_vec()).collect(),
            jacobian: v[12..12 + 6 * nq]
                .chunks(nq.max(1))
                .map(|c| c.to_vec())
                .collect(),
            jdot_qd: v[12 + 6 * nq..].to_vec(),
        }
    }

    /// `(∂τ/∂q, ∂τ/∂q̇)` at `(q, q̇, q̈)`, row-major.
    pub fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let x = &self.d.derivatives;
        let n = self.d.robot.dof();
        let outs = [x.dtau_dq.concat(), x.dtau_dqd.concat()].concat();
        let v = self.run(
            &Program::new(&self.d.arena, &outs),
            Set::Dynamic,
            q,
            qd,
            qdd,
        );
        let (a, b) = v.split_at(n * n);
        (Self::rows(a.to_vec(), n), Self::rows(b.to_vec(), n))
    }
    /// `∂g/∂q`, row-major.
    pub fn gravity_derivative(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let p = Program::new(&self.d.arena, &self.d.derivatives.dg_dq.concat());
        Self::rows(self.run(&p, Set::Dynamic, q, &[], &[]), self.d.robot.dof())
    }
    /// `M(q)⁻¹` (the generated factorization), row-major.
    pub fn mass_matrix_inverse(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let p = Program::new(
            &self.d.arena,
            &self.d.derivatives.mass_matrix_inverse.concat(),
        );
        Self::rows(self.run(&p, Set::Inertial, q, &[], &[]), self.d.robot.dof())
    }
    /// The generated forward dynamics and its derivatives at `(q, q̇, τ)`:
    /// `(q̈, ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)`, or `None` when a pivot of the factorization is not positive
    /// (`M` not positive definite) or a result is not finite.
    pub fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<ForwardValues> {
        let x = &self.d.derivatives;
        let n = self.d.robot.dof();
        // [q̈, pivots] then [pivots, ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ]
        let mut outs = x.forward_outputs();
        outs.extend(x.forward_derivative_outputs());
        let p = Program::new(&self.d.arena, &outs);
        let v = self.run_with(&p, Set::Dynamic, q, qd, &[], tau);
        let pivots = &v[n..2 * n];
        if !pivots.iter().all(|&d| d > 0.0 && d.is_finite()) || !v.iter().all(|x| x.is_finite()) {
            return None;
        }
        let block =
            |k: usize| Self::rows(v[3 * n + k * n * n..3 * n + (k + 1) * n * n].to_vec(), n);
        Some(ForwardValues {
            qdd: v[..n].to_vec(),
            dqdd_dq: block(0),
            dqdd_dqd: block(1),
            dqdd_dtau: block(2),
        })
    }
    /// The program of the elastic inverse dynamics (outputs `θ, θ̇, θ̈` per elastic joint, then
    /// `u` per joint; empty when the model has none).
    pub fn elastic_program(&self) -> Program {
        let outs: Vec<Id> = match &self.d.jets.elastic {
            Some(e) if e.unsupported.is_none() => e.outputs(),
            _ => Vec::new(),
        };
        Program::new(&self.d.arena, &outs)
    }
    /// Evaluates [`elastic_program`](Self::elastic_program) at the link-side jet
    /// `[q, q̇, q̈, q⁽³⁾, …]` up to the order the model needs
    /// ([`crate::jets::ElasticInverse::order`]; each entry one value per joint).
    pub fn elastic_inverse_dynamics(&self, p: &Program, jet: &[&[f64]]) -> Vec<f64> {
        let inputs: Vec<f64> = jet[3..].iter().flat_map(|d| d.iter()).copied().collect();
        self.run_with(p, Set::Dynamic, jet[0], jet[1], jet[2], &inputs)
    }
    /// `J̇(q, q̇)` of frame `k`, 6 × nq.
    pub fn jacobian_dot(&self, k: usize, q: &[f64], qd: &[f64]) -> Vec<Vec<f64>> {
        let outs = self.d.derivatives.frames[k].jacobian_dot.concat();
        Self::rows(self.expressions(&outs, q, qd), self.d.robot.dof())
    }

    /// Evaluates arbitrary expressions of the derivation (positions `q`, velocities `qd`; dynamic
    /// coefficients).
    pub fn expressions(&self, exprs: &[Id], q: &[f64], qd: &[f64]) -> Vec<f64> {
        let p = Program::new(&self.d.arena, exprs);
        self.run(&p, Set::Dynamic, q, qd, &[])
    }
}

/// The forward dynamics and its derivatives at one state (row-major matrices).
#[derive(Debug, Clone, PartialEq)]
pub struct ForwardValues {
    /// `q̈`.
    pub qdd: Vec<f64>,
    /// `∂q̈/∂q`.
    pub dqdd_dq: Vec<Vec<f64>>,
    /// `∂q̈/∂q̇`.
    pub dqdd_dqd: Vec<Vec<f64>>,
    /// `∂q̈/∂τ = M⁻¹`.
    pub dqdd_dtau: Vec<Vec<f64>>,
}

/// Numerical kinematics of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameValues {
    /// Origin in the base frame.
    pub position: Vec<f64>,
    /// Rotation matrix, row-major.
    pub rotation: Vec<Vec<f64>>,
    /// Geometric Jacobian, 6 × nq.
    pub jacobian: Vec<Vec<f64>>,
    /// `J̇ q̇`.
    pub jdot_qd: Vec<f64>,
}

/// Numerical evaluation of a [`crate::floating::FloatingDerivation`] (what `robodyn eval` prints
/// for a floating-base model): `q` has `7 + nq` entries (position, quaternion `x y z w`, joints),
/// `v` and `a` `6 + nq` (base linear and angular velocity in the base frame, joint rates).
pub struct FloatingEvaluator<'d> {
    d: &'d crate::floating::FloatingDerivation,
    params: Vec<f64>,
    inertial: Vec<f64>,
    dynamic: Vec<f64>,
}

impl<'d> FloatingEvaluator<'d> {
    /// An evaluator for parameter values `params` (one per symbol, in model order).
    pub fn new(d: &'d crate::floating::FloatingDerivation, params: Vec<f64>) -> Self {
        FloatingEvaluator {
            inertial: d.coefficient_values(&d.inertial, &params),
            dynamic: d.coefficient_values(&d.dynamic, &params),
            d,
            params,
        }
    }
    /// Inertial coefficient values `a_M`.
    pub fn inertial_coefficients(&self) -> &[f64] {
        &self.inertial
    }
    /// Dynamic coefficient values `a`.
    pub fn coefficients(&self) -> &[f64] {
        &self.dynamic
    }
    /// `outs` at `(q, v, a)` with forces `tau` (`Var::Input`), in the inertial (`dynamic =
    /// false`) or the dynamic coefficients.
    pub fn eval(
        &self,
        outs: &[Id],
        dynamic: bool,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        tau: &[f64],
    ) -> Vec<f64> {
        let (set, vals) = if dynamic {
            (&self.d.dynamic, &self.dynamic)
        } else {
            (&self.d.inertial, &self.inertial)
        };
        let at = |x: &[f64], i: usize| x.get(i).copied().unwrap_or(f64::NAN);
        Program::new(&self.d.arena, outs).eval(&|var| match var {
            Var::Param(i) => self.params[i as usize],
            Var::Base(k) if k < 7 => at(q, k as usize),
            Var::Base(k) if k < 13 => at(v, k as usize - 7),
            Var::Base(k) => at(a, k as usize - 13),
            Var::Q(i) => at(q, 7 + i as usize),
            Var::Qd(i) => at(v, 6 + i as usize),
            Var::Qdd(i) => at(a, 6 + i as usize),
            Var::Coef(k) => set.position(k as usize).map_or(f64::NAN, |p| vals[p]),
            Var::Input(k) => at(tau, k as usize),
        })
    }
    /// Rows of `cols` entries.
    pub fn rows(v: Vec<f64>, cols: usize) -> Vec<Vec<f64>> {
        if cols == 0 {
            return vec![Vec::new(); v.len()];
        }
        v.chunks(cols).map(|c| c.to_vec()).collect()
    }
}
