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

/// Shared by the tests of the merged angles of parallel axes.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::expr::{Arena, Id, Node};
    use crate::mechanics::chain::Chain;
    use crate::model::{Robot, resolve::load};

    /// A bundled model of `models/` with an arena holding its chain.
    pub(crate) fn model(file: &str) -> (Robot, Arena, Chain) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let robot = load(&dir.join(file)).expect("model loads");
        let mut a = Arena::new();
        let chain = Chain::new(&mut a, &robot);
        (robot, a, chain)
    }

    /// How many cosines of a sum of angles `outputs` reach.
    pub(crate) fn merged_angles(a: &Arena, outputs: &[Id]) -> usize {
        a.reachable(outputs)
            .into_iter()
            .filter(|&id| matches!(a.node(id), Node::Cos(x) if matches!(a.node(*x), Node::Add(_))))
            .count()
    }
}
