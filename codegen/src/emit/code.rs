//! Lowering expressions to straight-line Rust: every shared or costly node becomes one `let`
//! (common-subexpression elimination is free on a hash-consed DAG), single-use nodes are inlined,
//! sines and cosines of the same angle are computed together with `sin_cos`, and operator
//! precedence is handled here so the printed code carries no redundant parentheses.
//!
//! Statements and expressions are built as `syn` trees, shaped exactly as `syn` parses the
//! tokens they print as (`a * b * c` is `(a * b) * c`, `-a * b` is `(-a) * b`), and reach the
//! module either as tokens or, when the flavour carries a [`Splices`] store, as placeholders
//! filled in at formatting (see [`super::splice`]).

use super::prefetch::{Prefetch, Request};
use super::splice::Splices;
use super::straight_line::{Op, Slot, StraightLine, Term};
use crate::expr::{Arena, Id, Number, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{ToTokens, quote};
use rustc_hash::FxHashMap as HashMap;
use syn::{BinOp, Expr};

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
    /// The path's `K::piece`, which runs one piece of a long body as a function of its own
    /// (`None`: bodies stay whole; see [`super::pieces`]). Only for bodies inside a method
    /// generic over the path's arithmetic `K`.
    pub piece: Option<TokenStream>,
    /// `use` items that bring the runtime's elementary functions into a generated module.
    pub prelude: TokenStream,
    /// Where lowered bodies are kept as syntax trees until the module is formatted (`None`:
    /// [`lower`] returns plain tokens).
    pub splices: Option<Splices>,
    /// Programs built ahead in parallel (see [`super::prefetch`]).
    pub prefetch: Prefetch,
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
            piece: None,
            prelude,
            splices: None,
            prefetch: Prefetch::default(),
        }
    }

    /// The same flavour with a fresh [`Splices`] store: what [`lower`] returns is placeholders,
    /// to be filled by [`Splices::file`].
    pub fn spliced(mut self) -> Self {
        self.splices = Some(Splices::default());
        self
    }
}

impl Default for Flavor {
    fn default() -> Self {
        Flavor::new(false, false)
    }
}

/// The body of a generated function: `let` statements, then one expression per output. With a
/// [`Splices`] store in the flavour, the statements after the batched sines and cosines are one
/// placeholder and each output is a placeholder (see [`super::splice`]); quote them as they are.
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

/// The widest expression (in printed characters, estimated) that lowering nests inside a call's
/// argument list or parentheses; a wider one gets its own intermediate first. Deeply nested
/// expressions are what makes formatted source large: each level of a broken call is one more
/// indentation on every line below it, so a chain nested hundreds deep grows with the square
/// of its length. The bound is loose on purpose: every extra intermediate is one more store and
/// load for the compiler to promote (at 60 characters a random 6-joint chain's module built 20 %
/// slower in release; at 300 as fast as without the bound, and 12 % smaller).
pub const NEST_WIDTH: usize = 300;

/// The statement `let name = e;`, built directly (parsing it from tokens costs more).
pub(crate) fn let_stmt(name: Ident, e: Box<Expr>) -> syn::Stmt {
    syn::Stmt::Local(syn::Local {
        attrs: Vec::new(),
        let_token: Default::default(),
        pat: syn::Pat::Ident(syn::PatIdent {
            attrs: Vec::new(),
            by_ref: None,
            mutability: None,
            ident: name,
            subpat: None,
        }),
        init: Some(syn::LocalInit {
            eq_token: Default::default(),
            expr: e,
            diverge: None,
        }),
        semi_token: Default::default(),
    })
}

/// Lowers `outputs`; `leaf` spells each variable. The expressions first become an optimized
/// [`StraightLine`] program (shared partial sums and products, shared weights and factors).
pub fn lower(
    arena: &Arena,
    outputs: &[Id],
    leaf: &dyn Fn(Var) -> TokenStream,
    flavor: &Flavor,
) -> Lowered {
    lower_into(arena, outputs, leaf, flavor, None).0
}

