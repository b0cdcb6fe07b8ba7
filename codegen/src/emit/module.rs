//! The generated module of one model: header, constants, `Params`, the robot type with its
//! coefficient arrays, one documented method per derived quantity, and the runtime trait impls.
//! Output goes through `syn` and `prettyplease`; the header is the only text outside the token tree.

use super::code::{self, Lowered};
use super::names;
use crate::derivation::{CoefficientSet, Derivation};
use crate::expr::print::{Style, render};
use crate::expr::{Id, Var};
use crate::progress::Stage;
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;

/// Options of the emitted code.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct EmitOptions {
    /// Use `f32` instead of `f64`.
    pub float32: bool,
    /// Generate `no_std` code: only `nalgebra` (no default features) and `libm` are used; the
    /// runtime traits, `forward_dynamics`, `forward_dynamics_derivatives`,
    /// `elastic_inverse_dynamics`, the feedback linearization and `Pose` (which need the runtime
    /// crate) are left out.
    pub no_std: bool,
}

impl EmitOptions {
    /// True when the code may use the runtime crate (std and f64).
    pub fn runtime(&self) -> bool {
        !self.float32 && !self.no_std
    }
    /// The lowering flavour.
    pub fn flavor(&self) -> code::Flavor {
        let mut f = code::Flavor::new(self.float32, self.no_std).spliced();
        if self.dispatched() {
            f.piece = Some(quote! { K::piece });
        }
        f
    }
    /// True when each generated function is compiled twice, portable and AVX2+FMA, and chosen
    /// at run time (`robodyn::dispatch`; needs the runtime crate, so not for `no_std`).
    pub fn dispatched(&self) -> bool {
        !self.no_std
    }
}

/// Which coefficient array a function reads.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Coefs {
    Inertial,
    Dynamic,
}

/// What lowering needs to spell variables: the arena, the parameter names and the two
/// coefficient sets.
pub(crate) struct Ctx<'d> {
    pub(crate) arena: &'d crate::expr::Arena,
    pub(crate) symbols: &'d [crate::model::Symbol],
    pub(crate) inertial: &'d CoefficientSet,
    pub(crate) dynamic: &'d CoefficientSet,
    pub(crate) flavor: code::Flavor,
    /// See [`EmitOptions::dispatched`].
    pub(crate) dispatched: bool,
    /// A floating-base model: coordinates are read from `q` (position, quaternion, joints), `v`
    /// and `a` (base then joints) instead of `q`, `qd`, `qdd`.
    pub(crate) floating: bool,
    /// The dispatched methods made so far, sorted (their `copies` modules).
    pub(crate) copies: std::cell::RefCell<std::collections::BTreeSet<Ident>>,
}

