//! Straight-line programs: the form in which a set of expressions is emitted, and the
//! rewrites that make it cheaper to evaluate.
//!
//! The expression arena keeps sums and products flat and canonical, which is what symbolic work
//! needs, but it hides the sharing of *partial* sums and products: `a + b + c` and `a + b + d`
//! are two unrelated nodes there. A [`StraightLine`] holds sums as lists of weighted terms
//! `Σ cᵢ·xᵢ` and products as `c·Πxᵢ` over slots, and rewrites them, each step exact in real
//! arithmetic:
//!
//! 1. single-use products in a sum that have a factor in common share it,
//!    `s·x·y + s·z → s·(x·y + z)` (greedily, the most frequent factor first);
//! 2. terms of a sum with the same constant weight share one multiplication,
//!    `0.4·x + 0.4·y → 0.4·(x + y)`;
//! 3. a pair of terms that occurs in several sums is computed once (greedy pair extraction, the
//!    most frequent pair first, up to a common sign);
//! 4. the same for pairs of factors in products.
//!
//! Every decision is taken in a deterministic order (slots, then number keys), so the same input
//! gives the same program.

use super::stats::OpCount;
use crate::expr::number::NumberKey;
use crate::expr::{Arena, Id, Node, Number, Var};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::hash::Hash;

/// Index of an operation in a [`StraightLine`].
pub type Slot = usize;

/// A weighted term `coef · slot` of a sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Term {
    /// The constant weight (never zero).
    pub coef: Number,
    /// The value it multiplies.
    pub slot: Slot,
}

/// One operation of a straight-line program.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Op {
    /// A constant.
    Num(Number),
    /// A variable.
    Var(Var),
    /// `Σ coef·slot` over two or more terms (a constant term multiplies the constant one).
    Add(Vec<Term>),
    /// `c · Π slots` (at least one factor; repeated factors are powers).
    Mul(Number, Vec<Slot>),
    /// Sine.
    Sin(Slot),
    /// Cosine.
    Cos(Slot),
    /// Square root.
    Sqrt(Slot),
    /// Reciprocal.
    Recip(Slot),
    /// Sign with `sign(0) = 0`.
    Sign(Slot),
}

impl Op {
    /// Calls `f` on each slot this operation reads, last first (no allocation: the
    /// traversals of whole programs call it for every operation).
    fn each_child_rev(&self, mut f: impl FnMut(Slot)) {
        match self {
            Op::Num(_) | Op::Var(_) => {}
            Op::Add(t) => t.iter().rev().for_each(|t| f(t.slot)),
            Op::Mul(_, x) => x.iter().rev().for_each(|&k| f(k)),
            Op::Sin(x) | Op::Cos(x) | Op::Sqrt(x) | Op::Recip(x) | Op::Sign(x) => f(*x),
        }
    }

    /// The slots this operation reads.
    pub fn children(&self) -> Vec<Slot> {
        match self {
            Op::Num(_) | Op::Var(_) => Vec::new(),
            Op::Add(t) => t.iter().map(|t| t.slot).collect(),
            Op::Mul(_, f) => f.clone(),
            Op::Sin(x) | Op::Cos(x) | Op::Sqrt(x) | Op::Recip(x) | Op::Sign(x) => vec![*x],
        }
    }
}

/// A straight-line program computing some outputs.
#[derive(Debug, Clone, Default)]
pub struct StraightLine {
    /// The operations; slots index this vector. Not necessarily in evaluation order (see
    /// [`StraightLine::order`]).
    pub ops: Vec<Op>,
    index: HashMap<Op, Slot>,
    /// The slots of the requested outputs.
    pub outputs: Vec<Slot>,
}

fn unit(c: Number) -> bool {
    c.is_one() || c.is_minus_one()
}

impl StraightLine {
    /// The program for `outputs`, converted from the arena and optimized.
    pub fn new(arena: &Arena, outputs: &[Id]) -> Self {
        let mut p = Self::from_arena(arena, outputs);
        p.optimize();
        p
    }

    /// The program without its lookup index, which only building needs (lowering reads the
    /// operations): lighter to hold while many wait to be lowered.
    pub fn without_index(mut self) -> Self {
        self.index = HashMap::default();
        self
    }

