//! Dependencies among coefficient *values*. When some standard parameters of the model are
//! structurally zero (a numeric inertia with zero products, a centre of mass on an axis), two
//! base coefficients can be proportional as functions of the remaining standard parameters
//! (UR5: `MX4 = 0.09465·m6` and `XZ4 = −0.0088·m6`). The regressor is then not minimal. Here each
//! non-zero standard parameter of every link body (10 per body, in the body frame), rotor, spring
//! and friction term becomes an independent unknown; the coefficients are linear forms in them,
//! and a coefficient that is a combination of earlier ones (`a_d = Σ γ_i a_i`, checked on two
//! geometry samples) is merged away: the regressor column of each `a_i` becomes `Y_i + γ_i Y_d`.

use super::base::{self, BasisError, SplitMix, Stack};
use super::grouping::{self, Grouped, Kind};
use crate::expr::poly;
use crate::expr::{Arena, Id, Number, Var, eval::Program};
use crate::mechanics::bodies::Dynamics;
use crate::mechanics::chain::Chain;
use crate::mechanics::inertia::Std;
use crate::model::Robot;

/// Merges of one coefficient set: for each kept position, the dropped positions it absorbs with
/// their factors (`a_dropped = Σ γ a_kept`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ValueMerge {
    /// Kept positions (into the set), in order.
    pub kept: Vec<usize>,
    /// Per kept position: `(dropped position, γ)`.
    pub absorbs: Vec<Vec<(usize, Number)>>,
}

/// The grouped parameters written as linear forms in independent standard-parameter unknowns
/// (`Var::Input`), structurally zero ones left out.
pub fn linear_forms(a: &mut Arena, chain: &Chain, phys: &Dynamics, grouped: &Grouped) -> Vec<Id> {
    let n = chain.len();
    let input_bodies: Vec<Std> = phys
        .bodies
        .iter()
        .enumerate()
        .map(|(j, b)| unknowns(a, b, 10 * j as u32))
        .collect();
    // the floating base's components after the links' rotors, springs and friction
    let input_base = phys.base.map(|b| unknowns(a, &b, 14 * n as u32));
    let (transferred, base) = grouping::transfer(a, chain, &input_bodies, input_base);
    grouped
        .kinds
        .iter()
        .map(|k| match k {
            Kind::Body { body, component } => transferred[*body].to_array()[*component],
            Kind::Base { component } => base.map_or(a.zero(), |b| b.to_array()[*component]),
            Kind::Rotor(j) => a.var(Var::Input((10 * n + j) as u32)),
            Kind::Stiffness(j) => a.var(Var::Input((11 * n + j) as u32)),
            Kind::Viscous(j) => a.var(Var::Input((12 * n + j) as u32)),
            Kind::Coulomb(j) => a.var(Var::Input((13 * n + j) as u32)),
        })
        .collect()
}

/// Body parameters `b` with each component that is not structurally zero replaced by the
/// unknown `Var::Input(first + component)`.
fn unknowns(a: &mut Arena, b: &Std, first: u32) -> Std {
    let arr = b.to_array();
    let mut out = [a.zero(); 10];
    for c in 0..10 {
        let zero = poly::expand(a, arr[c], 20_000)
            .map(|p| p.is_zero())
            .unwrap_or(false);
        if !zero {
            out[c] = a.var(Var::Input(first + c as u32));
        }
    }
    Std::from_array(out)
}

/// Finds the value dependencies among coefficients `coefs` (their linear forms).
pub fn find(
    a: &Arena,
    robot: &Robot,
    coefs: &[Id],
    names: &[String],
    n_joints: usize,
) -> Result<ValueMerge, BasisError> {
    let prog = Program::new(a, coefs);
    // the links' inputs, then the floating base's ten (unused for a fixed base: zero columns)
    let inputs = 14 * n_joints + if robot.is_floating() { 10 } else { 0 };
    let stack = |seed: u64| -> Stack {
        let mut rng = SplitMix(seed);
        let params: Vec<f64> = robot
            .symbols
            .iter()
            .map(|_| rng.uniform(0.5, 1.5))
            .collect();
        (0..inputs)
            .map(|c| {
                prog.eval(&|v| match v {
                    Var::Param(i) => params[i as usize],
                    Var::Input(i) => f64::from(u8::from(i as usize == c)),
                    _ => 0.0,
                })
            })
            .collect()
    };
    let order: Vec<usize> = (0..coefs.len()).collect();
    let b = base::find_basis(&stack(7), &stack(8), &order, names)?;
    Ok(ValueMerge {
        kept: b.kept,
        absorbs: b.absorbs,
    })
}
