//! Expansion of expressions into canonical sparse polynomials over "atoms" (variables, sines,
//! cosines, square roots, reciprocals), with `sin²u` rewritten as `1 − cos²u`. Used to print
//! closed forms readably (coefficients such as `I1 + m1·dc1² + …`) and to decide exactly whether a
//! parameter expression is identically zero. Expansion is bounded by a term budget: past it the
//! caller falls back to the DAG form.

use super::arena::{Arena, Id, Node};
use super::number::Number;
use std::collections::BTreeMap;

/// A monomial: atoms with positive powers, sorted by atom id.
pub type Monomial = Vec<(Id, u32)>;

/// A polynomial: monomial → coefficient (no zero coefficients).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Poly {
    /// The terms.
    pub terms: BTreeMap<Monomial, Number>,
}

/// Expansion exceeded its term budget.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooLarge;

impl Poly {
    /// The constant `c`.
    pub fn constant(c: Number) -> Self {
        let mut p = Poly::default();
        if !c.is_zero() {
            p.terms.insert(Vec::new(), c);
        }
        p
    }
    /// The single atom `x`.
    pub fn atom(x: Id) -> Self {
        let mut p = Poly::default();
        p.terms.insert(vec![(x, 1)], Number::one());
        p
    }
    /// True if identically zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }
    fn add_term(&mut self, m: Monomial, c: Number) {
        use std::collections::btree_map::Entry;
        match self.terms.entry(m) {
            Entry::Occupied(mut e) => {
                let v = e.get().add(c);
                if v.is_zero() {
                    e.remove();
                } else {
                    *e.get_mut() = v;
                }
            }
            Entry::Vacant(e) => {
                if !c.is_zero() {
                    e.insert(c);
                }
            }
        }
    }
    /// Sum.
    pub fn add(&mut self, o: &Poly) {
        for (m, c) in &o.terms {
            self.add_term(m.clone(), *c);
        }
    }
    /// Product (fails past `budget` terms).
    pub fn mul(&self, o: &Poly, budget: usize) -> Result<Poly, TooLarge> {
        let mut r = Poly::default();
        for (m1, c1) in &self.terms {
            for (m2, c2) in &o.terms {
                r.add_term(mul_monomials(m1, m2), c1.mul(*c2));
                if r.terms.len() > budget {
                    return Err(TooLarge);
                }
            }
        }
        Ok(r)
    }
    /// Drops float coefficients below `rel` times the largest one (round-off of numeric geometry).
    pub fn clean(&mut self, rel: f64) {
        let max = self
            .terms
            .values()
            .map(|c| c.to_f64().abs())
            .fold(0.0, f64::max);
        self.terms
            .retain(|_, c| !matches!(c, Number::Float(x) if x.abs() <= rel * max));
    }
}

fn mul_monomials(a: &Monomial, b: &Monomial) -> Monomial {
    let mut m: BTreeMap<Id, u32> = BTreeMap::new();
    for &(x, p) in a.iter().chain(b.iter()) {
        *m.entry(x).or_insert(0) += p;
    }
    m.into_iter().collect()
}

/// Expands `root` into a polynomial over atoms, with at most `budget` terms at any step.
pub fn expand(arena: &mut Arena, root: Id, budget: usize) -> Result<Poly, TooLarge> {
    let mut memo: BTreeMap<Id, Poly> = BTreeMap::new();
    let mut p = expand_rec(arena, root, budget, &mut memo)?;
    reduce_sin_squares(arena, &mut p, budget)?;
    p.clean(1e-13);
    Ok(p)
}

fn expand_rec(
    arena: &mut Arena,
    x: Id,
    budget: usize,
    memo: &mut BTreeMap<Id, Poly>,
) -> Result<Poly, TooLarge> {
    if let Some(p) = memo.get(&x) {
        return Ok(p.clone());
    }
    let node = arena.node(x).clone();
    let p = match node {
        Node::Num(n) => Poly::constant(n),
        Node::Add(t) => {
            let mut acc = Poly::default();
            for y in t.iter() {
                acc.add(&expand_rec(arena, *y, budget, memo)?);
                if acc.terms.len() > budget {
                    return Err(TooLarge);
                }
            }
            acc
        }
        Node::Mul(f) => {
            let mut acc = Poly::constant(Number::one());
            for y in f.iter() {
                acc = acc.mul(&expand_rec(arena, *y, budget, memo)?, budget)?;
            }
            acc
        }
        Node::Share(y) => expand_rec(arena, y, budget, memo)?,
        _ => Poly::atom(x),
    };
    memo.insert(x, p.clone());
    Ok(p)
}

/// Rewrites every `sin(u)^k`, k ≥ 2, as `sin(u)^(k−2)·(1 − cos(u)²)` until none is left.
fn reduce_sin_squares(arena: &mut Arena, p: &mut Poly, budget: usize) -> Result<(), TooLarge> {
    loop {
        let target = p.terms.keys().find_map(|m| {
            m.iter()
                .find(|&&(x, k)| k >= 2 && matches!(arena.node(x), Node::Sin(_)))
                .map(|&(x, _)| (m.clone(), x))
        });
        let Some((mono, s)) = target else {
            return Ok(());
        };
        let Node::Sin(u) = *arena.node(s) else {
            return Ok(());
        };
        let c = p.terms.remove(&mono).unwrap_or_else(Number::zero);
        let cos_u = arena.cos(u);
        let reduced: Monomial = mono
            .iter()
            .filter_map(|&(x, k)| {
                if x == s {
                    if k > 2 { Some((x, k - 2)) } else { None }
                } else {
                    Some((x, k))
                }
            })
            .collect();
        p.add_term(reduced.clone(), c);
        p.add_term(mul_monomials(&reduced, &vec![(cos_u, 2)]), c.neg());
        if p.terms.len() > budget {
            return Err(TooLarge);
        }
    }
}

/// Rebuilds an expression from a polynomial (terms in canonical order).
pub fn to_expr(arena: &mut Arena, p: &Poly) -> Id {
    let mut terms = Vec::new();
    for (m, c) in &p.terms {
        let mut f = vec![arena.num(*c)];
        for &(x, k) in m {
            for _ in 0..k {
                f.push(x);
            }
        }
        terms.push(arena.mul(f));
    }
    arena.add(terms)
}
