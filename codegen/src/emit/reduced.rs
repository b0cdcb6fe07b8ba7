//! The generated module of a reduced model (coordinates `q_b` held at `q_b,d`): the reduced
//! inertia `M_aa`, the coupling `M_ab`, the non-inertial terms `n_a`, `n_b`, and the laws built on
//! them (forward dynamics, constraint forces, zero-force torque, feedback linearization). A
//! floating-base model's reduction keeps the base free: its configuration `q` has `NQ = NA + 1`
//! entries (base position and quaternion, then the free joints) and its velocity `NA` (the
//! base's six, then the free joints), Pinocchio's free-flyer convention as in the full model.

use super::module::{Coefs, Ctx, EmitOptions, doc_attrs, ident, idx};
use super::names;
use crate::derivation::Derivation;
use crate::reduction::Reduction;
use quote::quote;

/// Renders the reduced module as formatted Rust source.
pub fn module(d: &Derivation, r: &Reduction, opts: &EmitOptions) -> Result<String, syn::Error> {
    let parts = Parts {
        arena: &d.arena,
        robot: &d.robot,
        inertial: &d.inertial,
        dynamic: &d.dynamic,
        free_names: {
            let names = d.robot.coordinate_names();
            r.free.iter().map(|&i| names[i].clone()).collect()
        },
        floating: false,
    };
    render(&parts, r, opts)
}

/// Renders the reduced module of floating-base model `d` (the base stays free).
pub fn module_floating(
    d: &crate::floating::FloatingDerivation,
    r: &Reduction,
    opts: &EmitOptions,
) -> Result<String, syn::Error> {
    let names = d.robot.coordinate_names();
    let parts = Parts {
        arena: &d.arena,
        robot: &d.robot,
        inertial: &d.inertial,
        dynamic: &d.dynamic,
        free_names: super::floating::BASE_VELOCITY
            .iter()
            .map(|s| s.to_string())
            .chain(r.free.iter().map(|&i| names[i].clone()))
            .collect(),
        floating: true,
    };
    render(&parts, r, opts)
}

/// What the two kinds of derivation share for rendering a reduction.
struct Parts<'d> {
    arena: &'d crate::expr::Arena,
    robot: &'d crate::model::Robot,
    inertial: &'d crate::derivation::CoefficientSet,
    dynamic: &'d crate::derivation::CoefficientSet,
    /// Names of the rows of `M_aa` (a floating base's six velocity coordinates first).
    free_names: Vec<String>,
    floating: bool,
}

