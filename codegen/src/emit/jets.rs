//! The generated methods of [`crate::jets`]: `Ṁ`, `M̈`, `ġ`, `g̈`, the jet of the rigid-body
//! inverse dynamics, and for elastic models (reduced rotor model) the exact elastic inverse
//! dynamics.

use super::code::Lowered;
use super::derivatives::Inputs;
use super::module::{Coefs, Ctx, doc_attrs, idx};
use crate::derivation::Derivation;
use proc_macro2::TokenStream;
use quote::quote;

/// The robot type's time-derivative methods (inside its `impl` block), and the module-level
/// constants of the elastic inverse dynamics.
pub(crate) fn methods(
    ctx: &Ctx<'_>,
    d: &Derivation,
    runtime: bool,
) -> syn::Result<(Vec<TokenStream>, TokenStream)> {
    let t = ctx.flavor.t.clone();
    let na = ctx.flavor.na.clone();
    let nq = d.robot.dof();
    let j = &d.jets;
    let none = Inputs(&[]);
    let mut out = Vec::new();

    let body = ctx.matrices_fn(&[&j.mass_matrix_dot], Coefs::Inertial, &none, nq);
    out.push(ctx.method(
        quote! {
            /// Time derivative of the inertia matrix along the motion, `Ṁ = Σ_k ∂M/∂q_k q̇_k`
            /// (equal to `C + Cᵀ` with [`Self::coriolis_matrix`]).
            pub fn mass_matrix_dot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
        },
        body,
    )?);
    let body = ctx.matrices_fn(&[&j.mass_matrix_ddot], Coefs::Inertial, &none, nq);
    out.push(ctx.method(
        quote! {
            /// Second time derivative of the inertia matrix, `M̈(q, q̇, q̈)`, along a motion with
            /// these velocities and accelerations.
            pub fn mass_matrix_ddot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SMatrix<#t, NQ, NQ>
        },
        body,
    )?);
    let vec_body = |exprs: &[crate::expr::Id], inputs: &Inputs<'_>| -> TokenStream {
        let Lowered { stmts, outputs } = ctx.lower_with(exprs, Coefs::Dynamic, inputs, nq);
        quote! {
            #(#stmts)*
            #na::SVector::<#t, NQ>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
        }
    };
    out.push(ctx.method(
        quote! {
            /// Time derivative of the gravity term, `ġ = ∂g/∂q q̇`.
            pub fn gravity_dot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>) -> SVector<#t, NQ>
        },
        vec_body(&j.gravity_dot, &none),
    )?);
    out.push(ctx.method(
        quote! {
            /// Second time derivative of the gravity term, `g̈(q, q̇, q̈)`.
            pub fn gravity_ddot(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>) -> SVector<#t, NQ>
        },
        vec_body(&j.gravity_ddot, &none),
    )?);

    let jet_in = Inputs(&["q3", "q4"]);
    let Lowered { stmts, outputs } = ctx.lower_with(&j.jet_outputs(), Coefs::Dynamic, &jet_in, nq);
    let vecs = outputs.chunks(nq.max(1)).map(|c| {
        quote! { #na::SVector::<#t, NQ>::from_array_storage(#na::ArrayStorage([[#(#c),*]])) }
    });
    let vecs: Vec<TokenStream> = if nq == 0 {
        vec![quote! { #na::SVector::<#t, 0>::zeros() }; 3]
    } else {
        vecs.collect()
    };
    out.push(ctx.method(
        quote! {
            /// Rigid-body inverse dynamics `τ_r = M(q) q̈ + c(q, q̇) + g(q)` (links and rotors;
            /// springs and friction left out) and its first two time derivatives along a
            /// trajectory with the derivatives `q⁽³⁾` (`q3`) and `q⁽⁴⁾` (`q4`):
            /// `(τ_r, τ̇_r, τ̈_r)`, in one program (Taylor mode through the recursion).
            pub fn inverse_dynamics_jet(&self, q: &SVector<#t, NQ>, qd: &SVector<#t, NQ>, qdd: &SVector<#t, NQ>, q3: &SVector<#t, NQ>, q4: &SVector<#t, NQ>) -> (SVector<#t, NQ>, SVector<#t, NQ>, SVector<#t, NQ>)
        },
        quote! { #(#stmts)* (#(#vecs),*) },
    )?);

    let mut consts = quote! {};
    if let Some(e) = &j.elastic {
        let l = idx(e.links);
        let ne = idx(d.robot.elastic().len());
        let doc_l = "Number of link coordinates (the joints), the first `NL` entries of `q`.";
        let doc_e = "Number of elastic joints (motor coordinates), the last `NE` entries of `q`.";
        let elastic_joints = elastic_joints_const(&d.robot);
        consts = quote! {
            #[doc = #doc_l]
            pub const NL: usize = #l;
            #[doc = #doc_e]
            pub const NE: usize = #ne;
            #elastic_joints
        };
        let Lowered { stmts, outputs } = ctx.lower_with(&e.stiffness, Coefs::Dynamic, &none, nq);
        out.push(ctx.method(
            quote! {
                /// The transmission stiffnesses `K` of the elastic joints (joint order) [N·m/rad or N/m].
                pub fn stiffness(&self) -> SVector<#t, NE>
            },
            quote! {
                #(#stmts)*
                #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
            },
        )?);
        let all_elastic = d.robot.elastic().len() == e.links;
        if all_elastic && e.decoupled && e.unsupported.is_none() && runtime {
            out.push(quote! {
                /// Link accelerations and jerks `(q̈, q⁽³⁾)` from the measured link and motor states
                /// (see `robodyn::elastic::linearizing_state`).
                pub fn linearizing_state(&self, q: &SVector<#t, NL>, qd: &SVector<#t, NL>, theta: &SVector<#t, NE>, theta_dot: &SVector<#t, NE>) -> Result<(SVector<#t, NL>, SVector<#t, NL>), ::robodyn::model::DynamicsError> {
                    ::robodyn::elastic::linearizing_state::<Self, NL, NQ>(self, q, qd, theta, theta_dot)
                }
                /// The static state feedback that makes the closed loop `q⁽⁴⁾ = v` (decoupling matrix
                /// `B K⁻¹ M`; see `robodyn::elastic::feedback_linearization`): the motor torques.
                pub fn feedback_linearization(&self, q: &SVector<#t, NL>, qd: &SVector<#t, NL>, theta: &SVector<#t, NE>, theta_dot: &SVector<#t, NE>, v: &SVector<#t, NL>) -> Result<SVector<#t, NL>, ::robodyn::model::DynamicsError> {
                    ::robodyn::elastic::feedback_linearization::<Self, NL, NQ>(self, q, qd, theta, theta_dot, v)
                }
            });
        }
        if e.unsupported.is_none() && runtime {
            out.push(elastic_inverse(ctx, d, e)?);
        }
        let order_doc = format!(
            "The highest derivative of the link trajectory that `elastic_inverse_dynamics` takes: {} ({}).",
            e.order,
            if e.order == 4 {
                "`q⁽⁴⁾`, as under the reduced rotor model"
            } else {
                "the complete rotor model: the motor accelerations in the link equations add two orders each"
            }
        );
        let inverse = inverse_consts(e, runtime, &order_doc);
        consts = quote! { #consts #inverse };
    }
    Ok((out, consts))
}

/// Names of the link-jet entries `q`, `q̇`, `q̈`, `q⁽³⁾`, … up to `order`.
fn jet_names(order: usize) -> Vec<String> {
    let mut names: Vec<String> = ["q", "qd", "qdd"].map(String::from).to_vec();
    names.extend((3..=order).map(|k| format!("q{k}")));
    names
}

/// `elastic_inverse_dynamics`: with separate arguments `q … q4` when the model needs the 4th
/// derivative (reduced rotor model), with the jet as one array otherwise.
fn elastic_inverse(
    ctx: &Ctx<'_>,
    d: &Derivation,
    e: &crate::jets::ElasticInverse,
) -> syn::Result<TokenStream> {
    let t = ctx.flavor.t.clone();
    let na = ctx.flavor.na.clone();
    let names = jet_names(e.order);
    let extra: Vec<&str> = names[3..].iter().map(String::as_str).collect();
    let outs = e.outputs();
    let Lowered { stmts, outputs } =
        ctx.lower_with(&outs, Coefs::Dynamic, &Inputs(&extra), e.links);
    let ne_n = d.robot.elastic().len();
    let (th, rest) = outputs.split_at(ne_n);
    let (thd, rest) = rest.split_at(ne_n);
    let (thdd, u) = rest.split_at(ne_n);
    let body = quote! {
        ::robodyn::elastic::ElasticReference {
            theta: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#th),*]])),
            theta_dot: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#thd),*]])),
            theta_ddot: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#thdd),*]])),
            u: #na::SVector::<#t, NL>::from_array_storage(#na::ArrayStorage([[#(#u),*]])),
        }
    };
    let what = "the actuator torques `u` (one per joint: the motor torque `B θ̈ + K (θ − q)` plus motor friction for an elastic joint, the joint torque for a rigid one)";
    if e.order == 4 {
        let theta = if e.decoupled {
            "`θ = q + K⁻¹ τ_L(q, q̇, q̈)`"
        } else {
            "`θ`"
        };
        let doc = doc_attrs(&format!(
            "Exact inverse dynamics of the elastic joints: the motor trajectory {theta}, `θ̇`, `θ̈` (motor angles reflected through the gear, one per elastic joint) and {what} that make the links follow the trajectory with the link-side jet `(q, q̇, q̈, q⁽³⁾, q⁽⁴⁾)` exactly."
        ));
        return ctx.method(
            quote! {
                #doc
                pub fn elastic_inverse_dynamics(&self, q: &SVector<#t, NL>, qd: &SVector<#t, NL>, qdd: &SVector<#t, NL>, q3: &SVector<#t, NL>, q4: &SVector<#t, NL>) -> ::robodyn::elastic::ElasticReference<NL, NE>
            },
            quote! { #(#stmts)* #body },
        );
    }
    // bind the jet's entries by name; those no output needs are bound as `_`
    let links = e.links.max(1);
    let binds = bindings(&d.arena, &outs, &names, |v| match v {
        crate::expr::Var::Q(_) => Some(0),
        crate::expr::Var::Qd(_) => Some(1),
        crate::expr::Var::Qdd(_) => Some(2),
        crate::expr::Var::Input(i) => Some(3 + i as usize / links),
        _ => None,
    });
    let doc = doc_attrs(&format!(
        "Exact inverse dynamics of the elastic joints (complete rotor model): the motor trajectory `θ`, `θ̇`, `θ̈` (motor angles reflected through the gear, one per elastic joint) and {what} that make the links follow the trajectory with the link-side jet `jet = [q, q̇, q̈, q⁽³⁾, …, q{sup}]` exactly (`{n}` = [`ELASTIC_INVERSE_ORDER`]). The link equation of each elastic joint, `τ_L + K (q − θ) = 0`, is solved for its motor angle outermost joint first: the rates and accelerations of the motors carried further out enter it through the rotor coupling, so each adds two derivatives of `q`.",
        n = e.order,
        sup = crate::jets::superscript(e.order)
    ));
    ctx.method(
        quote! {
            #doc
            pub fn elastic_inverse_dynamics(&self, jet: &[SVector<#t, NL>; ELASTIC_INVERSE_ORDER + 1]) -> ::robodyn::elastic::ElasticReference<NL, NE>
        },
        quote! {
            let [#(#binds),*] = jet;
            #(#stmts)*
            #body
        },
    )
}

/// The patterns that bind an array argument's entries `names` in a generated function of
/// `outs`: the name where some output reads the entry (`entry(v)` says which entry a variable
/// belongs to), `_` where none does.
pub(crate) fn bindings(
    arena: &crate::expr::Arena,
    outs: &[crate::expr::Id],
    names: &[String],
    entry: impl Fn(crate::expr::Var) -> Option<usize>,
) -> Vec<TokenStream> {
    let mut used = vec![false; names.len()];
    for id in arena.reachable(outs) {
        if let crate::expr::Node::Var(v) = arena.node(id)
            && let Some(u) = entry(*v).and_then(|k| used.get_mut(k))
        {
            *u = true;
        }
    }
    names
        .iter()
        .zip(used)
        .map(|(n, used)| {
            if used {
                let id = proc_macro2::Ident::new(n, proc_macro2::Span::call_site());
                quote! { #id }
            } else {
                quote! { _ }
            }
        })
        .collect()
}

/// `ELASTIC_JOINTS`: the index among the joints of each elastic joint, in motor order (motor
/// coordinate `k` is the motor of joint `ELASTIC_JOINTS[k]`).
pub(crate) fn elastic_joints_const(robot: &crate::model::Robot) -> TokenStream {
    let joints = robot.elastic();
    let names: Vec<&str> = joints
        .iter()
        .map(|&j| robot.joints[j].name.as_str())
        .collect();
    let doc = format!(
        "Index among the joints of each elastic joint, in motor order: motor coordinate `k` drives joint `ELASTIC_JOINTS[k]` through its spring ({}).",
        names.join(", ")
    );
    let doc = doc_attrs(&doc);
    let idxs = joints.iter().map(|&j| idx(j));
    quote! {
        #doc
        pub const ELASTIC_JOINTS: [usize; NE] = [#(#idxs),*];
    }
}

/// `ELASTIC_INVERSE_DYNAMICS` (whether the function is generated; a doc saying why not) and,
/// where the model's order is known, `ELASTIC_INVERSE_ORDER` with `order_doc`.
pub(crate) fn inverse_consts(
    e: &crate::jets::ElasticInverse,
    runtime: bool,
    order_doc: &str,
) -> TokenStream {
    let why = match (&e.unsupported, runtime) {
        (Some(why), _) => Some(why.clone()),
        (None, false) => Some(
            "it returns the runtime crate's types, and this code is generated without the runtime (no_std or f32)"
                .to_string(),
        ),
        (None, true) => None,
    };
    let flag = match why {
        Some(why) => {
            let doc = doc_attrs(&format!(
                "`elastic_inverse_dynamics` is not generated for this model: {why}."
            ));
            quote! {
                #doc
                pub const ELASTIC_INVERSE_DYNAMICS: bool = false;
            }
        }
        None => quote! {
            /// `elastic_inverse_dynamics` is generated.
            pub const ELASTIC_INVERSE_DYNAMICS: bool = true;
        },
    };
    if e.unsupported.is_some() {
        return flag;
    }
    let order = idx(e.order);
    quote! {
        #flag
        #[doc = #order_doc]
        pub const ELASTIC_INVERSE_ORDER: usize = #order;
    }
}
