//! Reduced dynamics of a model whose coordinates `q_b` are held at constant values `q_b,d`
//! (geometric constraint `h(q) = q_b − q_b,d = 0`, the seed's Exercise 4), symbolically:
//! `q_b,d` become parameters, `q̇_b = q̈_b = 0`, and the blocks of `M` and `n = c + g + τ_j` are
//! re-indexed on the free coordinates `q_a`:
//!
//! `M_aa(q_a) q̈_a + n_a(q_a, q̇_a) = τ_a`, `λ = M_abᵀ q̈_a + n_b − τ_b`.

use crate::derivation::Derivation;
use crate::expr::transform::Substitution;
use crate::expr::{Arena, Id, Var};
use crate::model::Symbol;

/// The reduced model.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// Name of the generated module.
    pub name: String,
    /// Free coordinates (indices into the full model's coordinates).
    pub free: Vec<usize>,
    /// Fixed coordinates.
    pub fixed: Vec<usize>,
    /// Parameters: the full model's symbols, then one per fixed coordinate (its value `q_b,d`).
    pub symbols: Vec<Symbol>,
    /// `M_aa(q_a)`.
    pub m_aa: Vec<Vec<Id>>,
    /// `M_ab(q_a)`.
    pub m_ab: Vec<Vec<Id>>,
    /// `n_a(q_a, q̇_a)`.
    pub n_a: Vec<Id>,
    /// `n_b(q_a, q̇_a)`.
    pub n_b: Vec<Id>,
}

/// Why a reduction is invalid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReductionError {
    /// A name is not a coordinate.
    #[error(
        "reduced model `{name}`: `{coordinate}` is not a coordinate of model `{model}` (coordinates: {known})"
    )]
    UnknownCoordinate {
        /// Reduced model name.
        name: String,
        /// The offending name.
        coordinate: String,
        /// Full model name.
        model: String,
        /// Its coordinates.
        known: String,
    },
    /// Nothing left free, or nothing fixed.
    #[error("reduced model `{name}`: {why}")]
    Invalid {
        /// Reduced model name.
        name: String,
        /// What is wrong.
        why: String,
    },
}

/// `(fixed, free, symbols)` of [`select`].
type Selection = (Vec<usize>, Vec<usize>, Vec<Symbol>);

/// The fixed and free coordinates (indices into `robot`'s coordinates) and the reduced model's
/// parameters, validated; `floating`: the base stays free, so every joint may be fixed.
fn select(
    robot: &crate::model::Robot,
    name: &str,
    fixed: &[&str],
    floating: bool,
) -> Result<Selection, ReductionError> {
    let names = robot.coordinate_names();
    let mut fixed_idx = Vec::new();
    for f in fixed {
        let i =
            names
                .iter()
                .position(|n| n == f)
                .ok_or_else(|| ReductionError::UnknownCoordinate {
                    name: name.into(),
                    coordinate: f.to_string(),
                    model: robot.name.clone(),
                    known: names.join(", "),
                })?;
        if fixed_idx.contains(&i) {
            return Err(ReductionError::Invalid {
                name: name.into(),
                why: format!("`{f}` is listed twice"),
            });
        }
        fixed_idx.push(i);
    }
    fixed_idx.sort_unstable();
    if fixed_idx.is_empty() || (!floating && fixed_idx.len() == names.len()) {
        return Err(ReductionError::Invalid {
            name: name.into(),
            why: "fix at least one coordinate and leave at least one free".into(),
        });
    }
    for &b in &fixed_idx {
        if robot.symbols.iter().any(|s| s.name == names[b]) {
            return Err(ReductionError::Invalid {
                name: name.into(),
                why: format!(
                    "the fixed coordinate `{}` would become a parameter, but the model already has a parameter with that name",
                    names[b]
                ),
            });
        }
    }
    let free: Vec<usize> = (0..names.len())
        .filter(|i| !fixed_idx.contains(i))
        .collect();
    let mut symbols = robot.symbols.clone();
    for &b in &fixed_idx {
        symbols.push(Symbol {
            name: names[b].clone(),
            nominal: Some(0.0),
            doc: Some(format!(
                "value q_b,d at which coordinate `{}` is held",
                names[b]
            )),
        });
    }
    Ok((fixed_idx, free, symbols))
}

/// `(M_aa, M_ab, n_a, n_b)`.
type Blocks = (Vec<Vec<Id>>, Vec<Vec<Id>>, Vec<Id>, Vec<Id>);

