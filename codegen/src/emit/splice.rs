//! Function bodies kept as syntax trees until the module is formatted.
//!
//! Generated modules are assembled with `quote!` and formatted by `prettyplease`, which needs a
//! `syn` tree: the whole module's tokens are parsed once. For large models almost all of those
//! tokens are the straight-line bodies, and parsing them back costs several times what
//! formatting does. The lowering ([`super::code::lower`]) therefore builds its statements and
//! expressions as `syn` trees directly, shaped exactly as `syn` parses the tokens it used to
//! print, and, when the flavour carries a [`Splices`] store, hands out small placeholders
//! (`__robodyn_stmts!(k);`, `__robodyn_expr!(k)`) that the assembly quotes like any tokens.
//! [`Splices::file`] parses the module with its placeholders and puts each stored tree in place,
//! so the formatted source is the same as if the bodies had been parsed.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use std::cell::RefCell;
use std::rc::Rc;
use syn::visit_mut::VisitMut;

/// The store of bodies handed out as placeholders while one module is assembled (shared by the
/// clones of a [`super::code::Flavor`]).
#[derive(Clone, Default)]
pub struct Splices(Rc<RefCell<Store>>);

#[derive(Default)]
struct Store {
    stmts: Vec<Option<Vec<syn::Stmt>>>,
    exprs: Vec<Option<syn::Expr>>,
}

impl std::fmt::Debug for Splices {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self.0.borrow();
        f.debug_struct("Splices")
            .field("stmts", &s.stmts.len())
            .field("exprs", &s.exprs.len())
            .finish()
    }
}

const STMTS: &str = "__robodyn_stmts";
const EXPR: &str = "__robodyn_expr";

impl Splices {
    /// A placeholder statement standing for `stmts` (in order).
    pub(crate) fn stmts(&self, stmts: Vec<syn::Stmt>) -> TokenStream {
        let mut s = self.0.borrow_mut();
        let k = Literal::usize_unsuffixed(s.stmts.len());
        s.stmts.push(Some(stmts));
        quote! { __robodyn_stmts!(#k); }
    }

    /// A placeholder expression standing for `e`.
    pub(crate) fn expr(&self, e: syn::Expr) -> TokenStream {
        let mut s = self.0.borrow_mut();
        let k = Literal::usize_unsuffixed(s.exprs.len());
        s.exprs.push(Some(e));
        quote! { __robodyn_expr!(#k) }
    }

    /// Parses a module's tokens and replaces every placeholder by what it stands for (each can
    /// be used once).
    pub fn file(&self, tokens: TokenStream) -> syn::Result<syn::File> {
        let mut file: syn::File = syn::parse2(tokens)?;
        let mut store = self.0.borrow_mut();
        let mut filler = Filler {
            store: &mut store,
            error: None,
        };
        filler.visit_file_mut(&mut file);
        match filler.error {
            Some(e) => Err(e),
            None => Ok(file),
        }
    }
}

/// Which store a placeholder macro names, and its index.
fn placeholder(mac: &syn::Macro) -> Option<(bool, usize)> {
    let name = mac.path.get_ident()?;
    let stmts = if name == STMTS {
        true
    } else if name == EXPR {
        false
    } else {
        return None;
    };
    let k: syn::LitInt = syn::parse2(mac.tokens.clone()).ok()?;
    Some((stmts, k.base10_parse().ok()?))
}

struct Filler<'s> {
    store: &'s mut Store,
    error: Option<syn::Error>,
}

impl Filler<'_> {
    fn missing(&mut self, mac: &syn::Macro) {
        if self.error.is_none() {
            self.error = Some(syn::Error::new_spanned(
                mac,
                "internal error: a generated body was placed twice or never stored",
            ));
        }
    }

    fn take_stmts(&mut self, mac: &syn::Macro, k: usize) -> Vec<syn::Stmt> {
        match self.store.stmts.get_mut(k).and_then(Option::take) {
            Some(s) => s,
            None => {
                self.missing(mac);
                Vec::new()
            }
        }
    }

    fn take_expr(&mut self, mac: &syn::Macro, k: usize) -> syn::Expr {
        match self.store.exprs.get_mut(k).and_then(Option::take) {
            Some(e) => e,
            None => {
                self.missing(mac);
                syn::Expr::Verbatim(TokenStream::new())
            }
        }
    }
}

impl VisitMut for Filler<'_> {
    fn visit_block_mut(&mut self, block: &mut syn::Block) {
        let old = std::mem::take(&mut block.stmts);
        for mut stmt in old {
            if let syn::Stmt::Macro(m) = &stmt {
                match placeholder(&m.mac) {
                    Some((true, k)) => {
                        let stmts = self.take_stmts(&m.mac, k);
                        block.stmts.extend(stmts);
                        continue;
                    }
                    Some((false, k)) => {
                        let e = self.take_expr(&m.mac, k);
                        block.stmts.push(syn::Stmt::Expr(e, m.semi_token));
                        continue;
                    }
                    None => {}
                }
            }
            self.visit_stmt_mut(&mut stmt);
            block.stmts.push(stmt);
        }
    }

    fn visit_expr_mut(&mut self, e: &mut syn::Expr) {
        if let syn::Expr::Macro(m) = e {
            if let Some((false, k)) = placeholder(&m.mac) {
                let mac = m.mac.clone();
                *e = self.take_expr(&mac, k);
                return;
            }
        }
        syn::visit_mut::visit_expr_mut(self, e);
    }
}

#[cfg(test)]
mod tests {
    use super::Splices;
    use quote::quote;

    #[test]
    fn placeholders_are_replaced_by_what_they_stand_for() {
        let sp = Splices::default();
        let body = sp.stmts(vec![
            syn::parse_quote! { let x0 = a * b; },
            syn::parse_quote! { let x1 = x0 + 1.0; },
        ]);
        let out = sp.expr(syn::parse_quote! { x1 * x0 });
        let tail = sp.expr(syn::parse_quote! { [x1] });
        let file = sp
            .file(quote! {
                fn f(a: f64, b: f64) -> [f64; 2] { #body [#out, 0.0] }
                fn g(x1: f64) -> [f64; 1] { #tail }
            })
            .expect("fills");
        let want: syn::File = syn::parse_quote! {
            fn f(a: f64, b: f64) -> [f64; 2] { let x0 = a * b; let x1 = x0 + 1.0; [x1 * x0, 0.0] }
            fn g(x1: f64) -> [f64; 1] { [x1] }
        };
        assert_eq!(prettyplease::unparse(&file), prettyplease::unparse(&want));
    }

    #[test]
    fn a_placeholder_used_twice_is_an_error() {
        let sp = Splices::default();
        let e = sp.expr(syn::parse_quote! { 1.0 });
        let Err(err) = sp.file(quote! { fn f() -> (f64, f64) { (#e, #e) } }) else {
            panic!("a second use is refused");
        };
        assert!(err.to_string().contains("placed twice"), "{err}");
    }
}
