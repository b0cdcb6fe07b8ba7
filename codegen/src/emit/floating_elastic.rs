//! The elastic-joint methods of a floating-base module: `stiffness`, the exact
//! `elastic_inverse_dynamics` along a motion of the base and the links (with the base wrench the
//! motion needs), their constants (`NL`, `NE`, `NQL`, `NVL`, `ELASTIC_INVERSE_ORDER`) and the
//! `robodyn::elastic` trait impls.
//!
//! The link-side motion is a configuration of the base and the links only (`NQL = 7 + NL`
//! entries; the motors are what the function computes), its velocity `v`, acceleration `a` and
//! the derivatives of `a` the model needs, all with `NVL = 6 + NL` entries in the module's
//! conventions (base first).

use super::code::Lowered;
use super::derivatives::Inputs;
use super::module::{Coefs, Ctx, doc_attrs, idx};
use crate::floating::FloatingDerivation;
use crate::jets::ElasticInverse;
use proc_macro2::{Ident, TokenStream};
use quote::quote;

/// What the elastic part adds to a floating-base module.
#[derive(Default)]
pub(crate) struct ElasticItems {
    /// Methods inside the robot type's `impl` block.
    pub methods: Vec<TokenStream>,
    /// Module-level constants.
    pub consts: TokenStream,
    /// Trait impls.
    pub impls: TokenStream,
}

/// Names of the acceleration derivatives `a, ȧ, ä, a⁽³⁾, …` a function of `order` takes (order
/// counts derivatives of the configuration: `a` is the 2nd).
fn accel_names(order: usize) -> Vec<String> {
    (2..=order)
        .map(|k| match k {
            2 => "a".to_string(),
            3 => "a_dot".to_string(),
            4 => "a_ddot".to_string(),
            k => format!("a{}", k - 2),
        })
        .collect()
}

