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

impl std::ops::Add for OpCount {
    type Output = OpCount;
    /// The counts of two functions run one after the other.
    fn add(self, o: OpCount) -> OpCount {
        OpCount {
            mul: self.mul + o.mul,
            add: self.add + o.add,
            trig: self.trig + o.trig,
            sqrt: self.sqrt + o.sqrt,
        }
    }
}

impl OpCount {
    /// The generator's cost model for choosing between formulations: one per arithmetic
    /// operation, 10 per sine or cosine, 4 per square root.
    pub fn cost(&self) -> usize {
        self.mul + self.add + 10 * self.trig + 4 * self.sqrt
    }
}

/// Counts the operations needed to evaluate `outputs` as [`super::code::lower`] emits them.
pub fn count(arena: &Arena, outputs: &[Id]) -> OpCount {
    StraightLine::new(arena, outputs).count()
}
