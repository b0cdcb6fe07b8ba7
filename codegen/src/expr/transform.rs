//! Structural transformations of expressions: symbolic differentiation and substitution of
//! variables, both memoized over the DAG so that shared subexpressions are processed once.

use super::arena::{Arena, Id, Node, Var};
use super::number::Number;
use rustc_hash::FxHashMap as HashMap;

/// Memoized differentiation with respect to one variable, or along a direction (forward mode:
/// each variable's derivative is a given expression).
pub struct Differentiator {
    seed: Seed,
    memo: HashMap<Id, Id>,
}

/// What the variables' own derivatives are.
enum Seed {
    /// `∂v/∂v = 1`, every other variable 0.
    One(Var),
    /// `dv = seeds[v]`, variables not listed 0.
    Along(HashMap<Var, Id>),
}

impl Differentiator {
    /// Differentiates with respect to `var`.
    pub fn new(var: Var) -> Self {
        Differentiator {
            seed: Seed::One(var),
            memo: HashMap::default(),
        }
    }

    /// The directional derivative `Σ_v ∂x/∂v · dv` with `dv` given per variable (`seeds`;
    /// variables not listed are constants). With `q̇` as the seed of `q`, `q̈` of `q̇` and so on,
    /// it is the total time derivative along a trajectory.
    pub fn along(seeds: impl IntoIterator<Item = (Var, Id)>) -> Self {
        Differentiator {
            seed: Seed::Along(seeds.into_iter().collect()),
            memo: HashMap::default(),
        }
    }

    /// `∂x/∂var`.
    pub fn diff(&mut self, a: &mut Arena, x: Id) -> Id {
        if let Some(&d) = self.memo.get(&x) {
            return d;
        }
        // a sum's or product's children are read in place (the arena never changes a node), so
        // the node is not copied
        let node = match a.node(x) {
            Node::Add(_) | Node::Mul(_) => None,
            other => Some(other.clone()),
        };
        let d = match node {
            None => self.diff_children(a, x),
            Some(node) => self.diff_leaf(a, x, node),
        };
        self.memo.insert(x, d);
        d
    }

    /// The derivative of a sum or product `x`.
    fn diff_children(&mut self, a: &mut Arena, x: Id) -> Id {
        let child = |a: &Arena, k: usize| a.node(x).children()[k];
        let n = a.node(x).children().len();
        if matches!(a.node(x), Node::Add(_)) {
            let mut ds: Vec<Id> = Vec::new();
            for k in 0..n {
                let d = self.diff(a, child(a, k));
                if !a.is_zero(d) {
                    ds.push(d);
                }
            }
            return if ds.is_empty() { a.zero() } else { a.add(ds) };
        }
        let mut sum = Vec::new();
        for i in 0..n {
            let di = self.diff(a, child(a, i));
            if a.is_zero(di) {
                continue;
            }
            let mut prod: Vec<Id> = (0..n).filter(|&j| j != i).map(|j| child(a, j)).collect();
            prod.push(di);
            sum.push(a.mul(prod));
        }
        if sum.is_empty() { a.zero() } else { a.add(sum) }
    }

    /// The derivative of `x`, which is `node` (neither a sum nor a product).
    fn diff_leaf(&mut self, a: &mut Arena, x: Id, node: Node) -> Id {
        match node {
            Node::Num(_) => a.zero(),
            Node::Var(v) => match &self.seed {
                Seed::One(var) if *var == v => a.one(),
                Seed::One(_) => a.zero(),
                Seed::Along(seeds) => match seeds.get(&v) {
                    Some(&d) => d,
                    None => a.zero(),
                },
            },
            Node::Add(_) | Node::Mul(_) => self.diff_children(a, x),
            Node::Sin(u) => {
                let du = self.diff(a, u);
                if a.is_zero(du) {
                    a.zero()
                } else {
                    let c = a.cos(u);
                    a.mul([c, du])
                }
            }
            Node::Cos(u) => {
                let du = self.diff(a, u);
                if a.is_zero(du) {
                    a.zero()
                } else {
                    let s = a.sin(u);
                    let m = a.neg(s);
                    a.mul([m, du])
                }
            }
            Node::Sqrt(u) => {
                let du = self.diff(a, u);
                if a.is_zero(du) {
                    a.zero()
                } else {
                    // d√u = du / (2√u)
                    let two = a.num(Number::ratio(1, 2));
                    let r = a.recip(x).unwrap_or(x);
                    a.mul([two, r, du])
                }
            }
            Node::Recip(u) => {
                let du = self.diff(a, u);
                if a.is_zero(du) {
                    a.zero()
                } else {
                    let m1 = a.int(-1);
                    a.mul([m1, x, x, du])
                }
            }
            Node::Sign(_) => a.zero(),
            Node::Share(u) => {
                let du = self.diff(a, u);
                a.share(du)
            }
        }
    }
}

/// Memoized substitution of variables by expressions.
pub struct Substitution<'f> {
    map: &'f dyn Fn(&mut Arena, Var) -> Option<Id>,
    memo: HashMap<Id, Id>,
}

impl<'f> Substitution<'f> {
    /// Replaces every variable `v` for which `map` returns `Some(e)` by `e`.
    pub fn new(map: &'f dyn Fn(&mut Arena, Var) -> Option<Id>) -> Self {
        Substitution {
            map,
            memo: HashMap::default(),
        }
    }

    /// The substituted (and re-folded) expression.
    pub fn apply(&mut self, a: &mut Arena, x: Id) -> Id {
        if let Some(&d) = self.memo.get(&x) {
            return d;
        }
        let node = a.node(x).clone();
        let r = match node {
            Node::Num(_) => x,
            Node::Var(v) => (self.map)(a, v).unwrap_or(x),
            Node::Add(t) => {
                let t: Vec<Id> = t.iter().map(|&y| self.apply(a, y)).collect();
                a.add(t)
            }
            Node::Mul(f) => {
                let f: Vec<Id> = f.iter().map(|&y| self.apply(a, y)).collect();
                a.mul(f)
            }
            Node::Sin(u) => {
                let u = self.apply(a, u);
                a.sin(u)
            }
            Node::Cos(u) => {
                let u = self.apply(a, u);
                a.cos(u)
            }
            Node::Sqrt(u) => {
                let u = self.apply(a, u);
                a.sqrt(u)
            }
            Node::Recip(u) => {
                let u = self.apply(a, u);
                // A reciprocal whose argument folds to zero stays symbolic (cannot happen for the
                // quantities the engine divides by: masses of rotors are never divided).
                a.recip(u).unwrap_or(x)
            }
            Node::Sign(u) => {
                let u = self.apply(a, u);
                a.sign(u)
            }
            Node::Share(u) => {
                let u = self.apply(a, u);
                a.share(u)
            }
        };
        self.memo.insert(x, r);
        r
    }
}
