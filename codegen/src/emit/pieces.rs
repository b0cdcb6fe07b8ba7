//! Long flat bodies cut into separately compiled pieces.
//!
//! A flat body (see [`super::code::FLAT_THRESHOLD`]) is a run of assignments `x[k] = …;` to
//! one scratch array. The optimizer's time on one function grows faster than the function's
//! length (register allocation and scheduling of one huge block), so a body of many thousand
//! statements compiles in minutes where the same statements in pieces of a few thousand take
//! seconds. [`cut`] wraps each run of [`PIECE`] assignments in a call of the path's
//! `K::piece(#[inline(always)] || { … })`, which compiles the closure as one function of its own
//! for that path (`robodyn::dispatch::Arith::piece`). Inside a piece, a value that no other piece
//! reads is a local `let yj = …;` of the piece; the values that cross pieces stay in `x`,
//! renumbered densely. Locals rather than a second array because the compiler's type check
//! spends far longer on an indexing expression than on a local (about ten times, on long
//! straight-line bodies), and a piece is short enough for its nested `let` scopes. The operations and their order are unchanged,
//! so every value is the same bit for bit.

use proc_macro2::{Literal, Span, TokenStream};
use syn::visit_mut::VisitMut;
use syn::{Expr, Stmt};

/// The most assignments in one piece. Smaller pieces compile faster but pass more values
/// through memory: on a random 12-joint chain, pieces of 500 ran 14–20 % slower than pieces of
/// 1000, pieces of 2000 as fast but built slower; at this bound its four cut functions ran
/// 5–27 % faster than whole.
pub const PIECE: usize = 1500;

/// Bodies of at most this many assignments stay whole (the 38-coordinate humanoid's mass
/// matrix, 1009 assignments, ran 12 % slower in two pieces; the random 24-joint chain's, 2672,
/// as fast in two as whole).
pub const CUT_ABOVE: usize = 2000;

/// Runs of assignments shorter than this (between other statements) stay in the body.
const SHORT_RUN: usize = 64;

/// Where a statement runs: in the body itself, or in piece `k`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Place {
    Body,
    Piece(usize),
}

