//! The generated module of a floating-base model ([`FloatingDerivation`]): constants (`NQ`
//! configuration entries, `NV` velocity coordinates), `Params`, the robot type with its
//! coefficient arrays, one documented method per derived quantity, the frames, the centroidal
//! quantities, the configuration-space operations (`integrate`, `difference`, `neutral`, from
//! `robodyn::floating`) and the `robodyn::model::FloatingBase` impl.
//!
//! Without the runtime crate (`no_std`, `f32`) the module keeps every plain function (the
//! poses as tuples, `neutral` written out) and leaves out what returns the runtime's types:
//! the checked `forward_dynamics` and its derivatives, `integrate`, `difference`, the trait
//! impls and the elastic inverse dynamics, as for a fixed base. Models with elastic joints get
//! their exact inverse dynamics along a motion of the base and the links
//! ([`super::floating_elastic`]); the feedback linearization of fixed-base elastic models needs
//! every coordinate actuated and is not generated for a free base.

use super::code::{self, Lowered};
use super::derivatives::Inputs;
use super::module::{Coefs, Ctx, EmitOptions, RobotItems, doc_attrs, ident, idx};
use super::names;
use crate::floating::FloatingDerivation;
use crate::progress::Stage;
use proc_macro2::TokenStream;
use quote::quote;

/// Names of the base's velocity coordinates (base frame): linear, then angular.
pub const BASE_VELOCITY: [&str; 6] = [
    "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
];
/// Names of the base's configuration entries: position in the world, quaternion `x y z w`.
pub const BASE_CONFIGURATION: [&str; 7] = [
    "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw",
];

/// Velocity coordinate names of a floating-base robot: the base's six, then the joints (and
/// motors of elastic joints).
pub fn velocity_names(d: &FloatingDerivation) -> Vec<String> {
    BASE_VELOCITY
        .iter()
        .map(|s| s.to_string())
        .chain(d.robot.coordinate_names())
        .collect()
}

/// Configuration entry names: the base's seven, then the joints.
pub fn configuration_names(d: &FloatingDerivation) -> Vec<String> {
    BASE_CONFIGURATION
        .iter()
        .map(|s| s.to_string())
        .chain(d.robot.coordinate_names())
        .collect()
}

