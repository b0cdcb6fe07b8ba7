//! Mechanics, symbolically: the chain in body frames ([`chain`]), 3-D algebra ([`spatial`]),
//! standard inertial parameters ([`inertia`]), the dynamic description of links and rotors
//! ([`bodies`]), the inertia matrix ([`crba`]), inverse dynamics ([`rnea`]) and kinematics
//! ([`kinematics`]).

pub mod bodies;
pub mod chain;
pub mod crba;
pub mod inertia;
pub mod kinematics;
pub mod rnea;
pub mod spatial;