/// `stmts` and `outputs` of a flat body with its runs of assignments in pieces, each run through
/// `piece` (the path's `K::piece`). The first `keep` statements stay in
/// the body (and come first again). Returns the statements and the new length of `x`, and
/// renumbers `outputs` in place; `Err` with the statements unchanged when the body is too short
/// to cut.
pub fn cut(
    stmts: Vec<Stmt>,
    keep: usize,
    outputs: &mut [Expr],
    piece: &TokenStream,
) -> Result<(Vec<Stmt>, usize), Vec<Stmt>> {
    let slots: Vec<Option<usize>> = stmts.iter().map(assigned).collect();
    if slots[keep.min(slots.len())..]
        .iter()
        .filter(|s| s.is_some())
        .count()
        <= CUT_ABOVE
    {
        return Err(stmts);
    }
    // runs of assignments, each cut into equal pieces of at most PIECE
    let mut place = vec![Place::Body; stmts.len()];
    let mut pieces = 0;
    let runs: Vec<bool> = stmts
        .iter()
        .zip(&slots)
        .map(|(st, s)| s.is_some() || stores_output(st))
        .collect();
    let mut i = keep.min(slots.len());
    while i < slots.len() {
        let len = runs[i..].iter().take_while(|&&r| r).count();
        if len >= SHORT_RUN {
            let parts = len.div_ceil(PIECE);
            for (j, p) in place[i..i + len].iter_mut().enumerate() {
                *p = Place::Piece(pieces + j * parts / len);
            }
            pieces += parts;
        }
        i += len.max(1);
    }
    // where each slot is written and whether any other place reads it
    let len = slots.iter().flatten().max().map_or(0, |k| k + 1);
    let mut home: Vec<Option<Place>> = vec![None; len];
    for (s, p) in slots.iter().zip(&place) {
        if let Some(k) = s {
            home[*k] = Some(*p);
        }
    }
    let mut shared = vec![false; len];
    let mut stmts = stmts;
    let mut reads = Reads::default();
    let mut unwritten = false;
    let mut note = |reads: &mut Reads, at: Option<Place>| {
        for k in reads.0.drain(..) {
            match home.get(k).copied().flatten() {
                Some(h) => shared[k] |= Some(h) != at,
                None => unwritten = true,
            }
        }
    };
    for (st, p) in stmts.iter_mut().zip(&place) {
        visit_reads(st, &mut reads);
        note(&mut reads, Some(*p));
    }
    for o in outputs.iter_mut() {
        reads.visit_expr_mut(o);
        note(&mut reads, None);
    }
    if unwritten {
        // a read of a slot no statement here writes: not a body this module cuts
        return Err(stmts);
    }
    // new indices: values written in the body or read across places densely in `x`, the
    // others densely as their piece's locals `yj`
    let mut renamed: Vec<Option<(bool, usize)>> = vec![None; len];
    let mut n_shared = 0;
    let mut n_local = vec![0usize; pieces];
    for k in 0..len {
        match home[k] {
            Some(Place::Piece(i)) if !shared[k] => {
                renamed[k] = Some((false, n_local[i]));
                n_local[i] += 1;
            }
            Some(_) => {
                renamed[k] = Some((true, n_shared));
                n_shared += 1;
            }
            None => {}
        }
    }
    let mut rename = Rename {
        to: &renamed,
        lits: Vec::new(),
        locals: Vec::new(),
    };
    for st in &mut stmts {
        rename.visit_stmt_mut(st);
    }
    for o in outputs.iter_mut() {
        rename.visit_expr_mut(o);
    }
    // assemble
    let mut out: Vec<Stmt> = Vec::new();
    let mut open: Option<(usize, Vec<Stmt>)> = None;
    let func = super::code::parse_expr(piece.clone());
    let close = |open: Option<(usize, Vec<Stmt>)>, out: &mut Vec<Stmt>| {
        if let Some((_, body)) = open {
            let block: Vec<Stmt> = body.into_iter().map(bind_local).collect();
            // `piece(#[inline(always)] || { … })`, built around the statements (parsing them
            // back from tokens would cost more than all the rest of the lowering)
            let closure = Expr::Closure(syn::ExprClosure {
                attrs: vec![syn::parse_quote! { #[inline(always)] }],
                lifetimes: None,
                constness: None,
                movability: None,
                asyncness: None,
                capture: None,
                or1_token: Default::default(),
                inputs: Default::default(),
                or2_token: Default::default(),
                output: syn::ReturnType::Default,
                body: Box::new(Expr::Block(syn::ExprBlock {
                    attrs: Vec::new(),
                    label: None,
                    block: syn::Block {
                        brace_token: Default::default(),
                        stmts: block,
                    },
                })),
            });
            let call = super::code::call(&func, vec![closure]);
            out.push(Stmt::Expr(call, Some(Default::default())));
        }
    };
    for (st, p) in stmts.into_iter().zip(place) {
        match p {
            Place::Body => {
                close(open.take(), &mut out);
                out.push(st);
            }
            Place::Piece(i) => match &mut open {
                Some((j, body)) if *j == i => body.push(st),
                _ => {
                    close(open.take(), &mut out);
                    open = Some((i, vec![st]));
                }
            },
        }
    }
    close(open, &mut out);
    Ok((out, n_shared))
}

/// The index `k` of `x[k]` in an expression, if it is one.
fn scratch_index(e: &Expr) -> Option<usize> {
    let Expr::Index(ix) = e else { return None };
    let Expr::Path(p) = &*ix.expr else {
        return None;
    };
    if !p.path.is_ident("x") {
        return None;
    }
    match &*ix.index {
        Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) => i.base10_digits().parse().ok(),
        _ => None,
    }
}

/// The slot a statement `x[k] = …;` assigns.
fn assigned(st: &Stmt) -> Option<usize> {
    match st {
        Stmt::Expr(Expr::Assign(a), Some(_)) => scratch_index(&a.left),
        _ => None,
    }
}

/// Whether a statement stores an output in its place (an assignment to anything but `x[k]`,
/// see [`super::code::lower_into`]): it belongs to the run of assignments around it.
fn stores_output(st: &Stmt) -> bool {
    matches!(st, Stmt::Expr(Expr::Assign(a), Some(_)) if scratch_index(&a.left).is_none())
}

/// The slots a statement reads (its right-hand side, or the whole of any other statement).
fn visit_reads(st: &mut Stmt, reads: &mut Reads) {
    match st {
        Stmt::Expr(Expr::Assign(a), Some(_)) if scratch_index(&a.left).is_some() => {
            reads.visit_expr_mut(&mut a.right);
        }
        other => reads.visit_stmt_mut(other),
    }
}

/// Collects the indices of `x[k]` reads.
#[derive(Default)]
struct Reads(Vec<usize>);

impl VisitMut for Reads {
    fn visit_expr_mut(&mut self, e: &mut Expr) {
        if let Some(k) = scratch_index(e) {
            self.0.push(k);
            return;
        }
        syn::visit_mut::visit_expr_mut(self, e);
    }
}

/// Rewrites `x[k]` to its new place: `x[j]` (shared) or the local `yj` of its piece.
struct Rename<'a> {
    to: &'a [Option<(bool, usize)>],
    /// The index literals and the locals' names made so far (cloned: cheaper than making them
    /// again).
    lits: Vec<Option<syn::Lit>>,
    locals: Vec<Option<Expr>>,
}

