//! The generated methods of [`crate::derivatives`]: partial derivatives of `τ` and `g`, `M⁻¹`,
//! the specialized forward dynamics and its derivatives, the JVP of `τ`, and per frame `J̇` and
//! the derivatives of the classical acceleration. Each method is one straight-line program, so a
//! function returning several matrices computes their common subexpressions once.

use super::code::{self, Lowered};
use super::module::{Coefs, Ctx, doc_attrs, ident, idx};
use crate::derivation::Derivation;
use crate::expr::{Id, Var};
use proc_macro2::TokenStream;
use quote::quote;

/// Extra inputs of a function: `Var::Input(k)` for `k` in `offset..offset + NQ` is `name[k - offset]`.
pub(crate) struct Inputs<'n>(pub(crate) &'n [&'n str]);

impl Ctx<'_> {
    /// Lowers `outputs` with extra named inputs (see [`Inputs`]), `nq` entries each.
    pub(crate) fn lower_with(
        &self,
        outputs: &[Id],
        coefs: Coefs,
        inputs: &Inputs<'_>,
        nq: usize,
    ) -> Lowered {
        self.lower_into(outputs, coefs, inputs, nq, None).0
    }

    /// [`Self::lower_with`], storing the outputs into `places` when the body is long (see
    /// [`code::lower_into`]; the `bool` tells whether it did).
    fn lower_into(
        &self,
        outputs: &[Id],
        coefs: Coefs,
        inputs: &Inputs<'_>,
        nq: usize,
        places: Option<&[syn::Expr]>,
    ) -> (Lowered, bool) {
        let base = self.leaf(coefs);
        let leaf = move |v: Var| match v {
            Var::Input(k) if nq > 0 && (k as usize) < inputs.0.len() * nq => {
                let name = ident(inputs.0[k as usize / nq]);
                let i = idx(k as usize % nq);
                quote! { #name[#i] }
            }
            other => base(other),
        };
        code::lower_into(self.arena, outputs, &leaf, &self.flavor, places)
    }

    /// `R × C` matrices from consecutive slices of lowered outputs (column-major storage).
    fn matrices(&self, outputs: &[TokenStream], shapes: &[(usize, usize)]) -> Vec<TokenStream> {
        let (t, na) = (&self.flavor.t, &self.flavor.na);
        let mut at = 0;
        shapes
            .iter()
            .map(|&(r, c)| {
                let block = &outputs[at..at + r * c];
                at += r * c;
                let cols = (0..c).map(|j| {
                    let col = block.iter().skip(j).step_by(c.max(1));
                    quote! { [#(#col),*] }
                });
                let (rr, cc) = (idx(r), idx(c));
                quote! { #na::SMatrix::<#t, #rr, #cc>::from_array_storage(#na::ArrayStorage([#(#cols),*])) }
            })
            .collect()
    }

    /// A body returning one matrix or a tuple of matrices (row-major `mats`), all from one program.
    pub(crate) fn matrices_fn(
        &self,
        mats: &[&[Vec<Id>]],
        coefs: Coefs,
        inputs: &Inputs<'_>,
        nq: usize,
    ) -> TokenStream {
        let flat: Vec<Id> = mats.iter().flat_map(|m| m.concat()).collect();
        let shapes: Vec<(usize, usize)> = mats
            .iter()
            .map(|m| (m.len(), m.first().map_or(0, |r| r.len())))
            .collect();
        // long bodies store into the matrices as they go (see `code::lower_into`)
        let res = self.results(&shapes);
        let (Lowered { stmts, outputs }, stored) =
            self.lower_into(&flat, coefs, inputs, nq, Some(&res.places));
        if stored {
            return res.body(&stmts);
        }
        let ms = self.matrices(&outputs, &shapes);
        if ms.len() == 1 {
            quote! { #(#stmts)* #(#ms)* }
        } else {
            quote! { #(#stmts)* (#(#ms),*) }
        }
    }
}

/// The robot type's derivative methods (inside its `impl` block).
pub(crate) fn methods(
    ctx: &Ctx<'_>,
    d: &Derivation,
    runtime: bool,
) -> syn::Result<Vec<TokenStream>> {
    let t = ctx.flavor.t.clone();
    let nq = d.robot.dof();
    let x = &d.derivatives;
    let none = Inputs(&[]);
    let mut out = Vec::new();

    let body = ctx.matrices_fn(&[&x.dtau_dq, &x.dtau_dqd], Coefs::Dynamic, &none, nq);
    out.push(ctx.method(
        quote! {
            /// Partial derivatives of the inverse dynamics, `(∂τ/∂q, ∂τ/∂q̇)` (`NQ × NQ`, row `i`
            /// column `j` is `∂τ_i/∂q_j`), at `(q, q̇, q̈)`; `∂τ/∂q̈` is [`Self::mass_matrix`].
            /// Elastic and friction forces included; the derivative of Coulomb friction's
            /// `sign(q̇)` is taken as 0 (exact away from `q̇ = 0`, where it does not exist).
            pub fn inverse_dynamics_derivatives(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> (SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>)
        },
        body,
    )?);

    let body = ctx.matrices_fn(&[&x.dg_dq], Coefs::Dynamic, &none, nq);
    out.push(ctx.method(
        quote! {
            /// Derivative of the gravity term, `∂g/∂q` (`NQ × NQ`, row `i` column `j` is `∂g_i/∂q_j`).
            pub fn gravity_derivative(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
        },
        body,
    )?);

    let body = ctx.matrices_fn(&[&x.mass_matrix_inverse], Coefs::Inertial, &none, nq);
    out.push(ctx.method(
        quote! {
            /// Inverse inertia matrix `M(q)⁻¹`, from a `Lᵀ D L` factorization generated for this
            /// model's sparsity (eliminating from the last coordinate; structural zeros of `M` cost
            /// nothing). Not checked: for parameters that make `M` indefinite the result is the
            /// inverse of an indefinite matrix, and infinite for a singular one; use
            /// [`Self::forward_dynamics`] for a checked solve.
            pub fn mass_matrix_inverse(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
        },
        body,
    )?);

    let dirs = Inputs(&["dq", "dqd", "dqdd"]);
    let Lowered { stmts, outputs } =
        ctx.lower_with(&x.inverse_dynamics_jvp, Coefs::Dynamic, &dirs, nq);
    let na = &ctx.flavor.na;
    out.push(ctx.method(
        quote! {
            /// Directional derivative of the inverse dynamics at `(q, q̇, q̈)` along
            /// `(dq, dq̇, dq̈)`: `∂τ/∂q dq + ∂τ/∂q̇ dq̇ + M(q) dq̈`, in one forward-mode pass (the
            /// cost of about two `inverse_dynamics` calls, not of the full Jacobians).
            pub fn inverse_dynamics_jvp(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>, dq: &SVector<#t, NQ>, dqd: &SVector<#t, NQ>, dqdd: &SVector<#t, NQ>) -> SVector<#t, NQ>
        },
        quote! {
            #(#stmts)*
            #na::SVector::<#t, NQ>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
        },
    )?);

    if runtime {
        let tau = Inputs(&["tau"]);
        let finite = quote! {
            ::robodyn::model::check_finite("q", q)?;
            ::robodyn::model::check_finite("qd", qd)?;
            ::robodyn::model::check_finite("tau", tau)?;
        };
        let Lowered { stmts, outputs } =
            ctx.lower_with(&x.forward_outputs(), Coefs::Dynamic, &tau, nq);
        let (qdd, piv) = outputs.split_at(nq);
        let how = match x.forward_method {
            crate::derivatives::ForwardMethod::Factorization => {
                "solved with the `Lᵀ D L` factorization generated for this model (no run-time matrix factorization)"
            }
            crate::derivatives::ForwardMethod::ArticulatedBody => {
                "computed by the articulated-body recursion generated for this model (its pivots `D_j` are those of `M`'s factorization)"
            }
        };
        let doc = super::module::doc_attrs(&format!(
            "Forward dynamics `q̈ = M(q)⁻¹ (τ − c − g − τ_j)`, {how}. Rejects non-finite inputs and a non-positive-definite `M` (a pivot ≤ 0)."
        ));
        out.push(ctx.method(
            quote! {
                #doc
                pub fn forward_dynamics(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, tau: &SVector<#t, NQ>) -> Result<SVector<#t, NQ>, ::robodyn::model::DynamicsError>
            },
            quote! {
                #finite
                #(#stmts)*
                let pivots: [#t; NQ] = [#(#piv),*];
                let qdd = #na::SVector::<#t, NQ>::from_array_storage(#na::ArrayStorage([[#(#qdd),*]]));
                ::robodyn::model::checked_solution(&pivots, qdd)
            },
        )?);

        let sig = quote! {
            pub fn forward_dynamics_derivatives(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, tau: &SVector<#t, NQ>) -> Result<(SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>), ::robodyn::model::DynamicsError>
        };
        if x.forward_derivatives_composed {
            let composed = composed_forward_derivatives(&ident("qd"));
            out.push(quote! {
                /// Derivatives of the forward dynamics at `(q, q̇, τ)`:
                /// `(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)` with `∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇)` evaluated at
                /// `q̈ = FD(q, q̇, τ)` and `∂q̈/∂τ = M⁻¹`: [`Self::forward_dynamics`],
                /// [`Self::inverse_dynamics_derivatives`] and [`Self::mass_matrix_inverse`]
                /// combined with two dense products (this model's one-program form would be
                /// very large; `[model] forward_dynamics_derivatives` chooses). Errors as
                /// `forward_dynamics`.
                #sig { #composed }
            });
        } else {
            // the pivots, then the three matrices; a long body stores into them as it goes
            let res = ctx.results(&[(nq, nq); 3]);
            let places: Vec<syn::Expr> = (0..nq)
                .map(|i| {
                    let i = idx(i);
                    syn::parse_quote! { pivots[#i] }
                })
                .chain(res.places.iter().cloned())
                .collect();
            let outputs = x.forward_derivative_outputs();
            let (Lowered { stmts, outputs }, stored) =
                ctx.lower_into(&outputs, Coefs::Dynamic, &tau, nq, Some(&places));
            let (decls, piv, ms) = if stored {
                let decls = &res.decls;
                let decls = quote! { let mut pivots: [#t; NQ] = [0.0; NQ]; #decls };
                let ms = res.names.iter().map(|n| quote! { #n }).collect();
                (decls, quote! {}, ms)
            } else {
                let (piv, rest) = outputs.split_at(nq);
                let ms = ctx.matrices(rest, &[(nq, nq), (nq, nq), (nq, nq)]);
                (
                    quote! {},
                    quote! { let pivots: [#t; NQ] = [#(#piv),*]; },
                    ms,
                )
            };
            out.push(ctx.method(
                quote! {
                    /// Derivatives of the forward dynamics at `(q, q̇, τ)`:
                    /// `(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ)` with `∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇)` evaluated at
                    /// `q̈ = FD(q, q̇, τ)` and `∂q̈/∂τ = M⁻¹`, all from one program sharing the
                    /// factorization of [`Self::forward_dynamics`]. Errors as `forward_dynamics`.
                    #sig
                },
                quote! {
                    #finite
                    #decls
                    #(#stmts)*
                    #piv
                    ::robodyn::model::checked_pivots(&pivots)?;
                    Ok((#(#ms),*))
                },
            )?);
        }
    }
    Ok(out)
}

/// The body of a `forward_dynamics_derivatives` composed at run time, over the arguments `q`,
/// `rate` and `tau`: `−M⁻¹ ∂τ/∂(q, rate)` at the generated forward dynamics' acceleration, and
/// `M⁻¹`.
pub(crate) fn composed_forward_derivatives(rate: &proc_macro2::Ident) -> TokenStream {
    quote! {
        let acc = self.forward_dynamics(q, #rate, tau)?;
        let (dtau_dq, dtau_drate) = self.inverse_dynamics_derivatives(q, #rate, &acc);
        let minv = self.mass_matrix_inverse(q);
        Ok((-(minv * dtau_dq), -(minv * dtau_drate), minv))
    }
}

/// Per-frame derivative methods and their `Frame` dispatchers (inside the robot's `impl`).
pub(crate) fn frame_methods(ctx: &Ctx<'_>, d: &Derivation) -> syn::Result<Vec<TokenStream>> {
    let t = ctx.flavor.t.clone();
    let nq = d.robot.dof();
    let none = Inputs(&[]);
    let mut out = Vec::new();
    let mut jd_arms = Vec::new();
    let mut acc_arms = Vec::new();
    for (f, fd) in d.frames.iter().zip(&d.derivatives.frames) {
        let v = ident(&super::names::camel_case(&f.name));
        let jd_fn = ident(&format!("{}_jacobian_dot", f.name));
        let acc_fn = ident(&format!("{}_acceleration_derivatives", f.name));
        let jd_doc = doc_attrs(&format!(
            "Time derivative `J̇(q, q̇) = Σ_k ∂J/∂q_k q̇_k` of the geometric Jacobian of frame `{}` (6 × NQ, base-frame coordinates, rows 0–2 linear, 3–5 angular): `J̇ q̇` is [`Self::{}_jacobian_dot_qdot`], the classical acceleration of the origin at `q̈ = 0`.",
            f.name, f.name
        ));
        let acc_doc = doc_attrs(&format!(
            "Derivatives `(∂a/∂q, ∂a/∂q̇, ∂a/∂q̈)` (each 6 × NQ) of the acceleration `a = J q̈ + J̇ q̇` of frame `{}`: the classical acceleration of its origin (rows 0–2, the second time derivative of its position, so the point differentiated moves with the frame) and its angular acceleration (rows 3–5), base-frame coordinates. `∂a/∂q̈` is the Jacobian.",
            f.name
        ));
        let body = ctx.matrices_fn(&[&fd.jacobian_dot], Coefs::Dynamic, &none, nq);
        out.push(ctx.method(
            quote! { #jd_doc pub fn #jd_fn(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> },
            body,
        )?);
        let body = ctx.matrices_fn(
            &[&fd.da_dq, &fd.da_dqd, &fd.da_dqdd],
            Coefs::Dynamic,
            &none,
            nq,
        );
        out.push(ctx.method(
            quote! { #acc_doc pub fn #acc_fn(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> (SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>) },
            body,
        )?);
        jd_arms.push(quote! { Frame::#v => self.#jd_fn(q, qd) });
        acc_arms.push(quote! { Frame::#v => self.#acc_fn(q, qd, qdd) });
    }
    out.push(quote! {
        /// `J̇(q, q̇)` of `frame` (see the per-frame `*_jacobian_dot`).
        pub fn jacobian_dot(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> {
            match frame { #(#jd_arms),* }
        }
        /// `(∂a/∂q, ∂a/∂q̇, ∂a/∂q̈)` of the classical acceleration of `frame` (see the per-frame
        /// `*_acceleration_derivatives`).
        pub fn acceleration_derivatives(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> (SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>) {
            match frame { #(#acc_arms),* }
        }
    });
    Ok(out)
}