fn render(d: &Parts<'_>, r: &Reduction, opts: &EmitOptions) -> Result<String, syn::Error> {
    if !opts.runtime() {
        return Err(syn::Error::new(
            proc_macro2::Span::call_site(),
            "reduced models need the runtime crate (std, f64): generate them without `no_std`/`f32`",
        ));
    }
    let ctx = Ctx {
        arena: d.arena,
        symbols: &r.symbols,
        inertial: d.inertial,
        dynamic: d.dynamic,
        flavor: opts.flavor(),
        dispatched: opts.dispatched(),
        floating: d.floating,
        copies: Default::default(),
    };
    let names_all = d.robot.coordinate_names();
    let free: Vec<&str> = d.free_names.iter().map(String::as_str).collect();
    let fixed: Vec<&str> = r.fixed.iter().map(|&i| names_all[i].as_str()).collect();
    let (na, nb) = (idx(free.len()), idx(r.fixed.len()));
    let nq = idx(free.len() + usize::from(d.floating));
    // the velocity's name in the generated expressions (`v` on a floating base, as in the full
    // model's module)
    let vn = ident(if d.floating { "v" } else { "qd" });
    let quaternion = if d.floating {
        quote! { ::robodyn::model::check_quaternion(q)?; }
    } else {
        quote! {}
    };
    let nq_doc = if d.floating {
        "Number of configuration entries (the base's position and quaternion x y z w, then the free joints)."
    } else {
        "Number of configuration entries (= `NA`)."
    };
    let free_doc = if d.floating {
        "Names of the free velocity coordinates: the base's six (base frame), then the free joints."
    } else {
        "Names of the free coordinates `q_a`."
    };
    let (p, pm) = (idx(d.dynamic.len()), idx(d.inertial.len()));
    let modname = ident(&r.name);
    let tname = ident(&names::camel_case(&r.name));
    let (fields, default_impl) = ctx.params_items(
        &tname,
        "Nominal values of the full model; fixed coordinates held at 0.",
        "The reduced robot with default parameters.",
    );
    let (in_init, dyn_init) = (
        ctx.coefficient_init(d.inertial),
        ctx.coefficient_init(d.dynamic),
    );
    let maa = ctx.matrix_fn(&r.m_aa, Coefs::Inertial);
    let mab = ctx.matrix_fn(&r.m_ab, Coefs::Inertial);
    let n_a = ctx.vector_fn(&r.n_a, Coefs::Dynamic);
    let n_b = ctx.vector_fn(&r.n_b, Coefs::Dynamic);
    let methods = [
        (
            quote! {
                /// Reduced inertia `M_aa(q_a)` (at `q_b = q_b,d`).
                pub fn mass_matrix(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NA, NA>
            },
            maa,
        ),
        (
            quote! {
                /// Coupling block `M_ab(q_a)`.
                pub fn coupling_matrix(&self, q: &SVector<f64, NQ>) -> SMatrix<f64, NA, NB>
            },
            mab,
        ),
        (
            quote! {
                /// Non-inertial terms on the free coordinates, `n_a(q_a, q̇_a) = c_a + g_a + τ_j,a` at `q̇_b = 0`.
                pub fn bias(&self, q: &SVector<f64, NQ>, #vn: &SVector<f64, NA>) -> SVector<f64, NA>
            },
            n_a,
        ),
        (
            quote! {
                /// Non-inertial terms on the fixed coordinates, `n_b(q_a, q̇_a)`.
                pub fn constraint_bias(&self, q: &SVector<f64, NQ>, #vn: &SVector<f64, NA>) -> SVector<f64, NB>
            },
            n_b,
        ),
    ]
    .into_iter()
    .map(|(sig, body)| ctx.method(sig, body))
    .collect::<syn::Result<Vec<_>>>()?;
    let doc = format!(
        "Reduced dynamics of `{}` with `{}` held fixed (h(q) = q_b − q_b,d = 0).\n\nFree coordinates q_a = ({}); the fixed values q_b,d are fields of [`Params`].\n\n```text\nM_aa(q_a) q̈_a + n_a(q_a, q̇_a) = τ_a\nλ = M_abᵀ q̈_a + n_b − τ_b\n```",
        d.robot.name,
        fixed.join(", "),
        free.join(", ")
    );
    let doc = doc_attrs(&doc);
    let prelude = &ctx.flavor.prelude;
    let copies = ctx.take_copies();
    let tokens = quote! {
        #doc
        pub mod #modname {
            // Parameter and coordinate names follow the model file (I1, Im2, ...), as in textbooks.
            #![allow(non_snake_case)]
            // Geometry and inertia from data files carry all the digits they were given.
            #![allow(clippy::excessive_precision)]
            // Numeric model values such as 1.5707963 are data, not approximations of constants.
            #![allow(clippy::approx_constant)]
            // Terms come out of the symbolic engine in canonical order, `-x + y` included.
            #![allow(clippy::neg_multiply)]
            #![allow(unused_variables)]

            use ::robodyn::nalgebra::{SMatrix, SVector};
            #prelude
            #copies

            /// Number of free (velocity) coordinates.
            pub const NA: usize = #na;
            #[doc = #nq_doc]
            pub const NQ: usize = #nq;
            /// Number of fixed coordinates.
            pub const NB: usize = #nb;
            #[doc = #free_doc]
            pub const FREE: [&str; NA] = [#(#free),*];
            /// Names of the fixed coordinates `q_b` (their values are parameters).
            pub const FIXED: [&str; NB] = [#(#fixed),*];

            /// Parameters: those of the full model, then the fixed values `q_b,d`.
            #[derive(Debug, Clone, Copy, PartialEq)]
            pub struct Params { #(#fields),* }

            /// The reduced robot.
            #[derive(Debug, Clone, PartialEq)]
            pub struct #tname {
                params: Params,
                inertial: [f64; #pm],
                dynamic: [f64; #p],
            }

            #default_impl

            impl #tname {
                /// The reduced robot with the given parameters.
                pub fn new(params: Params) -> Self {
                    let inertial = #in_init;
                    let dynamic = #dyn_init;
                    #tname { params, inertial, dynamic }
                }
                /// The parameters.
                pub fn params(&self) -> &Params { &self.params }
                #(#methods)*
                /// Reduced forward dynamics `q̈_a = M_aa⁻¹ (τ_a − n_a)`.
                pub fn forward_dynamics(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NA>, tau_a: &SVector<f64, NA>) -> Result<SVector<f64, NA>, ::robodyn::model::DynamicsError> {
                    ::robodyn::model::check_finite("q", q)?;
                    ::robodyn::model::check_finite("qd", qd)?;
                    ::robodyn::model::check_finite("tau", tau_a)?;
                    #quaternion
                    ::robodyn::model::solve_forward(self.mass_matrix(q), tau_a - self.bias(q, qd))
                }
                /// Constraint forces `λ = M_abᵀ q̈_a + n_b − τ_b` (the generalized force the constraint
                /// applies on `q_b`).
                pub fn constraint_forces(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NA>, qdd: &SVector<f64, NA>, tau_b: &SVector<f64, NB>) -> SVector<f64, NB> {
                    self.coupling_matrix(q).transpose() * qdd + self.constraint_bias(q, qd) - tau_b
                }
                /// The torque on the fixed coordinates for which the constraint force vanishes:
                /// `τ_b = M_abᵀ M_aa⁻¹ (τ_a − n_a) + n_b`.
                pub fn zero_force_torque(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NA>, tau_a: &SVector<f64, NA>) -> Result<SVector<f64, NB>, ::robodyn::model::DynamicsError> {
                    let qdd = self.forward_dynamics(q, qd, tau_a)?;
                    Ok(self.coupling_matrix(q).transpose() * qdd + self.constraint_bias(q, qd))
                }
                /// Feedback linearization: `τ_a = M_aa a + n_a`, `τ_b = M_abᵀ a + n_b − λ_d` give
                /// `q̈_a = a` and `λ = λ_d`.
                pub fn control_law(&self, q: &SVector<f64, NQ>, qd: &SVector<f64, NA>, a: &SVector<f64, NA>, lambda_d: &SVector<f64, NB>) -> (SVector<f64, NA>, SVector<f64, NB>) {
                    let tau_a = self.mass_matrix(q) * a + self.bias(q, qd);
                    let tau_b = self.coupling_matrix(q).transpose() * a + self.constraint_bias(q, qd) - lambda_d;
                    (tau_a, tau_b)
                }
            }
        }
    };
    let file = super::module::splice_file(&ctx.flavor, tokens)?;
    Ok(format!(
        "// @generated by robodyn-codegen {} from {} (reduced: {} fixed). Do not edit: change the model file and rebuild.\n\n{}",
        env!("CARGO_PKG_VERSION"),
        d.robot.path,
        fixed.join(", "),
        prettyplease::unparse(&file)
    ))
}
