//! The hash-consed expression arena: a flat vector of nodes addressed by [`Id`], children always
//! created before their parents (like egg's `RecExpr`), so ids are a topological order.
//!
//! Every node goes through a smart constructor that folds constants, flattens and sorts commutative
//! operations, collects like terms and applies the trigonometric rules of [`crate::expr::rules`].
//! Two structurally equal expressions therefore get the same id. Iteration never depends on hash
//! order: the hash map only answers "does this node exist already", ids come from creation order.

use super::number::Number;
use super::rules;

/// Index of a node in an [`Arena`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

impl Id {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A leaf variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// A symbolic model parameter (index into the robot's symbol list).
    Param(u32),
    /// Generalized coordinate `q_i`.
    Q(u32),
    /// Generalized velocity `q̇_i`.
    Qd(u32),
    /// Generalized acceleration `q̈_i`.
    Qdd(u32),
    /// A dynamic-parameter symbol (grouped standard parameter or coefficient), meaning set by the
    /// derivation stage that creates it.
    Coef(u32),
    /// An extra input of a generated function (meaning set by its creator).
    Input(u32),
    /// An entry of a floating base's state ([`crate::floating`]): `0..7` the configuration's
    /// position and quaternion `x y z w`, `7..13` the velocity, `13..19` the acceleration.
    Base(u32),
}

/// One node of the expression DAG.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant.
    Num(Number),
    /// A variable.
    Var(Var),
    /// Sum of two or more terms, sorted by id (a constant, if any, first).
    Add(Box<[Id]>),
    /// Product of two or more factors, sorted by id (a constant, if any, first); repeated factors
    /// are powers.
    Mul(Box<[Id]>),
    /// Sine.
    Sin(Id),
    /// Cosine.
    Cos(Id),
    /// Square root.
    Sqrt(Id),
    /// Reciprocal `1/x`.
    Recip(Id),
    /// Sign with `sign(0) = 0`.
    Sign(Id),
    /// A shared temporary: equal in value to its child, but an atom for the smart constructors
    /// (never flattened into a sum or product, never distributed over), so that a quantity of a
    /// recursion (a body's velocity, a composite inertia, a force) is computed once and read by
    /// every later step, as the numeric recursion does. See [`Arena::share`].
    Share(Id),
}

impl Node {
    /// The children of this node.
    pub fn children(&self) -> &[Id] {
        match self {
            Node::Num(_) | Node::Var(_) => &[],
            Node::Add(c) | Node::Mul(c) => c,
            Node::Sin(x)
            | Node::Cos(x)
            | Node::Sqrt(x)
            | Node::Recip(x)
            | Node::Sign(x)
            | Node::Share(x) => std::slice::from_ref(x),
        }
    }
}

/// The hash of a node for the arena's table (rustc-hash's: fast, and no output depends on it).
/// Sums and products hash their children as a slice, so that [`Arena::lookup_mul`] finds a
/// product from borrowed factors.
fn hash_of(node: &Node) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = rustc_hash::FxHasher::default();
    match node {
        Node::Add(terms) => {
            0u8.hash(&mut h);
            terms[..].hash(&mut h);
        }
        Node::Mul(factors) => return hash_of_mul(factors),
        other => {
            2u8.hash(&mut h);
            other.hash(&mut h);
        }
    }
    h.finish()
}

/// [`hash_of`] a product of `factors`.
fn hash_of_mul(factors: &[Id]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = rustc_hash::FxHasher::default();
    1u8.hash(&mut h);
    factors.hash(&mut h);
    h.finish()
}

/// The arena of hash-consed nodes.
#[derive(Debug, Default, Clone)]
pub struct Arena {
    nodes: Vec<Node>,
    /// Every node's id with its hash, found by the node's value: the node itself is stored once,
    /// in `nodes` (a map from nodes to ids would hold a second copy of every child list).
    index: hashbrown::HashTable<(u64, Id)>,
    /// A node budget (see [`Arena::set_limit`]) and the zero returned once it is exceeded.
    limit: Option<(usize, Id)>,
    exceeded: bool,
    /// Σ of the nodes' child counts: what evaluating every node once would cost, about.
    weight: usize,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    /// True if no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }
    /// Looks the product of `factors` (sorted, as [`Node::Mul`] holds them) up without creating
    /// it or copying the factors.
    fn lookup_mul(&self, factors: &[Id]) -> Option<Id> {
        let hash = hash_of_mul(factors);
        self.index
            .find(hash, |&(h, id)| {
                h == hash && matches!(&self.nodes[id.index()], Node::Mul(g) if **g == *factors)
            })
            .map(|&(_, id)| id)
    }
    /// Looks a node up without creating it.
    pub fn lookup(&self, node: &Node) -> Option<Id> {
        let hash = hash_of(node);
        self.index
            .find(hash, |&(h, id)| {
                h == hash && self.nodes[id.index()] == *node
            })
            .map(|&(_, id)| id)
    }
    /// The total number of child links of all nodes (an operation count of the whole arena).
    pub fn weight(&self) -> usize {
        self.weight
    }

