//! The raw model-file schema: exactly what a `models/*.toml` file may contain, deserialized with
//! serde and carrying source spans so that later stages can point at the offending value.
//!
//! Nothing here is validated beyond TOML syntax, unknown keys and value types; `model::resolve`
//! turns a [`ModelFile`] into a typed, checked [`crate::model::Robot`]. The same types serialize
//! back to TOML (used by the URDF importer), so the schema documented in `docs/model-format.md`
//! is this file.

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use toml::Spanned;

/// A scalar field: a number or an arithmetic expression over parameters (`"l1/2"`, `"0.5*m2"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scalar {
    /// An integer literal.
    Int(i64),
    /// A floating-point literal (its exact decimal text is re-read from the source).
    Float(f64),
    /// An expression over parameters, numbers, `pi`, `+ - * / ^`, `sqrt`, `sin`, `cos`.
    Expr(String),
}

/// A scalar together with its byte span in the source file.
pub type SScalar = Spanned<Scalar>;

/// The whole file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Model-level settings.
    #[serde(default)]
    pub model: ModelSection,
    /// The base: fixed to the world (default) or a free-floating body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Spanned<BaseSpec>>,
    /// Named parameters, in file order.
    #[serde(default)]
    pub parameters: IndexMap<String, Spanned<ParamSpec>>,
    /// The serial chain, from the base outwards.
    #[serde(default)]
    pub joints: Vec<Spanned<JointSpec>>,
    /// Named frames attached to links (tool, end-effector, camera, ...).
    #[serde(default)]
    pub frames: Vec<Spanned<FrameSpec>>,
}

/// The `[base]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// `"fixed"` (default) or `"floating"`.
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<Spanned<String>>,
    /// Mass properties of the floating base body, in the base frame (only for `"floating"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link: Option<Spanned<LinkSpec>>,
}

/// The `[model]` table.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// Model name (snake_case); defaults to the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<Spanned<String>>,
    /// One line saying what the robot is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Where the numbers come from (paper, datasheet, URDF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Gravity acceleration vector in the base frame [m/s²]; default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Spanned<Vec<SScalar>>>,
    /// Neglect the carrying link's angular velocity in every rotor's kinetic energy
    /// (the usual simplifying assumption for high reduction ratios). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simplified_rotors: Option<bool>,
    /// Replace every numeric angle within 1e-3 rad of a multiple of π/4 (a URDF's 1.5708) by
    /// that exact multiple; each replacement is reported. Default false: angles are honoured as
    /// written, and the near-special ones reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snap_angles: Option<bool>,
    /// How the generated `forward_dynamics` computes `q̈`: `"auto"` (default: the cheaper in
    /// operations), `"factorization"` (`LᵀDL` of `M`) or `"articulated_body"` (Featherstone's
    /// recursion; chains without elastic joints or complete-model rotors).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_dynamics: Option<Spanned<super::robot::ForwardDynamics>>,
    /// How the generated `forward_dynamics_derivatives` is built: `"auto"` (default: one
    /// straight-line program unless it would be very large), `"program"` or `"composed"` (the
    /// generated forward dynamics, `∂τ/∂(q, q̇)` and `M⁻¹` combined at run time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forward_dynamics_derivatives: Option<Spanned<super::robot::ForwardDerivatives>>,
}

/// A parameter: a number (numeric constant, folded into generated code), a string (a derived
/// expression, inlined where used) or a table (a symbolic parameter that becomes a `Params` field).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamSpec {
    /// Integer constant.
    Int(i64),
    /// Floating-point constant.
    Float(f64),
    /// Derived expression.
    Expr(String),
    /// Symbolic parameter.
    Symbol(SymbolSpec),
}

/// A symbolic parameter.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymbolSpec {
    /// Nominal value, used by `Default` of the generated `Params` and by `robodyn eval`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    /// What the parameter is, with its unit; becomes the field's doc comment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub doc: Option<String>,
}