/// The elastic items of floating-base model `d` (empty without elastic joints); without the
/// runtime crate (`runtime` false: no_std, f32) the constants and `stiffness` only, as for a
/// fixed base.
pub(crate) fn items(
    ctx: &Ctx<'_>,
    d: &FloatingDerivation,
    tname: &Ident,
    runtime: bool,
) -> syn::Result<ElasticItems> {
    let Some(e) = &d.jets.elastic else {
        return Ok(ElasticItems::default());
    };
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let nvl = e.links + 6;
    let (l, ne) = (idx(e.links), idx(d.robot.elastic().len()));
    let elastic_joints = super::jets::elastic_joints_const(&d.robot);
    let consts = quote! {
        /// Number of joints (link coordinates): the motion `elastic_inverse_dynamics` follows
        /// is that of the base and these.
        pub const NL: usize = #l;
        /// Number of elastic joints (motor coordinates, the last `NE` entries of `q` and `v`).
        pub const NE: usize = #ne;
        /// Configuration entries of the base and the links (`7 + NL`).
        pub const NQL: usize = NL + 7;
        /// Velocity coordinates of the base and the links (`6 + NL`).
        pub const NVL: usize = NL + 6;
        #elastic_joints
    };
    let Lowered { stmts, outputs } =
        ctx.lower_with(&e.stiffness, Coefs::Dynamic, &Inputs(&[]), nvl);
    let mut methods = vec![ctx.method(
        quote! {
            /// The transmission stiffnesses `K` of the elastic joints (joint order) [N·m/rad or N/m].
            pub fn stiffness(&self) -> SVector<#t, NE>
        },
        quote! {
            #(#stmts)*
            #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
        },
    )?];
    let order_doc = format!(
        "The highest derivative of the link-side configuration that `elastic_inverse_dynamics` takes: {} (`a⁽{}⁾`; {}).",
        e.order,
        e.order.saturating_sub(2),
        if e.order == 4 {
            "`ä`, as under the reduced rotor model"
        } else {
            "the complete rotor model: the motor accelerations in the link equations add two orders each"
        }
    );
    let inverse_consts = super::jets::inverse_consts(e, runtime, &order_doc);
    let consts = quote! { #consts #inverse_consts };
    if !runtime || e.unsupported.is_some() {
        return Ok(ElasticItems {
            methods,
            consts,
            impls: quote! {},
        });
    }
    methods.push(inverse(ctx, d, e)?);
    let q_t = quote! { &SVector<#t, NQL> };
    let v_t = quote! { &SVector<#t, NVL> };
    let reference = quote! { ::robodyn::elastic::FloatingElasticReference<NL, NE> };
    let impls = if e.order == 4 {
        quote! {
            impl ::robodyn::elastic::FloatingElasticInverseDynamics<NQL, NVL, NL, NE> for #tname {
                fn elastic_inverse_dynamics(&self, q: #q_t, v: #v_t, a: #v_t, a_dot: #v_t, a_ddot: #v_t) -> #reference { #tname::elastic_inverse_dynamics(self, q, v, a, a_dot, a_ddot) }
            }
            impl ::robodyn::elastic::FloatingElasticInverseJet<NQL, NVL, NL, NE, { ELASTIC_INVERSE_ORDER - 1 }> for #tname {
                const ELASTIC_JOINTS: [usize; NE] = ELASTIC_JOINTS;
                fn elastic_inverse_jet(&self, q: #q_t, v: #v_t, accel: &[SVector<#t, NVL>; ELASTIC_INVERSE_ORDER - 1]) -> #reference {
                    let [a, a_dot, a_ddot] = accel;
                    #tname::elastic_inverse_dynamics(self, q, v, a, a_dot, a_ddot)
                }
            }
        }
    } else {
        quote! {
            impl ::robodyn::elastic::FloatingElasticInverseJet<NQL, NVL, NL, NE, { ELASTIC_INVERSE_ORDER - 1 }> for #tname {
                const ELASTIC_JOINTS: [usize; NE] = ELASTIC_JOINTS;
                fn elastic_inverse_jet(&self, q: #q_t, v: #v_t, accel: &[SVector<#t, NVL>; ELASTIC_INVERSE_ORDER - 1]) -> #reference { #tname::elastic_inverse_dynamics(self, q, v, accel) }
            }
        }
    };
    Ok(ElasticItems {
        methods,
        consts,
        impls,
    })
}

/// `elastic_inverse_dynamics`: `(q, v, a, a_dot, a_ddot)` when the model needs `ä`, the
/// acceleration derivatives as one array otherwise.
fn inverse(ctx: &Ctx<'_>, d: &FloatingDerivation, e: &ElasticInverse) -> syn::Result<TokenStream> {
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let nvl = e.links + 6;
    let names = accel_names(e.order);
    let extra: Vec<&str> = names[1..].iter().map(String::as_str).collect();
    let outs = e.outputs();
    let Lowered { stmts, outputs } = ctx.lower_with(&outs, Coefs::Dynamic, &Inputs(&extra), nvl);
    let ne_n = d.robot.elastic().len();
    let (th, rest) = outputs.split_at(ne_n);
    let (thd, rest) = rest.split_at(ne_n);
    let (thdd, rest) = rest.split_at(ne_n);
    let (u, wrench) = rest.split_at(e.links);
    let body = quote! {
        ::robodyn::elastic::FloatingElasticReference {
            theta: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#th),*]])),
            theta_dot: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#thd),*]])),
            theta_ddot: #na::SVector::<#t, NE>::from_array_storage(#na::ArrayStorage([[#(#thdd),*]])),
            u: #na::SVector::<#t, NL>::from_array_storage(#na::ArrayStorage([[#(#u),*]])),
            base_wrench: #na::SVector::<#t, 6>::from_array_storage(#na::ArrayStorage([[#(#wrench),*]])),
        }
    };
    let what = "the actuator torques `u` (one per joint: the motor torque `B θ̈ + K (θ − q)` plus motor friction for an elastic joint, the joint torque for a rigid one) and the wrench on the base the motion needs (`base_wrench`, base frame: force, then torque about the base origin; the base is not actuated, so the environment must supply it)";
    let motion = "the motion of the base and the links with configuration `q` (base position, quaternion `x y z w`, joints: `NQL` entries, no motors), velocity `v` and acceleration `a` (base in base coordinates, then the joints: `NVL` entries)";
    let reference = quote! { ::robodyn::elastic::FloatingElasticReference<NL, NE> };
    let q_t = quote! { &SVector<#t, NQL> };
    let v_t = quote! { &SVector<#t, NVL> };
    if e.order == 4 {
        let doc = doc_attrs(&format!(
            "Exact inverse dynamics of the elastic joints: the motor trajectory `θ`, `θ̇`, `θ̈` (motor angles reflected through the gear, one per elastic joint), {what}, that make the robot follow {motion}, `ȧ` (`a_dot`) and `ä` (`a_ddot`) exactly, the configuration moving as `integrate` does. Each link equation `τ_L + K (q − θ) = 0` gives its motor angle `θ = q + K⁻¹ τ_L`; `θ̇`, `θ̈` are its time derivatives along the motion."
        ));
        return ctx.method(
            quote! {
                #doc
                pub fn elastic_inverse_dynamics(&self, q: #q_t, v: #v_t, a: #v_t, a_dot: #v_t, a_ddot: #v_t) -> #reference
            },
            quote! { #(#stmts)* #body },
        );
    }
    // bind the array's entries by name; those no output needs are bound as `_`
    let binds = super::jets::bindings(&d.arena, &outs, &names, |v| match v {
        crate::expr::Var::Qdd(_) => Some(0),
        crate::expr::Var::Base(b) if b >= 13 => Some(0),
        crate::expr::Var::Input(i) => Some(1 + i as usize / nvl),
        _ => None,
    });
    let doc = doc_attrs(&format!(
        "Exact inverse dynamics of the elastic joints (complete rotor model): the motor trajectory `θ`, `θ̇`, `θ̈` (motor angles reflected through the gear, one per elastic joint), {what}, that make the robot follow {motion} and the derivatives of `a`: `accel = [a, ȧ, ä, …, a⁽{m}⁾]` ([`ELASTIC_INVERSE_ORDER`] − 1 = {len} entries), the configuration moving as `integrate` does. The link equation of each elastic joint, `τ_L + K (q − θ) = 0`, is solved for its motor angle outermost joint first: the rates and accelerations of the motors carried further out enter it through the rotor coupling, so each adds two derivatives.",
        m = e.order - 2,
        len = e.order - 1
    ));
    ctx.method(
        quote! {
            #doc
            pub fn elastic_inverse_dynamics(&self, q: #q_t, v: #v_t, accel: &[SVector<#t, NVL>; ELASTIC_INVERSE_ORDER - 1]) -> #reference
        },
        quote! {
            let [#(#binds),*] = accel;
            #(#stmts)*
            #body
        },
    )
}
