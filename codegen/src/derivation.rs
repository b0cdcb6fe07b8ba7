//! The table of contents of code generation: from a validated [`Robot`] to every symbolic output
//! that the emitter writes and `robodyn eval` evaluates, in one pass.
//!
//! 1. chain in body frames; physical dynamics of links and rotors;
//! 2. grouped parameters (symbolic merging along the chain);
//! 3. regressor columns of the grouped parameters (exact derivatives of the recursive algorithms);
//! 4. base coefficients by numerical rank (one set for `M(q)`, one for the full model);
//! 5. `M`, `C`, `c`, `g`, `τ`, `Y_M`, `Y` expressed with those coefficients;
//! 6. kinematics of the named frames.
//!
//! Coefficients whose closed form is a constant are folded into the expressions; the others stay
//! as `Var::Coef(k)` (k = grouped-parameter index) and become fields of the generated robot.

use crate::expr::transform::{Differentiator, Substitution};
use crate::expr::{Arena, Id, Number, Var, eval::Program};
use crate::mechanics::chain::Chain;
use crate::mechanics::kinematics::{self, FrameKinematics};
use crate::mechanics::rnea::{self, Terms};
use crate::mechanics::{bodies, crba};
use crate::model::Robot;
use crate::progress::Stage;
use crate::regressor::base::{self, Basis, BasisError, SplitMix};
use crate::regressor::grouping::{self, Grouped};
use crate::regressor::values;

/// A minimal coefficient set.
#[derive(Debug, Clone)]
pub struct CoefficientSet {
    /// Names (those of the grouped parameters they extend).
    pub names: Vec<String>,
    /// Grouped-parameter index of each coefficient.
    pub grouped: Vec<usize>,
    /// Closed forms in the model parameters.
    pub values: Vec<Id>,
    /// The rank analysis behind it.
    pub basis: Basis,
    /// Coefficients merged away because their value is a combination of kept ones
    /// (see [`crate::regressor::values`]): `(grouped index, [(kept grouped index, γ)])`.
    pub merged: Vec<(usize, Vec<(usize, Number)>)>,
}

impl CoefficientSet {
    /// Number of coefficients `p`.
    pub fn len(&self) -> usize {
        self.names.len()
    }
    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
    /// Position of grouped parameter `k` in this set.
    pub fn position(&self, k: usize) -> Option<usize> {
        self.grouped.iter().position(|&g| g == k)
    }
}

/// Every symbolic output of a model.
#[derive(Debug, Clone)]
pub struct Derivation {
    /// The model.
    pub robot: Robot,
    /// The arena holding every expression below.
    pub arena: Arena,
    /// The chain in body frames.
    pub chain: Chain,
    /// Grouped parameters.
    pub grouped: Grouped,
    /// Coefficients of `M(q)` (and `Y_M`).
    pub inertial: CoefficientSet,
    /// Coefficients of the full model (and `Y`).
    pub dynamic: CoefficientSet,
    /// `M(q)`, with inertial coefficients.
    pub mass_matrix: Vec<Vec<Id>>,
    /// `Y_M(q, q̈)`, `nq × p_M`.
    pub inertial_regressor: Vec<Vec<Id>>,
    /// `τ(q, q̇, q̈)`, with dynamic coefficients.
    pub inverse_dynamics: Vec<Id>,
    /// `g(q)`.
    pub gravity: Vec<Id>,
    /// `c(q, q̇)` (Coriolis and centrifugal).
    pub coriolis: Vec<Id>,
    /// Elastic and friction forces `τ_e(q) + τ_f(q̇)`.
    pub joint_forces: Vec<Id>,
    /// `C(q, q̇)` from Christoffel symbols of `M`.
    pub coriolis_matrix: Vec<Vec<Id>>,
    /// `Y(q, q̇, q̈)`, `nq × p`.
    pub regressor: Vec<Vec<Id>>,
    /// Kinematics of the named frames.
    pub frames: Vec<FrameKinematics>,
}

/// Errors of the derivation.
#[derive(Debug, thiserror::Error)]
pub enum DerivationError {
    /// The base-parameter analysis failed.
    #[error("model `{model}`: {source}")]
    Basis {
        /// Model name.
        model: String,
        /// Cause.
        source: BasisError,
    },
}

fn vars(a: &mut Arena, n: usize, f: fn(u32) -> Var) -> Vec<Id> {
    (0..n).map(|i| a.var(f(i as u32))).collect()
}

