//! Operation counts of generated functions, as emitted (after common-subexpression sharing):
//! multiplications (a division counts as one), additions/subtractions, and sines/cosines
//! (a `sin_cos` pair counts once for each).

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

/// Counts the operations needed to evaluate `outputs`.
pub fn count(arena: &Arena, outputs: &[Id]) -> OpCount {
    let mut c = OpCount::default();
    let reachable = arena.reachable(outputs);
    let set: HashSet<Id> = reachable.iter().copied().collect();
    for &id in &reachable {
        match arena.node(id) {
            Node::Add(t) => c.add += t.len() - 1,
            Node::Mul(f) => {
                let coef = arena.as_num(f[0]);
                let factors =
                    f.len() - usize::from(coef.is_some_and(|n| n.is_one() || n.is_minus_one()));
                c.mul += factors.saturating_sub(1);
            }
            Node::Sin(_) | Node::Cos(_) => c.trig += 1,
            Node::Sqrt(_) => c.sqrt += 1,
            Node::Recip(_) => c.mul += 1,
            Node::Num(_) | Node::Var(_) | Node::Sign(_) => {}
        }
    }
    let _ = set;
    c
}