    /// The program for `outputs` as the arena holds them (no rewriting).
    pub fn from_arena(arena: &Arena, outputs: &[Id]) -> Self {
        let mut p = StraightLine::default();
        // arena ids are a topological order: children before parents
        let mut needed: Vec<bool> = vec![false; arena.len()];
        let mut stack: Vec<Id> = outputs.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut needed[id.index()], true) {
                continue;
            }
            stack.extend_from_slice(arena.node(id).children());
        }
        let mut slot: HashMap<Id, Slot> = HashMap::default();
        for (k, _) in needed.iter().enumerate().filter(|(_, n)| **n) {
            let id = Id(k as u32);
            let s = p.convert(arena, id, &slot);
            slot.insert(id, s);
        }
        p.outputs = outputs.iter().map(|o| slot[o]).collect();
        p
    }

    fn convert(&mut self, arena: &Arena, id: Id, slot: &HashMap<Id, Slot>) -> Slot {
        match arena.node(id) {
            Node::Num(n) => self.intern(Op::Num(*n)),
            Node::Var(v) => self.intern(Op::Var(*v)),
            Node::Sin(x) => self.intern(Op::Sin(slot[x])),
            Node::Cos(x) => self.intern(Op::Cos(slot[x])),
            Node::Sqrt(x) => self.intern(Op::Sqrt(slot[x])),
            Node::Recip(x) => self.intern(Op::Recip(slot[x])),
            Node::Sign(x) => self.intern(Op::Sign(slot[x])),
            Node::Share(x) => slot[x],
            Node::Add(ts) => {
                let terms: Vec<Term> = ts.iter().map(|&t| self.term_of(arena, t, slot)).collect();
                self.add(terms)
            }
            Node::Mul(f) => {
                let (c, rest) = split_coef(arena, f);
                let factors = self.factors_of(arena, rest, slot);
                self.mul(c, factors)
            }
        }
    }

    /// A coefficient-free product: the existing node if the arena has it, else its factors.
    fn factors_of(&mut self, arena: &Arena, rest: &[Id], slot: &HashMap<Id, Slot>) -> Vec<Slot> {
        if rest.len() >= 2 {
            if let Some(r) = arena.lookup(&Node::Mul(rest.into())) {
                if let Some(&s) = slot.get(&r) {
                    return vec![s];
                }
            }
        }
        rest.iter().map(|x| slot[x]).collect()
    }

    fn term_of(&mut self, arena: &Arena, t: Id, slot: &HashMap<Id, Slot>) -> Term {
        match arena.node(t) {
            Node::Num(n) => Term {
                coef: *n,
                slot: self.intern(Op::Num(Number::one())),
            },
            Node::Mul(f) if arena.as_num(f[0]).is_some() => {
                let (c, rest) = split_coef(arena, f);
                let factors = self.factors_of(arena, rest, slot);
                Term {
                    coef: c,
                    slot: self.mul(Number::one(), factors),
                }
            }
            _ => Term {
                coef: Number::one(),
                slot: slot[&t],
            },
        }
    }

    fn intern(&mut self, op: Op) -> Slot {
        if let Some(&s) = self.index.get(&op) {
            return s;
        }
        let s = self.ops.len();
        self.ops.push(op.clone());
        self.index.insert(op, s);
        s
    }

    /// `Σ terms`, normalized: equal slots merged, sorted, a single unit term is the slot itself.
    pub fn add(&mut self, terms: Vec<Term>) -> Slot {
        let mut merged: BTreeMap<Slot, Number> = BTreeMap::new();
        for t in terms {
            // a negated value enters with its sign flipped
            let (coef, slot) = match &self.ops[t.slot] {
                Op::Mul(k, f) if k.is_minus_one() && f.len() == 1 => (t.coef.neg(), f[0]),
                _ => (t.coef, t.slot),
            };
            let c = merged.entry(slot).or_insert(Number::zero());
            *c = c.add(coef);
        }
        let terms: Vec<Term> = merged
            .into_iter()
            .filter(|(_, c)| !c.is_zero())
            .map(|(slot, coef)| Term { coef, slot })
            .collect();
        match terms.as_slice() {
            [] => self.intern(Op::Num(Number::zero())),
            [t] => self.mul(t.coef, vec![t.slot]),
            _ => self.intern(Op::Add(terms)),
        }
    }

    /// `c · Π factors`, normalized: sorted, a unit product of one factor is the factor itself.
    pub fn mul(&mut self, mut c: Number, mut factors: Vec<Slot>) -> Slot {
        // negated factors give their sign to the coefficient
        for x in factors.iter_mut() {
            if let Op::Mul(k, f) = &self.ops[*x] {
                if k.is_minus_one() && f.len() == 1 {
                    c = c.neg();
                    *x = f[0];
                }
            }
        }
        factors.sort_unstable();
        if c.is_zero() {
            return self.intern(Op::Num(Number::zero()));
        }
        match factors.as_slice() {
            [] => self.intern(Op::Num(c)),
            [x] if c.is_one() => *x,
            [x] if matches!(self.ops[*x], Op::Num(_)) => {
                let Op::Num(n) = self.ops[*x] else {
                    unreachable!()
                };
                self.intern(Op::Num(c.mul(n)))
            }
            _ => self.intern(Op::Mul(c, factors)),
        }
    }

    /// Replaces the operation at `s` by an equal-valued one, keeping the index truthful.
    fn replace(&mut self, s: Slot, op: Op) {
        if self.index.get(&self.ops[s]) == Some(&s) {
            self.index.remove(&self.ops[s]);
        }
        self.index.entry(op.clone()).or_insert(s);
        self.ops[s] = op;
    }

    /// Every slot needed by the outputs, children before parents (deterministic post-order).
    pub fn order(&self) -> Vec<Slot> {
        let mut order = Vec::new();
        let mut state: Vec<u8> = vec![0; self.ops.len()];
        for &o in &self.outputs {
            let mut stack: Vec<(Slot, bool)> = vec![(o, false)];
            while let Some((s, done)) = stack.pop() {
                if done {
                    state[s] = 2;
                    order.push(s);
                    continue;
                }
                if state[s] != 0 {
                    continue;
                }
                state[s] = 1;
                stack.push((s, true));
                self.ops[s].each_child_rev(|k| {
                    if state[k] == 0 {
                        stack.push((k, false));
                    }
                });
            }
        }
        order
    }

    /// How many times each slot is read by the needed operations and the outputs.
    pub fn uses(&self, order: &[Slot]) -> Vec<usize> {
        let mut uses = vec![0; self.ops.len()];
        for &s in order {
            self.ops[s].each_child_rev(|k| uses[k] += 1);
        }
        for &o in &self.outputs {
            uses[o] += 1;
        }
        uses
    }

    /// A latency model of the program in cycles (4 per floating-point operation, 40 for a
    /// sine/cosine, 15 for a square root or division): when each slot's value is ready, its sums
    /// evaluated with the earliest terms first. The emitter orders the terms of sums by it so
    /// that the latest operand enters last and the rest of the sum is done by then.
    pub fn ready_times(&self, order: &[Slot]) -> Vec<u32> {
        let mut t = vec![0u32; self.ops.len()];
        for &s in order {
            t[s] = match &self.ops[s] {
                Op::Num(_) | Op::Var(_) => 0,
                Op::Sin(x) | Op::Cos(x) => t[*x] + 40,
                Op::Sqrt(x) | Op::Recip(x) => t[*x] + 15,
                Op::Sign(x) => t[*x] + 2,
                Op::Mul(_, f) => {
                    f.iter().map(|x| t[*x]).max().unwrap_or(0) + 4 * (f.len().max(2) as u32 - 1)
                }
                Op::Add(terms) => {
                    let mut r: Vec<u32> = terms.iter().map(|x| t[x.slot]).collect();
                    r.sort_unstable();
                    r.iter().skip(1).fold(r[0], |acc, &x| acc.max(x) + 4)
                }
            };
        }
        t
    }

    /// The operation counts of evaluating the outputs once.
    pub fn count(&self) -> OpCount {
        let mut c = OpCount::default();
        let mut trig: HashSet<Slot> = HashSet::default();
        for s in self.order() {
            match &self.ops[s] {
                Op::Add(t) => {
                    c.add += t.len() - 1;
                    c.mul += t
                        .iter()
                        .filter(|t| !unit(t.coef) && !self.is_one(t.slot))
                        .count();
                }
                Op::Mul(k, f) => c.mul += f.len() - 1 + usize::from(!unit(*k)),
                Op::Sin(x) | Op::Cos(x) => {
                    if trig.insert(*x) {
                        c.trig += 1;
                    }
                }
                Op::Sqrt(_) => c.sqrt += 1,
                Op::Recip(_) => c.mul += 1,
                Op::Num(_) | Op::Var(_) | Op::Sign(_) => {}
            }
        }
        c
    }

    /// Evaluates the outputs in `f64`, in the order the emitted code evaluates them (used to
    /// check the rewrites against the arena).
    pub fn eval(&self, env: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let mut v = vec![0.0; self.ops.len()];
        for s in self.order() {
            v[s] = match &self.ops[s] {
                Op::Num(n) => n.to_f64(),
                Op::Var(x) => env(*x),
                Op::Add(t) => t.iter().map(|t| t.coef.to_f64() * v[t.slot]).sum(),
                Op::Mul(c, f) => f.iter().fold(c.to_f64(), |p, x| p * v[*x]),
                Op::Sin(x) => v[*x].sin(),
                Op::Cos(x) => v[*x].cos(),
                Op::Sqrt(x) => v[*x].sqrt(),
                Op::Recip(x) => 1.0 / v[*x],
                Op::Sign(x) => {
                    if v[*x] == 0.0 {
                        0.0
                    } else {
                        v[*x].signum()
                    }
                }
            };
        }
        self.outputs.iter().map(|&o| v[o]).collect()
    }

    /// True if the slot is the constant one (a constant term of a sum).
    pub fn is_one(&self, s: Slot) -> bool {
        matches!(&self.ops[s], Op::Num(n) if n.is_one())
    }

    /// Applies the rewrites of the module documentation, then drops dead operations.
    /// Two rounds: the pairs shared in the first expose new common factors.
    pub fn optimize(&mut self) {
        for _ in 0..2 {
            self.factor_sums();
            self.share_weights();
            self.share_term_pairs();
            self.share_factor_pairs();
            self.compact();
        }
    }

    fn live_adds(&self) -> Vec<Slot> {
        let mut adds: Vec<Slot> = self
            .order()
            .into_iter()
            .filter(|&s| matches!(self.ops[s], Op::Add(_)))
            .collect();
        adds.sort_unstable();
        adds
    }

    /// Rewrite 2: `c·x + c·y → c·(x + y)` (and `c·x − c·y → c·(x − y)`).
    fn share_weights(&mut self) {
        for s in self.live_adds() {
            let Op::Add(terms) = self.ops[s].clone() else {
                continue;
            };
            let mut groups: BTreeMap<NumberKey, Vec<Term>> = BTreeMap::new();
            let mut keep: Vec<Term> = Vec::new();
            for t in terms {
                if unit(t.coef) {
                    keep.push(t);
                } else {
                    groups.entry(abs(t.coef).key()).or_default().push(t);
                }
            }
            let mut changed = false;
            for (_, g) in groups {
                if g.len() < 2 {
                    keep.extend(g);
                    continue;
                }
                let w = abs(g[0].coef);
                let inner: Vec<Term> = g
                    .iter()
                    .map(|t| Term {
                        coef: if t.coef.is_negative() {
                            Number::int(-1)
                        } else {
                            Number::one()
                        },
                        slot: t.slot,
                    })
                    .collect();
                let inner = self.add(inner);
                keep.push(Term {
                    coef: w,
                    slot: inner,
                });
                changed = true;
            }
            if changed {
                keep.sort_by_key(|t| t.slot);
                self.replace(s, Op::Add(keep));
            }
        }
    }

    /// Rewrite 1: single-use products in a sum share their most frequent common factor.
    fn factor_sums(&mut self) {
        let order = self.order();
        let mut uses = self.uses(&order);
        let mut work: Vec<Slot> = self.live_adds();
        work.reverse();
        while let Some(s) = work.pop() {
            while let Op::Add(terms) = self.ops[s].clone() {
                // candidate terms: single-use products of two or more factors
                let mut freq: BTreeMap<Slot, usize> = BTreeMap::new();
                for t in &terms {
                    if let Op::Mul(_, f) = &self.ops[t.slot] {
                        if uses[t.slot] == 1 && f.len() >= 2 {
                            let mut seen = f.clone();
                            seen.dedup();
                            for x in seen {
                                *freq.entry(x).or_insert(0) += 1;
                            }
                        }
                    }
                }
                // a weighted plain term `c·x` joins a factoring by `x` (its weight moves inside)
                let plain =
                    |ops: &[Op], t: &Term| !unit(t.coef) && !matches!(ops[t.slot], Op::Num(_));
                for t in terms.iter().filter(|t| plain(&self.ops, t)) {
                    if let Some(n) = freq.get_mut(&t.slot) {
                        *n += 1;
                    }
                }
                let Some((&f, _)) = freq
                    .iter()
                    .filter(|(_, n)| **n >= 2)
                    .max_by_key(|(x, n)| (**n, Reverse(**x)))
                else {
                    break;
                };
                let mut inner: Vec<Term> = Vec::new();
                let mut keep: Vec<Term> = Vec::new();
                let mut taken = 0;
                for t in terms {
                    let hit = match &self.ops[t.slot] {
                        Op::Mul(k, fs) if uses[t.slot] == 1 && fs.len() >= 2 && fs.contains(&f) => {
                            Some((*k, fs.clone()))
                        }
                        _ => None,
                    };
                    if hit.is_none() && t.slot == f && plain(&self.ops, &t) {
                        taken += 1;
                        let one = self.intern(Op::Num(Number::one()));
                        grow(&mut uses, self.ops.len());
                        inner.push(Term {
                            coef: t.coef,
                            slot: one,
                        });
                        continue;
                    }
                    let Some((k, mut fs)) = hit else {
                        keep.push(t);
                        continue;
                    };
                    if let Some(p) = fs.iter().position(|x| *x == f) {
                        fs.remove(p);
                    }
                    // the old product is dropped; its other factors are read by the new one
                    uses[t.slot] = 0;
                    taken += 1;
                    let before = self.ops.len();
                    let r = self.mul(k, fs.clone());
                    grow(&mut uses, self.ops.len());
                    if r < before {
                        for x in &fs {
                            uses[*x] = uses[*x].saturating_sub(1);
                        }
                    }
                    uses[r] += 1;
                    inner.push(Term {
                        coef: t.coef,
                        slot: r,
                    });
                }
                uses[f] = uses[f].saturating_sub(taken - 1);
                let inner_slot = self.add(inner);
                grow(&mut uses, self.ops.len());
                uses[inner_slot] += 1;
                let prod = self.mul(Number::one(), vec![f, inner_slot]);
                grow(&mut uses, self.ops.len());
                uses[prod] += 1;
                keep.push(Term {
                    coef: Number::one(),
                    slot: prod,
                });
                if matches!(self.ops[inner_slot], Op::Add(_)) && uses[inner_slot] == 1 {
                    work.push(inner_slot);
                }
                if keep.len() == 1 {
                    // the whole sum became one product: the slot holds `1·prod`
                    self.replace(s, Op::Mul(Number::one(), vec![prod]));
                    break;
                }
                keep.sort_by_key(|t| t.slot);
                self.replace(s, Op::Add(keep));
            }
        }
    }

    /// Rewrite 3: pairs of terms shared by several sums, up to a common sign.
    fn share_term_pairs(&mut self) {
        let adds = self.live_adds();
        // every weight a pair can carry (the sums' weights, their opposites, and the ±1 of the
        // shared pairs), ranked in the order of their keys: a pair's key is four small numbers
        // that compare as the slots and weights do
        let one = Number::one();
        let minus_one = Number::int(-1);
        let mut weights: Vec<NumberKey> = vec![one.key(), minus_one.key()];
        for &s in &adds {
            if let Op::Add(t) = &self.ops[s] {
                weights.extend(t.iter().flat_map(|t| [t.coef.key(), t.coef.neg().key()]));
            }
        }
        weights.sort_unstable();
        weights.dedup();
        let rank_of: HashMap<NumberKey, u32> = weights
            .iter()
            .enumerate()
            .map(|(k, w)| (*w, k as u32))
            .collect();
        let ranked = |t: Term| Ranked {
            term: t,
            rank: rank_of[&t.coef.key()],
            neg_rank: rank_of[&t.coef.neg().key()],
        };
        let mut bags: Vec<Vec<Ranked>> = adds
            .iter()
            .map(|&s| match &self.ops[s] {
                Op::Add(t) => t.iter().map(|&t| ranked(t)).collect(),
                _ => Vec::new(),
            })
            .collect();
        let key = |a: &Ranked, b: &Ranked| -> (TermPair, bool) {
            let (a, b) = if a.term.slot <= b.term.slot {
                (a, b)
            } else {
                (b, a)
            };
            let flip = a.term.coef.is_negative();
            let (ra, rb) = if flip {
                (a.neg_rank, b.neg_rank)
            } else {
                (a.rank, b.rank)
            };
            ((a.term.slot as u32, ra, b.term.slot as u32, rb), flip)
        };
        // the ranks (of the weight, of its opposite) of +1 and −1
        let plus = (rank_of[&one.key()], rank_of[&minus_one.key()]);
        let minus = (plus.1, plus.0);
        let mut made: HashMap<TermPair, Slot> = HashMap::default();
        let mut make = |p: &mut StraightLine, k: &TermPair, a: &Ranked, b: &Ranked, flip: bool| {
            let slot = *made.entry(*k).or_insert_with(|| {
                let sign = |t: &Term| if flip { t.coef.neg() } else { t.coef };
                let terms = vec![
                    Term {
                        coef: sign(&a.term),
                        slot: a.term.slot,
                    },
                    Term {
                        coef: sign(&b.term),
                        slot: b.term.slot,
                    },
                ];
                p.add(terms)
            });
            let (rank, neg_rank) = if flip { minus } else { plus };
            Ranked {
                term: Term {
                    coef: if flip { minus_one } else { one },
                    slot,
                },
                rank,
                neg_rank,
            }
        };
        extract_pairs(
            self,
            &mut bags,
            key,
            |t: &Ranked| t.term.slot,
            |k: &TermPair| (k.0 as Slot, k.2 as Slot),
            &mut make,
        );
        for (s, bag) in adds.into_iter().zip(bags) {
            let mut bag: Vec<Term> = bag.into_iter().map(|r| r.term).collect();
            bag.sort_by_key(|t| t.slot);
            let op = match bag.as_slice() {
                // the sum was the shared pair itself: it stays as it is
                [t] if t.slot == s => continue,
                [t] => Op::Mul(t.coef, vec![t.slot]),
                _ => Op::Add(bag),
            };
            self.replace(s, op);
        }
    }

    /// Rewrite 4: pairs of factors shared by several products.
    fn share_factor_pairs(&mut self) {
        let muls: Vec<Slot> = {
            let mut m: Vec<Slot> = self
                .order()
                .into_iter()
                .filter(|&s| matches!(&self.ops[s], Op::Mul(_, f) if f.len() >= 2))
                .collect();
            m.sort_unstable();
            m
        };
        let mut bags: Vec<Vec<Slot>> = muls
            .iter()
            .map(|&s| match &self.ops[s] {
                Op::Mul(_, f) => f.clone(),
                _ => Vec::new(),
            })
            .collect();
        let key = |a: &Slot, b: &Slot| ((*a).min(*b), (*a).max(*b));
        let key = |a: &Slot, b: &Slot| (key(a, b), false);
        let mut made: HashMap<(Slot, Slot), Slot> = HashMap::default();
        let mut make = |p: &mut StraightLine, k: &(Slot, Slot), _: &Slot, _: &Slot, _: bool| {
            *made
                .entry(*k)
                .or_insert_with(|| p.mul(Number::one(), vec![k.0, k.1]))
        };
        extract_pairs(
            self,
            &mut bags,
            key,
            |x: &Slot| *x,
            |k: &(Slot, Slot)| *k,
            &mut make,
        );
        for (s, mut bag) in muls.into_iter().zip(bags) {
            let Op::Mul(c, _) = self.ops[s] else { continue };
            if bag == [s] {
                // the product was the shared pair itself: it stays as it is
                continue;
            }
            bag.sort_unstable();
            self.replace(s, Op::Mul(c, bag));
        }
    }

    /// Rebuilds the program from the outputs: equal operations merged, one-term sums and unit
    /// products of one factor replaced by what they wrap, dead operations dropped.
    fn compact(&mut self) {
        let order = self.order();
        let old = std::mem::take(self);
        let mut map: HashMap<Slot, Slot> = HashMap::default();
        for s in order {
            let op = match &old.ops[s] {
                Op::Num(_) | Op::Var(_) => self.intern(old.ops[s].clone()),
                Op::Sin(x) => self.intern(Op::Sin(map[x])),
                Op::Cos(x) => self.intern(Op::Cos(map[x])),
                Op::Sqrt(x) => self.intern(Op::Sqrt(map[x])),
                Op::Recip(x) => self.intern(Op::Recip(map[x])),
                Op::Sign(x) => self.intern(Op::Sign(map[x])),
                Op::Add(t) => {
                    let terms = t
                        .iter()
                        .map(|t| Term {
                            coef: t.coef,
                            slot: map[&t.slot],
                        })
                        .collect();
                    self.add(terms)
                }
                Op::Mul(c, f) => {
                    let f = f.iter().map(|x| map[x]).collect();
                    self.mul(*c, f)
                }
            };
            map.insert(s, op);
        }
        self.outputs = old.outputs.iter().map(|o| map[o]).collect();
    }
}

