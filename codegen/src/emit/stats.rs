//! Operation counts of generated functions, as emitted (after common-subexpression sharing):
//! multiplications (a division counts as one), additions/subtractions, and sines/cosines
//! (one `sin_cos` call per distinct angle).

use crate::expr::{Arena, Id, Node};
use std::collections::HashSet;

/// Operation counts of one function.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Multiplications and divisions.
    pub mul: usize,
    /// Additions and subtractions (negations of a product are folded into a subtraction).
    pub add: usize,
    /// Sines and cosines.
    pub trig: usize,
    /// Square roots.
    pub sqrt: usize,
}

/// Counts the operations needed to evaluate `outputs` as [`super::code::lower`] emits them.
pub fn count(arena: &Arena, outputs: &[Id]) -> OpCount {
    let plan = super::code::schedule(arena, outputs);
    let mut c = OpCount::default();
    let mut trig_args: HashSet<Id> = HashSet::new();
    for &id in &plan.order {
        match arena.node(id) {
            Node::Add(t) => c.add += t.len() - 1,
            Node::Mul(f) => {
                let coef = arena.as_num(f[0]);
                let unit = coef.is_some_and(|n| n.is_one() || n.is_minus_one());
                if plan.alias.contains_key(&id) {
                    c.mul += usize::from(!unit);
                } else {
                    c.mul += (f.len() - usize::from(unit)).saturating_sub(1);
                }
            }
            Node::Sin(x) | Node::Cos(x) => {
                if trig_args.insert(*x) {
                    c.trig += 1;
                }
            }
            Node::Sqrt(_) => c.sqrt += 1,
            Node::Recip(_) => c.mul += 1,
            Node::Num(_) | Node::Var(_) | Node::Sign(_) => {}
        }
    }
    c
}
