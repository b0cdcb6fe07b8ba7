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
//! Each generated function is built in the recursive formulation (the recursions keep every
//! per-body quantity as a shared temporary, [`Chain::shared`], so the cost is bounded by the
//! numeric recursion's on any geometry) and, within a budget, in the expanded one (every quantity
//! substituted into the next step, which collapses on sparse geometry); the cheaper is emitted.
//!
//! Coefficients whose closed form is a constant are folded into the expressions; the others stay
//! as `Var::Coef(k)` (k = grouped-parameter index) and become fields of the generated robot.

use crate::derivatives::{self, Derivatives};
use crate::emit::stats;
use crate::expr::transform::{Differentiator, Substitution};
use crate::expr::{Arena, Id, Number, Var, eval::Program};
use crate::jets::{self, Jets};
use crate::mechanics::chain::Chain;
use crate::mechanics::kinematics::{self, FrameKinematics};
use crate::mechanics::rnea::{self, Terms};
use crate::mechanics::{aba, bodies, crba};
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
    /// Derivatives, `M⁻¹` and the forward dynamics ([`crate::derivatives`]).
    pub derivatives: Derivatives,
    /// Time derivatives and the elastic inverse dynamics ([`crate::jets`]).
    pub jets: Jets,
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
    /// The model has a floating base: its outputs are a [`crate::floating::FloatingDerivation`].
    #[error(
        "model `{0}` has a floating base (`[base] type = \"floating\"`): this needs the floating-base derivation (robodyn_codegen::floating::FloatingDerivation), which the generated code (the Builder, `robodyn generate`), `robodyn show` and `robodyn eval` use; this tool works on fixed-base models only"
    )]
    FloatingBase(String),
}