    /// Sets (`Some(w)`: a [`weight`](Self::weight) of at most `w`) or clears (`None`) a budget,
    /// and tells whether the previous budget was exceeded. Past the budget every new node is the
    /// constant zero: whatever is being built is meaningless and must be discarded, but the work
    /// stops growing. Used to abandon a formulation that blows up.
    pub fn set_limit(&mut self, limit: Option<usize>) -> bool {
        let zero = self.int(0);
        self.limit = limit.map(|n| (n, zero));
        std::mem::replace(&mut self.exceeded, false)
    }

    fn intern(&mut self, node: Node) -> Id {
        let hash = hash_of(&node);
        let nodes = &self.nodes;
        if let Some(&(_, id)) = self
            .index
            .find(hash, |&(h, id)| h == hash && nodes[id.index()] == node)
        {
            return id;
        }
        if let Some((n, zero)) = self.limit {
            if self.weight >= n {
                self.exceeded = true;
                return zero;
            }
        }
        self.weight += node.children().len();
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node);
        self.index.insert_unique(hash, (hash, id), |&(h, _)| h);
        id
    }

    /// The constant of a node, if it is one.
    pub fn as_num(&self, id: Id) -> Option<Number> {
        match self.node(id) {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }
    /// True if the node is the constant zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id).is_some_and(|n| n.is_zero())
    }

    /// A constant.
    pub fn num(&mut self, n: Number) -> Id {
        self.intern(Node::Num(n))
    }
    /// An integer constant.
    pub fn int(&mut self, n: i64) -> Id {
        self.num(Number::int(n))
    }
    /// A float constant.
    pub fn float(&mut self, x: f64) -> Id {
        self.num(Number::float(x))
    }
    /// Zero.
    pub fn zero(&mut self) -> Id {
        self.int(0)
    }
    /// One.
    pub fn one(&mut self) -> Id {
        self.int(1)
    }
    /// A variable.
    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    /// Splits a term into its constant coefficient and the rest (`3·x·y` → `(3, x·y)`).
    pub fn split_coef(&mut self, id: Id) -> (Number, Option<Id>) {
        let (c, rest) = match self.node(id) {
            Node::Num(n) => return (*n, None),
            Node::Mul(f) => match self.as_num(f[0]) {
                Some(c) if f.len() == 2 => return (c, Some(f[1])),
                Some(c) => match self.lookup_mul(&f[1..]) {
                    Some(rest) => return (c, Some(rest)),
                    None => (c, Node::Mul(f[1..].into())),
                },
                None => return (Number::one(), Some(id)),
            },
            _ => return (Number::one(), Some(id)),
        };
        (c, Some(self.intern(rest)))
    }

    /// The sum of `terms`, folded and canonical.
    pub fn add(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut constant = Number::zero();
        // (rest, coefficient) of every term in the order met, then like terms collected in that
        // order: a stable sort by `rest` and one pass
        let mut met: Vec<(Id, Number)> = Vec::new();
        let mut stack: Vec<Id> = terms.into_iter().collect();
        while let Some(t) = stack.pop() {
            if let Node::Add(inner) = self.node(t) {
                stack.extend(inner.iter().copied());
                continue;
            }
            match self.split_coef(t) {
                (c, None) => constant = constant.add(c),
                (c, Some(rest)) => met.push((rest, c)),
            }
        }
        met.sort_by_key(|&(rest, _)| rest);
        let mut collected: Vec<(Id, Number)> = Vec::with_capacity(met.len());
        for (rest, c) in met {
            match collected.last_mut() {
                Some((last, e)) if *last == rest => *e = e.add(c),
                _ => collected.push((rest, Number::zero().add(c))),
            }
        }
        collected.retain(|(_, c)| !c.is_zero());
        rules::merge_pythagorean(self, &mut collected, &mut constant);
        let mut out: Vec<Id> = Vec::with_capacity(collected.len() + 1);
        for (rest, c) in collected {
            out.push(self.scale(c, rest));
        }
        out.sort();
        if !constant.is_zero() {
            let c = self.num(constant);
            out.insert(0, c);
        }
        match out.len() {
            0 => self.zero(),
            1 => out[0],
            _ => self.intern(Node::Add(out.into())),
        }
    }

    /// `c · x` without re-flattening `x` when `c` is one.
    pub fn scale(&mut self, c: Number, x: Id) -> Id {
        if c.is_one() {
            x
        } else if c.is_zero() {
            self.zero()
        } else {
            let cid = self.num(c);
            self.mul([cid, x])
        }
    }

    /// The product of `factors`, folded and canonical.
    pub fn mul(&mut self, factors: impl IntoIterator<Item = Id>) -> Id {
        let mut constant = Number::one();
        let mut out: Vec<Id> = Vec::new();
        let mut stack: Vec<Id> = factors.into_iter().collect();
        while let Some(f) = stack.pop() {
            match self.node(f) {
                Node::Num(n) => constant = constant.mul(*n),
                Node::Mul(inner) => stack.extend(inner.iter().copied()),
                _ => out.push(f),
            }
        }
        if constant.is_zero() {
            return self.zero();
        }
        out.sort();
        // x · (1/x) = 1 (the engine only builds reciprocals of quantities that are never zero).
        let mut i = 0;
        while i < out.len() {
            if let Node::Recip(inner) = *self.node(out[i]) {
                if let Some(j) = out.iter().position(|&o| o == inner) {
                    let (a, b) = if i > j { (i, j) } else { (j, i) };
                    out.remove(a);
                    out.remove(b);
                    i = 0;
                    continue;
                }
            }
            i += 1;
        }
        // A constant times a single sum is distributed (`2·(x + y) → 2x + 2y`), so that linear
        // combinations are canonical and cancel (`s − s` with `s` a sum folds to zero).
        if out.len() == 1 && !constant.is_one() {
            if let Node::Add(terms) = self.node(out[0]).clone() {
                let scaled: Vec<Id> = terms
                    .iter()
                    .map(|&t| {
                        let (c, rest) = self.split_coef(t);
                        match rest {
                            None => self.num(c.mul(constant)),
                            Some(r) => self.scale(c.mul(constant), r),
                        }
                    })
                    .collect();
                return self.add(scaled);
            }
        }
        if !constant.is_one() {
            let c = self.num(constant);
            out.insert(0, c);
        }
        match out.len() {
            0 => self.one(),
            1 => out[0],
            _ => self.intern(Node::Mul(out.into())),
        }
    }

    /// `-x`.
    pub fn neg(&mut self, x: Id) -> Id {
        self.scale(Number::int(-1), x)
    }
    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add([a, nb])
    }
    /// `a · b`.
    pub fn mul2(&mut self, a: Id, b: Id) -> Id {
        self.mul([a, b])
    }
    /// `a + b`.
    pub fn add2(&mut self, a: Id, b: Id) -> Id {
        self.add([a, b])
    }
    /// `1/x`; `None` for a constant zero.
    pub fn recip(&mut self, x: Id) -> Option<Id> {
        match self.node(x).clone() {
            Node::Num(n) => Number::one().div(n).map(|r| self.num(r)),
            Node::Recip(inner) => Some(inner),
            _ => Some(self.intern(Node::Recip(x))),
        }
    }
    /// `1/0` as a node (it evaluates to infinity): what a pivot that folds to zero becomes, so
    /// that whatever depends on it is non-finite rather than silently wrong.
    pub fn recip_of_zero(&mut self) -> Id {
        let z = self.zero();
        self.intern(Node::Recip(z))
    }
    /// `a / b`; `None` for a constant zero divisor.
    pub fn div(&mut self, a: Id, b: Id) -> Option<Id> {
        let r = self.recip(b)?;
        Some(self.mul([a, r]))
    }
    /// `x^n` for a small integer `n ≥ 0`.
    pub fn powi(&mut self, x: Id, n: u32) -> Id {
        let f = vec![x; n as usize];
        self.mul(f)
    }
    /// `sin x`.
    pub fn sin(&mut self, x: Id) -> Id {
        if let Some(n) = self.as_num(x) {
            return self.trig_const(n.to_f64(), false);
        }
        if let (c, Some(rest)) = self.split_coef(x) {
            if c.is_negative() {
                let pos = self.scale(c.neg(), rest);
                let s = self.sin(pos);
                return self.neg(s);
            }
        }
        self.intern(Node::Sin(x))
    }
    /// `cos x`.
    pub fn cos(&mut self, x: Id) -> Id {
        if let Some(n) = self.as_num(x) {
            return self.trig_const(n.to_f64(), true);
        }
        if let (c, Some(rest)) = self.split_coef(x) {
            if c.is_negative() {
                let pos = self.scale(c.neg(), rest);
                return self.cos(pos);
            }
        }
        self.intern(Node::Cos(x))
    }
    /// Sine or cosine of a constant angle. An angle within 1e-10 of a multiple of π/2 (such as
    /// `1.570796327` from a URDF) is taken as that multiple, for sine and cosine alike, so the
    /// rotation stays orthonormal; any other angle (`1.5708`) keeps its float values.
    fn trig_const(&mut self, x: f64, cosine: bool) -> Id {
        let quarter = std::f64::consts::FRAC_PI_2;
        let k = (x / quarter).round();
        if (x - k * quarter).abs() <= 1e-10 && k.abs() < 1e9 {
            let m = (k as i64).rem_euclid(4);
            let v = if cosine {
                [1, 0, -1, 0][m as usize]
            } else {
                [0, 1, 0, -1][m as usize]
            };
            return self.int(v);
        }
        self.float(if cosine { x.cos() } else { x.sin() })
    }
    /// `√x`.
    pub fn sqrt(&mut self, x: Id) -> Id {
        if let Some(n) = self.as_num(x) {
            if let Some(r) = n.as_rational() {
                let (p, q) = (*r.numer(), *r.denom());
                if p >= 0 {
                    let (sp, sq) = (isqrt(p), isqrt(q));
                    if sp * sp == p && sq * sq == q {
                        return self.num(Number::ratio(sp, sq));
                    }
                }
            }
            return self.float(n.to_f64().sqrt());
        }
        self.intern(Node::Sqrt(x))
    }
    /// `sign x` with `sign(0) = 0`.
    pub fn sign(&mut self, x: Id) -> Id {
        if let Some(n) = self.as_num(x) {
            let v = n.to_f64();
            return self.int(if v > 0.0 {
                1
            } else if v < 0.0 {
                -1
            } else {
                0
            });
        }
        self.intern(Node::Sign(x))
    }

    /// `x` as a shared temporary ([`Node::Share`]) when later steps could otherwise expand it:
    /// a sum, or a product with more than three factors or with a factor that is not an atom.
    /// Constants, variables, functions of one argument and small products of atoms are returned
    /// as they are: they cost at most two multiplications to recompute, and exposing them lets
    /// the geometry's zeros, signs and Pythagorean identities fold across steps.
    pub fn share(&mut self, x: Id) -> Id {
        let keep = match self.node(x) {
            Node::Add(_) => false,
            Node::Mul(f) => {
                let f = match self.as_num(f[0]) {
                    Some(_) => &f[1..],
                    None => &f[..],
                };
                f.len() <= 3 && f.iter().all(|&y| self.is_atom(y))
            }
            _ => true,
        };
        if keep { x } else { self.intern(Node::Share(x)) }
    }

    /// True for leaves, shared temporaries and one-argument functions of those.
    fn is_atom(&self, x: Id) -> bool {
        match self.node(x) {
            Node::Num(_) | Node::Var(_) | Node::Share(_) => true,
            Node::Sin(y) | Node::Cos(y) | Node::Sqrt(y) | Node::Recip(y) | Node::Sign(y) => {
                matches!(self.node(*y), Node::Var(_) | Node::Share(_) | Node::Num(_))
            }
            _ => false,
        }
    }

    /// Ids of every node reachable from `roots`, in topological (creation) order.
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            stack.extend(self.node(id).children().iter().copied());
        }
        (0..self.nodes.len())
            .filter(|&i| seen[i])
            .map(|i| Id(i as u32))
            .collect()
    }

    /// True if the expression mentions a variable for which `pred` holds.
    pub fn depends_on(&self, root: Id, pred: impl Fn(Var) -> bool) -> bool {
        self.reachable(&[root])
            .into_iter()
            .any(|id| matches!(self.node(id), Node::Var(v) if pred(*v)))
    }
}