/// One joint of the chain, with the link it moves and the motor that drives it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Coordinate name (a Rust identifier).
    pub name: Spanned<String>,
    /// `"revolute"` (also `"continuous"`) or `"prismatic"`.
    #[serde(rename = "type")]
    pub kind: Spanned<String>,
    /// The joint whose link carries this joint, or `"base"`; omitted: the previous joint in the
    /// file (the base for the first), so that a serial chain needs no `parent` at all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<Spanned<String>>,
    /// Standard Denavit–Hartenberg parameters (frame i on the axis of joint i+1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dh: Option<Spanned<DhSpec>>,
    /// Modified Denavit–Hartenberg parameters (Craig; frame i on the axis of joint i).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mdh: Option<Spanned<DhSpec>>,
    /// URDF-style origin of the joint frame in the parent link frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<Spanned<OriginSpec>>,
    /// URDF-style joint axis in the joint frame (default `[0, 0, 1]`); only with `origin`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<Spanned<Vec<SScalar>>>,
    /// Joint stiffness [N·m/rad or N/m]: present means the joint is elastic and the motor angle
    /// becomes an extra coordinate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<SScalar>,
    /// Friction on the actuated coordinate (the joint for rigid joints, the motor for elastic ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Spanned<FrictionSpec>>,
    /// Joint limits (used by SNS examples and tools; not by the dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<Spanned<LimitsSpec>>,
    /// The link this joint moves.
    pub link: Spanned<LinkSpec>,
    /// The motor driving this joint, mounted on the preceding link with its rotor on the joint axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<Spanned<MotorSpec>>,
}

/// DH parameters; `theta` and `d` are the constant offsets (the joint variable is added to theta for
/// revolute joints and to d for prismatic ones).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhSpec {
    /// Link length a [m].
    #[serde(default = "zero")]
    pub a: SScalar,
    /// Link twist alpha [rad].
    #[serde(default = "zero")]
    pub alpha: SScalar,
    /// Offset d along z [m].
    #[serde(default = "zero")]
    pub d: SScalar,
    /// Offset theta about z [rad].
    #[serde(default = "zero")]
    pub theta: SScalar,
}

/// A pose: translation then roll-pitch-yaw (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OriginSpec {
    /// Translation [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xyz: Option<Spanned<Vec<SScalar>>>,
    /// Roll, pitch, yaw [rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<Spanned<Vec<SScalar>>>,
}

/// Mass properties of a link, in the link frame.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Mass [kg] (required; zero is allowed for massless links).
    pub mass: Option<SScalar>,
    /// Centre of mass in the link frame [m]; default origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com: Option<Spanned<Vec<SScalar>>>,
    /// Inertia tensor about the centre of mass, axes of the link frame [kg·m²]; omitted entries are 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Spanned<InertiaSpec>>,
}

/// Inertia tensor components; a planar model may give only `izz`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaSpec {
    /// I_xx.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ixx: Option<SScalar>,
    /// I_yy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iyy: Option<SScalar>,
    /// I_zz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub izz: Option<SScalar>,
    /// I_xy (the tensor entry, i.e. −∫xy dm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ixy: Option<SScalar>,
    /// I_xz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ixz: Option<SScalar>,
    /// I_yz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iyz: Option<SScalar>,
}

/// A motor: balanced rotor on the joint axis, carried by the preceding link.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Rotor mass [kg] (centre of mass on the joint axis, at the joint frame origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<SScalar>,
    /// Rotor inertia about its spinning axis [kg·m²].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<SScalar>,
    /// Rotor inertia about an axis perpendicular to the spinning one, through its centre [kg·m²].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transverse_inertia: Option<SScalar>,
    /// Gear reduction ratio r (rotor angle = r × joint-side angle); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio: Option<SScalar>,
}

/// Friction coefficients.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Viscous coefficient (torque = fv · velocity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous: Option<SScalar>,
    /// Coulomb coefficient (torque = fc · sign(velocity)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<SScalar>,
}

/// Joint limits (position, velocity, acceleration, effort); all optional.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Lower position limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<SScalar>,
    /// Upper position limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<SScalar>,
    /// Symmetric velocity limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<SScalar>,
    /// Symmetric acceleration limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<SScalar>,
    /// Symmetric effort limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<SScalar>,
}

/// A named frame rigidly attached to a link.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Frame name (a Rust identifier), e.g. `tool`.
    pub name: Spanned<String>,
    /// The joint whose link carries the frame, or `"base"`.
    pub parent: Spanned<String>,
    /// Translation in the parent link frame [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xyz: Option<Spanned<Vec<SScalar>>>,
    /// Orientation (roll, pitch, yaw) relative to the parent link frame [rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<Spanned<Vec<SScalar>>>,
}

fn zero() -> SScalar {
    Spanned::new(0..0, Scalar::Int(0))
}
