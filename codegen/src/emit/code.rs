//! Lowering expressions to straight-line Rust: every shared or costly node becomes one `let`
//! (common-subexpression elimination is free on a hash-consed DAG), single-use nodes are inlined,
//! sines and cosines of the same angle are computed together with `sin_cos`, and operator
//! precedence is handled here so the printed code carries no redundant parentheses.

use super::straight_line::{Op, Slot, StraightLine, Term};
use crate::expr::{Arena, Id, Number, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use rustc_hash::FxHashMap as HashMap;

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
    /// A function `[T; N] -> [(sin, cos); N]` for several angles at once (`None`: one call each).
    pub sin_cos_n: Option<TokenStream>,
    /// A function `(a, b, c) -> a·b + c` that fuses where the target can (`None`: plain `a * b + c`).
    pub mul_add: Option<TokenStream>,
    /// `use` items that bring the runtime's elementary functions into a generated module.
    pub prelude: TokenStream,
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
            (false, false) => (quote! { sin_cos }, quote! { f64::sqrt }),
            (true, false) => (quote! { f32::sin_cos }, quote! { f32::sqrt }),
            (false, true) => (quote! { ::libm::sincos }, quote! { ::libm::sqrt }),
            (true, true) => (quote! { ::libm::sincosf }, quote! { ::libm::sqrtf }),
        };
        let sign = if !float32 && !no_std {
            quote! { ::robodyn::model::sign }
        } else {
            quote! { sign }
        };
        let mul_add = match (float32, no_std) {
            (false, false) => Some(quote! { mul_add }),
            (true, false) => Some(quote! { mul_add_f32 }),
            (_, true) => None,
        };
        let sin_cos_n = (!float32 && !no_std).then(|| quote! { sin_cos_n });
        let prelude = match (float32, no_std) {
            (false, false) => quote! {
                #[allow(unused_imports)]
                use ::robodyn::math::{mul_add, sin_cos, sin_cos_n};
            },
            (true, false) => quote! {
                #[allow(unused_imports)]
                use ::robodyn::math::mul_add_f32;
            },
            (_, true) => quote! {},
        };
        Flavor {
            t,
            na,
            sin_cos,
            sin_cos_n,
            sign,
            sqrt,
            mul_add,
            prelude,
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

/// A factor of a product being printed: a constant or a slot.
enum Piece {
    Lit(f64),
    Slot(Slot),
}

#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Sum,
    Product,
    Unary,
    Atom,
}

/// Above this many shared intermediates a body uses a scratch array (see [`lower`]).
pub const FLAT_THRESHOLD: usize = 300;

/// The longest chain of dependent `mul_add`s in one sum (see `fused_sum`).
pub const FMA_CHAIN: usize = 8;

