//! Linearity in the dynamic parameters: symbolic grouping of standard parameters ([`grouping`])
//! and the numerical rank analysis that leaves a minimal set with exact closed forms ([`base`]).

pub mod base;
pub mod grouping;
pub mod values;