/// Doc attributes for `text`: one `#[doc]` per line, wrapped at 96 columns (prettyplease prints
/// them as `///` lines; code blocks and list items are kept intact).
pub fn doc_attrs(text: &str) -> TokenStream {
    let mut lines: Vec<String> = Vec::new();
    let mut in_code = false;
    for raw in text.lines() {
        if raw.trim_start().starts_with("```") {
            in_code = !in_code;
        }
        if in_code || raw.len() <= 96 || raw.trim_start().starts_with("```") {
            lines.push(raw.to_string());
            continue;
        }
        let indent = if raw.starts_with("- ") { "  " } else { "" };
        let mut cur = String::new();
        for w in raw.split(' ') {
            // never break inside an inline code span, nor before a word that would start a
            // Markdown list item on the next line
            let in_span = cur.matches('`').count() % 2 == 1;
            let marker = matches!(w, "+" | "-" | "*" | ">" | "#")
                || (w.ends_with('.') && w[..w.len() - 1].chars().all(|c| c.is_ascii_digit()));
            if !cur.is_empty() && cur.len() + 1 + w.len() > 96 && !in_span && !marker {
                lines.push(std::mem::take(&mut cur));
                cur.push_str(indent);
            }
            if !cur.is_empty() && !cur.ends_with(' ') {
                cur.push(' ');
            }
            cur.push_str(w);
        }
        lines.push(cur);
    }
    let attrs = lines.iter().map(|l| {
        let l = if l.is_empty() {
            String::new()
        } else {
            format!(" {l}")
        };
        quote! { #[doc = #l] }
    });
    quote! { #(#attrs)* }
}

/// An unsuffixed integer literal (`3`, not `3usize`).
pub fn idx(i: usize) -> proc_macro2::Literal {
    proc_macro2::Literal::usize_unsuffixed(i)
}

/// The result matrices of a body that stores its outputs where it computes them (see
/// [`Ctx::results`]): `out` for one matrix, `out0`, `out1`, … for several.
pub(crate) struct Results {
    /// One place per output: each matrix's entries row by row, one matrix after the other.
    pub(crate) places: Vec<syn::Expr>,
    /// `let mut outK = SMatrix::zeros();` for each matrix.
    pub(crate) decls: TokenStream,
    /// The matrices, in order.
    pub(crate) names: Vec<Ident>,
}

impl Results {
    /// The declarations, `stmts`, then the matrix (or the tuple of matrices).
    pub(crate) fn body(&self, stmts: &[TokenStream]) -> TokenStream {
        let (decls, names) = (&self.decls, &self.names);
        match names.as_slice() {
            [one] => quote! { #decls #(#stmts)* #one },
            _ => quote! { #decls #(#stmts)* (#(#names),*) },
        }
    }
}

pub(crate) fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

impl Ctx<'_> {
    /// A generated method from its signature (with docs) and body, in two copies when dispatched
    /// ([`super::multiversion`]).
    pub(crate) fn method(&self, sig: TokenStream, body: TokenStream) -> syn::Result<TokenStream> {
        let (method, name) = super::multiversion::method(sig, body, &self.flavor, self.dispatched)?;
        self.copies.borrow_mut().extend(name);
        Ok(method)
    }

    /// The `copies` module of the methods made so far (see [`super::multiversion::copies`]),
    /// which starts a new list.
    pub(crate) fn take_copies(&self) -> TokenStream {
        let names: Vec<Ident> = std::mem::take(&mut *self.copies.borrow_mut())
            .into_iter()
            .collect();
        super::multiversion::copies(&names)
    }

    pub(crate) fn leaf(&self, coefs: Coefs) -> impl Fn(Var) -> TokenStream + '_ {
        let floating = self.floating;
        move |v| match v {
            Var::Q(i) if floating => {
                let i = idx(i as usize + 7);
                quote! { q[#i] }
            }
            Var::Qd(i) if floating => {
                let i = idx(i as usize + 6);
                quote! { v[#i] }
            }
            Var::Qdd(i) if floating => {
                let i = idx(i as usize + 6);
                quote! { a[#i] }
            }
            Var::Base(k) => {
                let k = k as usize;
                match k {
                    0..7 => {
                        let i = idx(k);
                        quote! { q[#i] }
                    }
                    7..13 => {
                        let i = idx(k - 7);
                        quote! { v[#i] }
                    }
                    _ => {
                        let i = idx(k - 13);
                        quote! { a[#i] }
                    }
                }
            }
            Var::Q(i) => {
                let i = idx(i as usize);
                quote! { q[#i] }
            }
            Var::Qd(i) => {
                let i = idx(i as usize);
                quote! { qd[#i] }
            }
            Var::Qdd(i) => {
                let i = idx(i as usize);
                quote! { qdd[#i] }
            }
            Var::Param(i) => {
                let f = ident(&self.symbols[i as usize].name);
                quote! { self.params.#f }
            }
            Var::Coef(k) => {
                let (set, arr) = match coefs {
                    Coefs::Inertial => (self.inertial, quote! { self.inertial }),
                    Coefs::Dynamic => (self.dynamic, quote! { self.dynamic }),
                };
                let p = idx(set.position(k as usize).unwrap_or(usize::MAX));
                quote! { #arr[#p] }
            }
            Var::Input(i) => {
                let i = idx(i as usize);
                quote! { input[#i] }
            }
        }
    }

    pub(crate) fn body(&self, outputs: &[Id], coefs: Coefs) -> Lowered {
        self.body_into(outputs, coefs, None).0
    }

    /// [`Self::body`], storing the outputs into `places` when the body is long (see
    /// [`code::lower_into`]; the `bool` tells whether it did).
    pub(crate) fn body_into(
        &self,
        outputs: &[Id],
        coefs: Coefs,
        places: Option<&[syn::Expr]>,
    ) -> (Lowered, bool) {
        let leaf = self.leaf(coefs);
        code::lower_into(self.arena, outputs, &leaf, &self.flavor, places)
    }

    /// Zeroed result matrices of `shapes` (rows, columns) for a body that stores its outputs
    /// where it computes them ([`code::lower_into`]).
    pub(crate) fn results(&self, shapes: &[(usize, usize)]) -> Results {
        let (t, na) = (&self.flavor.t, &self.flavor.na);
        let names: Vec<Ident> = (0..shapes.len())
            .map(|k| match shapes.len() {
                1 => ident("out"),
                _ => ident(&format!("out{k}")),
            })
            .collect();
        let places = names
            .iter()
            .zip(shapes)
            .flat_map(|(name, &(r, c))| code::places(name, r * c, c))
            .collect();
        let decls = names.iter().zip(shapes).map(|(name, &(r, c))| {
            let (ri, ci) = (idx(r), idx(c));
            if c == 1 {
                quote! { let mut #name = #na::SVector::<#t, #ri>::zeros(); }
            } else {
                quote! { let mut #name = #na::SMatrix::<#t, #ri, #ci>::zeros(); }
            }
        });
        Results {
            places,
            decls: quote! { #(#decls)* },
            names,
        }
    }

    /// A function body returning an `R × C` matrix built from `rows`.
    pub(crate) fn matrix_fn(&self, rows: &[Vec<Id>], coefs: Coefs) -> TokenStream {
        let (t, na) = (&self.flavor.t, &self.flavor.na);
        let r = idx(rows.len());
        let c = idx(rows.first().map_or(0, |x| x.len()));
        let flat: Vec<Id> = rows.concat();
        let ncols = rows.first().map_or(0, |x| x.len());
        let res = self.results(&[(rows.len(), ncols)]);
        let (Lowered { stmts, outputs }, stored) = self.body_into(&flat, coefs, Some(&res.places));
        if stored {
            return res.body(&stmts);
        }
        // built in place, column by column (nalgebra's storage order), instead of copied from a
        // row-major slice
        let cols = (0..ncols).map(|j| {
            let col = outputs.iter().skip(j).step_by(ncols.max(1));
            quote! { [#(#col),*] }
        });
        quote! {
            #(#stmts)*
            #na::SMatrix::<#t, #r, #c>::from_array_storage(#na::ArrayStorage([#(#cols),*]))
        }
    }

    pub(crate) fn vector_fn(&self, v: &[Id], coefs: Coefs) -> TokenStream {
        let (t, na) = (&self.flavor.t, &self.flavor.na);
        let n = idx(v.len());
        let res = self.results(&[(v.len(), 1)]);
        let (Lowered { stmts, outputs }, stored) = self.body_into(v, coefs, Some(&res.places));
        if stored {
            return res.body(&stmts);
        }
        quote! {
            #(#stmts)*
            #na::SVector::<#t, #n>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
        }
    }

    pub(crate) fn params_leaf(&self) -> impl Fn(Var) -> TokenStream + '_ {
        let t = self.flavor.t.clone();
        move |v| match v {
            Var::Param(i) => {
                let f = ident(&self.symbols[i as usize].name);
                quote! { params.#f }
            }
            _ => quote! { #t::NAN },
        }
    }

    /// The fields of `Params` (one per symbol, documented with its meaning and nominal value)
    /// and, when every symbol has a nominal value, `Default` for `Params` and the robot type.
    pub(crate) fn params_items(
        &self,
        tname: &Ident,
        params_doc: &str,
        robot_doc: &str,
    ) -> (Vec<TokenStream>, TokenStream) {
        let t = &self.flavor.t;
        let fields = self
            .symbols
            .iter()
            .map(|s| {
                let f = ident(&s.name);
                let doc = match (&s.doc, s.nominal) {
                    (Some(doc), Some(v)) => format!("{doc} (nominal {v})."),
                    (Some(doc), None) => format!("{doc}."),
                    (None, Some(v)) => format!("Parameter `{}` (nominal {v}).", s.name),
                    (None, None) => format!("Parameter `{}`.", s.name),
                };
                quote! { #[doc = #doc] pub #f: #t }
            })
            .collect();
        let Some(vals) = self
            .symbols
            .iter()
            .map(|s| s.nominal)
            .collect::<Option<Vec<f64>>>()
        else {
            return (fields, quote! {});
        };
        let inits = self.symbols.iter().zip(vals).map(|(s, v)| {
            let f = ident(&s.name);
            let lit = code::float_lit(v.abs());
            if v < 0.0 {
                quote! { #f: -#lit }
            } else {
                quote! { #f: #lit }
            }
        });
        let default_impl = quote! {
            impl Default for Params {
                #[doc = #params_doc]
                fn default() -> Self { Params { #(#inits),* } }
            }
            impl Default for #tname {
                #[doc = #robot_doc]
                fn default() -> Self { Self::new(Params::default()) }
            }
        };
        (fields, default_impl)
    }

    /// The block computing the values of a coefficient set from `params` (closed forms).
    pub(crate) fn coefficient_init(&self, set: &CoefficientSet) -> TokenStream {
        let pleaf = self.params_leaf();
        // not inside a method generic over the path: the body stays whole
        let flavor = code::Flavor {
            piece: None,
            ..self.flavor.clone()
        };
        let Lowered { stmts, outputs } = code::lower(self.arena, &set.values, &pleaf, &flavor);
        quote! { { #(#stmts)* [#(#outputs),*] } }
    }

    pub(crate) fn coefficient_docs(&self, set: &CoefficientSet) -> String {
        let syms = &self.symbols;
        let namer = |v: Var| match v {
            Var::Param(i) => syms[i as usize].name.clone(),
            _ => "?".into(),
        };
        // a text block: formulas are wrapped at `+`/`-` with an indent, never reflowed as markdown
        let mut s = String::from("\n\n```text");
        for (k, (n, &v)) in set.names.iter().zip(&set.values).enumerate() {
            let f = render(self.arena, v, Style::Text, &namer);
            let mut line = format!("a[{k}] = {n} = ");
            for (i, term) in f.split(" + ").enumerate() {
                let piece = if i == 0 {
                    term.to_string()
                } else {
                    format!("+ {term}")
                };
                if line.len() + piece.len() > 92 && !line.trim_end().ends_with('=') {
                    s.push('\n');
                    s.push_str(line.trim_end());
                    line = String::from("        ");
                }
                line.push_str(&piece);
                line.push(' ');
            }
            s.push('\n');
            s.push_str(line.trim_end());
        }
        s.push_str("\n```");
        s
    }
}

/// Renders the module for `d` as formatted Rust source.
pub fn module(d: &Derivation, opts: &EmitOptions) -> Result<String, syn::Error> {
    module_with_progress(d, opts, &mut |_| {})
}

/// The items every generated robot module shares: the coefficient constants, `Params`, the
/// robot type with its coefficient arrays (and `Default` when every parameter has a nominal
/// value), and the constructor and accessors that open its `impl`.
pub(crate) struct RobotItems {
    /// `P`, `P_INERTIAL`, `COEFFICIENTS`, `INERTIAL_COEFFICIENTS`.
    pub(crate) consts: TokenStream,
    /// `Params`, the robot type, `Default`.
    pub(crate) types: TokenStream,
    /// `new`, `params`, `coefficients`, `inertial_coefficients`.
    pub(crate) accessors: TokenStream,
}

impl Ctx<'_> {
    /// The [`RobotItems`] of type `tname` documented by `type_doc`, with the coefficient docs
    /// `dyn_doc` and `in_doc` (their first line) of the two sets.
    pub(crate) fn robot_items(
        &self,
        tname: &Ident,
        type_doc: &TokenStream,
        (dyn_doc, in_doc): (&str, &str),
    ) -> RobotItems {
        let t = &self.flavor.t;
        let (p, pm) = (idx(self.dynamic.len()), idx(self.inertial.len()));
        let (dyn_names, in_names) = (&self.dynamic.names, &self.inertial.names);
        let dyn_doc = doc_attrs(&format!(
            "{dyn_doc}; closed forms:{}",
            self.coefficient_docs(self.dynamic)
        ));
        let in_doc = doc_attrs(&format!(
            "{in_doc}; closed forms:{}",
            self.coefficient_docs(self.inertial)
        ));
        let (fields, default_impl) = self.params_items(
            tname,
            "The nominal values given in the model file.",
            "The robot with nominal parameters.",
        );
        let (in_init, dyn_init) = (
            self.coefficient_init(self.inertial),
            self.coefficient_init(self.dynamic),
        );
        RobotItems {
            consts: quote! {
                /// Number of coefficients of the full model.
                pub const P: usize = #p;
                /// Number of coefficients of the inertial term.
                pub const P_INERTIAL: usize = #pm;
                #dyn_doc
                pub const COEFFICIENTS: [&str; P] = [#(#dyn_names),*];
                #in_doc
                pub const INERTIAL_COEFFICIENTS: [&str; P_INERTIAL] = [#(#in_names),*];
            },
            types: quote! {
                /// Symbolic parameters of the model (SI units).
                #[derive(Debug, Clone, Copy, PartialEq)]
                pub struct Params { #(#fields),* }

                #type_doc
                #[derive(Debug, Clone, PartialEq)]
                pub struct #tname {
                    params: Params,
                    inertial: [#t; P_INERTIAL],
                    dynamic: [#t; P],
                }

                #default_impl
            },
            accessors: quote! {
                /// The robot with the given parameters; computes the coefficient values once.
                pub fn new(params: Params) -> Self {
                    let inertial = #in_init;
                    let dynamic = #dyn_init;
                    #tname { params, inertial, dynamic }
                }

                /// The parameters.
                pub fn params(&self) -> &Params { &self.params }

                /// The coefficients `a` of the full model (see [`COEFFICIENTS`]).
                pub fn coefficients(&self) -> SVector<#t, P> { SVector::<#t, P>::from_column_slice(&self.dynamic) }

                /// The coefficients `a_M` of the inertial term (see [`INERTIAL_COEFFICIENTS`]).
                pub fn inertial_coefficients(&self) -> SVector<#t, P_INERTIAL> { SVector::<#t, P_INERTIAL>::from_column_slice(&self.inertial) }
            },
        }
    }
}

/// [`module`], calling `progress` as each emission [`Stage`] starts.
pub fn module_with_progress(
    d: &Derivation,
    opts: &EmitOptions,
    progress: &mut dyn FnMut(Stage),
) -> Result<String, syn::Error> {
    progress(Stage::Emission);
    let ctx = Ctx {
        arena: &d.arena,
        symbols: &d.robot.symbols,
        inertial: &d.inertial,
        dynamic: &d.dynamic,
        flavor: opts.flavor(),
        dispatched: opts.dispatched(),
        floating: false,
        copies: Default::default(),
    };
    let robot = &d.robot;
    let coords = robot.coordinate_names();
    let (p_n, pm_n) = (d.dynamic.len(), d.inertial.len());
    let tokens = super::prefetch::twice(
        &ctx.flavor.prefetch,
        ctx.arena,
        || -> Result<TokenStream, syn::Error> {
            let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
            let nq = idx(robot.dof());
            let modname = ident(&robot.name);
            let tname = ident(&names::camel_case(&robot.name));
            let sym_names: Vec<&str> = robot.symbols.iter().map(|s| s.name.as_str()).collect();
            let nsym = idx(sym_names.len());

            let m_body = ctx.matrix_fn(&d.mass_matrix, Coefs::Inertial);
            let ym_body = ctx.matrix_fn(&d.inertial_regressor, Coefs::Inertial);
            let y_body = ctx.matrix_fn(&d.regressor, Coefs::Dynamic);
            let tau_body = ctx.vector_fn(&d.inverse_dynamics, Coefs::Dynamic);
            let g_body = ctx.vector_fn(&d.gravity, Coefs::Dynamic);
            let c_body = ctx.vector_fn(&d.coriolis, Coefs::Dynamic);
            let cm_body = ctx.matrix_fn(&d.coriolis_matrix, Coefs::Inertial);
            let jf_body = ctx.vector_fn(&d.joint_forces, Coefs::Dynamic);

            let methods = [
        (
            quote! {
                /// Joint-space inertia matrix `M(q)`, symmetric positive definite, such that the
                /// kinetic energy of links and rotors is `T = ½ q̇ᵀ M(q) q̇`.
                pub fn mass_matrix(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
            },
            m_body,
        ),
        (
            quote! {
                /// Inertial regressor `Y_M(q, q̈)`: `M(q) q̈ = Y_M(q, q̈) a_M`.
                pub fn inertial_regressor(&self, q: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, P_INERTIAL>
            },
            ym_body,
        ),
        (
            quote! {
                /// Full regressor `Y(q, q̇, q̈)`: `τ = Y(q, q̇, q̈) a` (inertia, Coriolis, gravity,
                /// elasticity, friction).
                pub fn regressor(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, P>
            },
            y_body,
        ),
        (
            quote! {
                /// Inverse dynamics: generalized forces `τ = M(q) q̈ + c(q, q̇) + g(q) + τ_j(q, q̇)`.
                pub fn inverse_dynamics(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SVector<#t, NQ>
            },
            tau_body,
        ),
        (
            quote! {
                /// Gravity term `g(q) = ∂U/∂q` (links and rotors).
                pub fn gravity(&self, q: &SVector<#t, NQ>) -> SVector<#t, NQ>
            },
            g_body,
        ),
        (
            quote! {
                /// Coriolis and centrifugal term `c(q, q̇) = C(q, q̇) q̇`.
                pub fn coriolis(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ>
            },
            c_body,
        ),
        (
            quote! {
                /// `C(q, q̇)` from the Christoffel symbols of `M`:
                /// `C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k`, so `Ṁ − 2C` is skew-symmetric.
                pub fn coriolis_matrix(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
            },
            cm_body,
        ),
        (
            quote! {
                /// Elastic and friction forces `τ_j(q, q̇)`: `k (θ − θm)` on link rows and its
                /// opposite on motor rows; `fv q̇ + fc sign(q̇)` on actuated coordinates.
                pub fn joint_forces(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ>
            },
            jf_body,
        ),
    ]
    .into_iter()
    .map(|(sig, body)| ctx.method(sig, body))
    .collect::<syn::Result<Vec<_>>>()?;

            let kin = frames_tokens(&ctx, d, &tname, opts.runtime())?;
            let mut derivative_methods = super::derivatives::methods(&ctx, d, opts.runtime())?;
            let (jet_methods, jet_consts) = super::jets::methods(&ctx, d, opts.runtime())?;
            derivative_methods.extend(jet_methods);
            let elastic_impl = match &d.jets.elastic {
                Some(e) if e.unsupported.is_none() && opts.runtime() => {
                    let control = if robot.elastic().len() == e.links && e.decoupled {
                        quote! {
                            impl ::robodyn::elastic::ElasticControl<NL, NQ> for #tname {
                                fn stiffness(&self) -> SVector<#t, NL> { #tname::stiffness(self) }
                            }
                        }
                    } else {
                        quote! {}
                    };
                    // `ElasticInverseJet` for every elastic model; where the jet stops at q⁽⁴⁾ the
                    // generated function has the five-argument form of `ElasticInverseDynamics` too
                    let jet_impl = if e.order == 4 {
                        quote! {
                            impl ::robodyn::elastic::ElasticInverseDynamics<NL, NE> for #tname {
                                fn elastic_inverse_dynamics(&self, q: &SVector<#t, NL>, qd: &SVector<#t, NL>, qdd: &SVector<#t, NL>, q3: &SVector<#t, NL>, q4: &SVector<#t, NL>) -> ::robodyn::elastic::ElasticReference<NL, NE> { #tname::elastic_inverse_dynamics(self, q, qd, qdd, q3, q4) }
                            }
                            impl ::robodyn::elastic::ElasticInverseJet<NL, NE, { ELASTIC_INVERSE_ORDER + 1 }> for #tname {
                                const ELASTIC_JOINTS: [usize; NE] = ELASTIC_JOINTS;
                                fn elastic_inverse_jet(&self, jet: &[SVector<#t, NL>; ELASTIC_INVERSE_ORDER + 1]) -> ::robodyn::elastic::ElasticReference<NL, NE> {
                                    let [q, qd, qdd, q3, q4] = jet;
                                    #tname::elastic_inverse_dynamics(self, q, qd, qdd, q3, q4)
                                }
                            }
                        }
                    } else {
                        quote! {
                            impl ::robodyn::elastic::ElasticInverseJet<NL, NE, { ELASTIC_INVERSE_ORDER + 1 }> for #tname {
                                const ELASTIC_JOINTS: [usize; NE] = ELASTIC_JOINTS;
                                fn elastic_inverse_jet(&self, jet: &[SVector<#t, NL>; ELASTIC_INVERSE_ORDER + 1]) -> ::robodyn::elastic::ElasticReference<NL, NE> { #tname::elastic_inverse_dynamics(self, jet) }
                            }
                        }
                    };
                    quote! { #jet_impl #control }
                }
                _ => quote! {},
            };

            let mod_doc = format!(
                "Generated dynamics of `{}`{}.\n\nCoordinates `q` = ({}). {}",
                robot.name,
                robot
                    .description
                    .as_ref()
                    .map(|s| format!(": {s}"))
                    .unwrap_or_default(),
                coords.join(", "),
                robot
                    .source
                    .as_ref()
                    .map(|s| format!("Source: {s}."))
                    .unwrap_or_default()
            );

            let mod_doc = doc_attrs(&mod_doc);
            let type_doc = format!(
                "The `{}` robot: its parameters and the coefficient values computed from them.",
                robot.name
            );
            let type_doc = doc_attrs(&type_doc);
            let RobotItems {
        consts: coefficient_consts,
        types,
        accessors,
    } = ctx.robot_items(
        &tname,
        &type_doc,
        (
            &format!("Names of the {p_n} coefficients `a` of the full model, `τ = Y(q, q̇, q̈) a`"),
            &format!(
                "Names of the {pm_n} coefficients `a_M` of the inertial term, `M(q) q̈ = Y_M(q, q̈) a_M`"
            ),
        ),
    );

            let (forward, trait_impls, sign_fn) = if opts.runtime() {
                (
                    quote! {},
                    quote! {
                        impl ::robodyn::model::MassMatrix<NQ> for #tname {
                            const COORDINATES: [&'static str; NQ] = COORDINATES;
                            fn mass_matrix(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::mass_matrix(self, q) }
                        }

                        impl ::robodyn::model::Dynamics<NQ> for #tname {
                            fn inverse_dynamics(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::inverse_dynamics(self, q, qd, qdd) }
                            fn gravity(&self, q: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::gravity(self, q) }
                            fn coriolis(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::coriolis(self, q, qd) }
                            fn coriolis_matrix(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::coriolis_matrix(self, q, qd) }
                            fn joint_forces(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::joint_forces(self, q, qd) }
                            fn forward_dynamics(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, tau: &SVector<#t, NQ>) -> Result<SVector<#t, NQ>, ::robodyn::model::DynamicsError> { #tname::forward_dynamics(self, q, qd, tau) }
                        }

                        impl ::robodyn::model::DynamicsDerivatives<NQ> for #tname {
                            fn inverse_dynamics_derivatives(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> (SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>) { #tname::inverse_dynamics_derivatives(self, q, qd, qdd) }
                            fn gravity_derivative(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::gravity_derivative(self, q) }
                            fn mass_matrix_inverse(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::mass_matrix_inverse(self, q) }
                            fn forward_dynamics_derivatives(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, tau: &SVector<#t, NQ>) -> Result<(SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>, SMatrix<#t, NQ, NQ>), ::robodyn::model::DynamicsError> { #tname::forward_dynamics_derivatives(self, q, qd, tau) }
                            fn inverse_dynamics_jvp(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>, dq: &SVector<#t, NQ>, dqd: &SVector<#t, NQ>, dqdd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::inverse_dynamics_jvp(self, q, qd, qdd, dq, dqd, dqdd) }
                        }

                        impl ::robodyn::model::TimeDerivatives<NQ> for #tname {
                            fn mass_matrix_dot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::mass_matrix_dot(self, q, qd) }
                            fn mass_matrix_ddot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ> { #tname::mass_matrix_ddot(self, q, qd, qdd) }
                            fn gravity_dot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::gravity_dot(self, q, qd) }
                            fn gravity_ddot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SVector<#t, NQ> { #tname::gravity_ddot(self, q, qd, qdd) }
                            fn inverse_dynamics_jet(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>, q3: &SVector<#t, NQ>, q4: &SVector<#t, NQ>) -> (SVector<#t, NQ>, SVector<#t, NQ>, SVector<#t, NQ>) { #tname::inverse_dynamics_jet(self, q, qd, qdd, q3, q4) }
                        }

                        impl ::robodyn::model::Regressor<NQ, P> for #tname {
                            const COEFFICIENTS: [&'static str; P] = COEFFICIENTS;
                            fn coefficients(&self) -> SVector<#t, P> { #tname::coefficients(self) }
                            fn regressor(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, P> { #tname::regressor(self, q, qd, qdd) }
                        }

                        impl ::robodyn::model::InertialRegressor<NQ, P_INERTIAL> for #tname {
                            const INERTIAL_COEFFICIENTS: [&'static str; P_INERTIAL] = INERTIAL_COEFFICIENTS;
                            fn inertial_coefficients(&self) -> SVector<#t, P_INERTIAL> { #tname::inertial_coefficients(self) }
                            fn inertial_regressor(&self, q: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, P_INERTIAL> { #tname::inertial_regressor(self, q, qdd) }
                        }
                    },
                    quote! {},
                )
            } else {
                (quote! {}, quote! {}, local_sign(&t))
            };
            let prelude = &ctx.flavor.prelude;
            let allowances = allowances();
            let copies = ctx.take_copies();
            let tokens = quote! {
                #mod_doc
                pub mod #modname {
                    #allowances

                    use #na::{SMatrix, SVector};
                    #prelude
                    #copies

                    /// Number of generalized coordinates.
                    pub const NQ: usize = #nq;
                    /// Names of the generalized coordinates, in order (links, then motors of elastic joints).
                    pub const COORDINATES: [&str; NQ] = [#(#coords),*];
                    /// Names of the symbolic parameters (the fields of [`Params`]).
                    pub const PARAMETERS: [&str; #nsym] = [#(#sym_names),*];
                    #coefficient_consts
                    #jet_consts

                    #types

                    impl #tname {
                        #accessors

                        #(#methods)*

                        #(#derivative_methods)*

                        #forward
                    }

                    #kin

                    #trait_impls
                    #elastic_impl
                    #sign_fn
                }
            };
            Ok(tokens)
        },
    )?;
    let robot = &d.robot;
    let coords = robot.coordinate_names();
    let (p_n, pm_n) = (d.dynamic.len(), d.inertial.len());
    progress(Stage::Formatting);
    let file = splice_file(&ctx.flavor, tokens)?;
    let body = prettyplease::unparse(&file);
    let header = format!(
        "// @generated by robodyn-codegen {} from {}. Do not edit: change the model file and rebuild.\n// p = {p_n} coefficients (full model), p_M = {pm_n} (inertial term); coordinates:\n// {}.\n\n",
        env!("CARGO_PKG_VERSION"),
        robot.path,
        coords.join(", ")
    );
    Ok(header + &body)
}

/// The inner attributes of a generated module: the lints that straight-line code from a symbolic
/// derivation trips by construction.
pub(crate) fn allowances() -> TokenStream {
    quote! {
        // Parameter and coordinate names follow the model file (I1, Im2, ...), as in textbooks.
        #![allow(non_snake_case)]
        // Geometry and inertia from data files carry all the digits they were given.
        #![allow(clippy::excessive_precision)]
        // Numeric model values such as 1.5707963 are data, not approximations of constants.
        #![allow(clippy::approx_constant)]
        // Straight-line code from a symbolic derivation: long bodies, many locals.
        #![allow(clippy::too_many_lines, clippy::many_single_char_names)]
        // Terms come out of the symbolic engine in canonical order, `-x + y` included.
        #![allow(clippy::neg_multiply, clippy::suspicious_operation_groupings)]
        // `let` bindings keep the symbolic structure visible even when used once.
        #![allow(clippy::let_and_return)]
        // Derivative functions return tuples of matrices and take a direction per input.
        #![allow(clippy::type_complexity, clippy::too_many_arguments)]
        #![allow(unused_variables)]
    }
}

/// `sign` for code without the runtime crate, in the scalar type `t`.
pub(crate) fn local_sign(t: &TokenStream) -> TokenStream {
    quote! {
        /// `sign(x)` with `sign(0) = 0` (Coulomb friction).
        // Only models with Coulomb friction call it.
        #[allow(dead_code)]
        #[inline]
        fn sign(x: #t) -> #t { if x > 0.0 { 1.0 } else if x < 0.0 { -1.0 } else { 0.0 } }
    }
}

/// The syntax tree of a module's tokens, with the bodies that lowering kept aside (see
/// [`super::splice`]) in place.
pub(crate) fn splice_file(flavor: &code::Flavor, tokens: TokenStream) -> syn::Result<syn::File> {
    match &flavor.splices {
        Some(sp) => sp.file(tokens),
        None => syn::parse2(tokens),
    }
}

/// The `Frame` enum of a generated module (one documented variant per named frame) with `ALL`,
/// `name` and `from_name`.
pub(crate) fn frame_enum(variants: &[Ident], names: &[&str], docs: &[String]) -> TokenStream {
    let nf = idx(variants.len());
    quote! {
        /// The named frames of the model.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Frame { #(#[doc = #docs] #variants),* }

        impl Frame {
            /// Every frame, in model order.
            pub const ALL: [Frame; #nf] = [#(Frame::#variants),*];
            /// The frame's name in the model file.
            pub fn name(self) -> &'static str {
                match self { #(Frame::#variants => #names),* }
            }
            /// The frame with this name.
            pub fn from_name(name: &str) -> Option<Frame> {
                Frame::ALL.into_iter().find(|f| f.name() == name)
            }
        }
    }
}

/// The `Frame` enum, per-frame kinematics methods and the `Kinematics` impl.
fn frames_tokens(
    ctx: &Ctx<'_>,
    d: &Derivation,
    tname: &Ident,
    runtime: bool,
) -> syn::Result<TokenStream> {
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let pose_ty = if runtime {
        quote! { ::robodyn::model::Pose }
    } else {
        quote! { (#na::Vector3<#t>, #na::Matrix3<#t>) }
    };
    let kin_impl = if runtime {
        quote! {
        impl ::robodyn::model::Kinematics<NQ> for #tname {
            type Frame = Frame;
            const FRAMES: &'static [Frame] = &Frame::ALL;
            fn pose(&self, frame: Frame, q: &SVector<#t, NQ>) -> ::robodyn::model::Pose { #tname::pose(self, frame, q) }
            fn jacobian(&self, frame: Frame, q: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> { #tname::jacobian(self, frame, q) }
            fn jacobian_dot_qdot(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, 6> { #tname::jacobian_dot_qdot(self, frame, q, qd) }
        }

        impl ::robodyn::model::KinematicsDerivatives<NQ> for #tname {
            fn jacobian_dot(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> { #tname::jacobian_dot(self, frame, q, qd) }
            fn acceleration_derivatives(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> (SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>, SMatrix<#t, 6, NQ>) { #tname::acceleration_derivatives(self, frame, q, qd, qdd) }
        }
        }
    } else {
        quote! {}
    };
    let variants: Vec<Ident> = d
        .frames
        .iter()
        .map(|f| ident(&names::camel_case(&f.name)))
        .collect();
    let fnames: Vec<&str> = d.frames.iter().map(|f| f.name.as_str()).collect();
    let vdocs: Vec<String> = d
        .frames
        .iter()
        .map(|f| match f.parent {
            Some(j) => format!(
                "Frame `{}`, carried by the link of joint `{}`.",
                f.name, d.robot.joints[j].name
            ),
            None => format!("Frame `{}`, fixed to the base.", f.name),
        })
        .collect();
    let mut methods = Vec::new();
    let mut pose_arms = Vec::new();
    let mut jac_arms = Vec::new();
    let mut jd_arms = Vec::new();
    let derivative_methods = super::derivatives::frame_methods(ctx, d)?;
    for (f, v) in d.frames.iter().zip(&variants) {
        let pose_fn = ident(&format!("{}_pose", f.name));
        let jac_fn = ident(&format!("{}_jacobian", f.name));
        let jd_fn = ident(&format!("{}_jacobian_dot_qdot", f.name));
        let mut outs: Vec<Id> = f.position.to_vec();
        for r in 0..3 {
            for c in 0..3 {
                outs.push(f.rotation[r][c]);
            }
        }
        let leaf = ctx.leaf(Coefs::Dynamic);
        let Lowered { stmts, outputs } = code::lower(&d.arena, &outs, &leaf, &ctx.flavor);
        let (p, r) = outputs.split_at(3);
        let pdoc = format!("Pose of frame `{}` in the base frame.", f.name);
        let pdoc = doc_attrs(&pdoc);
        let jdoc = format!(
            "Geometric Jacobian of frame `{}` (6 × NQ): rows 0–2 linear velocity of its origin, rows 3–5 angular velocity, base-frame coordinates.",
            f.name
        );
        let jdoc = doc_attrs(&jdoc);
        let jddoc = format!(
            "Drift `J̇(q, q̇) q̇` of frame `{}`: classical acceleration of its origin (rows 0–2) and angular acceleration (rows 3–5) at `q̈ = 0`, base-frame coordinates.",
            f.name
        );
        let jddoc = doc_attrs(&jddoc);
        let jac_body = ctx.matrix_fn(&f.jacobian, Coefs::Dynamic);
        let jd_body = ctx.vector_fn(&f.jdot_qd, Coefs::Dynamic);
        let pose_ctor = if runtime {
            quote! { ::robodyn::model::Pose { position: #na::Vector3::new(#(#p),*), rotation: #na::Matrix3::new(#(#r),*) } }
        } else {
            quote! { (#na::Vector3::new(#(#p),*), #na::Matrix3::new(#(#r),*)) }
        };
        methods.push(ctx.method(
            quote! { #pdoc pub fn #pose_fn(&self, q: &SVector<#t, NQ>) -> #pose_ty },
            quote! { #(#stmts)* #pose_ctor },
        )?);
        methods.push(ctx.method(
            quote! { #jdoc pub fn #jac_fn(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> },
            jac_body,
        )?);
        methods.push(ctx.method(
            quote! { #jddoc pub fn #jd_fn(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, 6> },
            jd_body,
        )?);
        if f.planar {
            let pl_fn = ident(&format!("{}_planar_jacobian", f.name));
            let rows = vec![
                f.jacobian[0].clone(),
                f.jacobian[1].clone(),
                f.jacobian[5].clone(),
            ];
            let body = ctx.matrix_fn(&rows, Coefs::Dynamic);
            let doc = format!(
                "Planar task Jacobian of frame `{}` (3 × NQ): rows x, y of its origin and its orientation angle about the base z axis (rows 0, 1 and 5 of the geometric Jacobian).",
                f.name
            );
            methods.push(ctx.method(
                quote! { #[doc = #doc] pub fn #pl_fn(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, 3, NQ> },
                body,
            )?);
        }
        pose_arms.push(quote! { Frame::#v => self.#pose_fn(q) });
        jac_arms.push(quote! { Frame::#v => self.#jac_fn(q) });
        jd_arms.push(quote! { Frame::#v => self.#jd_fn(q, qd) });
    }
    let frame_enum = frame_enum(&variants, &fnames, &vdocs);
    Ok(quote! {
        #frame_enum

        impl #tname {
            #(#methods)*

            #(#derivative_methods)*

            /// Pose of `frame` in the base frame.
            pub fn pose(&self, frame: Frame, q: &SVector<#t, NQ>) -> #pose_ty {
                match frame { #(#pose_arms),* }
            }
            /// Geometric Jacobian of `frame` (LOCAL_WORLD_ALIGNED, 6 × NQ).
            pub fn jacobian(&self, frame: Frame, q: &SVector<#t, NQ>) -> SMatrix<#t, 6, NQ> {
                match frame { #(#jac_arms),* }
            }
            /// Drift `J̇(q, q̇) q̇` of `frame`.
            pub fn jacobian_dot_qdot(&self, frame: Frame, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, 6> {
                match frame { #(#jd_arms),* }
            }
        }

        #kin_impl
    })
}