/// The blocks of the reduced model: `M`'s rows `rows_a` by columns `rows_a` and `rows_b`, and the
/// bias `n = τ(q, q̇, 0)` (`bias`, acceleration variables already zero) on both row sets, with the
/// fixed joint coordinates made parameters (`Param(n_sym + k)`), their rates and accelerations
/// zero, and the free ones renumbered (base variables untouched).
#[allow(clippy::too_many_arguments)]
fn blocks(
    a: &mut Arena,
    mass_matrix: &[Vec<Id>],
    bias: &[Id],
    free: &[usize],
    fixed: &[usize],
    rows: (&[usize], &[usize]),
    n_sym: usize,
) -> Blocks {
    let (free_c, fixed_c) = (free.to_vec(), fixed.to_vec());
    let map = move |a: &mut Arena, v: Var| -> Option<Id> {
        let remap = |i: u32| {
            free_c
                .iter()
                .position(|&f| f == i as usize)
                .map(|k| k as u32)
        };
        match v {
            Var::Q(i) => Some(match fixed_c.iter().position(|&b| b == i as usize) {
                Some(k) => a.var(Var::Param((n_sym + k) as u32)),
                None => a.var(Var::Q(remap(i).unwrap_or(i))),
            }),
            Var::Qd(i) => Some(match remap(i) {
                Some(k) => a.var(Var::Qd(k)),
                None => a.zero(),
            }),
            Var::Qdd(i) => Some(match remap(i) {
                Some(k) => a.var(Var::Qdd(k)),
                None => a.zero(),
            }),
            _ => None,
        }
    };
    let mut s = Substitution::new(&map);
    let (ra, rb) = rows;
    let mut block = |a: &mut Arena, rows: &[usize], cols: &[usize]| -> Vec<Vec<Id>> {
        rows.iter()
            .map(|&r| {
                cols.iter()
                    .map(|&c| s.apply(a, mass_matrix[r][c]))
                    .collect()
            })
            .collect()
    };
    let m_aa = block(a, ra, ra);
    let m_ab = block(a, ra, rb);
    let n_a: Vec<Id> = ra.iter().map(|&r| s.apply(a, bias[r])).collect();
    let n_b: Vec<Id> = rb.iter().map(|&r| s.apply(a, bias[r])).collect();
    (m_aa, m_ab, n_a, n_b)
}

/// Reduces `d` with the coordinates named in `fixed` held constant.
pub fn reduce(d: &mut Derivation, name: &str, fixed: &[&str]) -> Result<Reduction, ReductionError> {
    let (fixed_idx, free, symbols) = select(&d.robot, name, fixed, false)?;
    let n_sym = d.robot.symbols.len();
    let a: &mut Arena = &mut d.arena;
    // n(q, q̇) = τ(q, q̇, 0): substitute q̈ → 0 in the inverse dynamics
    let kill_qdd = |a: &mut Arena, v: Var| matches!(v, Var::Qdd(_)).then(|| a.zero());
    let mut s0 = Substitution::new(&kill_qdd);
    let bias: Vec<Id> = d.inverse_dynamics.iter().map(|&e| s0.apply(a, e)).collect();
    let b = blocks(
        a,
        &d.mass_matrix,
        &bias,
        &free,
        &fixed_idx,
        (&free, &fixed_idx),
        n_sym,
    );
    Ok(assemble(name, free, fixed_idx, symbols, b))
}

/// Reduces the floating-base model `d` with the joint coordinates named in `fixed` held
/// constant; the base stays free. The blocks' rows and columns are velocity coordinates: the
/// base's six, then the free joints (`M_aa` is `(6 + free) × (6 + free)`); `free` and `fixed` of
/// the result index the joint coordinates.
pub fn reduce_floating(
    d: &mut crate::floating::FloatingDerivation,
    name: &str,
    fixed: &[&str],
) -> Result<Reduction, ReductionError> {
    let (fixed_idx, free, symbols) = select(&d.robot, name, fixed, true)?;
    let n_sym = d.robot.symbols.len();
    let a: &mut Arena = &mut d.arena;
    // n(q, v) = τ(q, v, 0): the base's acceleration and the joints' q̈ → 0
    let kill = |a: &mut Arena, v: Var| match v {
        Var::Qdd(_) => Some(a.zero()),
        Var::Base(k) if (13..19).contains(&k) => Some(a.zero()),
        _ => None,
    };
    let mut s0 = Substitution::new(&kill);
    let bias: Vec<Id> = d.inverse_dynamics.iter().map(|&e| s0.apply(a, e)).collect();
    let rows_a: Vec<usize> = (0..6).chain(free.iter().map(|&i| 6 + i)).collect();
    let rows_b: Vec<usize> = fixed_idx.iter().map(|&i| 6 + i).collect();
    let b = blocks(
        a,
        &d.mass_matrix,
        &bias,
        &free,
        &fixed_idx,
        (&rows_a, &rows_b),
        n_sym,
    );
    Ok(assemble(name, free, fixed_idx, symbols, b))
}

/// The [`Reduction`] from the blocks of [`blocks`].
fn assemble(
    name: &str,
    free: Vec<usize>,
    fixed: Vec<usize>,
    symbols: Vec<Symbol>,
    (m_aa, m_ab, n_a, n_b): Blocks,
) -> Reduction {
    Reduction {
        name: name.to_string(),
        free,
        fixed,
        symbols,
        m_aa,
        m_ab,
        n_a,
        n_b,
    }
}