/// A pair of sum terms: the lower slot, its weight's rank, the other slot, its weight's rank
/// (weights as the first term's sign makes them; see `share_term_pairs`).
type TermPair = (u32, u32, u32, u32);

/// A term of a sum with the ranks of its weight and of the weight's opposite.
#[derive(Debug, Clone, Copy)]
struct Ranked {
    term: Term,
    rank: u32,
    neg_rank: u32,
}

fn abs(c: Number) -> Number {
    if c.is_negative() { c.neg() } else { c }
}

fn grow(v: &mut Vec<usize>, n: usize) {
    if v.len() < n {
        v.resize(n, 0);
    }
}

fn split_coef<'n>(arena: &Arena, f: &'n [Id]) -> (Number, &'n [Id]) {
    match arena.as_num(f[0]) {
        Some(c) => (c, &f[1..]),
        None => (Number::one(), f),
    }
}

/// Counts `m` more occurrences of the pair `key` in bag `b`: its count, a heap entry once it is
/// shared, and the bag among its holders.
fn credit<K: Copy + Ord + Hash>(
    counts: &mut HashMap<K, usize>,
    heap: &mut BinaryHeap<(usize, Reverse<K>)>,
    holders: &mut HashMap<K, Vec<usize>>,
    key: K,
    m: usize,
    b: usize,
) {
    let c = counts.entry(key).or_insert(0);
    *c += m;
    if *c >= 2 {
        heap.push((*c, Reverse(key)));
    }
    holders.entry(key).or_default().push(b);
}