impl Derivation {
    /// Derives everything for `robot`.
    pub fn new(robot: &Robot) -> Result<Self, DerivationError> {
        Self::with_progress(robot, &mut |_| {})
    }

    /// [`Derivation::new`], calling `progress` as each [`Stage`] starts.
    pub fn with_progress(
        robot: &Robot,
        progress: &mut dyn FnMut(Stage),
    ) -> Result<Self, DerivationError> {
        progress(Stage::Mechanics);
        let mut a = Arena::new();
        let chain = Chain::new(&mut a, robot);
        let phys = bodies::physical(&mut a, robot, &chain);
        let grouped = grouping::group(&mut a, robot, &chain, &phys);
        let nq = robot.dof();
        let k = grouped.names.len();
        let qd = vars(&mut a, nq, Var::Qd);
        let qdd = vars(&mut a, nq, Var::Qdd);
        let sym = &grouped.symbolic;
        let m_sym = crba::mass_matrix(&mut a, &chain, sym);
        let tau_sym = rnea::inverse_dynamics(&mut a, &chain, sym, &qd, &qdd, Terms::ALL);

        progress(Stage::Coefficients);
        // regressor columns of the grouped parameters
        let mut tau_cols: Vec<Vec<Id>> = Vec::with_capacity(k); // [k][row]
        let mut m_cols: Vec<Vec<Id>> = Vec::with_capacity(k); // [k][upper-triangle entry]
        for c in 0..k {
            let mut d = Differentiator::new(Var::Coef(c as u32));
            tau_cols.push(tau_sym.iter().map(|&t| d.diff(&mut a, t)).collect());
            let mut upper = Vec::new();
            for i in 0..nq {
                for j in i..nq {
                    upper.push(d.diff(&mut a, m_sym[i][j]));
                }
            }
            m_cols.push(upper);
        }
        let model = robot.name.clone();
        let err = |source| DerivationError::Basis {
            model: model.clone(),
            source,
        };
        let order: Vec<usize> = (0..k).collect();
        let n_states = 12 + 4 * nq;
        let tau_prog = Program::new(&a, &tau_cols.concat());
        let m_prog = Program::new(&a, &m_cols.concat());
        let stacks = |prog: &Program, rows: usize, seed: u64| -> base::Stack {
            let mut rng = SplitMix(seed);
            let params: Vec<f64> = robot
                .symbols
                .iter()
                .map(|_| rng.uniform(0.5, 1.5))
                .collect();
            let mut out = Vec::new();
            let mut scratch = Vec::new();
            for _ in 0..n_states {
                let q: Vec<f64> = (0..nq).map(|_| rng.uniform(-3.1, 3.1)).collect();
                let v: Vec<f64> = (0..nq).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let w: Vec<f64> = (0..nq).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let vals = prog.eval_into(
                    &|var| match var {
                        Var::Param(i) => params[i as usize],
                        Var::Q(i) => q[i as usize],
                        Var::Qd(i) => v[i as usize],
                        Var::Qdd(i) => w[i as usize],
                        _ => 0.0,
                    },
                    &mut scratch,
                );
                for r in 0..rows {
                    out.push((0..k).map(|c| vals[c * rows + r]).collect());
                }
            }
            out
        };
        let upper_len = nq * (nq + 1) / 2;
        let dyn_basis = base::find_basis(
            &stacks(&tau_prog, nq, 1),
            &stacks(&tau_prog, nq, 2),
            &order,
            &grouped.names,
        )
        .map_err(err)?;
        let m_basis = base::find_basis(
            &stacks(&m_prog, upper_len, 3),
            &stacks(&m_prog, upper_len, 4),
            &order,
            &grouped.names,
        )
        .map_err(err)?;
        let dynamic = coefficient_set(&mut a, &grouped, dyn_basis);
        let inertial = coefficient_set(&mut a, &grouped, m_basis);
        let forms = values::linear_forms(&mut a, &chain, &phys, &grouped);
        let dynamic = merge_values(&mut a, robot, &forms, dynamic).map_err(err)?;
        let inertial = merge_values(&mut a, robot, &forms, inertial).map_err(err)?;

        // substitute: coefficients outside a set -> 0, merged ones -> their combination of kept
        // ones, constant coefficients -> their value (when `fold`)
        let restrict_with =
            |a: &mut Arena, set: &CoefficientSet, exprs: &[Id], fold: bool| -> Vec<Id> {
                let consts: Vec<Option<Number>> = set
                    .values
                    .iter()
                    .map(|&v| if fold { a.as_num(v) } else { None })
                    .collect();
                let map = |a: &mut Arena, v: Var| -> Option<Id> {
                    let Var::Coef(c) = v else { return None };
                    let kept = |a: &mut Arena, k: usize| -> Id {
                        match set.position(k).and_then(|p| consts[p]) {
                            Some(n) => a.num(n),
                            None => a.var(Var::Coef(k as u32)),
                        }
                    };
                    match set.position(c as usize) {
                        Some(_) => Some(kept(a, c as usize)),
                        None => match set.merged.iter().find(|(d, _)| *d == c as usize) {
                            Some((_, combo)) => {
                                let terms: Vec<Id> = combo
                                    .iter()
                                    .map(|&(k, g)| {
                                        let x = kept(a, k);
                                        a.scale(g, x)
                                    })
                                    .collect();
                                Some(a.add(terms))
                            }
                            None => Some(a.zero()),
                        },
                    }
                };
                let mut s = Substitution::new(&map);
                exprs.iter().map(|&e| s.apply(a, e)).collect()
            };
        let restrict =
            |a: &mut Arena, set: &CoefficientSet, exprs: &[Id]| restrict_with(a, set, exprs, true);
        progress(Stage::Dynamics);
        let m_flat: Vec<Id> = m_sym.concat();
        let m_r = restrict(&mut a, &inertial, &m_flat);
        let mass_matrix: Vec<Vec<Id>> = m_r.chunks(nq).map(|c| c.to_vec()).collect();
        let inverse_dynamics = restrict(&mut a, &dynamic, &tau_sym);
        let zeros: Vec<Id> = vec![a.zero(); nq];
        let g_sym = rnea::inverse_dynamics(&mut a, &chain, sym, &zeros, &zeros, Terms::RIGID);
        let gravity = restrict(&mut a, &dynamic, &g_sym);
        let c_sym = rnea::inverse_dynamics(&mut a, &chain, sym, &qd, &zeros, Terms::INERTIAL);
        let coriolis = restrict(&mut a, &dynamic, &c_sym);
        let mut jf = zeros.clone();
        rnea::extra_forces(&mut a, sym, &qd, Terms::ALL, &mut jf);
        let joint_forces = restrict(&mut a, &dynamic, &jf);

        // regressors: the columns of the kept parameters
        // (derivatives of τ with the set's substitutions, constants not folded)
        let tau_set = restrict_with(&mut a, &dynamic, &tau_sym, false);
        let mut y_cols: Vec<Vec<Id>> = Vec::with_capacity(dynamic.len());
        for &c in &dynamic.grouped {
            let mut d = Differentiator::new(Var::Coef(c as u32));
            y_cols.push(tau_set.iter().map(|&t| d.diff(&mut a, t)).collect());
        }
        let regressor: Vec<Vec<Id>> = (0..nq)
            .map(|r| y_cols.iter().map(|col| col[r]).collect())
            .collect();
        // Y_M: derivatives of the Newton–Euler recursion at q̇ = 0 without gravity (= M q̈)
        let tau_m_sym = rnea::inverse_dynamics(&mut a, &chain, sym, &zeros, &qdd, Terms::INERTIAL);
        let tau_m_sym = restrict_with(&mut a, &inertial, &tau_m_sym, false);
        let mut ym_cols: Vec<Vec<Id>> = Vec::with_capacity(inertial.len());
        for &c in &inertial.grouped {
            let mut d = Differentiator::new(Var::Coef(c as u32));
            ym_cols.push(tau_m_sym.iter().map(|&t| d.diff(&mut a, t)).collect());
        }
        let inertial_regressor: Vec<Vec<Id>> = (0..nq)
            .map(|r| ym_cols.iter().map(|col| col[r]).collect())
            .collect();

        // C(q, q̇) from Christoffel symbols of M
        let dm: Vec<Vec<Vec<Id>>> = (0..nq)
            .map(|kk| {
                let mut d = Differentiator::new(Var::Q(kk as u32));
                mass_matrix
                    .iter()
                    .map(|row| row.iter().map(|&e| d.diff(&mut a, e)).collect())
                    .collect()
            })
            .collect();
        let half = a.num(Number::ratio(1, 2));
        let coriolis_matrix: Vec<Vec<Id>> = (0..nq)
            .map(|i| {
                (0..nq)
                    .map(|j| {
                        let terms: Vec<Id> = (0..nq)
                            .map(|kk| {
                                let t1 = dm[kk][i][j];
                                let t2 = dm[j][i][kk];
                                let t3 = dm[i][j][kk];
                                let s = a.add2(t1, t2);
                                let g = a.sub(s, t3);
                                a.mul([half, g, qd[kk]])
                            })
                            .collect();
                        a.add(terms)
                    })
                    .collect()
            })
            .collect();

        progress(Stage::Kinematics);
        let frames = kinematics::frames(&mut a, robot, &chain);
        Ok(Derivation {
            robot: robot.clone(),
            arena: a,
            chain,
            grouped,
            inertial,
            dynamic,
            mass_matrix,
            inertial_regressor,
            inverse_dynamics,
            gravity,
            coriolis,
            joint_forces,
            coriolis_matrix,
            regressor,
            frames,
        })
    }

