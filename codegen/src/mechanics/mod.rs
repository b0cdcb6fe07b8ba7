//! Mechanics, symbolically: the chain in body frames ([`chain`]), 3-D algebra ([`spatial`]),
//! standard inertial parameters ([`inertia`]), the dynamic description of links and rotors
//! ([`bodies`]), the inertia matrix ([`crba`]), inverse dynamics ([`rnea`]), forward dynamics by
//! the articulated-body algorithm ([`aba`]) and kinematics ([`kinematics`]), and what the numeric recursions cost on a model ([`reference`]).

pub mod aba;
pub mod bodies;
pub mod chain;
pub mod crba;
pub mod inertia;
pub mod kinematics;
pub mod reference;
pub mod rnea;
pub mod spatial;

/// Shared by the tests of the merged angles of parallel axes.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::emit::stats::{self, OpCount};
    use crate::expr::{Arena, Id, Node, Var, eval::Program};
    use crate::mechanics::chain::Chain;
    use crate::model::{Robot, resolve::load};
    use crate::regressor::base::SplitMix;

    /// How many cosines of a sum of angles `outputs` reach.
    fn merged_angles(a: &Arena, outputs: &[Id]) -> usize {
        a.reachable(outputs)
            .into_iter()
            .filter(|&id| matches!(a.node(id), Node::Cos(x) if matches!(a.node(*x), Node::Add(_))))
            .count()
    }

    /// Builds `outputs` for the bundled model `file` twice, with the chain merging runs of
    /// parallel joints and without, and checks: `expected` merged angles in the first and none in
    /// the second, `cheaper(merged, plain)` on their operation counts, and equal values at 50
    /// random draws of every variable (parameters in [0.5, 1.5]; coordinates, velocities and
    /// accelerations in [−3, 3]) within `tol` of the largest plain value (or of 1).
    pub(crate) fn check_merge(
        file: &str,
        expected: usize,
        tol: f64,
        cheaper: impl Fn(OpCount, OpCount) -> bool,
        outputs: impl Fn(&mut Arena, &Robot, &Chain) -> Vec<Id>,
    ) {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
        let robot = load(&dir.join(file)).expect("model loads");
        let mut a = Arena::new();
        let chain = Chain::new(&mut a, &robot);
        let plain_chain = Chain {
            merge_parallel: false,
            ..chain.clone()
        };
        let merged = outputs(&mut a, &robot, &chain);
        let plain = outputs(&mut a, &robot, &plain_chain);
        assert_eq!(
            merged_angles(&a, &merged),
            expected,
            "{file}: merged angles"
        );
        assert_eq!(merged_angles(&a, &plain), 0, "{file}: plain outputs");
        let (m, p) = (stats::count(&a, &merged), stats::count(&a, &plain));
        assert!(cheaper(m, p), "{file}: {m:?} against {p:?}");
        let prog = Program::new(&a, &[merged.clone(), plain].concat());
        let mut rng = SplitMix(7);
        let n = chain.len();
        for _ in 0..50 {
            let params: Vec<f64> = robot
                .symbols
                .iter()
                .map(|_| rng.uniform(0.5, 1.5))
                .collect();
            let x: Vec<f64> = (0..3 * n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let v = prog.eval(&|var| match var {
                Var::Param(i) => params[i as usize],
                Var::Q(i) => x[i as usize],
                Var::Qd(i) => x[n + i as usize],
                Var::Qdd(i) => x[2 * n + i as usize],
                _ => 0.0,
            });
            let (got, want) = v.split_at(merged.len());
            let scale = want.iter().fold(1.0_f64, |s, y| s.max(y.abs()));
            for (i, (x, y)) in got.iter().zip(want).enumerate() {
                assert!(
                    (x - y).abs() <= tol * scale,
                    "{file}: output {i}: {x} vs {y}"
                );
            }
        }
    }
}