/// The module source of floating-base model `d`.
pub fn module(
    d: &FloatingDerivation,
    opts: &EmitOptions,
    progress: &mut dyn FnMut(Stage),
) -> Result<String, syn::Error> {
    let runtime = opts.runtime();
    progress(Stage::Emission);
    let ctx = Ctx {
        arena: &d.arena,
        symbols: &d.robot.symbols,
        inertial: &d.inertial,
        dynamic: &d.dynamic,
        flavor: opts.flavor(),
        dispatched: opts.dispatched(),
        floating: true,
        copies: Default::default(),
    };
    let robot = &d.robot;
    let vnames = velocity_names(d);
    let (p_n, pm_n) = (d.dynamic.len(), d.inertial.len());
    let tokens = super::prefetch::twice(
        &ctx.flavor.prefetch,
        ctx.arena,
        || -> Result<TokenStream, syn::Error> {
            let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
            let nj = robot.dof();
            let (nq, nv, njl) = (idx(nj + 7), idx(nj + 6), idx(nj));
            let modname = ident(&robot.name);
            let tname = ident(&names::camel_case(&robot.name));
            let cnames = configuration_names(d);
            let sym_names: Vec<&str> = robot.symbols.iter().map(|s| s.name.as_str()).collect();
            let nsym = idx(sym_names.len());

            let q_t = quote! { &SVector<#t, NQ> };
            let v_t = quote! { &SVector<#t, NV> };
            let methods = [
        (
            quote! {
                /// Inertia matrix `M(q)` (NV × NV), symmetric positive definite: the kinetic
                /// energy is `½ vᵀ M v`. Rows and columns: the base's linear and angular velocity
                /// (base frame), then the joints. It depends on the joints only (not on the base
                /// pose).
                pub fn mass_matrix(&self, q: #q_t) -> SMatrix<#t, NV, NV>
            },
            ctx.matrix_fn(&d.mass_matrix, Coefs::Inertial),
        ),
        (
            quote! {
                /// Inertial regressor `Y_M(q, a)`: `M(q) a = Y_M(q, a) a_M`.
                pub fn inertial_regressor(&self, q: #q_t, a: #v_t) -> SMatrix<#t, NV, P_INERTIAL>
            },
            ctx.matrix_fn(&d.inertial_regressor, Coefs::Inertial),
        ),
        (
            quote! {
                /// Full regressor `Y(q, v, a)`: `τ = Y(q, v, a) a_coef`.
                pub fn regressor(&self, q: #q_t, v: #v_t, a: #v_t) -> SMatrix<#t, NV, P>
            },
            ctx.matrix_fn(&d.regressor, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Inverse dynamics `τ = M(q) a + c(q, v) + g(q) + τ_j`: the wrench on the base
                /// in the base frame (force, then torque about the base origin) that, with the
                /// joint forces, produces acceleration `a` (Pinocchio's `rnea` with a free flyer).
                pub fn inverse_dynamics(&self, q: #q_t, v: #v_t, a: #v_t) -> SVector<#t, NV>
            },
            ctx.vector_fn(&d.inverse_dynamics, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Gravity term `g(q)` (gravity in world coordinates, entering as `Rᵀ g`).
                pub fn gravity(&self, q: #q_t) -> SVector<#t, NV>
            },
            ctx.vector_fn(&d.gravity, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Coriolis and centrifugal term `c(q, v)` (the inverse dynamics at `a = 0`
                /// without gravity).
                pub fn coriolis(&self, q: #q_t, v: #v_t) -> SVector<#t, NV>
            },
            ctx.vector_fn(&d.coriolis, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Coriolis matrix `C(q, v)` (NV × NV): `C v = c(q, v)` and `Ṁ = C + Cᵀ`
                /// (`Ṁ − 2C` skew-symmetric), Pinocchio's `computeCoriolisMatrix` with a free
                /// flyer (the sum over the bodies of `J_iᵀ (Y_i J̇_i + B_i J_i)`; on the joint
                /// rows and columns the Christoffel symbols of `M`).
                pub fn coriolis_matrix(&self, q: #q_t, v: #v_t) -> SMatrix<#t, NV, NV>
            },
            ctx.matrix_fn(&d.coriolis_matrix, Coefs::Inertial),
        ),
        (
            quote! {
                /// Elastic and friction forces `τ_j(q, v)`: `k (θ − θm)` on link rows and its
                /// opposite on motor rows; `fv q̇ + fc sign(q̇)` on actuated coordinates; zero on
                /// the base rows.
                pub fn joint_forces(&self, q: #q_t, v: #v_t) -> SVector<#t, NV>
            },
            ctx.vector_fn(&d.joint_forces, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Centroidal momentum matrix `A_g(q)` (6 × NV): `A_g v` is the linear momentum,
                /// then the angular momentum about the centre of mass, world axes (Pinocchio's
                /// `computeCentroidalMap`).
                pub fn centroidal_map(&self, q: #q_t) -> SMatrix<#t, 6, NV>
            },
            ctx.matrix_fn(&d.centroidal_map, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Centroidal drift `Ȧ_g(q, v) v`: the rate of change of the centroidal momentum
                /// at `a = 0` (Pinocchio's `dccrba` times `v`).
                pub fn centroidal_map_dot_v(&self, q: #q_t, v: #v_t) -> SVector<#t, 6>
            },
            ctx.vector_fn(&d.centroidal_drift, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Centre of mass of the whole robot (links, base, rotors) in the world.
                pub fn center_of_mass(&self, q: #q_t) -> SVector<#t, 3>
            },
            ctx.vector_fn(&d.com, Coefs::Dynamic),
        ),
        (
            quote! {
                /// Jacobian of the centre of mass (3 × NV), world axes: `ċ = J_c v`.
                pub fn center_of_mass_jacobian(&self, q: #q_t) -> SMatrix<#t, 3, NV>
            },
            ctx.matrix_fn(&d.com_jacobian, Coefs::Dynamic),
        ),
    ]
    .into_iter()
    .map(|(sig, body)| ctx.method(sig, body))
    .collect::<syn::Result<Vec<_>>>()?;

            let total_mass = {
                let Lowered { stmts, outputs } = ctx.body(&[d.total_mass], Coefs::Dynamic);
                quote! {
                    /// Total mass of the robot (links, base, rotors).
                    pub fn total_mass(&self) -> #t { #(#stmts)* #(#outputs)* }
                }
            };

            // the checked solve returns the runtime's error type
            let forward = if !runtime {
                quote! {}
            } else {
                let tau = Inputs(&["tau"]);
                let outs: Vec<_> = d
                    .forward_dynamics
                    .iter()
                    .chain(&d.forward_pivots)
                    .copied()
                    .collect();
                let Lowered { stmts, outputs } =
                    ctx.lower_with(&outs, Coefs::Dynamic, &tau, nj + 6);
                let (acc, piv) = outputs.split_at(nj + 6);
                ctx.method(
            quote! {
                /// Forward dynamics `a = M(q)⁻¹ (τ − c(q, v) − g(q) − τ_j)`, solved with the
                /// `Lᵀ D L` factorization generated for this model (the base block is the root of
                /// the tree: no fill-in). Rejects non-finite inputs, a quaternion of zero norm
                /// and a non-positive-definite `M`.
                pub fn forward_dynamics(&self, q: #q_t, v: #v_t, tau: #v_t) -> Result<SVector<#t, NV>, ::robodyn::model::DynamicsError>
            },
            quote! {
                ::robodyn::model::check_finite("q", q)?;
                ::robodyn::model::check_finite("v", v)?;
                ::robodyn::model::check_finite("tau", tau)?;
                ::robodyn::model::check_quaternion(q)?;
                #(#stmts)*
                let pivots: [#t; NV] = [#(#piv),*];
                let a = #na::SVector::<#t, NV>::from_array_storage(#na::ArrayStorage([[#(#acc),*]]));
                ::robodyn::model::checked_solution(&pivots, a)
            },
        )?
            };

            let mut derivs = derivative_methods(&ctx, d, runtime)?;
            derivs.extend(jet_methods(&ctx, d)?);
            let super::floating_elastic::ElasticItems {
                methods: elastic_methods,
                consts: elastic_consts,
                impls: elastic_impls,
            } = super::floating_elastic::items(&ctx, d, &tname, runtime)?;
            derivs.extend(elastic_methods);

            let kin = frames_tokens(&ctx, d, &tname, runtime)?;

            let mod_doc = doc_attrs(&format!(
                "Generated dynamics of `{}`{}.\n\nA floating-base model. Configuration `q` = ({}): the base origin in the world, its orientation as a unit quaternion `x y z w` (normalized by every function, so any nonzero multiple gives the same result), then the joints. Velocity `v` = ({}): the linear velocity of the base origin and the angular velocity, both in base coordinates, then the joint rates; `a` = `v̇` likewise. Generalized forces: the wrench on the base in base coordinates (force, then torque about its origin), then the joint forces. Gravity is given in world coordinates. This is Pinocchio's free-flyer convention. {}",
                robot.name,
                robot
                    .description
                    .as_ref()
                    .map(|s| format!(": {s}"))
                    .unwrap_or_default(),
                cnames.join(", "),
                vnames.join(", "),
                robot
                    .source
                    .as_ref()
                    .map(|s| format!("Source: {s}."))
                    .unwrap_or_default()
            ));
            let type_doc = doc_attrs(&format!(
                "The `{}` robot (floating base): its parameters and the coefficient values computed from them.",
                robot.name
            ));
            let RobotItems {
        consts: coefficient_consts,
        types,
        accessors,
    } = ctx.robot_items(
        &tname,
        &type_doc,
        (
            &format!("Names of the {p_n} coefficients `a` of the full model, `τ = Y(q, v, a) a`"),
            &format!(
                "Names of the {pm_n} coefficients `a_M` of the inertial term, `M(q) a = Y_M(q, a) a_M`"
            ),
        ),
    );
            // the configuration-space operations, the traits and the checked functions use the runtime
            // crate; code without it (no_std, f32) keeps the plain methods and a local `sign`
            let (config_ops, trait_impls, sign_fn) = if runtime {
                (
                    quote! {
                        /// The configuration reached from `q` by moving with constant velocity `v` for
                        /// `dt` (the base by the SE(3) exponential of its twist, Pinocchio's `integrate`).
                        pub fn integrate(&self, q: #q_t, v: #v_t, dt: #t) -> Result<SVector<#t, NQ>, ::robodyn::floating::FloatingBaseError> {
                            ::robodyn::floating::integrate(q.as_slice(), v.as_slice(), dt).map(|x| SVector::<#t, NQ>::from_column_slice(&x))
                        }

                        /// The constant velocity that moves `q0` to `q1` in unit time (the base by the
                        /// SE(3) logarithm, Pinocchio's `difference`).
                        pub fn difference(&self, q0: #q_t, q1: #q_t) -> Result<SVector<#t, NV>, ::robodyn::floating::FloatingBaseError> {
                            ::robodyn::floating::difference(q0.as_slice(), q1.as_slice()).map(|x| SVector::<#t, NV>::from_column_slice(&x))
                        }

                        /// The neutral configuration: base at the origin, identity orientation, joints at 0.
                        pub fn neutral(&self) -> SVector<#t, NQ> {
                            SVector::<#t, NQ>::from_column_slice(&::robodyn::floating::neutral(NV))
                        }
                    },
                    quote! {
                    impl ::robodyn::model::FloatingBase<NQ, NV> for #tname {
                        type Frame = Frame;
                        const FRAMES: &'static [Frame] = &Frame::ALL;
                        const COORDINATES: [&'static str; NV] = COORDINATES;
                        fn mass_matrix(&self, q: #q_t) -> SMatrix<#t, NV, NV> { #tname::mass_matrix(self, q) }
                        fn inverse_dynamics(&self, q: #q_t, v: #v_t, a: #v_t) -> SVector<#t, NV> { #tname::inverse_dynamics(self, q, v, a) }
                        fn gravity(&self, q: #q_t) -> SVector<#t, NV> { #tname::gravity(self, q) }
                        fn coriolis(&self, q: #q_t, v: #v_t) -> SVector<#t, NV> { #tname::coriolis(self, q, v) }
                        fn coriolis_matrix(&self, q: #q_t, v: #v_t) -> SMatrix<#t, NV, NV> { #tname::coriolis_matrix(self, q, v) }
                        fn forward_dynamics(&self, q: #q_t, v: #v_t, tau: #v_t) -> Result<SVector<#t, NV>, ::robodyn::model::DynamicsError> { #tname::forward_dynamics(self, q, v, tau) }
                        fn pose(&self, frame: Frame, q: #q_t) -> ::robodyn::model::Pose { #tname::pose(self, frame, q) }
                        fn jacobian(&self, frame: Frame, q: #q_t) -> SMatrix<#t, 6, NV> { #tname::jacobian(self, frame, q) }
                        fn jacobian_dot_v(&self, frame: Frame, q: #q_t, v: #v_t) -> SVector<#t, 6> { #tname::jacobian_dot_v(self, frame, q, v) }
                        fn centroidal_map(&self, q: #q_t) -> SMatrix<#t, 6, NV> { #tname::centroidal_map(self, q) }
                        fn centroidal_map_dot_v(&self, q: #q_t, v: #v_t) -> SVector<#t, 6> { #tname::centroidal_map_dot_v(self, q, v) }
                        fn center_of_mass(&self, q: #q_t) -> SVector<#t, 3> { #tname::center_of_mass(self, q) }
                        fn center_of_mass_jacobian(&self, q: #q_t) -> SMatrix<#t, 3, NV> { #tname::center_of_mass_jacobian(self, q) }
                        fn total_mass(&self) -> #t { #tname::total_mass(self) }
                    }

                    impl ::robodyn::model::FloatingDerivatives<NQ, NV> for #tname {
                        fn inverse_dynamics_derivatives(&self, q: #q_t, v: #v_t, a: #v_t) -> (SMatrix<#t, NV, NV>, SMatrix<#t, NV, NV>) { #tname::inverse_dynamics_derivatives(self, q, v, a) }
                        fn gravity_derivative(&self, q: #q_t) -> SMatrix<#t, NV, NV> { #tname::gravity_derivative(self, q) }
                        fn mass_matrix_inverse(&self, q: #q_t) -> SMatrix<#t, NV, NV> { #tname::mass_matrix_inverse(self, q) }
                        fn forward_dynamics_derivatives(&self, q: #q_t, v: #v_t, tau: #v_t) -> Result<(SMatrix<#t, NV, NV>, SMatrix<#t, NV, NV>, SMatrix<#t, NV, NV>), ::robodyn::model::DynamicsError> { #tname::forward_dynamics_derivatives(self, q, v, tau) }
                        fn inverse_dynamics_jvp(&self, q: #q_t, v: #v_t, a: #v_t, dq: #v_t, dv: #v_t, da: #v_t) -> SVector<#t, NV> { #tname::inverse_dynamics_jvp(self, q, v, a, dq, dv, da) }
                    }

                    impl ::robodyn::model::FloatingTimeDerivatives<NQ, NV> for #tname {
                        fn mass_matrix_dot(&self, q: #q_t, v: #v_t) -> SMatrix<#t, NV, NV> { #tname::mass_matrix_dot(self, q, v) }
                        fn mass_matrix_ddot(&self, q: #q_t, v: #v_t, a: #v_t) -> SMatrix<#t, NV, NV> { #tname::mass_matrix_ddot(self, q, v, a) }
                        fn gravity_dot(&self, q: #q_t, v: #v_t) -> SVector<#t, NV> { #tname::gravity_dot(self, q, v) }
                        fn gravity_ddot(&self, q: #q_t, v: #v_t, a: #v_t) -> SVector<#t, NV> { #tname::gravity_ddot(self, q, v, a) }
                        fn inverse_dynamics_jet(&self, q: #q_t, v: #v_t, a: #v_t, a_dot: #v_t, a_ddot: #v_t) -> (SVector<#t, NV>, SVector<#t, NV>, SVector<#t, NV>) { #tname::inverse_dynamics_jet(self, q, v, a, a_dot, a_ddot) }
                    }

                    #elastic_impls
                    },
                    quote! {},
                )
            } else {
                (
                    quote! {
                        /// The neutral configuration: base at the origin, identity orientation, joints at 0.
                        pub fn neutral(&self) -> SVector<#t, NQ> {
                            let mut q = SVector::<#t, NQ>::zeros();
                            q[6] = 1.0;
                            q
                        }
                    },
                    quote! {},
                    super::module::local_sign(&t),
                )
            };
            let prelude = &ctx.flavor.prelude;
            let allowances = super::module::allowances();
            let copies = ctx.take_copies();
            let tokens = quote! {
                #mod_doc
                pub mod #modname {
                    #allowances

                    use #na::{SMatrix, SVector};
                    #prelude
                    #copies
                    #sign_fn

                    /// Number of configuration entries (7 for the base, then the joints).
                    pub const NQ: usize = #nq;
                    /// Number of velocity coordinates (6 for the base, then the joints).
                    pub const NV: usize = #nv;
                    /// Number of joint (and motor) coordinates.
                    pub const NJ: usize = #njl;
                    /// Names of the configuration entries, in order.
                    pub const CONFIGURATION: [&str; NQ] = [#(#cnames),*];
                    /// Names of the velocity coordinates, in order (the rows of `M`, `τ`, `J`'s columns).
                    pub const COORDINATES: [&str; NV] = [#(#vnames),*];
                    /// Names of the symbolic parameters (the fields of [`Params`]).
                    pub const PARAMETERS: [&str; #nsym] = [#(#sym_names),*];
                    #elastic_consts
                    #coefficient_consts

                    #types

                    impl #tname {
                        #accessors

                        #(#methods)*

                        #total_mass

                        #forward

                        #(#derivs)*

                        #config_ops
                    }

                    #kin

                    #trait_impls
                }
            };
            Ok(tokens)
        },
    )?;
    let robot = &d.robot;
    let vnames = velocity_names(d);
    let (p_n, pm_n) = (d.dynamic.len(), d.inertial.len());
    progress(Stage::Formatting);
    let file = super::module::splice_file(&ctx.flavor, tokens)?;
    let body = prettyplease::unparse(&file);
    let header = format!(
        "// @generated by robodyn-codegen {} from {}. Do not edit: change the model file and rebuild.\n// Floating base; p = {p_n} coefficients (full model), p_M = {pm_n} (inertial term); velocity coordinates:\n// {}.\n\n",
        env!("CARGO_PKG_VERSION"),
        robot.path,
        vnames.join(", ")
    );
    Ok(header + &body)
}

/// The `Frame` enum and the per-frame kinematics methods (world coordinates).
fn frames_tokens(
    ctx: &Ctx<'_>,
    d: &FloatingDerivation,
    tname: &proc_macro2::Ident,
    runtime: bool,
) -> syn::Result<TokenStream> {
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let pose_ty = if runtime {
        quote! { ::robodyn::model::Pose }
    } else {
        quote! { (#na::Vector3<#t>, #na::Matrix3<#t>) }
    };
    let variants: Vec<proc_macro2::Ident> = d
        .frames
        .iter()
        .map(|f| ident(&names::camel_case(&f.name)))
        .collect();
    let fnames: Vec<&str> = d.frames.iter().map(|f| f.name.as_str()).collect();
    let vdocs: Vec<String> = d
        .robot
        .frames
        .iter()
        .map(|f| match f.parent {
            Some(j) => format!(
                "Frame `{}`, carried by the link of joint `{}`.",
                f.name, d.robot.joints[j].name
            ),
            None => format!("Frame `{}`, fixed to the floating base.", f.name),
        })
        .collect();
    let mut methods = Vec::new();
    let (mut pose_arms, mut jac_arms, mut jd_arms) = (Vec::new(), Vec::new(), Vec::new());
    for (f, v) in d.frames.iter().zip(&variants) {
        let pose_fn = ident(&format!("{}_pose", f.name));
        let jac_fn = ident(&format!("{}_jacobian", f.name));
        let jd_fn = ident(&format!("{}_jacobian_dot_v", f.name));
        let mut outs: Vec<crate::expr::Id> = f.position.to_vec();
        outs.extend(f.rotation.iter().flatten());
        let leaf = ctx.leaf(Coefs::Dynamic);
        let Lowered { stmts, outputs } = code::lower(&d.arena, &outs, &leaf, &ctx.flavor);
        let (p, r) = outputs.split_at(3);
        let pdoc = doc_attrs(&format!("Pose of frame `{}` in the world.", f.name));
        let jdoc = doc_attrs(&format!(
            "Jacobian of frame `{}` (6 × NV, LOCAL_WORLD_ALIGNED): rows 0–2 the linear velocity of its origin, rows 3–5 its angular velocity, world axes; columns the velocity coordinates (base first).",
            f.name
        ));
        let jddoc = doc_attrs(&format!(
            "Drift `J̇(q, v) v` of frame `{}`: the classical acceleration of its origin (rows 0–2) and its angular acceleration (rows 3–5) at `a = 0`, world axes.",
            f.name
        ));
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
            quote! { #jdoc pub fn #jac_fn(&self, q: &SVector<#t, NQ>) -> SMatrix<#t, 6, NV> },
            ctx.matrix_fn(&f.jacobian, Coefs::Dynamic),
        )?);
        methods.push(ctx.method(
            quote! { #jddoc pub fn #jd_fn(&self, q: &SVector<#t, NQ>, v: &SVector<#t, NV>) -> SVector<#t, 6> },
            ctx.vector_fn(&f.jdot_v, Coefs::Dynamic),
        )?);
        pose_arms.push(quote! { Frame::#v => self.#pose_fn(q) });
        jac_arms.push(quote! { Frame::#v => self.#jac_fn(q) });
        jd_arms.push(quote! { Frame::#v => self.#jd_fn(q, v) });
    }
    let frame_enum = super::module::frame_enum(&variants, &fnames, &vdocs);
    Ok(quote! {
        #frame_enum

        impl #tname {
            #(#methods)*

            /// Pose of `frame` in the world.
            pub fn pose(&self, frame: Frame, q: &SVector<#t, NQ>) -> #pose_ty {
                match frame { #(#pose_arms),* }
            }
            /// Jacobian of `frame` (LOCAL_WORLD_ALIGNED, 6 × NV).
            pub fn jacobian(&self, frame: Frame, q: &SVector<#t, NQ>) -> SMatrix<#t, 6, NV> {
                match frame { #(#jac_arms),* }
            }
            /// Drift `J̇(q, v) v` of `frame`.
            pub fn jacobian_dot_v(&self, frame: Frame, q: &SVector<#t, NQ>, v: &SVector<#t, NV>) -> SVector<#t, 6> {
                match frame { #(#jd_arms),* }
            }
        }
    })
}

/// The partial-derivative methods (inside the robot type's `impl` block): `∂τ/∂(q, v)`, `∂g/∂q`,
/// `M⁻¹`, the forward dynamics' derivatives and the JVP of `τ`, derivatives in `q` taken on the
/// configuration's tangent space as Pinocchio does.
fn derivative_methods(
    ctx: &Ctx<'_>,
    d: &FloatingDerivation,
    runtime: bool,
) -> syn::Result<Vec<TokenStream>> {
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let nv = d.robot.dof() + 6;
    let none = Inputs(&[]);
    let q_t = quote! { &SVector<#t, NQ> };
    let v_t = quote! { &SVector<#t, NV> };
    let m_t = quote! { SMatrix<#t, NV, NV> };
    let mut out = Vec::new();
    out.push(ctx.method(
        quote! {
            /// Partial derivatives of the inverse dynamics, `(∂τ/∂q, ∂τ/∂v)` (NV × NV, row `i`
            /// column `j` is `∂τ_i/∂(q or v)_j`) at `(q, v, a)`, Pinocchio's
            /// `computeRNEADerivatives` with a free flyer: the `q` columns are derivatives along
            /// the tangent space, `τ(integrate(q, δ e_j, 1))` at `δ = 0` (base linear
            /// displacement in base coordinates, rotation about the base axes, then the joints),
            /// with `v` and `a` held in base coordinates. `∂τ/∂a` is [`Self::mass_matrix`].
            /// Elastic and friction forces included (Coulomb's `sign(q̇)` differentiated as 0).
            pub fn inverse_dynamics_derivatives(&self, q: #q_t, v: #v_t, a: #v_t) -> (#m_t, #m_t)
        },
        ctx.matrices_fn(&[&d.dtau_dq, &d.dtau_dv], Coefs::Dynamic, &none, nv),
    )?);
    out.push(ctx.method(
        quote! {
            /// Derivative of the gravity term along the tangent space, `∂g/∂q` (NV × NV, columns
            /// as in [`Self::inverse_dynamics_derivatives`]).
            pub fn gravity_derivative(&self, q: #q_t) -> #m_t
        },
        ctx.matrices_fn(&[&d.dg_dq], Coefs::Dynamic, &none, nv),
    )?);
    out.push(ctx.method(
        quote! {
            /// Inverse inertia matrix `M(q)⁻¹` from the `Lᵀ D L` factorization generated for this
            /// tree (no fill-in). Not checked: use [`Self::forward_dynamics`] for a checked
            /// solve.
            pub fn mass_matrix_inverse(&self, q: #q_t) -> #m_t
        },
        ctx.matrices_fn(&[&d.mass_matrix_inverse], Coefs::Inertial, &none, nv),
    )?);
    let dirs = Inputs(&["dq", "dv", "da"]);
    let Lowered { stmts, outputs } =
        ctx.lower_with(&d.inverse_dynamics_jvp, Coefs::Dynamic, &dirs, nv);
    out.push(ctx.method(
        quote! {
            /// Directional derivative of the inverse dynamics at `(q, v, a)` along the tangent
            /// direction `dq` (NV entries, as the columns of `∂τ/∂q`) and `dv`, `da`:
            /// `∂τ/∂q dq + ∂τ/∂v dv + M(q) da`, in one forward-mode pass.
            pub fn inverse_dynamics_jvp(&self, q: #q_t, v: #v_t, a: #v_t, dq: #v_t, dv: #v_t, da: #v_t) -> SVector<#t, NV>
        },
        quote! {
            #(#stmts)*
            #na::SVector::<#t, NV>::from_array_storage(#na::ArrayStorage([[#(#outputs),*]]))
        },
    )?);
    if !runtime {
        // composed with the checked forward dynamics, which needs the runtime's error type
        return Ok(out);
    }
    out.push(ctx.method(
        quote! {
            /// Derivatives of the forward dynamics at `(q, v, τ)`, Pinocchio's
            /// `computeABADerivatives` with a free flyer: `(∂a/∂q, ∂a/∂v, ∂a/∂τ)` with
            /// `∂a/∂(q, v) = −M⁻¹ ∂τ/∂(q, v)` evaluated at `a = FD(q, v, τ)` (`q` columns on the
            /// tangent space, as in [`Self::inverse_dynamics_derivatives`]) and `∂a/∂τ = M⁻¹`:
            /// the generated forward dynamics, partial derivatives and `M⁻¹`, combined with two
            /// dense products. Errors as [`Self::forward_dynamics`].
            pub fn forward_dynamics_derivatives(&self, q: #q_t, v: #v_t, tau: #v_t) -> Result<(#m_t, #m_t, #m_t), ::robodyn::model::DynamicsError>
        },
        super::derivatives::composed_forward_derivatives(&ident("v")),
    )?);
    Ok(out)
}

/// The time-derivative methods (inside the robot type's `impl` block): `Ṁ`, `M̈`, `ġ`, `g̈` and
/// the jet of the rigid-body inverse dynamics, along a motion with velocity `v` (the
/// configuration moving as `integrate` does), acceleration `a`, and `ȧ`, `ä`.
fn jet_methods(ctx: &Ctx<'_>, d: &FloatingDerivation) -> syn::Result<Vec<TokenStream>> {
    let (t, na) = (ctx.flavor.t.clone(), ctx.flavor.na.clone());
    let nv = d.robot.dof() + 6;
    let j = &d.jets;
    let none = Inputs(&[]);
    let q_t = quote! { &SVector<#t, NQ> };
    let v_t = quote! { &SVector<#t, NV> };
    let m_t = quote! { SMatrix<#t, NV, NV> };
    let vec_body = |exprs: &[crate::expr::Id], inputs: &Inputs<'_>| -> TokenStream {
        let Lowered { stmts, outputs } = ctx.lower_with(exprs, Coefs::Dynamic, inputs, nv);
        let vecs = outputs.chunks(nv).map(|c| {
            quote! { #na::SVector::<#t, NV>::from_array_storage(#na::ArrayStorage([[#(#c),*]])) }
        });
        let vecs: Vec<TokenStream> = vecs.collect();
        if vecs.len() == 1 {
            quote! { #(#stmts)* #(#vecs)* }
        } else {
            quote! { #(#stmts)* (#(#vecs),*) }
        }
    };
    let mut out = Vec::new();
    out.push(ctx.method(
        quote! {
            /// Time derivative of the inertia matrix along a motion with velocity `v`,
            /// `Ṁ(q, v)` (NV × NV; equal to `C + Cᵀ` with [`Self::coriolis_matrix`]).
            pub fn mass_matrix_dot(&self, q: #q_t, v: #v_t) -> #m_t
        },
        ctx.matrices_fn(&[&j.mass_matrix_dot], Coefs::Inertial, &none, nv),
    )?);
    out.push(ctx.method(
        quote! {
            /// Second time derivative of the inertia matrix, `M̈(q, v, a)`, along a motion with
            /// velocity `v` and acceleration `a = v̇`.
            pub fn mass_matrix_ddot(&self, q: #q_t, v: #v_t, a: #v_t) -> #m_t
        },
        ctx.matrices_fn(&[&j.mass_matrix_ddot], Coefs::Inertial, &none, nv),
    )?);
    out.push(ctx.method(
        quote! {
            /// Time derivative of the gravity term along a motion with velocity `v`, `ġ(q, v)`
            /// (the base's rotation turns gravity in the base frame).
            pub fn gravity_dot(&self, q: #q_t, v: #v_t) -> SVector<#t, NV>
        },
        vec_body(&j.gravity_dot, &none),
    )?);
    out.push(ctx.method(
        quote! {
            /// Second time derivative of the gravity term, `g̈(q, v, a)`.
            pub fn gravity_ddot(&self, q: #q_t, v: #v_t, a: #v_t) -> SVector<#t, NV>
        },
        vec_body(&j.gravity_ddot, &none),
    )?);
    out.push(ctx.method(
        quote! {
            /// Rigid-body inverse dynamics `τ_r = M(q) a + c(q, v) + g(q)` (links, base and
            /// rotors; springs and friction left out) and its first two time derivatives along a
            /// motion with velocity `v`, acceleration `a`, `ȧ` (`a_dot`) and `ä` (`a_ddot`), the
            /// configuration moving as `integrate` does: `(τ_r, τ̇_r, τ̈_r)`, in one program
            /// (Taylor mode through the recursion).
            pub fn inverse_dynamics_jet(&self, q: #q_t, v: #v_t, a: #v_t, a_dot: #v_t, a_ddot: #v_t) -> (SVector<#t, NV>, SVector<#t, NV>, SVector<#t, NV>)
        },
        vec_body(&j.jet_outputs(), &Inputs(&["a_dot", "a_ddot"])),
    )?);
    Ok(out)
}