    /// Numerical values of the grouped parameters for parameter values `params`.
    pub fn grouped_values(&self, params: &[f64]) -> Vec<f64> {
        let prog = Program::new(&self.arena, &self.grouped.values);
        prog.eval(&|v| match v {
            Var::Param(i) => params[i as usize],
            _ => f64::NAN,
        })
    }
    /// Numerical values of a coefficient set for parameter values `params`.
    pub fn coefficient_values(&self, set: &CoefficientSet, params: &[f64]) -> Vec<f64> {
        let prog = Program::new(&self.arena, &set.values);
        prog.eval(&|v| match v {
            Var::Param(i) => params[i as usize],
            _ => f64::NAN,
        })
    }
}

/// Removes the coefficients of `set` whose values depend linearly on kept ones.
fn merge_values(
    a: &mut Arena,
    robot: &Robot,
    forms: &[Id],
    set: CoefficientSet,
) -> Result<CoefficientSet, BasisError> {
    // linear forms of the coefficients
    let mut lin = Vec::with_capacity(set.len());
    for (i, &k) in set.grouped.iter().enumerate() {
        let mut terms = vec![forms[k]];
        for &(d, beta) in &set.basis.absorbs[i] {
            let x = forms[d];
            terms.push(a.scale(beta, x));
        }
        lin.push(a.add(terms));
    }
    let vm = values::find(a, robot, &lin, &set.names, robot.joints.len())?;
    let mut keep: Vec<usize> = vm.kept.clone();
    let absorbed: Vec<usize> = vm.absorbs.iter().flatten().map(|(d, _)| *d).collect();
    // a position neither kept nor absorbed (zero linear form) is kept as it was
    for p in 0..set.len() {
        if !keep.contains(&p) && !absorbed.contains(&p) {
            keep.push(p);
        }
    }
    keep.sort_unstable();
    let mut merged: Vec<(usize, Vec<(usize, Number)>)> = Vec::new();
    for (ki, deps) in vm.kept.iter().zip(&vm.absorbs) {
        for &(d, gamma) in deps {
            match merged.iter_mut().find(|(x, _)| *x == set.grouped[d]) {
                Some((_, v)) => v.push((set.grouped[*ki], gamma)),
                None => merged.push((set.grouped[d], vec![(set.grouped[*ki], gamma)])),
            }
        }
    }
    Ok(CoefficientSet {
        names: keep.iter().map(|&p| set.names[p].clone()).collect(),
        grouped: keep.iter().map(|&p| set.grouped[p]).collect(),
        values: keep.iter().map(|&p| set.values[p]).collect(),
        basis: set.basis,
        merged,
    })
}

fn coefficient_set(a: &mut Arena, g: &Grouped, basis: Basis) -> CoefficientSet {
    let mut names = Vec::new();
    let mut values = Vec::new();
    for (i, &k) in basis.kept.iter().enumerate() {
        names.push(g.names[k].clone());
        let mut terms = vec![g.values[k]];
        for &(d, beta) in &basis.absorbs[i] {
            let b = a.num(beta);
            terms.push(a.mul2(b, g.values[d]));
        }
        let v = a.add(terms);
        let v = match crate::expr::poly::expand(a, v, 20_000) {
            Ok(p) => crate::expr::poly::to_expr(a, &p),
            Err(_) => v,
        };
        values.push(v);
    }
    CoefficientSet {
        names,
        grouped: basis.kept.clone(),
        values,
        basis,
        merged: Vec::new(),
    }
}