fn isqrt(n: i128) -> i128 {
    if n < 2 {
        return n;
    }
    let mut x = (n as f64).sqrt() as i128;
    while x * x > n {
        x -= 1;
    }
    while (x + 1) * (x + 1) <= n {
        x += 1;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::{Arena, Node, Var};
    use crate::expr::Number;

    /// A product's rest after its coefficient is found by value (the hash of borrowed factors
    /// matches the stored node's) without a new node, and a new rest is created once.
    #[test]
    fn split_coefficient_finds_the_rest_by_value() {
        let mut a = Arena::new();
        let (x, y, z) = (a.var(Var::Q(0)), a.var(Var::Q(1)), a.var(Var::Q(2)));
        let rest = a.mul([x, y, z]);
        let three = a.int(3);
        let term = a.mul([three, rest]);
        assert!(matches!(a.node(term), Node::Mul(f) if f.len() == 4));
        let before = a.len();
        assert_eq!(a.split_coef(term), (Number::int(3), Some(rest)));
        assert_eq!(a.len(), before);
        assert_eq!(a.lookup(a.node(rest)), Some(rest));
        // a coefficient times a product that was never built alone: the rest is created once
        let w = a.var(Var::Q(3));
        let five = a.int(5);
        let other = a.mul([five, x, w, y]);
        let (c, r) = a.split_coef(other);
        assert_eq!(c, Number::int(5));
        let r = r.expect("a rest");
        assert_eq!(a.node(r).children().len(), 3);
        assert_eq!(a.split_coef(other), (Number::int(5), Some(r)));
        assert_eq!(a.mul([x, y, w]), r);
    }
}