impl Rename<'_> {
    /// `yj`, the local of piece-local value `j`.
    fn local(&mut self, j: usize) -> Expr {
        if self.locals.len() <= j {
            self.locals.resize(j + 1, None);
        }
        self.locals[j]
            .get_or_insert_with(|| {
                let name = syn::Ident::new(&format!("y{j}"), Span::call_site());
                syn::parse_quote! { #name }
            })
            .clone()
    }
}

impl VisitMut for Rename<'_> {
    fn visit_expr_mut(&mut self, e: &mut Expr) {
        if let Some(k) = scratch_index(e) {
            if let Some(&Some((shared, j))) = self.to.get(k) {
                if !shared {
                    *e = self.local(j);
                } else if let Expr::Index(ix) = e {
                    if let Expr::Lit(l) = &mut *ix.index {
                        if self.lits.len() <= j {
                            self.lits.resize(j + 1, None);
                        }
                        l.lit = self.lits[j]
                            .get_or_insert_with(|| {
                                syn::Lit::Int(syn::LitInt::from(Literal::usize_unsuffixed(j)))
                            })
                            .clone();
                    }
                }
            }
            return;
        }
        syn::visit_mut::visit_expr_mut(self, e);
    }
}

/// `let yj = …;` for a renamed assignment `yj = …;` of a piece-local value (any other statement
/// unchanged).
fn bind_local(st: Stmt) -> Stmt {
    match st {
        Stmt::Expr(Expr::Assign(a), Some(semi)) => {
            let name = match &*a.left {
                Expr::Path(p) => p.path.get_ident().cloned(),
                _ => None,
            };
            match name {
                Some(name) => super::code::let_stmt(name, a.right),
                None => Stmt::Expr(Expr::Assign(a), Some(semi)),
            }
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;
    use std::collections::HashMap as Map;

    /// Evaluates statements `x[k] = …;` / `let yk = …;` (sums, products, literals, reads of
    /// `x`, `yk` and `q`), piece calls included, and returns the outputs' values.
    fn run(stmts: &[Stmt], outputs: &[Expr], q: &[f64]) -> Vec<f64> {
        /// `("x", k)` for `x[k]`.
        fn place(e: &Expr) -> (String, usize) {
            let Expr::Index(ix) = e else {
                panic!("not an indexed place: {}", quote!(#e))
            };
            let Expr::Path(p) = &*ix.expr else {
                panic!("index of what")
            };
            let Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Int(i),
                ..
            }) = &*ix.index
            else {
                panic!("index")
            };
            let name = p.path.get_ident().map(ToString::to_string);
            (name.expect("a name"), i.base10_parse().expect("an index"))
        }
        fn eval(e: &Expr, mem: &Map<(String, usize), f64>, q: &[f64]) -> f64 {
            match e {
                Expr::Binary(b) => {
                    let (l, r) = (eval(&b.left, mem, q), eval(&b.right, mem, q));
                    match b.op {
                        syn::BinOp::Add(_) => l + r,
                        syn::BinOp::Mul(_) => l * r,
                        _ => panic!("unexpected operator"),
                    }
                }
                Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Float(f),
                    ..
                }) => f.base10_parse().unwrap(),
                Expr::Path(p) => {
                    let name = p.path.get_ident().expect("a local").to_string();
                    *mem.get(&(name, 0)).expect("local read before bound")
                }
                Expr::Index(_) => {
                    let (name, i) = place(e);
                    if name == "q" {
                        q[i]
                    } else {
                        *mem.get(&(name, i)).expect("read before written")
                    }
                }
                _ => panic!("unexpected expression {}", quote!(#e)),
            }
        }
        fn exec(stmts: &[Stmt], mem: &mut Map<(String, usize), f64>, q: &[f64]) {
            for st in stmts {
                match st {
                    Stmt::Expr(Expr::Assign(a), _) => {
                        let v = eval(&a.right, mem, q);
                        mem.insert(place(&a.left), v);
                    }
                    Stmt::Expr(Expr::Call(c), _) => {
                        // `piece(|| { stmts })`: the locals `yk` are the piece's own
                        let Some(Expr::Closure(cl)) = c.args.first() else {
                            panic!("piece arg")
                        };
                        let Expr::Block(b) = &*cl.body else {
                            panic!("closure body")
                        };
                        let is_local = |n: &str| n.starts_with('y');
                        mem.retain(|(n, _), _| !is_local(n));
                        exec(&b.block.stmts, mem, q);
                        mem.retain(|(n, _), _| !is_local(n));
                    }
                    Stmt::Local(l) => {
                        let syn::Pat::Ident(p) = &l.pat else {
                            panic!("a local's name")
                        };
                        let init = l.init.as_ref().expect("an initialized local");
                        let v = eval(&init.expr, mem, q);
                        mem.insert((p.ident.to_string(), 0), v);
                    }
                    other => panic!("unexpected statement {}", quote!(#other)),
                }
            }
        }
        let mut mem = Map::new();
        exec(stmts, &mut mem, q);
        outputs.iter().map(|o| eval(o, &mem, q)).collect()
    }

    /// A long flat body: each value a weighted sum of two earlier ones (some far back, so
    /// that values cross pieces) and of a coordinate.
    fn body(n: usize) -> (Vec<Stmt>, Vec<Expr>) {
        let mut stmts: Vec<Stmt> = Vec::new();
        let mut seed = 7u64;
        let mut next = |m: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize % m
        };
        for k in 0..n {
            let i = Literal::usize_unsuffixed(k);
            let qi = Literal::usize_unsuffixed(k % 3);
            if k < 2 {
                stmts.push(syn::parse_quote! { x[#i] = q[#qi] * 0.5; });
                continue;
            }
            let a = Literal::usize_unsuffixed(k - 1);
            let b = Literal::usize_unsuffixed(if next(4) == 0 { next(k) } else { k - 2 });
            stmts.push(syn::parse_quote! { x[#i] = x[#a] * 0.75 + x[#b] * 0.25 + q[#qi]; });
        }
        let outs = [n - 1, n / 2, 3]
            .iter()
            .map(|&k| {
                let k = Literal::usize_unsuffixed(k);
                syn::parse_quote! { x[#k] }
            })
            .collect();
        (stmts, outs)
    }

    /// `stmts` cut with the first statement kept in the body; panics if not cut.
    fn cut_after_first(stmts: Vec<Stmt>, outs: &mut [Expr]) -> (Vec<Stmt>, usize) {
        let n = stmts.len();
        match cut(stmts, 1, outs, &quote! { K::piece }) {
            Ok(c) => c,
            Err(_) => panic!("a body of {n} statements is cut"),
        }
    }

    /// How many piece calls a cut body makes.
    fn piece_calls(cut: &[Stmt]) -> usize {
        cut.iter()
            .filter(|s| matches!(s, Stmt::Expr(Expr::Call(_), _)))
            .count()
    }

    #[test]
    fn a_cut_body_computes_the_same_values_with_fewer_shared_slots() {
        let n = 2 * CUT_ABOVE + 17;
        let (stmts, outs) = body(n);
        let q = [0.3, -1.1, 2.5];
        let whole = run(&stmts, &outs, &q);
        let mut cut_outs = outs.clone();
        let (cut, shared) = cut_after_first(stmts, &mut cut_outs);
        let pieces = piece_calls(&cut);
        assert_eq!(
            pieces,
            (n - 1).div_ceil(PIECE),
            "equal pieces of at most PIECE"
        );
        assert!(shared < n / 4, "{shared} of {n} values in the shared array");
        // the others are locals of their pieces
        let text = quote!(#(#cut)*).to_string();
        assert!(!text.contains("y ["), "no second array");
        let locals = text.matches("let y").count();
        assert_eq!(
            locals + shared,
            n,
            "each value a local or in the shared array"
        );
        // the first statement was kept in the body, in front
        assert!(matches!(&cut[0], Stmt::Expr(Expr::Assign(_), _)));
        assert_eq!(run(&cut, &cut_outs, &q), whole);
    }

    #[test]
    fn outputs_stored_between_the_assignments_go_into_the_pieces() {
        // a store `out[m] = x[k];` after every 50th assignment (see `code::lower_into`)
        let n = 2 * CUT_ABOVE + 17;
        let (stmts, _) = body(n);
        let mut with_stores: Vec<Stmt> = Vec::new();
        let mut outs: Vec<Expr> = Vec::new();
        for (k, st) in stmts.into_iter().enumerate() {
            with_stores.push(st);
            if k % 50 == 49 {
                let (m, k) = (
                    Literal::usize_unsuffixed(outs.len()),
                    Literal::usize_unsuffixed(k),
                );
                with_stores.push(syn::parse_quote! { out[#m] = x[#k]; });
                outs.push(syn::parse_quote! { out[#m] });
            }
        }
        let q = [0.3, -1.1, 2.5];
        let whole = run(&with_stores, &outs, &q);
        let (cut, _) = cut_after_first(with_stores, &mut []);
        // the stores did not break the runs: the same pieces as without them, and nothing
        // but the kept statement outside them
        let pieces = piece_calls(&cut);
        assert_eq!(pieces, (n - 1).div_ceil(PIECE));
        assert_eq!(cut.len(), pieces + 1);
        assert_eq!(run(&cut, &outs, &q), whole);
    }

    #[test]
    fn values_kept_in_the_body_stay_apart_from_the_renumbered_ones() {
        // the three kept statements read each other: `x[2]` reads `x[0]`, which nothing after
        // them reads, and `x[1]`, which the pieces read
        let n = 2 * CUT_ABOVE + 17;
        let mut stmts: Vec<Stmt> = vec![
            syn::parse_quote! { x[0] = q[0] * 0.5; },
            syn::parse_quote! { x[1] = q[1] * 0.5; },
            syn::parse_quote! { x[2] = x[0] * 0.75 + x[1] * 0.25 + q[2]; },
        ];
        for k in 3..n {
            let (i, a, b) = (k, k - 1, k - 2);
            let (i, a, b) = (
                Literal::usize_unsuffixed(i),
                Literal::usize_unsuffixed(a),
                Literal::usize_unsuffixed(b),
            );
            stmts.push(syn::parse_quote! { x[#i] = x[#a] * 0.75 + x[#b] * 0.25 + q[1]; });
        }
        let last = Literal::usize_unsuffixed(n - 1);
        let outs: Vec<Expr> = vec![syn::parse_quote! { x[#last] }];
        let q = [0.7, 0.2, -1.9];
        let whole = run(&stmts, &outs, &q);
        let mut cut_outs = outs.clone();
        let piece = quote! { K::piece };
        let Ok((cut, _)) = cut(stmts, 3, &mut cut_outs, &piece) else {
            panic!("a body of {n} assignments is cut");
        };
        assert_eq!(run(&cut, &cut_outs, &q), whole);
    }

    #[test]
    fn a_short_body_is_left_whole() {
        let (stmts, outs) = body(CUT_ABOVE);
        let mut o = outs.clone();
        let text = |s: &[Stmt]| quote!(#(#s)*).to_string();
        let back = cut(stmts.clone(), 0, &mut o, &quote! { K::piece });
        assert_eq!(back.err().map(|b| text(&b)), Some(text(&stmts)));
        assert_eq!(quote!(#(#o)*).to_string(), quote!(#(#outs)*).to_string());
    }
}
