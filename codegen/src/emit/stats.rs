//! Operation counts of generated functions, as emitted (after common-subexpression sharing):
//! multiplications (a division counts as one), additions/subtractions, and sines/cosines
//! (one `sin_cos` call per distinct angle), from the same [`StraightLine`] program as the code.

use super::straight_line::StraightLine;
use crate::expr::{Arena, Id};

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
    StraightLine::new(arena, outputs).count()
}