/// Greedy extraction of element pairs that several bags (sums or products) share: the most
/// frequent pair is replaced, in every bag that holds it, by one element computed once; counts
/// are updated incrementally. `key` gives an order-independent key of a pair and whether the bag
/// holds it negated; `make` creates (once per key) the shared element and returns what replaces
/// the pair in a bag. `id` names the slot an element reads and `ids` the two slots of a key: in a
/// bag whose elements read distinct slots each key occurs at most once, and replacing a pair only
/// changes the keys of pairs that touch it, which is what the update then visits (linear in the
/// bag's length instead of quadratic); bags with a repeated slot (powers `x·x`, or a shared
/// element equal to a term already there) are recounted whole.
fn extract_pairs<E, K>(
    p: &mut StraightLine,
    bags: &mut [Vec<E>],
    key: impl Fn(&E, &E) -> (K, bool),
    id: impl Fn(&E) -> Slot,
    ids: impl Fn(&K) -> (Slot, Slot),
    make: &mut dyn FnMut(&mut StraightLine, &K, &E, &E, bool) -> E,
) where
    E: Clone,
    K: Copy + Ord + Hash,
{
    let mut counts: HashMap<K, usize> = HashMap::default();
    let mut holders: HashMap<K, Vec<usize>> = HashMap::default();
    let mut heap: BinaryHeap<(usize, Reverse<K>)> = BinaryHeap::new();
    // each key of a bag with how many disjoint pairs of the bag have it (`x·x·y·y` holds `x·y`
    // twice)
    let pairs_of = |bag: &[E]| -> Vec<(K, usize)> {
        let mut ks: Vec<(K, usize, usize)> = Vec::new();
        for i in 0..bag.len() {
            for j in i + 1..bag.len() {
                ks.push((key(&bag[i], &bag[j]).0, i, j));
            }
        }
        ks.sort_unstable_by_key(|(k, _, _)| *k);
        let mut out: Vec<(K, usize)> = Vec::new();
        let mut used: Vec<bool> = vec![false; bag.len()];
        for (n, &(k, i, j)) in ks.iter().enumerate() {
            if n == 0 || ks[n - 1].0 != k {
                used.iter_mut().for_each(|u| *u = false);
                out.push((k, 0));
            }
            if !used[i] && !used[j] {
                used[i] = true;
                used[j] = true;
                if let Some(last) = out.last_mut() {
                    last.1 += 1;
                }
            }
        }
        out
    };
    let distinct_slots = |bag: &[E]| -> bool {
        let mut s: Vec<Slot> = bag.iter().map(&id).collect();
        s.sort_unstable();
        s.windows(2).all(|w| w[0] != w[1])
    };
    let mut distinct: Vec<bool> = bags.iter().map(|b| distinct_slots(b)).collect();
    for (b, bag) in bags.iter().enumerate() {
        for (k, n) in pairs_of(bag) {
            *counts.entry(k).or_insert(0) += n;
            holders.entry(k).or_default().push(b);
        }
    }
    let mut keys: Vec<(&K, &usize)> = counts.iter().collect();
    keys.sort_unstable_by_key(|(k, _)| **k);
    for (k, &n) in keys {
        if n >= 2 {
            heap.push((n, Reverse(*k)));
        }
    }
    while let Some((n, Reverse(k))) = heap.pop() {
        if counts.get(&k).copied() != Some(n) || n < 2 {
            continue;
        }
        let mut hs = holders.remove(&k).unwrap_or_default();
        hs.sort_unstable();
        hs.dedup();
        for b in hs {
            if distinct[b] {
                // the key's one occurrence, if the bag still holds it
                let (u, w) = ids(&k);
                let bag = &bags[b];
                let pu = bag.iter().position(|e| id(e) == u);
                let pw = bag.iter().position(|e| id(e) == w);
                let (Some(pu), Some(pw)) = (pu, pw) else {
                    continue;
                };
                let (i, j) = (pu.min(pw), pu.max(pw));
                let (x, y) = (bag[i].clone(), bag[j].clone());
                let (kx, flip) = key(&x, &y);
                if kx != k {
                    continue;
                }
                // pairs that lose an element: (x, y) itself and those of x or y with the rest
                if let Some(c) = counts.get_mut(&k) {
                    *c -= 1;
                }
                for (e, other) in bag.iter().enumerate() {
                    if e == i || e == j {
                        continue;
                    }
                    for lost in [&x, &y] {
                        let old = key(lost, other).0;
                        if let Some(c) = counts.get_mut(&old) {
                            *c -= 1;
                            if *c >= 2 {
                                heap.push((*c, Reverse(old)));
                            }
                        }
                    }
                }
                let repl = make(p, &k, &x, &y, flip);
                let bag = &mut bags[b];
                bag.remove(j);
                bag.remove(i);
                let r = id(&repl);
                if bag.iter().any(|e| id(e) == r) {
                    // the shared element is already a term of this bag: recount it whole
                    for (old, m) in pairs_of(bag) {
                        if let Some(c) = counts.get_mut(&old) {
                            *c -= m;
                        }
                    }
                    bag.push(repl);
                    distinct[b] = false;
                    for (new, m) in pairs_of(&bags[b]) {
                        credit(&mut counts, &mut heap, &mut holders, new, m, b);
                    }
                    continue;
                }
                bag.push(repl);
                let bag = &bags[b];
                let Some((last, rest)) = bag.split_last() else {
                    continue;
                };
                for other in rest {
                    credit(
                        &mut counts,
                        &mut heap,
                        &mut holders,
                        key(other, last).0,
                        1,
                        b,
                    );
                }
                continue;
            }
            let before = pairs_of(&bags[b]);
            if !before.iter().any(|(x, _)| *x == k) {
                continue;
            }
            for (old, m) in before {
                if let Some(c) = counts.get_mut(&old) {
                    *c -= m;
                    if *c >= 2 && old != k {
                        heap.push((*c, Reverse(old)));
                    }
                }
            }
            // replace every disjoint occurrence
            loop {
                let bag = &bags[b];
                let found = (0..bag.len())
                    .flat_map(|i| (i + 1..bag.len()).map(move |j| (i, j)))
                    .find(|&(i, j)| key(&bag[i], &bag[j]).0 == k);
                let Some((i, j)) = found else { break };
                let (x, y) = (bag[i].clone(), bag[j].clone());
                let flip = key(&x, &y).1;
                let repl = make(p, &k, &x, &y, flip);
                let bag = &mut bags[b];
                bag.remove(j);
                bag.remove(i);
                bag.push(repl);
            }
            for (new, m) in pairs_of(&bags[b]) {
                credit(&mut counts, &mut heap, &mut holders, new, m, b);
            }
        }
    }
}
