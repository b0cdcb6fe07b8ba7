//! One generated method as two compiled copies chosen at run time: the public method calls
//! `copies::<name>::dispatch` with two instances of a private `#[inline(always)]` method
//! `<name>_with::<K>`, generic over the arithmetic `K` (portable, or fused inside an AVX2+FMA
//! function). The module `copies::<name>` is declared once per generated module by
//! [`copies`] (`robodyn::copies!`): each copy of each function is compiled in a codegen unit of
//! its own, so the compiler builds them in parallel. The body itself is emitted once, unchanged: a local `let mul_add = K::mul_add;`
//! shadows the module's `mul_add` import (and `sin_cos_n` likewise), so the same source takes
//! each path's multiply-add and vector shape.
//! Code without the runtime crate (`no_std`) keeps the plain method.

use super::code::Flavor;
use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

/// The method with attributes, visibility and signature `sig` (a `&self` receiver and plain
/// argument names) and the statements `body`; `dispatched` selects the two-copy form.
pub(crate) fn method(
    sig: TokenStream,
    body: TokenStream,
    flavor: &Flavor,
    dispatched: bool,
) -> syn::Result<(TokenStream, Option<Ident>)> {
    if !dispatched {
        return Ok((quote! { #sig { #body } }, None));
    }
    // the signature alone is parsed (the body can be thousands of lines)
    let item: syn::ImplItemFn = syn::parse2(quote! { #sig {} })?;
    let (attrs, vis, sig) = (&item.attrs, &item.vis, &item.sig);
    let mut args = Vec::new();
    for input in &sig.inputs {
        match input {
            syn::FnArg::Receiver(_) => {}
            syn::FnArg::Typed(t) => match &*t.pat {
                syn::Pat::Ident(p) => args.push(p.ident.clone()),
                other => return Err(syn::Error::new_spanned(other, "argument without a name")),
            },
        }
    }
    let name = &sig.ident;
    let with = format_ident!("{}_with", sig.ident);
    let mut inner = sig.clone();
    inner.ident = with.clone();
    inner.generics = syn::parse_quote! { <K: ::robodyn::dispatch::Arith> };
    let mut shadow = TokenStream::new();
    if let Some(m) = &flavor.mul_add {
        shadow.extend(quote! { let #m = K::#m; });
    }
    // the batched sines and cosines, shaped for the path's vectors (its `N` is inferred from
    // the one call, so the binding is only written where the body makes that call)
    if let Some(batch) = &flavor.sin_cos_n {
        if mentions(&body, &batch.to_string()) {
            shadow.extend(quote! { let #batch = K::#batch; });
        }
    }
    let doc = format!(
        " [`Self::{}`] with the arithmetic `K`: one compiled copy per path.",
        sig.ident
    );
    let method = quote! {
        #(#attrs)*
        #vis #sig {
            copies::#name::dispatch(
                #[inline(always)]
                || self.#with::<copies::#name::Portable>(#(#args),*),
                #[inline(always)]
                || self.#with::<copies::#name::Fused>(#(#args),*),
            )
        }

        #[doc = #doc]
        #[inline(always)]
        #inner {
            #shadow
            #body
        }
    };
    Ok((method, Some(name.clone())))
}

/// True when `ts` contains the identifier `name` (at any depth).
fn mentions(ts: &TokenStream, name: &str) -> bool {
    ts.clone().into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == name,
        proc_macro2::TokenTree::Group(g) => mentions(&g.stream(), name),
        _ => false,
    })
}

/// The module `copies` of a generated module whose dispatched methods are `names`: one
/// `robodyn::copies!` module per method (empty when nothing is dispatched).
pub(crate) fn copies(names: &[Ident]) -> TokenStream {
    if names.is_empty() {
        return quote! {};
    }
    quote! {
        /// The two compiled copies of each generated function, one module (and so one codegen
        /// unit, built in parallel with the others) per copy: see `robodyn::dispatch::Copies`.
        mod copies {
            ::robodyn::copies!(#(#names),*);
        }
    }
}