pub(crate) fn vars(a: &mut Arena, n: usize, f: fn(u32) -> Var) -> Vec<Id> {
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
        if robot.is_floating() {
            return Err(DerivationError::FloatingBase(robot.name.clone()));
        }
        progress(Stage::Mechanics);
        let mut a = Arena::new();
        let chain = Chain::new(&mut a, robot);
        let phys = bodies::physical(&mut a, robot, &chain);
        let grouped = grouping::group(&mut a, robot, &chain, &phys);
        let nq = robot.dof();
        let qd = vars(&mut a, nq, Var::Qd);
        let qdd = vars(&mut a, nq, Var::Qdd);
        let sym = &grouped.symbolic;
        let m_sym = crba::mass_matrix(&mut a, &chain, sym);
        let tau_sym = rnea::inverse_dynamics(&mut a, &chain, sym, &qd, &qdd, Terms::ALL);

        progress(Stage::Coefficients);
        let (inertial, dynamic) = coefficient_sets(
            &mut a, robot, &chain, &phys, &grouped, &tau_sym, &m_sym, false,
        )?;

        progress(Stage::Dynamics);
        let sets = Sets {
            inertial: &inertial,
            dynamic: &dynamic,
            grouped: &grouped,
        };
        let plain = Chain {
            shared: false,
            ..chain.clone()
        };
        let (mass_matrix, gravity, coriolis, coriolis_matrix) = {
            let m = cheaper(&mut a, &chain, &plain, |a, ch| {
                let m = crba::mass_matrix(a, ch, sym);
                sets.restrict(a, Coefs::Inertial, &m.concat(), true)
            });
            let g = cheaper(&mut a, &chain, &plain, |a, ch| {
                let zeros = vec![a.zero(); nq];
                let g = rnea::inverse_dynamics(a, ch, sym, &zeros, &zeros, Terms::RIGID);
                sets.restrict(a, Coefs::Dynamic, &g, true)
            });
            let c = cheaper(&mut a, &chain, &plain, |a, ch| {
                let zeros = vec![a.zero(); nq];
                let c = rnea::inverse_dynamics(a, ch, sym, &qd, &zeros, Terms::INERTIAL);
                sets.restrict(a, Coefs::Dynamic, &c, true)
            });
            // C(q, q̇) = ½ ∂c/∂q̇: c is a quadratic form in q̇ whose coefficients are the
            // Christoffel symbols of M (c_i = Σ Γ_ijk q̇_j q̇_k, Γ symmetric in j, k), so its
            // velocity Jacobian is 2 Σ_k Γ_ijk q̇_k = 2 C_ij. Differentiating the recursion's
            // program costs O(n²), against O(n³) for the symbols themselves.
            let velocity_jacobian = |a: &mut Arena, ch: &Chain| {
                let zeros = vec![a.zero(); nq];
                let c = rnea::inverse_dynamics(a, ch, sym, &qd, &zeros, Terms::INERTIAL);
                // ½ c: c is linear in the coefficients, so the ½ goes into them
                let half = Number::ratio(1, 2);
                let c = sets.restrict_scaled(a, Coefs::Inertial, &c, true, half);
                let mut cm = vec![a.zero(); nq * nq];
                for j in 0..nq {
                    let mut d = Differentiator::new(Var::Qd(j as u32));
                    for i in 0..nq {
                        cm[i * nq + j] = d.diff(a, c[i]);
                    }
                }
                cm
            };
            // or from the Christoffel symbols of M, cheaper when the expansion collapses
            let christoffel = |a: &mut Arena| christoffel(a, &rows(&m, nq), &qd);
            let cm = cheapest(
                &mut a,
                |a| velocity_jacobian(a, &chain),
                &[&|a| velocity_jacobian(a, &plain), &christoffel],
            );
            (rows(&m, nq), g, c, rows(&cm, nq))
        };
        let inverse_dynamics = cheaper(&mut a, &chain, &plain, |a, ch| {
            let tau = rnea::inverse_dynamics(a, ch, sym, &qd, &qdd, Terms::ALL);
            sets.restrict(a, Coefs::Dynamic, &tau, true)
        });
        let zeros: Vec<Id> = vec![a.zero(); nq];
        let mut jf = zeros.clone();
        rnea::extra_forces(&mut a, sym, &qd, Terms::ALL, &mut jf);
        let joint_forces = sets.restrict(&mut a, Coefs::Dynamic, &jf, true);

        // regressors: the columns of the kept parameters (derivatives of τ with the set's
        // substitutions, constants not folded); Y_M from the recursion at q̇ = 0 without gravity
        // (= M q̈)
        let regressor = cheaper(&mut a, &chain, &plain, |a, ch| {
            let tau = rnea::inverse_dynamics(a, ch, sym, &qd, &qdd, Terms::ALL);
            sets.columns(a, Coefs::Dynamic, &tau)
        });
        let inertial_regressor = cheaper(&mut a, &chain, &plain, |a, ch| {
            let zeros = vec![a.zero(); nq];
            let tau = rnea::inverse_dynamics(a, ch, sym, &zeros, &qdd, Terms::INERTIAL);
            sets.columns(a, Coefs::Inertial, &tau)
        });
        let regressor = rows(&regressor, dynamic.len());
        let inertial_regressor = rows(&inertial_regressor, inertial.len());

        progress(Stage::Kinematics);
        let frames = frames(&mut a, robot, &chain, &plain);

        progress(Stage::Derivatives);
        let mass_matrix_dynamic = cheaper(&mut a, &chain, &plain, |a, ch| {
            let m = crba::mass_matrix(a, ch, sym);
            sets.restrict(a, Coefs::Dynamic, &m.concat(), true)
        });
        let tau_jacobians = cheaper(&mut a, &chain, &plain, |a, ch| {
            let tau = rnea::inverse_dynamics(a, ch, sym, &qd, &qdd, Terms::ALL);
            let tau = sets.restrict(a, Coefs::Dynamic, &tau, true);
            let dq = derivatives::jacobian(a, &tau, Var::Q, nq);
            let dqd = derivatives::jacobian(a, &tau, Var::Qd, nq);
            [dq.concat(), dqd.concat()].concat()
        });
        let (dq, dqd) = tau_jacobians.split_at(nq * nq);
        // built only where it may be kept (measured against the factorization under `auto`)
        let wanted = robot.forward_dynamics != crate::model::robot::ForwardDynamics::Factorization;
        // in the recursive formulation only: expanded, a recursion's divisions by the
        // articulated pivots nest and it is never the cheaper
        let articulated =
            (wanted && aba::applies(&chain, sym)).then(|| {
                match aba::forward_dynamics(&mut a, &chain, sym) {
                    Some((qdd, pivots)) => {
                        sets.restrict(&mut a, Coefs::Dynamic, &[qdd, pivots].concat(), true)
                    }
                    None => Vec::new(),
                }
            });
        let derivatives = derivatives::derive(
            &mut a,
            &derivatives::Sources {
                articulated: articulated.filter(|v| v.len() == 2 * nq),
                choice: robot.forward_dynamics,
                derivatives_choice: robot.forward_dynamics_derivatives,
                nq,
                tau: &inverse_dynamics,
                tau_jacobians: (rows(dq, nq), rows(dqd, nq)),
                gravity: &gravity,
                mass_matrix: &mass_matrix,
                mass_matrix_dynamic: &rows(&mass_matrix_dynamic, nq),
                frames: &frames,
            },
        );
        let tau_rigid = cheaper(&mut a, &chain, &plain, |a, ch| {
            let tau = rnea::inverse_dynamics(a, ch, sym, &qd, &qdd, Terms::RIGID);
            sets.restrict(a, Coefs::Dynamic, &tau, true)
        });
        let jets = jets::derive(
            &mut a,
            robot,
            &jets::Sources {
                mass_matrix: &mass_matrix,
                gravity: &gravity,
                tau_rigid: &tau_rigid,
                tau: &inverse_dynamics,
                joint_forces: &joint_forces,
            },
        );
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
            derivatives,
            jets,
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

/// The two minimal coefficient sets (of `M` and of the full model) from `τ` and `M` written
/// with the grouped parameters: their regressor columns (derivatives with respect to each
/// grouped parameter), numerical rank on random states, then the value merges. `floating`:
/// the expressions also read a floating base's state (`Var::Base`), drawn at random too, and
/// have `6 + nq` rows.
#[allow(clippy::too_many_arguments)]
pub(crate) fn coefficient_sets(
    a: &mut Arena,
    robot: &Robot,
    chain: &Chain,
    phys: &bodies::Dynamics,
    grouped: &Grouped,
    tau_sym: &[Id],
    m_sym: &[Vec<Id>],
    floating: bool,
) -> Result<(CoefficientSet, CoefficientSet), DerivationError> {
    let nq = robot.dof();
    let nv = tau_sym.len();
    let k = grouped.names.len();
    // regressor columns of the grouped parameters
    let mut tau_cols: Vec<Vec<Id>> = Vec::with_capacity(k); // [k][row]
    let mut m_cols: Vec<Vec<Id>> = Vec::with_capacity(k); // [k][upper-triangle entry]
    for c in 0..k {
        let mut d = Differentiator::new(Var::Coef(c as u32));
        tau_cols.push(tau_sym.iter().map(|&t| d.diff(a, t)).collect());
        let mut upper = Vec::new();
        for i in 0..nv {
            for j in i..nv {
                upper.push(d.diff(a, m_sym[i][j]));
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
    // random states per stack: 12 + 4 nv; beyond 8 coordinates (and with a floating base) only
    // as many as give four rows per grouped parameter (the stack of M has nv(nv+1)/2 rows per
    // state)
    let n_states = |rows: usize| -> usize {
        let all = 12 + 4 * nv;
        if nv <= 8 && !floating {
            all
        } else {
            all.min((4 * k).div_ceil(rows).max(12))
        }
    };
    let tau_prog = Program::new(a, &tau_cols.concat());
    let m_prog = Program::new(a, &m_cols.concat());
    let stacks = |prog: &Program, rows: usize, seed: u64| -> base::Stack {
        let mut rng = SplitMix(seed);
        let params: Vec<f64> = robot
            .symbols
            .iter()
            .map(|_| rng.uniform(0.5, 1.5))
            .collect();
        let mut out = Vec::new();
        let mut scratch = Vec::new();
        for _ in 0..n_states(rows) {
            let q: Vec<f64> = (0..nq).map(|_| rng.uniform(-3.1, 3.1)).collect();
            let v: Vec<f64> = (0..nq).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let w: Vec<f64> = (0..nq).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let b: Vec<f64> = if floating {
                (0..19).map(|_| rng.uniform(-1.0, 1.0)).collect()
            } else {
                Vec::new()
            };
            let vals = prog.eval_into(
                &|var| match var {
                    Var::Param(i) => params[i as usize],
                    Var::Q(i) => q[i as usize],
                    Var::Qd(i) => v[i as usize],
                    Var::Qdd(i) => w[i as usize],
                    Var::Base(i) => b[i as usize],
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
    let upper_len = nv * (nv + 1) / 2;
    // the four stacks side by side (each is deterministic: the same whatever the threads)
    use crate::parallel::both;
    let ((t1, t2), (m1, m2)) = both(
        || both(|| stacks(&tau_prog, nv, 1), || stacks(&tau_prog, nv, 2)),
        || {
            both(
                || stacks(&m_prog, upper_len, 3),
                || stacks(&m_prog, upper_len, 4),
            )
        },
    );
    let dyn_basis = base::find_basis(&t1, &t2, &order, &grouped.names).map_err(err)?;
    let m_basis = base::find_basis(&m1, &m2, &order, &grouped.names).map_err(err)?;
    let dynamic = coefficient_set(a, grouped, dyn_basis);
    let inertial = coefficient_set(a, grouped, m_basis);
    let forms = values::linear_forms(a, chain, phys, grouped);
    let dynamic = merge_values(a, robot, &forms, dynamic).map_err(err)?;
    let inertial = merge_values(a, robot, &forms, inertial).map_err(err)?;
    Ok((inertial, dynamic))
}

/// Which coefficient set an expression is written with.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Coefs {
    Inertial,
    Dynamic,
}

/// The coefficient sets that the generated functions are written with.
pub(crate) struct Sets<'s> {
    pub(crate) inertial: &'s CoefficientSet,
    pub(crate) dynamic: &'s CoefficientSet,
    pub(crate) grouped: &'s Grouped,
}

impl Sets<'_> {
    fn get(&self, which: Coefs) -> &CoefficientSet {
        match which {
            Coefs::Inertial => self.inertial,
            Coefs::Dynamic => self.dynamic,
        }
    }

    /// `exprs` in the grouped parameters, rewritten with the coefficients of one set:
    /// coefficients outside the set → 0, merged ones → their combination of kept ones, and
    /// (with `fold`) coefficients whose closed form is a constant → that constant.
    pub(crate) fn restrict(
        &self,
        a: &mut Arena,
        which: Coefs,
        exprs: &[Id],
        fold: bool,
    ) -> Vec<Id> {
        self.restrict_scaled(a, which, exprs, fold, Number::one())
    }

    /// [`restrict`](Self::restrict) of `exprs` linear in the coefficients, each coefficient
    /// scaled by `scale` (free for folded constants: `½ c` without a multiplication).
    pub(crate) fn restrict_scaled(
        &self,
        a: &mut Arena,
        which: Coefs,
        exprs: &[Id],
        fold: bool,
        scale: Number,
    ) -> Vec<Id> {
        let set = self.get(which);
        let consts: Vec<Option<Number>> = set
            .values
            .iter()
            .map(|&v| if fold { a.as_num(v) } else { None })
            .collect();
        let map = |a: &mut Arena, v: Var| -> Option<Id> {
            let Var::Coef(c) = v else { return None };
            let kept = |a: &mut Arena, k: usize| -> Id {
                match set.position(k).and_then(|p| consts[p]) {
                    Some(n) => a.num(n.mul(scale)),
                    None => {
                        let c = a.var(Var::Coef(k as u32));
                        a.scale(scale, c)
                    }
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
    }

    /// The regressor of `tau` (grouped parameters) for one set, row-major `nq × p`: the
    /// derivatives of the restricted `tau` with respect to each kept coefficient.
    pub(crate) fn columns(&self, a: &mut Arena, which: Coefs, tau: &[Id]) -> Vec<Id> {
        let tau = self.restrict(a, which, tau, false);
        let set = self.get(which);
        let mut out = vec![a.zero(); tau.len() * set.len()];
        for (col, &c) in set.grouped.iter().enumerate() {
            debug_assert!(c < self.grouped.names.len());
            let mut d = Differentiator::new(Var::Coef(c as u32));
            for (r, &t) in tau.iter().enumerate() {
                out[r * set.len() + col] = d.diff(a, t);
            }
        }
        out
    }
}

/// `C(q, q̇)` (row-major) from the Christoffel symbols of the first kind of `m`:
/// `C_ij = ½ Σ_k (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k`.
fn christoffel(a: &mut Arena, m: &[Vec<Id>], qd: &[Id]) -> Vec<Id> {
    let nq = m.len();
    let dm: Vec<Vec<Vec<Id>>> = (0..nq)
        .map(|k| {
            let mut d = Differentiator::new(Var::Q(k as u32));
            m.iter()
                .map(|row| row.iter().map(|&e| d.diff(a, e)).collect())
                .collect()
        })
        .collect();
    let half = a.num(Number::ratio(1, 2));
    let mut out = Vec::with_capacity(nq * nq);
    for i in 0..nq {
        for j in 0..nq {
            let terms: Vec<Id> = (0..nq)
                .map(|k| {
                    let s = a.add2(dm[k][i][j], dm[j][i][k]);
                    let g = a.sub(s, dm[i][j][k]);
                    a.mul([half, g, qd[k]])
                })
                .collect();
            out.push(a.add(terms));
        }
    }
    out
}

/// Splits a row-major flat matrix into rows of `cols`.
pub(crate) fn rows(flat: &[Id], cols: usize) -> Vec<Vec<Id>> {
    if cols == 0 {
        return vec![Vec::new(); flat.len()];
    }
    flat.chunks(cols).map(|c| c.to_vec()).collect()
}

/// How much a function costs to evaluate, for choosing between formulations: operations, with
/// a sine/cosine pair as ten.
fn cost(a: &Arena, outputs: &[Id]) -> usize {
    stats::count(a, outputs).cost()
}

/// Of two formulations of the same outputs, the one that costs less (the first on a tie).
fn choose(a: &Arena, rec: Vec<Id>, exp: Vec<Id>) -> Vec<Id> {
    cheapest_of(a, vec![rec, exp])
}

/// Runs `first`, then each of `others` within a budget of twice the arena
/// [weight](Arena::weight) that `first` added, plus a margin; the results of those that stayed
/// within it follow the first's. Expanded formulations grow as a high power of the chain's
/// length on generic geometry: they are abandoned early, so generation time follows the
/// recursive form's.
fn candidates<T>(
    a: &mut Arena,
    first: impl FnOnce(&mut Arena) -> T,
    others: &[&dyn Fn(&mut Arena) -> T],
) -> Vec<T> {
    let start = a.weight();
    let mut out = vec![first(a)];
    let budget = 2 * (a.weight() - start) + 2_000;
    for build in others {
        let limit = a.weight() + budget;
        a.set_limit(Some(limit));
        let r = build(a);
        if !a.set_limit(None) {
            out.push(r);
        }
    }
    out
}

/// A way to build a function's outputs in an arena.
type Build<'b> = &'b dyn Fn(&mut Arena) -> Vec<Id>;

/// The cheapest of several formulations of the same outputs (see [`candidates`]); the first
/// on a tie.
fn cheapest(
    a: &mut Arena,
    first: impl FnOnce(&mut Arena) -> Vec<Id>,
    others: &[Build<'_>],
) -> Vec<Id> {
    let all = candidates(a, first, others);
    cheapest_of(a, all)
}

/// The formulation of `all` (the same outputs) that costs least, the first on a tie; the
/// distinct ones are counted side by side (counting optimizes each program, the largest part
/// of choosing).
fn cheapest_of(a: &Arena, all: Vec<Vec<Id>>) -> Vec<Id> {
    let mut distinct: Vec<Vec<Id>> = Vec::new();
    for c in all {
        if !distinct.contains(&c) {
            distinct.push(c);
        }
    }
    if distinct.len() <= 1 {
        // one formulation left (the others blew up or coincide): nothing to count
        return distinct.pop().unwrap_or_default();
    }
    let costs = crate::parallel::map(&distinct, |c| cost(a, c));
    let best = (0..distinct.len())
        .min_by_key(|&i| (costs[i], i))
        .unwrap_or(0);
    distinct.swap_remove(best)
}

/// The outputs of one generated function under the recursive formulation (`shared`: per-body
/// quantities kept as shared temporaries) or the expanded one (`plain`), whichever costs less.
pub(crate) fn cheaper(
    a: &mut Arena,
    shared: &Chain,
    plain: &Chain,
    build: impl Fn(&mut Arena, &Chain) -> Vec<Id>,
) -> Vec<Id> {
    cheapest(a, |a| build(a, shared), &[&|a| build(a, plain)])
}

/// Kinematics of the named frames, each function (pose, Jacobian, `J̇q̇`) in its cheaper
/// formulation (see [`candidates`]).
pub(crate) fn frames(
    a: &mut Arena,
    robot: &Robot,
    shared: &Chain,
    plain: &Chain,
) -> Vec<FrameKinematics> {
    let mut all = candidates(
        a,
        |a| kinematics::frames(a, robot, shared),
        &[&|a| kinematics::frames(a, robot, plain)],
    );
    let rec = all.remove(0);
    let Some(exp) = all.pop() else { return rec };
    let nq = robot.dof();
    let pose = |f: &FrameKinematics| -> Vec<Id> {
        f.rotation.concat().into_iter().chain(f.position).collect()
    };
    rec.into_iter()
        .zip(exp)
        .map(|(r, e)| {
            let p = choose(a, pose(&r), pose(&e));
            let jac = choose(a, r.jacobian.concat(), e.jacobian.concat());
            let jdot = choose(a, r.jdot_qd.clone(), e.jdot_qd.clone());
            FrameKinematics {
                rotation: [[p[0], p[1], p[2]], [p[3], p[4], p[5]], [p[6], p[7], p[8]]],
                position: [p[9], p[10], p[11]],
                jacobian: rows(&jac, nq),
                jdot_qd: jdot,
                ..r
            }
        })
        .collect()
}

/// Removes the coefficients of `set` whose values depend linearly on kept ones.
pub(crate) fn merge_values(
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

pub(crate) fn coefficient_set(a: &mut Arena, g: &Grouped, basis: Basis) -> CoefficientSet {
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