/// [`lower`], storing each output in its place as soon as it is computed when the body is long
/// (flat, see [`FLAT_THRESHOLD`]) and `places` (one place expression per output, e.g.
/// `out.data.0[j][i]`, into storage that starts zeroed) is given; then the returned `bool` is
/// true and [`Lowered::outputs`] is empty: the statements store every nonzero output (a value
/// read by several outputs, such as both halves of a symmetric matrix, once into each place).
///
/// Why: a long body that returns its outputs in one literal at its end keeps every output alive
/// to the end, which in a body of a thousand intermediates means a store and a load of each on
/// the stack before its store into the result; stored where it is computed, it goes to the
/// result once, and leaves its register at once. The operations and their order are unchanged.
pub fn lower_into(
    arena: &Arena,
    outputs: &[Id],
    leaf: &dyn Fn(Var) -> TokenStream,
    flavor: &Flavor,
    places: Option<&[Expr]>,
) -> (Lowered, bool) {
    let prog = match flavor.prefetch.request(arena, outputs) {
        Request::Recorded => {
            // first pass of a prefetch: only the shape of the result matters
            let l = Lowered {
                stmts: Vec::new(),
                outputs: outputs.iter().map(|_| float_lit(0.0)).collect(),
            };
            return (l, false);
        }
        Request::Ready(p) => p,
        Request::Build => StraightLine::new(arena, outputs),
    };
    let order = prog.order();
    let uses = prog.uses(&order);
    let ready = prog.ready_times(&order);
    let path = |ts: &TokenStream| parse_expr(ts.clone());
    let mut l = Lowerer {
        prog: &prog,
        ready,
        leaf,
        leaves: HashMap::default(),
        names: HashMap::default(),
        head: Vec::new(),
        stmts: Vec::new(),
        counter: 0,
        flat: false,
        fns: Fns {
            sin_cos: path(&flavor.sin_cos),
            sign: path(&flavor.sign),
            sqrt: path(&flavor.sqrt),
            mul_add: flavor.mul_add.as_ref().map(path),
        },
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
    l.flat = flat;
    // outputs stored where they are computed: the output indices of each computed slot
    debug_assert!(places.is_none_or(|p| p.len() == prog.outputs.len()));
    let places = places.filter(|_| flat);
    let mut at: HashMap<Slot, Vec<usize>> = HashMap::default();
    if places.is_some() {
        for (k, &o) in prog.outputs.iter().enumerate() {
            if !matches!(
                prog.ops[o],
                Op::Num(_) | Op::Var(_) | Op::Sin(_) | Op::Cos(_)
            ) {
                at.entry(o).or_default().push(k);
            }
        }
    }
    let mut stored = vec![false; prog.outputs.len()];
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
                    l.bind(x);
                }
            }
            let mut pats = Vec::new();
            let mut vals = Vec::new();
            for &x in &args {
                let (si, co) = pairs.get(&x).copied().unwrap_or((None, None));
                let (sn, cn) = l.trig_names(x);
                let sp = match si {
                    Some(si) => {
                        l.names.insert(si, ident_expr(&sn));
                        quote! { #sn }
                    }
                    None => quote! { _ },
                };
                let cp = match co {
                    Some(co) => {
                        l.names.insert(co, ident_expr(&cn));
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
            // the call stays in tokens, where the dispatcher looks for it (see `multiversion`),
            // after the merged angles it reads
            l.head
                .extend(l.stmts.drain(..).map(|s| s.to_token_stream()));
            l.head
                .push(quote! { let [#(#pats),*] = #batch([#(#vals),*]); });
        }
    }
    for &s in &order {
        let stores = at.get(&s);
        if !(bound(s) || stores.is_some()) || l.names.contains_key(&s) {
            continue;
        }
        if let (Some(places), Some(ks)) = (places, stores) {
            if uses[s] == 1 {
                // read by this output alone: computed into its place
                let e = l.expr_node(s, Prec::Sum);
                l.assign(places[ks[0]].clone(), e);
                l.names.insert(s, places[ks[0]].clone());
            } else {
                l.bind(s);
                let name = l.names[&s].clone();
                for &k in ks {
                    l.assign(places[k].clone(), name.clone());
                }
            }
            for &k in ks {
                stored[k] = true;
            }
            continue;
        }
        if let Op::Sin(x) | Op::Cos(x) = prog.ops[s] {
            let (sn_slot, cn_slot) = pairs.get(&x).copied().unwrap_or((None, None));
            let (sn, cn) = l.trig_names(x);
            let arg = l.expr(x, Prec::Sum);
            let sc = l.fns.sin_cos.clone();
            let stmt: syn::Stmt = match (sn_slot, cn_slot) {
                (Some(si), Some(co)) => {
                    l.names.insert(si, ident_expr(&sn));
                    l.names.insert(co, ident_expr(&cn));
                    syn::parse_quote! { let (#sn, #cn) = #sc(#arg); }
                }
                (Some(si), None) => {
                    l.names.insert(si, ident_expr(&sn));
                    syn::parse_quote! { let #sn = #sc(#arg).0; }
                }
                (_, _) => {
                    l.names.insert(s, ident_expr(&cn));
                    syn::parse_quote! { let #cn = #sc(#arg).1; }
                }
            };
            l.stmts.push(stmt);
            continue;
        }
        l.bind(s);
    }
    let mut outs: Vec<Expr> = match places {
        Some(places) => {
            // the rest (constants, coordinates, sines and cosines) at the end; zeros stay
            for (k, &o) in prog.outputs.iter().enumerate() {
                let zero = matches!(prog.ops[o], Op::Num(c) if c.to_f64().to_bits() == 0);
                if !stored[k] && !zero {
                    let e = l.expr(o, Prec::Sum);
                    l.assign(places[k].clone(), e);
                }
            }
            Vec::new()
        }
        None => prog.outputs.iter().map(|&o| l.expr(o, Prec::Sum)).collect(),
    };
    let mut head = l.head;
    if let (true, Some(piece)) = (flat, &flavor.piece) {
        // the head's statements (the batched sines and cosines, and the merged angles before
        // them) stay in tokens ahead of the pieces, renumbered with the rest
        let parsed: Result<Vec<syn::Stmt>, _> = head
            .iter()
            .map(|t| syn::parse2::<syn::Stmt>(t.clone()))
            .collect();
        if let Ok(mut all) = parsed {
            let keep = all.len();
            all.append(&mut l.stmts);
            match super::pieces::cut(all, keep, &mut outs, piece) {
                Ok((cut, n)) => {
                    let mut cut = cut.into_iter();
                    head = cut
                        .by_ref()
                        .take(keep)
                        .map(|s| s.to_token_stream())
                        .collect();
                    l.stmts = cut.collect();
                    l.counter = n;
                }
                Err(mut all) => l.stmts = all.split_off(keep),
            }
        }
    }
    if flat {
        let n = Literal::usize_unsuffixed(l.counter.max(1));
        let t = &flavor.t;
        head.insert(0, quote! { let mut x: [#t; #n] = [0.0; #n]; });
    }
    match &flavor.splices {
        Some(sp) => {
            if !l.stmts.is_empty() {
                head.push(sp.stmts(l.stmts));
            }
            let l = Lowered {
                stmts: head,
                outputs: outs.into_iter().map(|e| sp.expr(e)).collect(),
            };
            (l, places.is_some())
        }
        None => {
            head.extend(l.stmts.iter().map(ToTokens::to_token_stream));
            let l = Lowered {
                stmts: head,
                outputs: outs.iter().map(ToTokens::to_token_stream).collect(),
            };
            (l, places.is_some())
        }
    }
}

/// The places of `n` outputs of a matrix with `ncols` columns, listed row by row, in nalgebra's
/// column-major storage `out`: `out.data.0[j][i]` for row `i`, column `j` (a vector has one
/// column).
pub fn places(out: &Ident, n: usize, ncols: usize) -> Vec<Expr> {
    let ncols = ncols.max(1);
    (0..n)
        .map(|k| {
            let (i, j) = (idx_lit(k / ncols), idx_lit(k % ncols));
            syn::parse_quote! { #out.data.0[#j][#i] }
        })
        .collect()
}

/// An unsuffixed index literal.
fn idx_lit(k: usize) -> Literal {
    Literal::usize_unsuffixed(k)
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

/// The flavour's elementary functions as expressions.
struct Fns {
    sin_cos: Expr,
    sign: Expr,
    sqrt: Expr,
    mul_add: Option<Expr>,
}

struct Lowerer<'a> {
    prog: &'a StraightLine,
    /// When each slot's value is ready ([`StraightLine::ready_times`]).
    ready: Vec<u32>,
    leaf: &'a dyn Fn(Var) -> TokenStream,
    /// The spelling of each variable met so far.
    leaves: HashMap<Var, Expr>,
    names: HashMap<Slot, Expr>,
    /// Statements kept as tokens, before the others (the batched sines and cosines).
    head: Vec<TokenStream>,
    stmts: Vec<syn::Stmt>,
    counter: usize,
    /// Intermediates live in one scratch array `x[K]` (see [`FLAT_THRESHOLD`]).
    flat: bool,
    fns: Fns,
    /// Separator of coordinate numbers in the names of merged angles: `s23`, or `s2_3` once a
    /// coordinate number of the function has two digits.
    angle_sep: &'static str,
}

impl Lowerer<'_> {
    /// Binds slot `s` to the next intermediate (`let xK = …;` or `x[K] = …;` when flat).
    fn bind(&mut self, s: Slot) {
        let e = self.expr_node(s, Prec::Sum);
        let place = self.spill(e);
        self.names.insert(s, place);
    }

    /// `e` as the next intermediate: a statement `let xK = e;` (or `x[K] = e;` when flat),
    /// and the name that reads it.
    fn spill(&mut self, e: Expr) -> Expr {
        let k = self.counter;
        self.counter += 1;
        if self.flat {
            let place = scratch(k);
            self.assign(place.clone(), e);
            return place;
        }
        let name = Ident::new(&format!("x{k}"), Span::call_site());
        self.stmts.push(let_stmt(name.clone(), Box::new(e)));
        ident_expr(&name)
    }

    /// The statement `place = e;`.
    fn assign(&mut self, place: Expr, e: Expr) {
        self.stmts.push(syn::Stmt::Expr(
            Expr::Assign(syn::ExprAssign {
                attrs: Vec::new(),
                left: Box::new(place),
                eq_token: Default::default(),
                right: Box::new(e),
            }),
            Some(Default::default()),
        ));
    }

    /// `(e)`, or the name of a new intermediate holding `e` when it is too wide to nest.
    fn parenthesized(&mut self, e: Expr) -> Expr {
        let e = self.nest(e, NEST_WIDTH);
        if is_operand(&e) { e } else { paren(e) }
    }

    /// `e`, or the name of a new intermediate holding it when it is wider than `room` and not
    /// a single operand: what goes inside a call or parentheses stays shallow.
    fn nest(&mut self, e: Expr, room: usize) -> Expr {
        if is_operand(&e) || width(&e, room) <= room {
            e
        } else {
            self.spill(e)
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
    fn expr(&mut self, s: Slot, ctx: Prec) -> Expr {
        if let Some(n) = self.names.get(&s) {
            return n.clone();
        }
        self.expr_node(s, ctx)
    }

    fn expr_node(&mut self, s: Slot, ctx: Prec) -> Expr {
        let (e, p) = self.build(s);
        if p < ctx { self.parenthesized(e) } else { e }
    }

    fn leaf(&mut self, v: Var) -> Expr {
        if let Some(e) = self.leaves.get(&v) {
            return e.clone();
        }
        let e = parse_expr((self.leaf)(v));
        self.leaves.insert(v, e.clone());
        e
    }

    fn build(&mut self, s: Slot) -> (Expr, Prec) {
        let prog = self.prog;
        match &prog.ops[s] {
            Op::Num(n) => {
                let v = n.to_f64();
                if v < 0.0 {
                    (neg(lit(-v)), Prec::Unary)
                } else {
                    (lit(v), Prec::Atom)
                }
            }
            Op::Var(v) => (self.leaf(*v), Prec::Atom),
            Op::Add(terms) => {
                // earliest operands first, so the latest one enters last
                let mut terms = terms.clone();
                terms.sort_by_key(|t| self.ready[t.slot]);
                let terms = &terms;
                if let Some(fma) = self.fns.mul_add.clone() {
                    if let Some(r) = self.fused_sum(terms, &fma) {
                        return r;
                    }
                }
                let items: Vec<(bool, Expr)> =
                    terms.iter().map(|t| self.term(t.coef, t.slot)).collect();
                (signed_sum(items), Prec::Sum)
            }
            Op::Mul(c, f) => {
                let (neg, e) = self.product(*c, f);
                if neg {
                    (negated(e), Prec::Unary)
                } else {
                    (e, Prec::Product)
                }
            }
            Op::Sin(x) => {
                let a = self.expr(*x, Prec::Sum);
                (field(call(&self.fns.sin_cos, vec![a]), 0), Prec::Atom)
            }
            Op::Cos(x) => {
                let a = self.expr(*x, Prec::Sum);
                (field(call(&self.fns.sin_cos, vec![a]), 1), Prec::Atom)
            }
            Op::Sqrt(x) => {
                let a = self.expr(*x, Prec::Sum);
                let a = self.nest(a, NEST_WIDTH);
                (call(&self.fns.sqrt, vec![a]), Prec::Atom)
            }
            Op::Recip(x) => {
                let a = self.expr(*x, Prec::Unary);
                (
                    join(lit(1.0), BinOp::Div(Default::default()), a),
                    Prec::Product,
                )
            }
            Op::Sign(x) => {
                let a = self.expr(*x, Prec::Sum);
                let a = self.nest(a, NEST_WIDTH);
                (call(&self.fns.sign, vec![a]), Prec::Atom)
            }
        }
    }

    /// A sum with product terms as nested fused multiply-adds: the other terms are summed
    /// first, then each product is added with one `mul_add(a, b, acc)`. Long sums are cut into
    /// chains of at most [`FMA_CHAIN`] products added together at the end: the chains are
    /// independent (the CPU overlaps them instead of waiting on each FMA's latency) and the
    /// formatted source stays shallow. `None` if no term is a product.
    fn fused_sum(&mut self, terms: &[Term], fma: &Expr) -> Option<(Expr, Prec)> {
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
        let plain: Vec<(bool, Expr)> = match rest.as_slice() {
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
        let mut chains = chains.into_iter();
        let first = chains.next()?;
        let sum = chains.fold(first, |acc, c| join(acc, BinOp::Add(Default::default()), c));
        Some((sum, Prec::Sum))
    }

    /// One chain of `mul_add`s adding `prods` to `start` (or to the first product).
    fn fma_chain(
        &mut self,
        start: Option<Expr>,
        mut prods: Vec<(bool, Vec<Piece>, Slot)>,
        fma: &Expr,
    ) -> Expr {
        let mut acc = match start {
            Some(s) => s,
            None => {
                let (neg, x, y) = prods.remove(0);
                let x = self.pieces(&x, Prec::Product);
                let y = self.expr(y, Prec::Product);
                let x = if neg { negated(x) } else { x };
                join(x, BinOp::Mul(Default::default()), y)
            }
        };
        for (neg, x, y) in prods {
            let y = self.expr(y, Prec::Sum);
            let lead = match x.first() {
                Some(Piece::Lit(v)) => Some(*v),
                _ => None,
            };
            let x = if let (true, Some(v)) = (neg, lead) {
                // a negative constant factor is written as a negative literal
                let mut x = x;
                x[0] = Piece::Lit(-v);
                self.pieces(&x, Prec::Sum)
            } else if neg {
                negated(self.pieces(&x, Prec::Unary))
            } else {
                self.pieces(&x, Prec::Sum)
            };
            let (x, y) = (self.nest(x, NEST_WIDTH), self.nest(y, NEST_WIDTH));
            acc = call(fma, vec![x, y, self.nest(acc, NEST_WIDTH)]);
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
    fn pieces(&mut self, p: &[Piece], ctx: Prec) -> Expr {
        if let [Piece::Slot(x)] = p {
            return self.expr(*x, ctx);
        }
        let mut acc: Option<Expr> = None;
        for piece in p {
            let e = match piece {
                Piece::Lit(v) => lit(*v),
                Piece::Slot(x) => self.expr(*x, Prec::Product),
            };
            acc = Some(match acc {
                None => e,
                Some(a) => join(a, BinOp::Mul(Default::default()), e),
            });
        }
        let e = acc.unwrap_or_else(|| lit(1.0));
        if Prec::Product < ctx {
            self.parenthesized(e)
        } else {
            e
        }
    }

    /// A term `c·x` of a sum without its sign, in product precedence: `(negative?, expression)`.
    fn term(&mut self, c: Number, s: Slot) -> (bool, Expr) {
        let neg = c.is_negative();
        let c = if neg { c.neg() } else { c };
        if self.prog.is_one(s) {
            return (neg, lit(c.to_f64()));
        }
        if self.names.contains_key(&s) || !matches!(self.prog.ops[s], Op::Mul(..)) {
            let x = self.expr(s, Prec::Product);
            return if c.is_one() {
                (neg, x)
            } else {
                (
                    neg,
                    join(lit(c.to_f64()), BinOp::Mul(Default::default()), x),
                )
            };
        }
        let Op::Mul(k, f) = &self.prog.ops[s] else {
            unreachable!("checked above")
        };
        let (n2, e) = self.product(*k, f);
        if c.is_one() {
            (neg != n2, e)
        } else {
            (
                neg != n2,
                join(lit(c.to_f64()), BinOp::Mul(Default::default()), e),
            )
        }
    }

    /// `c · Π f` without its sign: `(negative?, expression)`; unnamed reciprocals become
    /// divisions.
    fn product(&mut self, c: Number, f: &[Slot]) -> (bool, Expr) {
        let mut neg = c.is_negative();
        let c = if neg { c.neg() } else { c };
        let mut num: Vec<Expr> = Vec::new();
        let mut den: Vec<Expr> = Vec::new();
        if !c.is_one() {
            num.push(lit(c.to_f64()));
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
                    let (n2, e) = self.product(k, &g);
                    neg ^= n2;
                    num.push(e);
                }
                _ => num.push(self.expr(x, Prec::Product)),
            }
        }
        let mut num = num.into_iter();
        let mut acc = num.next().unwrap_or_else(|| lit(1.0));
        for e in num {
            acc = join(acc, BinOp::Mul(Default::default()), e);
        }
        for e in den {
            acc = join(acc, BinOp::Div(Default::default()), e);
        }
        (neg, acc)
    }
}

/// Signed terms joined into a sum, starting with a positive one (it reads better).
fn signed_sum(mut items: Vec<(bool, Expr)>) -> Expr {
    if let Some(k) = items.iter().position(|(neg, _)| !neg) {
        let first = items.remove(k);
        items.insert(0, first);
    }
    let mut out: Option<Expr> = None;
    for (neg, e) in items {
        out = Some(match (out, neg) {
            (None, true) => negated(e),
            (None, false) => e,
            (Some(acc), true) => match strip_minus(e) {
                Lead::Stripped(rest) => join(acc, BinOp::Add(Default::default()), rest),
                Lead::Plain(e) => join(acc, BinOp::Sub(Default::default()), e),
            },
            (Some(acc), false) => join(acc, BinOp::Add(Default::default()), e),
        });
    }
    out.unwrap_or_else(|| lit(0.0))
}

/// Whether `e` is read as one operand: a name, a scratch entry, a literal, a tuple field, or
/// one of these negated (nothing to gain from naming it).
fn is_operand(e: &Expr) -> bool {
    match e {
        Expr::Path(_) | Expr::Lit(_) | Expr::Index(_) => true,
        Expr::Field(f) => is_operand(&f.base),
        Expr::Unary(u) => is_operand(&u.expr),
        _ => false,
    }
}

/// The printed width of `e` on one line (estimated from its operands' spellings and the
/// separators), or any number above `budget` as soon as it exceeds it.
fn width(e: &Expr, budget: usize) -> usize {
    let mut w = 0;
    let mut stack = vec![e];
    while let Some(e) = stack.pop() {
        w += match e {
            Expr::Lit(l) => match &l.lit {
                syn::Lit::Float(f) => f.base10_digits().len(),
                syn::Lit::Int(i) => i.base10_digits().len(),
                _ => 8,
            },
            Expr::Path(p) => p
                .path
                .segments
                .iter()
                .map(|s| s.ident.to_string().len() + 2)
                .sum::<usize>()
                .saturating_sub(2),
            Expr::Index(i) => {
                stack.push(&i.expr);
                stack.push(&i.index);
                2
            }
            Expr::Field(f) => {
                stack.push(&f.base);
                2
            }
            Expr::Unary(u) => {
                stack.push(&u.expr);
                1
            }
            Expr::Paren(p) => {
                stack.push(&p.expr);
                2
            }
            Expr::Binary(b) => {
                stack.push(&b.left);
                stack.push(&b.right);
                3
            }
            Expr::Call(c) => {
                stack.push(&c.func);
                stack.extend(c.args.iter());
                2 * c.args.len().max(1)
            }
            _ => 8,
        };
        if w > budget {
            return w;
        }
    }
    w
}

/// Binding strength of a binary operator (the ones lowering writes).
fn binds(op: &BinOp) -> u8 {
    match op {
        BinOp::Mul(_) | BinOp::Div(_) => 2,
        _ => 1,
    }
}

/// `l op r` as `syn` parses the tokens `l op r`: where `r` is itself a chain of operators that
/// bind no tighter than `op` (it was printed without parentheses), its leftmost operand joins
/// `l` first (`a * (b * c)` printed as `a * b * c` is `(a * b) * c`); likewise a chain `l` of
/// looser operators keeps `op` on its right operand.
fn join(l: Expr, op: BinOp, r: Expr) -> Expr {
    let l = match l {
        Expr::Binary(b) if binds(&b.op) < binds(&op) => {
            return Expr::Binary(syn::ExprBinary {
                attrs: Vec::new(),
                left: b.left,
                op: b.op,
                right: Box::new(join(*b.right, op, r)),
            });
        }
        l => l,
    };
    match r {
        Expr::Binary(b) if binds(&b.op) <= binds(&op) => Expr::Binary(syn::ExprBinary {
            attrs: Vec::new(),
            left: Box::new(join(l, op, *b.left)),
            op: b.op,
            right: b.right,
        }),
        r => Expr::Binary(syn::ExprBinary {
            attrs: Vec::new(),
            left: Box::new(l),
            op,
            right: Box::new(r),
        }),
    }
}

/// An expression whose printed form started with a unary minus, with that minus removed, or an
/// expression that had none, unchanged.
enum Lead {
    Stripped(Expr),
    Plain(Expr),
}

/// The expression without the unary minus its printed form starts with, if it has one (the minus
/// of `-a * b` binds to `a`, the leftmost operand: dropping it negates the whole product).
fn strip_minus(e: Expr) -> Lead {
    match e {
        Expr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => Lead::Stripped(*u.expr),
        Expr::Binary(mut b) => match strip_minus(*b.left) {
            Lead::Stripped(left) => {
                b.left = Box::new(left);
                Lead::Stripped(Expr::Binary(b))
            }
            Lead::Plain(left) => {
                b.left = Box::new(left);
                Lead::Plain(Expr::Binary(b))
            }
        },
        e => Lead::Plain(e),
    }
}

/// The expression printed with a minus in front (`-a * b` is `(-a) * b`), without a double
/// minus when it already starts with one.
fn negated(e: Expr) -> Expr {
    match strip_minus(e) {
        Lead::Stripped(rest) => rest,
        Lead::Plain(Expr::Binary(mut b)) => {
            // the minus reaches the leftmost operand
            b.left = Box::new(negated(*b.left));
            Expr::Binary(b)
        }
        Lead::Plain(e) => neg(e),
    }
}

/// `-e` (a unary minus on an operand).
fn neg(e: Expr) -> Expr {
    Expr::Unary(syn::ExprUnary {
        attrs: Vec::new(),
        op: syn::UnOp::Neg(Default::default()),
        expr: Box::new(e),
    })
}

/// `(e)`.
fn paren(e: Expr) -> Expr {
    Expr::Paren(syn::ExprParen {
        attrs: Vec::new(),
        paren_token: Default::default(),
        expr: Box::new(e),
    })
}

/// `f(args)`.
pub(super) fn call(f: &Expr, args: Vec<Expr>) -> Expr {
    Expr::Call(syn::ExprCall {
        attrs: Vec::new(),
        func: Box::new(f.clone()),
        paren_token: Default::default(),
        args: args.into_iter().collect(),
    })
}

/// `e.k` (a tuple field).
fn field(e: Expr, k: u32) -> Expr {
    Expr::Field(syn::ExprField {
        attrs: Vec::new(),
        base: Box::new(e),
        dot_token: Default::default(),
        member: syn::Member::Unnamed(syn::Index {
            index: k,
            span: Span::call_site(),
        }),
    })
}

/// The scratch entry `x[k]`.
fn scratch(k: usize) -> Expr {
    Expr::Index(syn::ExprIndex {
        attrs: Vec::new(),
        expr: Box::new(ident_expr(&Ident::new("x", Span::call_site()))),
        bracket_token: Default::default(),
        index: Box::new(Expr::Lit(syn::ExprLit {
            attrs: Vec::new(),
            lit: syn::Lit::Int(syn::LitInt::from(Literal::usize_unsuffixed(k))),
        })),
    })
}

/// A variable read by name.
fn ident_expr(name: &Ident) -> Expr {
    Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: name.clone().into(),
    })
}

/// A float literal, spelled as [`float_lit`] spells it.
fn lit(v: f64) -> Expr {
    Expr::Lit(syn::ExprLit {
        attrs: Vec::new(),
        lit: syn::Lit::Float(syn::LitFloat::from(Literal::f64_unsuffixed(v))),
    })
}

/// Tokens of a variable or function path as an expression (kept verbatim if they are not one,
/// which the emitters never produce).
pub(super) fn parse_expr(ts: TokenStream) -> Expr {
    match syn::parse2::<Expr>(ts.clone()) {
        Ok(e) => e,
        Err(_) => Expr::Verbatim(ts),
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

#[cfg(test)]
mod tests {
    use super::{FLAT_THRESHOLD, Flavor, lower, lower_into};
    use crate::expr::{Arena, Number, Var};
    use quote::quote;

    fn q_leaf(v: Var) -> proc_macro2::TokenStream {
        match v {
            Var::Q(i) => {
                let i = proc_macro2::Literal::usize_unsuffixed(i as usize);
                quote! { q[#i] }
            }
            _ => quote! { 0.0 },
        }
    }

    #[test]
    fn a_long_body_stores_each_output_right_after_computing_it() {
        // p_k = q_k·q_{k+1000}, each read by two sums s_k = p_k + p_{k+1}: a long flat body
        // whose outputs are the sums (each read once), one of them twice, and leaves
        let mut a = Arena::new();
        let n = FLAT_THRESHOLD + 100;
        let p: Vec<_> = (0..=n as u32)
            .map(|k| {
                let (x, y) = (a.var(Var::Q(k)), a.var(Var::Q(k + 1000)));
                a.mul(vec![x, y])
            })
            .collect();
        let mut outputs: Vec<_> = (0..n).map(|k| a.add(vec![p[k], p[k + 1]])).collect();
        let c = a.num(Number::float(2.5));
        let (zero, q0) = (a.zero(), a.var(Var::Q(0)));
        outputs.extend([outputs[7], c, zero, q0]);
        let places: Vec<syn::Expr> = (0..outputs.len())
            .map(|k| {
                let k = proc_macro2::Literal::usize_unsuffixed(k);
                syn::parse_quote! { out[#k] }
            })
            .collect();
        let flavor = Flavor::default();
        let plain = lower(&a, &outputs, &q_leaf, &flavor);
        let (l, stored) = lower_into(&a, &outputs, &q_leaf, &flavor, Some(&places));
        assert!(stored);
        assert!(l.outputs.is_empty());
        let text = |t: &proc_macro2::TokenStream| t.to_string();
        // the statements are the plain body's with the stores put in, and each store writes
        // what the plain body returns at that output
        let mut rest = Vec::new();
        let mut written = vec![0; outputs.len()];
        for (at, st) in l.stmts.iter().enumerate() {
            let Ok(syn::Stmt::Expr(syn::Expr::Assign(asg), _)) =
                syn::parse2::<syn::Stmt>(st.clone())
            else {
                rest.push(text(st));
                continue;
            };
            let left = &asg.left;
            let left = quote!(#left).to_string();
            let Some(k) = (0..outputs.len()).find(|k| left == format!("out [{k}]")) else {
                rest.push(text(st));
                continue;
            };
            written[k] += 1;
            let right = &asg.right;
            assert_eq!(
                quote!(#right).to_string(),
                text(&plain.outputs[k]),
                "output {k}"
            );
            // a shared value is stored right after the statement that computes it
            let reads = quote!(#right).to_string();
            let scratch = match &*asg.right {
                syn::Expr::Index(ix) => {
                    matches!(&*ix.expr, syn::Expr::Path(p) if p.path.is_ident("x"))
                }
                _ => false,
            };
            if scratch {
                let prev = l.stmts[..at]
                    .iter()
                    .rev()
                    .map(text)
                    .find(|p| !p.starts_with("out ["));
                let prev = prev.unwrap_or_default();
                assert!(
                    prev.starts_with(&format!("{reads} =")),
                    "output {k} = {reads} stored after `{prev}`"
                );
            }
        }
        let plain_stmts: Vec<String> = plain.stmts.iter().map(text).collect();
        assert_eq!(rest, plain_stmts);
        // every output once, but the zero (the storage starts zeroed)
        let mut want = vec![1; outputs.len()];
        want[n + 2] = 0;
        assert_eq!(written, want);
    }

    /// The formatted function `f` returning the lowered `out`.
    fn formatted(a: &Arena, out: crate::expr::Id) -> String {
        let leaf = |v: Var| match v {
            Var::Q(i) => {
                let i = proc_macro2::Literal::usize_unsuffixed(i as usize);
                quote! { q[#i] }
            }
            _ => quote! { 0.0 },
        };
        let l = lower(a, &[out], &leaf, &Flavor::default());
        let (s, e) = (l.stmts, l.outputs);
        let file: syn::File =
            syn::parse2(quote! { fn f(q: &[f64]) -> f64 { #(#s)* #(#e)* } }).expect("parses");
        prettyplease::unparse(&file)
    }

    #[test]
    fn a_deep_single_use_expression_is_cut_into_statements_of_bounded_depth() {
        // e_k = e_{k-1} · q_k + q_{100+k}: every partial result is used once, so lowering would
        // inline them all into one call nested 60 deep
        let mut a = Arena::new();
        let mut e = a.var(Var::Q(0));
        for k in 1..=60 {
            let (x, y) = (a.var(Var::Q(k)), a.var(Var::Q(100 + k)));
            let p = a.mul(vec![e, x]);
            e = a.add(vec![p, y]);
        }
        let text = formatted(&a, e);
        let deepest = text
            .lines()
            .map(|l| l.len() - l.trim_start().len())
            .max()
            .unwrap_or(0);
        // each level prints about 25 characters, so at most a dozen levels share a statement
        assert!(deepest <= 48, "indented {deepest} deep:\n{text}");
        // the same 60 fused multiply-adds, none lost or repeated, in several statements
        assert_eq!(text.matches("mul_add(").count(), 60, "{text}");
        assert!(text.matches("let ").count() >= 4, "{text}");
        // every operand read once
        for k in 1..=60 {
            assert_eq!(
                text.matches(&format!("q[{k}]")).count(),
                1,
                "q[{k}] in\n{text}"
            );
        }
    }
}