/// Lowers `outputs`; `leaf` spells each variable. The expressions first become an optimized
/// [`StraightLine`] program (shared partial sums and products, shared weights and factors).
pub fn lower(
    arena: &Arena,
    outputs: &[Id],
    leaf: &dyn Fn(Var) -> TokenStream,
    flavor: &Flavor,
) -> Lowered {
    let prog = StraightLine::new(arena, outputs);
    let order = prog.order();
    let uses = prog.uses(&order);
    let ready = prog.ready_times(&order);
    let mut l = Lowerer {
        prog: &prog,
        ready,
        leaf,
        names: HashMap::default(),
        stmts: Vec::new(),
        counter: 0,
        flavor,
        angle_sep: if prog
            .ops
            .iter()
            .any(|op| matches!(op, Op::Var(Var::Q(i)) if *i >= 9))
        {
            "_"
        } else {
            ""
        },
    };
    let bound = |s: Slot| match &prog.ops[s] {
        Op::Num(_) | Op::Var(_) => false,
        Op::Sin(_) | Op::Cos(_) | Op::Sqrt(_) | Op::Recip(_) => true,
        _ => uses[s] >= 2,
    };
    // Very long bodies keep their intermediates in one scratch array instead of thousands of
    // nested `let` scopes (which debug-info generation recurses through); release builds turn
    // the constant-indexed array back into registers.
    let binds = order
        .iter()
        .filter(|&&s| bound(s) && !matches!(prog.ops[s], Op::Sin(_) | Op::Cos(_)))
        .count();
    let flat = binds > FLAT_THRESHOLD;
    // sin/cos pairs of the same argument
    let mut pairs: HashMap<Slot, (Option<Slot>, Option<Slot>)> = HashMap::default();
    for &s in &order {
        match prog.ops[s] {
            Op::Sin(x) => pairs.entry(x).or_default().0 = Some(s),
            Op::Cos(x) => pairs.entry(x).or_default().1 = Some(s),
            _ => {}
        }
    }
    // the sines and cosines of the coordinates, all in one call where the flavour batches them
    if let Some(batch) = flavor.sin_cos_n.clone() {
        let mut args: Vec<Slot> = Vec::new();
        for &s in &order {
            if let Op::Sin(x) | Op::Cos(x) = prog.ops[s] {
                let batched = matches!(prog.ops[x], Op::Var(_)) || angle_sum(&prog, x).is_some();
                if batched && !args.contains(&x) {
                    args.push(x);
                }
            }
        }
        // single coordinates in coordinate order, then merged angles (reads better; the slots
        // of distinct angles are distinct)
        args.sort_by_key(|&x| match prog.ops[x] {
            Op::Var(v) => (false, Some(v), None),
            _ => (true, None, angle_sum(&prog, x)),
        });
        if args.len() >= 2 {
            // a merged angle used elsewhere too gets its own name first
            for &x in &args {
                let (si, co) = pairs.get(&x).copied().unwrap_or((None, None));
                let trig_uses = usize::from(si.is_some()) + usize::from(co.is_some());
                if matches!(prog.ops[x], Op::Add(_)) && uses[x] > trig_uses {
                    l.bind(x, flat);
                }
            }
            let mut pats = Vec::new();
            let mut vals = Vec::new();
            for &x in &args {
                let (si, co) = pairs.get(&x).copied().unwrap_or((None, None));
                let (sn, cn) = l.trig_names(x);
                let sp = match si {
                    Some(si) => {
                        l.names.insert(si, quote! { #sn });
                        quote! { #sn }
                    }
                    None => quote! { _ },
                };
                let cp = match co {
                    Some(co) => {
                        l.names.insert(co, quote! { #cn });
                        quote! { #cn }
                    }
                    None => quote! { _ },
                };
                pats.push(quote! { (#sp, #cp) });
                let v = l.expr(x, Prec::Sum);
                // a merged angle used only here is spelled out in the call, once
                l.names.entry(x).or_insert_with(|| v.clone());
                vals.push(v);
            }
            l.stmts
                .push(quote! { let [#(#pats),*] = #batch([#(#vals),*]); });
        }
    }
    for &s in &order {
        if !bound(s) || l.names.contains_key(&s) {
            continue;
        }
        if let Op::Sin(x) | Op::Cos(x) = prog.ops[s] {
            let (sn_slot, cn_slot) = pairs.get(&x).copied().unwrap_or((None, None));
            let (sn, cn) = l.trig_names(x);
            let arg = l.expr(x, Prec::Sum);
            let sc = l.flavor.sin_cos.clone();
            match (sn_slot, cn_slot) {
                (Some(si), Some(co)) => {
                    l.stmts.push(quote! { let (#sn, #cn) = #sc(#arg); });
                    l.names.insert(si, quote! { #sn });
                    l.names.insert(co, quote! { #cn });
                }
                (Some(si), None) => {
                    l.stmts.push(quote! { let #sn = #sc(#arg).0; });
                    l.names.insert(si, quote! { #sn });
                }
                (_, _) => {
                    l.stmts.push(quote! { let #cn = #sc(#arg).1; });
                    l.names.insert(s, quote! { #cn });
                }
            }
            continue;
        }
        l.bind(s, flat);
    }
    let outs = prog.outputs.iter().map(|&o| l.expr(o, Prec::Sum)).collect();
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

/// The coordinates of an angle that is one coordinate `q_i` or a sum `q_i + q_j + …` of them
/// (a merged angle of parallel axes, possibly written with a shared partial sum), in increasing
/// order; `None` for any other angle.
fn angle_sum(prog: &StraightLine, x: Slot) -> Option<Vec<u32>> {
    match &prog.ops[x] {
        Op::Var(Var::Q(i)) => Some(vec![*i]),
        Op::Add(terms) => {
            let mut idx = Vec::with_capacity(terms.len());
            for t in terms {
                if t.coef != Number::one() {
                    return None;
                }
                idx.extend(angle_sum(prog, t.slot)?);
            }
            idx.sort_unstable();
            Some(idx)
        }
        _ => None,
    }
}

struct Lowerer<'a> {
    prog: &'a StraightLine,
    /// When each slot's value is ready ([`StraightLine::ready_times`]).
    ready: Vec<u32>,
    leaf: &'a dyn Fn(Var) -> TokenStream,
    names: HashMap<Slot, TokenStream>,
    stmts: Vec<TokenStream>,
    counter: usize,
    flavor: &'a Flavor,
    /// Separator of coordinate numbers in the names of merged angles: `s23`, or `s2_3` once a
    /// coordinate number of the function has two digits.
    angle_sep: &'static str,
}

impl Lowerer<'_> {
    /// Binds slot `s` to the next intermediate (`let xK = …;` or `x[K] = …;` when `flat`).
    fn bind(&mut self, s: Slot, flat: bool) {
        let e = self.expr_node(s, Prec::Sum);
        let k = self.counter;
        self.counter += 1;
        if flat {
            let i = Literal::usize_unsuffixed(k);
            self.stmts.push(quote! { x[#i] = #e; });
            self.names.insert(s, quote! { x[#i] });
        } else {
            let name = Ident::new(&format!("x{k}"), Span::call_site());
            self.stmts.push(quote! { let #name = #e; });
            self.names.insert(s, quote! { #name });
        }
    }

    /// `s2`/`c2` for `q[1]`, `s23`/`c23` for `q[1] + q[2]` (`s2_3` once a coordinate number has
    /// two digits), `s_K`/`c_K` for any other angle.
    fn trig_names(&mut self, x: Slot) -> (Ident, Ident) {
        if let Some(idx) = angle_sum(self.prog, x) {
            let k: Vec<String> = idx.iter().map(|i| (i + 1).to_string()).collect();
            let k = k.join(self.angle_sep);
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

    /// The expression for slot `s` in a context of precedence `ctx` (parenthesized if weaker).
    fn expr(&mut self, s: Slot, ctx: Prec) -> TokenStream {
        if let Some(n) = self.names.get(&s) {
            return n.clone();
        }
        self.expr_node(s, ctx)
    }

    fn expr_node(&mut self, s: Slot, ctx: Prec) -> TokenStream {
        let (ts, p) = self.build(s);
        if p < ctx {
            quote! { (#ts) }
        } else {
            ts
        }
    }

    fn build(&mut self, s: Slot) -> (TokenStream, Prec) {
        let prog = self.prog;
        match &prog.ops[s] {
            Op::Num(n) => {
                let v = n.to_f64();
                if v < 0.0 {
                    let lit = float_lit(-v);
                    (quote! { -#lit }, Prec::Unary)
                } else {
                    (float_lit(v), Prec::Atom)
                }
            }
            Op::Var(v) => ((self.leaf)(*v), Prec::Atom),
            Op::Add(terms) => {
                // earliest operands first, so the latest one enters last
                let mut terms = terms.clone();
                terms.sort_by_key(|t| self.ready[t.slot]);
                let terms = &terms;
                if let Some(fma) = self.flavor.mul_add.clone() {
                    if let Some(r) = self.fused_sum(terms, &fma) {
                        return r;
                    }
                }
                let items: Vec<(bool, TokenStream)> =
                    terms.iter().map(|t| self.term(t.coef, t.slot)).collect();
                (signed_sum(items), Prec::Sum)
            }
            Op::Mul(c, f) => {
                let (neg, ts) = self.product(*c, f);
                if neg {
                    (negated(ts), Prec::Unary)
                } else {
                    (ts, Prec::Product)
                }
            }
            Op::Sin(x) => {
                let a = self.expr(*x, Prec::Sum);
                let f = &self.flavor.sin_cos;
                (quote! { #f(#a).0 }, Prec::Atom)
            }
            Op::Cos(x) => {
                let a = self.expr(*x, Prec::Sum);
                let f = &self.flavor.sin_cos;
                (quote! { #f(#a).1 }, Prec::Atom)
            }
            Op::Sqrt(x) => {
                let a = self.expr(*x, Prec::Sum);
                let f = &self.flavor.sqrt;
                (quote! { #f(#a) }, Prec::Atom)
            }
            Op::Recip(x) => {
                let a = self.expr(*x, Prec::Unary);
                (quote! { 1.0 / #a }, Prec::Product)
            }
            Op::Sign(x) => {
                let a = self.expr(*x, Prec::Sum);
                let f = &self.flavor.sign;
                (quote! { #f(#a) }, Prec::Atom)
            }
        }
    }

    /// A sum with product terms as nested fused multiply-adds: the other terms are summed
    /// first, then each product is added with one `mul_add(a, b, acc)`. Long sums are cut into
    /// chains of at most [`FMA_CHAIN`] products added together at the end: the chains are
    /// independent (the CPU overlaps them instead of waiting on each FMA's latency) and the
    /// formatted source stays shallow. `None` if no term is a product.
    fn fused_sum(&mut self, terms: &[Term], fma: &TokenStream) -> Option<(TokenStream, Prec)> {
        let mut prods: Vec<(bool, Vec<Piece>, Slot)> = Vec::new();
        let mut rest: Vec<&Term> = Vec::new();
        for t in terms {
            match self.split_product(t) {
                Some(p) => prods.push(p),
                None => rest.push(t),
            }
        }
        if prods.is_empty() {
            return None;
        }
        let plain: Vec<(bool, TokenStream)> = match rest.as_slice() {
            // a lone unit term is a whole argument: no parentheses
            [t] if t.coef.is_one() => vec![(false, self.expr(t.slot, Prec::Sum))],
            _ => rest.iter().map(|t| self.term(t.coef, t.slot)).collect(),
        };
        let mut start = if plain.is_empty() {
            None
        } else {
            Some(signed_sum(plain))
        };
        let mut chains = Vec::new();
        let mut prods = prods.into_iter().peekable();
        while prods.peek().is_some() {
            let chunk: Vec<_> = prods.by_ref().take(FMA_CHAIN).collect();
            chains.push(self.fma_chain(start.take(), chunk, fma));
        }
        if chains.len() == 1 {
            return chains.pop().map(|c| (c, Prec::Atom));
        }
        Some((quote! { #(#chains)+* }, Prec::Sum))
    }

    /// One chain of `mul_add`s adding `prods` to `start` (or to the first product).
    fn fma_chain(
        &mut self,
        start: Option<TokenStream>,
        mut prods: Vec<(bool, Vec<Piece>, Slot)>,
        fma: &TokenStream,
    ) -> TokenStream {
        let mut acc = match start {
            Some(s) => s,
            None => {
                let (neg, x, y) = prods.remove(0);
                let x = self.pieces(&x, Prec::Product);
                let y = self.expr(y, Prec::Product);
                if neg {
                    let x = negated(x);
                    quote! { #x * #y }
                } else {
                    quote! { #x * #y }
                }
            }
        };
        for (neg, x, y) in prods {
            let y = self.expr(y, Prec::Sum);
            let lead = match x.first() {
                Some(Piece::Lit(v)) => Some(*v),
                _ => None,
            };
            acc = if let (true, Some(v)) = (neg, lead) {
                // a negative constant factor is written as a negative literal
                let mut x = x;
                x[0] = Piece::Lit(-v);
                let x = self.pieces(&x, Prec::Sum);
                quote! { #fma(#x, #y, #acc) }
            } else if neg {
                let x = negated(self.pieces(&x, Prec::Unary));
                quote! { #fma(#x, #y, #acc) }
            } else {
                let x = self.pieces(&x, Prec::Sum);
                quote! { #fma(#x, #y, #acc) }
            };
        }
        acc
    }

    /// A term of a sum as `(negative?, a, b)` with `|term| = a·b`, `a` a product of pieces,
    /// when it is a product computed in place (not a named value, no division).
    fn split_product(&mut self, t: &Term) -> Option<(bool, Vec<Piece>, Slot)> {
        if self.prog.is_one(t.slot) {
            return None;
        }
        let neg_c = t.coef.is_negative();
        let c = if neg_c { t.coef.neg() } else { t.coef };
        match &self.prog.ops[t.slot] {
            Op::Mul(k, f) if !self.names.contains_key(&t.slot) => {
                if f.iter().any(|x| matches!(self.prog.ops[*x], Op::Recip(_))) {
                    return None;
                }
                let neg_k = k.is_negative();
                let w = c.mul(if neg_k { k.neg() } else { *k });
                let (last, rest) = f.split_last()?;
                if w.is_one() && rest.is_empty() {
                    return None;
                }
                let mut a: Vec<Piece> = Vec::new();
                if !w.is_one() {
                    a.push(Piece::Lit(w.to_f64()));
                }
                a.extend(rest.iter().map(|&x| Piece::Slot(x)));
                Some((neg_c != neg_k, a, *last))
            }
            _ if !c.is_one() => Some((neg_c, vec![Piece::Lit(c.to_f64())], t.slot)),
            _ => None,
        }
    }

    /// A product of pieces in a context of precedence `ctx`.
    fn pieces(&mut self, p: &[Piece], ctx: Prec) -> TokenStream {
        if let [Piece::Slot(x)] = p {
            return self.expr(*x, ctx);
        }
        let mut ts = TokenStream::new();
        for (i, piece) in p.iter().enumerate() {
            if i > 0 {
                ts.extend(quote! { * });
            }
            ts.extend(match piece {
                Piece::Lit(v) => float_lit(*v),
                Piece::Slot(x) => self.expr(*x, Prec::Product),
            });
        }
        if Prec::Product < ctx {
            quote! { (#ts) }
        } else {
            ts
        }
    }

    /// A term `c·x` of a sum without its sign, in product precedence: `(negative?, tokens)`.
    fn term(&mut self, c: Number, s: Slot) -> (bool, TokenStream) {
        let neg = c.is_negative();
        let c = if neg { c.neg() } else { c };
        if self.prog.is_one(s) {
            return (neg, float_lit(c.to_f64()));
        }
        if self.names.contains_key(&s) || !matches!(self.prog.ops[s], Op::Mul(..)) {
            let x = self.expr(s, Prec::Product);
            return if c.is_one() {
                (neg, x)
            } else {
                let lit = float_lit(c.to_f64());
                (neg, quote! { #lit * #x })
            };
        }
        let Op::Mul(k, f) = &self.prog.ops[s] else {
            unreachable!("checked above")
        };
        let (n2, ts) = self.product(*k, f);
        if c.is_one() {
            (neg != n2, ts)
        } else {
            let lit = float_lit(c.to_f64());
            (neg != n2, quote! { #lit * #ts })
        }
    }

    /// `c · Π f` without its sign: `(negative?, tokens)`; unnamed reciprocals become divisions.
    fn product(&mut self, c: Number, f: &[Slot]) -> (bool, TokenStream) {
        let mut neg = c.is_negative();
        let c = if neg { c.neg() } else { c };
        let mut num: Vec<TokenStream> = Vec::new();
        let mut den: Vec<TokenStream> = Vec::new();
        if !c.is_one() {
            num.push(float_lit(c.to_f64()));
        }
        for &x in f {
            match &self.prog.ops[x] {
                Op::Recip(y) if !self.names.contains_key(&x) => {
                    let y = *y;
                    den.push(self.expr(y, Prec::Unary))
                }
                // an inlined product is written in line, its sign given to the whole product
                // (never `--a * b`)
                Op::Mul(k, g) if !self.names.contains_key(&x) => {
                    let (k, g) = (*k, g.clone());
                    let (n2, ts) = self.product(k, &g);
                    neg ^= n2;
                    num.push(ts);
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
}

/// Signed terms joined into a sum, starting with a positive one (it reads better).
fn signed_sum(mut items: Vec<(bool, TokenStream)>) -> TokenStream {
    if let Some(k) = items.iter().position(|(neg, _)| !neg) {
        let first = items.remove(k);
        items.insert(0, first);
    }
    let mut out = TokenStream::new();
    for (k, (neg, ts)) in items.into_iter().enumerate() {
        match (k, neg) {
            (0, true) => out.extend(negated(ts)),
            (0, false) => out.extend(ts),
            (_, true) => match strip_minus(&ts) {
                Some(rest) => out.extend(quote! { + #rest }),
                None => out.extend(quote! { - #ts }),
            },
            (_, false) => out.extend(quote! { + #ts }),
        }
    }
    out
}

/// `ts` without its leading unary minus, if it has one (`-a * b` → `a * b`: the minus binds to
/// the first factor only, so dropping it negates the whole product or power).
fn strip_minus(ts: &TokenStream) -> Option<TokenStream> {
    let mut it = ts.clone().into_iter();
    match it.next() {
        Some(proc_macro2::TokenTree::Punct(p)) if p.as_char() == '-' => Some(it.collect()),
        _ => None,
    }
}

/// `-ts`, written without a double minus when `ts` already starts with one.
fn negated(ts: TokenStream) -> TokenStream {
    match strip_minus(&ts) {
        Some(rest) => rest,
        None => quote! { -#ts },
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
