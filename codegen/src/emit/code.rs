//! Lowering expressions to straight-line Rust: every shared or costly node becomes one `let`
//! (common-subexpression elimination is free on a hash-consed DAG), single-use nodes are inlined,
//! sines and cosines of the same angle are computed together with `sin_cos`, and operator
//! precedence is handled here so the printed code carries no redundant parentheses.

use crate::expr::{Arena, Id, Node, Number, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use std::collections::HashMap;

/// How generated code spells its scalar type and elementary functions (std/no_std, f64/f32).
#[derive(Debug, Clone)]
pub struct Flavor {
    /// The scalar type (`f64` or `f32`).
    pub t: TokenStream,
    /// Path of nalgebra (`::robodyn::nalgebra` with the runtime, `::nalgebra` for no_std).
    pub na: TokenStream,
    /// A function `T -> (sin, cos)`.
    pub sin_cos: TokenStream,
    /// A function `T -> T` with `sign(0) = 0`.
    pub sign: TokenStream,
    /// A function `T -> T` for the square root.
    pub sqrt: TokenStream,
}

impl Flavor {
    /// The flavour for a scalar type and std/no_std.
    pub fn new(float32: bool, no_std: bool) -> Self {
        let t = if float32 {
            quote! { f32 }
        } else {
            quote! { f64 }
        };
        let na = if no_std {
            quote! { ::nalgebra }
        } else {
            quote! { ::robodyn::nalgebra }
        };
        let (sin_cos, sqrt) = match (float32, no_std) {
            (false, false) => (quote! { ::robodyn::math::sin_cos }, quote! { f64::sqrt }),
            (true, false) => (quote! { f32::sin_cos }, quote! { f32::sqrt }),
            (false, true) => (quote! { ::libm::sincos }, quote! { ::libm::sqrt }),
            (true, true) => (quote! { ::libm::sincosf }, quote! { ::libm::sqrtf }),
        };
        let sign = if !float32 && !no_std {
            quote! { ::robodyn::model::sign }
        } else {
            quote! { sign }
        };
        Flavor {
            t,
            na,
            sin_cos,
            sign,
            sqrt,
        }
    }
}

impl Default for Flavor {
    fn default() -> Self {
        Flavor::new(false, false)
    }
}

/// The body of a generated function: `let` statements, then one expression per output.
pub struct Lowered {
    /// `let` statements in dependency order.
    pub stmts: Vec<TokenStream>,
    /// One expression per requested output.
    pub outputs: Vec<TokenStream>,
}

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Unary,
    Atom,
}

/// The evaluation plan of some outputs: nodes in a valid order, each with its effective children.
pub struct Schedule {
    /// Every node needed, children before parents.
    pub order: Vec<Id>,
    /// Effective children of each node.
    pub kids: HashMap<Id, Vec<Id>>,
    /// Products with a constant coefficient evaluated as `c * rest`.
    pub alias: HashMap<Id, Id>,
}

/// Plans the evaluation of `outputs`: a product with a constant coefficient depends on its
/// coefficient-free part when that product exists in the arena.
pub fn schedule(arena: &Arena, outputs: &[Id]) -> Schedule {
    // effective children: a coefficient product depends on its coefficient-free part, if that exists
    let mut alias: HashMap<Id, Id> = HashMap::new();
    let children = |id: Id, alias: &mut HashMap<Id, Id>| -> Vec<Id> {
        if let Node::Mul(f) = arena.node(id) {
            if f.len() >= 3 && arena.as_num(f[0]).is_some() {
                if let Some(rest) = arena.lookup(&Node::Mul(f[1..].into())) {
                    alias.insert(id, rest);
                    return vec![rest];
                }
            }
        }
        arena.node(id).children().to_vec()
    };
    // post-order DFS: a valid evaluation order for the effective dependencies
    let mut order: Vec<Id> = Vec::new();
    let mut state: HashMap<Id, u8> = HashMap::new();
    let mut kids: HashMap<Id, Vec<Id>> = HashMap::new();
    for &o in outputs {
        let mut stack: Vec<(Id, bool)> = vec![(o, false)];
        while let Some((id, done)) = stack.pop() {
            if done {
                state.insert(id, 2);
                order.push(id);
                continue;
            }
            if state.contains_key(&id) {
                continue;
            }
            state.insert(id, 1);
            let c = children(id, &mut alias);
            stack.push((id, true));
            for &k in c.iter().rev() {
                if !state.contains_key(&k) {
                    stack.push((k, false));
                }
            }
            kids.insert(id, c);
        }
    }
    Schedule { order, kids, alias }
}

/// Above this many shared intermediates a body uses a scratch array (see [`lower`]).
pub const FLAT_THRESHOLD: usize = 300;

