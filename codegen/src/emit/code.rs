//! Lowering expressions to straight-line Rust: every shared or costly node becomes one `let`
//! (common-subexpression elimination is free on a hash-consed DAG), single-use nodes are inlined,
//! sines and cosines of the same angle are computed together with `sin_cos`, and operator
//! precedence is handled here so the printed code carries no redundant parentheses.

use crate::expr::{Arena, Id, Node, Number, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use std::collections::HashMap;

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

/// Lowers `outputs`; `leaf` spells each variable.
pub fn lower(arena: &Arena, outputs: &[Id], leaf: &dyn Fn(Var) -> TokenStream) -> Lowered {
    let order = arena.reachable(outputs);
    let mut uses: HashMap<Id, usize> = HashMap::new();
    for &id in &order {
        for &c in arena.node(id).children() {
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
    };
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
            if let Some(&(Some(s), Some(c))) = pairs.get(x) {
                let (sn, cn) = l.trig_names(*x);
                let arg = l.expr(*x, Prec::Atom);
                l.stmts.push(quote! { let (#sn, #cn) = #arg.sin_cos(); });
                l.names.insert(s, sn);
                l.names.insert(c, cn);
                continue;
            }
        }
        let name = match node {
            Node::Sin(x) => l.trig_names(*x).0,
            Node::Cos(x) => l.trig_names(*x).1,
            _ => l.fresh(),
        };
        let e = l.expr_node(id, Prec::Sum);
        l.stmts.push(quote! { let #name = #e; });
        l.names.insert(id, name);
    }
    let outs = outputs.iter().map(|&o| l.expr(o, Prec::Sum)).collect();
    Lowered {
        stmts: l.stmts,
        outputs: outs,
    }
}

struct Lowerer<'a> {
    arena: &'a Arena,
    leaf: &'a dyn Fn(Var) -> TokenStream,
    names: HashMap<Id, Ident>,
    stmts: Vec<TokenStream>,
    counter: usize,
}

impl Lowerer<'_> {
    fn fresh(&mut self) -> Ident {
        let n = Ident::new(&format!("x{}", self.counter), Span::call_site());
        self.counter += 1;
        n
    }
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
            return quote! { #n };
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
                let a = self.expr(x, Prec::Atom);
                (quote! { #a.sin() }, Prec::Atom)
            }
            Node::Cos(x) => {
                let a = self.expr(x, Prec::Atom);
                (quote! { #a.cos() }, Prec::Atom)
            }
            Node::Sqrt(x) => {
                let a = self.expr(x, Prec::Atom);
                (quote! { #a.sqrt() }, Prec::Atom)
            }
            Node::Recip(x) => {
                let a = self.expr(x, Prec::Unary);
                (quote! { 1.0 / #a }, Prec::Product)
            }
            Node::Sign(x) => {
                let a = self.expr(x, Prec::Sum);
                (quote! { ::robodyn::model::sign(#a) }, Prec::Atom)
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