/// Lowers `outputs`; `leaf` spells each variable.
///
/// A product with a constant coefficient, `c·x·y`, is emitted as `c * t` when the product `x·y`
/// itself is needed elsewhere (negations of shared products cost nothing).
pub fn lower(
    arena: &Arena,
    outputs: &[Id],
    leaf: &dyn Fn(Var) -> TokenStream,
    flavor: &Flavor,
) -> Lowered {
    let Schedule { order, kids, alias } = schedule(arena, outputs);
    let mut uses: HashMap<Id, usize> = HashMap::new();
    for id in &order {
        for &c in &kids[id] {
            *uses.entry(c).or_insert(0) += 1;
        }
    }
    for &o in outputs {
        *uses.entry(o).or_insert(0) += 1;
    }
    let mut l = Lowerer {
        arena,
        leaf,
        names: HashMap::new(),
        stmts: Vec::new(),
        counter: 0,
        alias,
        flavor,
    };
    // Very long bodies keep their intermediates in one scratch array instead of thousands of
    // nested `let` scopes (which debug-info generation recurses through); release builds turn
    // the constant-indexed array back into registers.
    let binds = order
        .iter()
        .filter(|&&id| {
            !matches!(arena.node(id), Node::Num(_) | Node::Var(_))
                && uses.get(&id).copied().unwrap_or(0) >= 2
        })
        .count();
    let flat = binds > FLAT_THRESHOLD;
    // sin/cos pairs of the same argument
    let mut pairs: HashMap<Id, (Option<Id>, Option<Id>)> = HashMap::new();
    for &id in &order {
        match arena.node(id) {
            Node::Sin(x) => pairs.entry(*x).or_default().0 = Some(id),
            Node::Cos(x) => pairs.entry(*x).or_default().1 = Some(id),
            _ => {}
        }
    }
    for &id in &order {
        let node = arena.node(id);
        let bind = match node {
            Node::Num(_) | Node::Var(_) => false,
            Node::Sin(_) | Node::Cos(_) | Node::Sqrt(_) | Node::Recip(_) => true,
            _ => uses.get(&id).copied().unwrap_or(0) >= 2,
        };
        if !bind || l.names.contains_key(&id) {
            continue;
        }
        if let Node::Sin(x) | Node::Cos(x) = node {
            let (s, c) = pairs.get(x).copied().unwrap_or((None, None));
            let (sn, cn) = l.trig_names(*x);
            let arg = l.expr(*x, Prec::Sum);
            let sc = l.flavor.sin_cos.clone();
            match (s, c) {
                (Some(s), Some(c)) => {
                    l.stmts.push(quote! { let (#sn, #cn) = #sc(#arg); });
                    l.names.insert(s, quote! { #sn });
                    l.names.insert(c, quote! { #cn });
                }
                (Some(s), None) => {
                    l.stmts.push(quote! { let #sn = #sc(#arg).0; });
                    l.names.insert(s, quote! { #sn });
                }
                (_, _) => {
                    l.stmts.push(quote! { let #cn = #sc(#arg).1; });
                    l.names.insert(id, quote! { #cn });
                }
            }
            continue;
        }
        let e = l.expr_node(id, Prec::Sum);
        let k = l.counter;
        l.counter += 1;
        if flat {
            let i = Literal::usize_unsuffixed(k);
            l.stmts.push(quote! { x[#i] = #e; });
            l.names.insert(id, quote! { x[#i] });
        } else {
            let name = Ident::new(&format!("x{k}"), Span::call_site());
            l.stmts.push(quote! { let #name = #e; });
            l.names.insert(id, quote! { #name });
        }
    }
    let outs = outputs.iter().map(|&o| l.expr(o, Prec::Sum)).collect();
    let mut stmts = l.stmts;
    if flat {
        let n = Literal::usize_unsuffixed(l.counter.max(1));
        let t = &flavor.t;
        stmts.insert(0, quote! { let mut x: [#t; #n] = [0.0; #n]; });
    }
    Lowered {
        stmts,
        outputs: outs,
    }
}

struct Lowerer<'a> {
    arena: &'a Arena,
    leaf: &'a dyn Fn(Var) -> TokenStream,
    names: HashMap<Id, TokenStream>,
    stmts: Vec<TokenStream>,
    counter: usize,
    /// Coefficient products emitted as `c * rest`.
    alias: HashMap<Id, Id>,
    flavor: &'a Flavor,
}

impl Lowerer<'_> {
    fn trig_names(&mut self, x: Id) -> (Ident, Ident) {
        if let Node::Var(Var::Q(i)) = self.arena.node(x) {
            let k = i + 1;
            return (
                Ident::new(&format!("s{k}"), Span::call_site()),
                Ident::new(&format!("c{k}"), Span::call_site()),
            );
        }
        let n = self.counter;
        self.counter += 1;
        (
            Ident::new(&format!("s_{n}"), Span::call_site()),
            Ident::new(&format!("c_{n}"), Span::call_site()),
        )
    }

    /// The expression for `id` in a context of precedence `ctx` (parenthesized if weaker).
    fn expr(&mut self, id: Id, ctx: Prec) -> TokenStream {
        if let Some(n) = self.names.get(&id) {
            return n.clone();
        }
        self.expr_node(id, ctx)
    }

    fn expr_node(&mut self, id: Id, ctx: Prec) -> TokenStream {
        let (ts, p) = self.build(id);
        if p < ctx {
            quote! { (#ts) }
        } else {
            ts
        }
    }

    fn build(&mut self, id: Id) -> (TokenStream, Prec) {
        match self.arena.node(id).clone() {
            Node::Num(n) => {
                let v = n.to_f64();
                if v < 0.0 {
                    let lit = float_lit(-v);
                    (quote! { -#lit }, Prec::Unary)
                } else {
                    (float_lit(v), Prec::Atom)
                }
            }
            Node::Var(v) => ((self.leaf)(v), Prec::Atom),
            Node::Add(terms) => {
                let mut out = TokenStream::new();
                // positive terms first reads better: keep canonical order but start with a positive one
                let mut items: Vec<(bool, TokenStream)> =
                    terms.iter().map(|&t| self.signed(t)).collect();
                if let Some(k) = items.iter().position(|(neg, _)| !neg) {
                    let first = items.remove(k);
                    items.insert(0, first);
                }
                for (k, (neg, ts)) in items.into_iter().enumerate() {
                    if k == 0 {
                        if neg {
                            out.extend(quote! { -#ts });
                        } else {
                            out.extend(ts);
                        }
                    } else if neg {
                        out.extend(quote! { - #ts });
                    } else {
                        out.extend(quote! { + #ts });
                    }
                }
                (out, Prec::Sum)
            }
            Node::Mul(_) => {
                let (neg, ts) = self.signed(id);
                if neg {
                    (quote! { -#ts }, Prec::Unary)
                } else {
                    (ts, Prec::Product)
                }
            }
            Node::Sin(x) => {
                let a = self.expr(x, Prec::Sum);
                let f = &self.flavor.sin_cos;
                (quote! { #f(#a).0 }, Prec::Atom)
            }
            Node::Cos(x) => {
                let a = self.expr(x, Prec::Sum);
                let f = &self.flavor.sin_cos;
                (quote! { #f(#a).1 }, Prec::Atom)
            }
            Node::Sqrt(x) => {
                let a = self.expr(x, Prec::Sum);
                let f = &self.flavor.sqrt;
                (quote! { #f(#a) }, Prec::Atom)
            }
            Node::Recip(x) => {
                let a = self.expr(x, Prec::Unary);
                (quote! { 1.0 / #a }, Prec::Product)
            }
            Node::Sign(x) => {
                let a = self.expr(x, Prec::Sum);
                let f = &self.flavor.sign;
                (quote! { #f(#a) }, Prec::Atom)
            }
        }
    }

    /// A term without its sign, in product precedence: `(negative?, tokens)`.
    fn signed(&mut self, id: Id) -> (bool, TokenStream) {
        if self.names.contains_key(&id) {
            return (false, self.expr(id, Prec::Product));
        }
        match self.arena.node(id).clone() {
            Node::Num(n) if n.is_negative() => (true, float_lit(-n.to_f64())),
            Node::Mul(f)
                if self
                    .alias
                    .get(&id)
                    .is_some_and(|r| self.names.contains_key(r)) =>
            {
                let rest = self.alias[&id];
                let c = self.arena.as_num(f[0]).unwrap_or(Number::one());
                let r = self.expr(rest, Prec::Product);
                let (neg, c) = if c.is_negative() {
                    (true, c.neg())
                } else {
                    (false, c)
                };
                if c.is_one() {
                    (neg, r)
                } else {
                    let lit = float_lit(c.to_f64());
                    (neg, quote! { #lit * #r })
                }
            }
            Node::Mul(f) => {
                let mut neg = false;
                let mut num: Vec<TokenStream> = Vec::new();
                let mut den: Vec<TokenStream> = Vec::new();
                for &x in f.iter() {
                    match self.arena.node(x).clone() {
                        Node::Num(c) => {
                            let c = if c.is_negative() {
                                neg = true;
                                c.neg()
                            } else {
                                c
                            };
                            if !c.is_one() {
                                num.push(float_lit(c.to_f64()));
                            }
                        }
                        Node::Recip(y) if !self.names.contains_key(&x) => {
                            den.push(self.expr(y, Prec::Unary))
                        }
                        _ => num.push(self.expr(x, Prec::Product)),
                    }
                }
                let mut ts = TokenStream::new();
                if num.is_empty() {
                    ts.extend(quote! { 1.0 });
                }
                for (k, t) in num.into_iter().enumerate() {
                    if k > 0 {
                        ts.extend(quote! { * });
                    }
                    ts.extend(t);
                }
                for t in den {
                    ts.extend(quote! { / #t });
                }
                (neg, ts)
            }
            _ => (false, self.expr(id, Prec::Product)),
        }
    }
}

/// An `f64` literal (always with a decimal point or exponent).
pub fn float_lit(v: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(v);
    quote! { #lit }
}

/// A literal for a constant (used in tables of nominal values).
pub fn number_lit(n: Number) -> TokenStream {
    let v = n.to_f64();
    if v < 0.0 {
        let l = float_lit(-v);
        quote! { -#l }
    } else {
        float_lit(v)
    }
}
