//! The typed, validated robot that every later stage works from: a serial chain of joints, each
//! with its geometry, the link it moves and the motor that drives it, plus symbolic parameters,
//! gravity and named frames. Scalars are [`Scalar`] trees over the symbolic parameters only.

use super::scalar::Scalar;

/// A symbolic parameter: a field of the generated `Params` struct.
#[derive(Debug, Clone, PartialEq)]
pub struct Symbol {
    /// Name (a Rust identifier).
    pub name: String,
    /// Nominal value, if the model gives one.
    pub nominal: Option<f64>,
    /// Documentation (meaning and unit).
    pub doc: Option<String>,
}

/// Revolute or prismatic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis [rad].
    Revolute,
    /// Translation along the joint axis [m].
    Prismatic,
}

/// How a joint's frame is placed relative to the preceding link frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Standard DH: `T = Rz(θ0 + q) Tz(d) Tx(a) Rx(α)` (prismatic: `d0 + q`).
    Dh {
        /// Link length.
        a: Scalar,
        /// Twist.
        alpha: Scalar,
        /// Offset along z.
        d: Scalar,
        /// Offset about z.
        theta: Scalar,
    },
    /// Modified DH (Craig): `T = Rx(α) Tx(a) Rz(θ0 + q) Tz(d)`.
    Mdh {
        /// Link length.
        a: Scalar,
        /// Twist.
        alpha: Scalar,
        /// Offset along z.
        d: Scalar,
        /// Offset about z.
        theta: Scalar,
    },
    /// URDF style: `T = Trans(xyz) Rot(rpy) · Motion(axis, q)`.
    Origin {
        /// Translation.
        xyz: [Scalar; 3],
        /// Roll, pitch, yaw.
        rpy: [Scalar; 3],
        /// Unit axis (numeric).
        axis: [f64; 3],
    },
}

/// Mass properties of a link in its link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Mass.
    pub mass: Scalar,
    /// Centre of mass.
    pub com: [Scalar; 3],
    /// Inertia about the centre of mass: `[xx, yy, zz, xy, xz, yz]`.
    pub inertia: [Scalar; 6],
}

/// A motor on the joint axis, carried by the preceding link.
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    /// Rotor mass (balanced).
    pub mass: Scalar,
    /// Axial rotor inertia.
    pub inertia: Scalar,
    /// Transverse rotor inertia.
    pub transverse: Scalar,
    /// Reduction ratio (rotor angle / joint-side angle).
    pub ratio: Scalar,
}

/// Friction on the actuated coordinate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Friction {
    /// Viscous coefficient.
    pub viscous: Option<Scalar>,
    /// Coulomb coefficient.
    pub coulomb: Option<Scalar>,
}

/// Joint limits (numeric, nominal values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Lower position limit.
    pub lower: Option<f64>,
    /// Upper position limit.
    pub upper: Option<f64>,
    /// Velocity limit.
    pub velocity: Option<f64>,
    /// Acceleration limit.
    pub acceleration: Option<f64>,
    /// Effort limit.
    pub effort: Option<f64>,
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Coordinate name.
    pub name: String,
    /// Index of the joint whose link carries this joint (always smaller than this joint's own);
    /// `None` for a joint on the base.
    pub parent: Option<usize>,
    /// Kind.
    pub kind: JointKind,
    /// Placement.
    pub geometry: Geometry,
    /// The link it moves.
    pub link: Link,
    /// The motor that drives it.
    pub motor: Option<Motor>,
    /// Stiffness: `Some` makes the joint elastic.
    pub stiffness: Option<Scalar>,
    /// Friction on the actuated coordinate.
    pub friction: Friction,
    /// Limits.
    pub limits: Limits,
}

/// A named frame on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Name.
    pub name: String,
    /// Index of the joint whose link carries it; `None` for the base.
    pub parent: Option<usize>,
    /// Translation in the parent link frame.
    pub xyz: [Scalar; 3],
    /// Orientation (roll, pitch, yaw) in the parent link frame.
    pub rpy: [Scalar; 3],
}

/// What the tree is mounted on.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Base {
    /// Fixed to the world: the base frame is the world frame.
    #[default]
    Fixed,
    /// A free body with six degrees of freedom of its own (Pinocchio's free flyer): the
    /// configuration starts with its position in the world and a unit quaternion `x y z w`, the
    /// velocity with its linear and angular velocity in the base frame.
    Floating {
        /// Mass properties of the base body, in the base frame.
        link: Box<Link>,
    },
}

/// A validated robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Model name (snake_case).
    pub name: String,
    /// Path of the model file as given (relative paths stay relative).
    pub path: String,
    /// Description.
    pub description: Option<String>,
    /// Source citation.
    pub source: Option<String>,
    /// Symbolic parameters, in file order.
    pub symbols: Vec<Symbol>,
    /// Gravity in the base frame (a fixed base) or in the world frame (a floating base).
    pub gravity: [Scalar; 3],
    /// The base (`[base]`).
    pub base: Base,
    /// Neglect the carrier's angular velocity in rotor kinetic energy.
    pub simplified_rotors: bool,
    /// The chain.
    pub joints: Vec<Joint>,
    /// Named frames.
    pub frames: Vec<Frame>,
    /// Angles replaced by exact multiples of π/4 (`[model] snap_angles = true`).
    pub snapped: Vec<super::angles::NearAngle>,
    /// The formulation of the generated forward dynamics (`[model] forward_dynamics`).
    pub forward_dynamics: ForwardDynamics,
    /// How the generated `forward_dynamics_derivatives` is built
    /// (`[model] forward_dynamics_derivatives`).
    pub forward_dynamics_derivatives: ForwardDerivatives,
}

/// `[model] forward_dynamics_derivatives`: one straight-line program, or the composition of
/// three generated functions at run time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForwardDerivatives {
    /// The program, unless it is so large that the composition is the better deal (the
    /// default; see `derivatives::COMPOSE_ABOVE`).
    #[default]
    Auto,
    /// One straight-line program sharing the factorization with `M⁻¹` and the substituted
    /// `∂τ/∂(q, q̇)`.
    Program,
    /// `forward_dynamics`, `inverse_dynamics_derivatives` and `mass_matrix_inverse` called in
    /// turn and combined with two dense products.
    Composed,
}

/// `[model] forward_dynamics`: how the generated `forward_dynamics` computes `q̈`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForwardDynamics {
    /// The cheaper of the two in operations (the default).
    #[default]
    Auto,
    /// `q̈ = M⁻¹ (τ − h)` through the symbolic `Lᵀ D L` factorization of `M`.
    Factorization,
    /// The articulated-body algorithm (chains without elastic joints whose rotors, if any,
    /// follow the simplified model or sit on the base).
    ArticulatedBody,
}

impl Robot {
    /// Indices of the elastic joints, in order; motor coordinate `k` belongs to joint `elastic()[k]`.
    pub fn elastic(&self) -> Vec<usize> {
        (0..self.joints.len())
            .filter(|&j| self.joints[j].stiffness.is_some())
            .collect()
    }
    /// Number of generalized coordinates (links, then motors of elastic joints).
    pub fn dof(&self) -> usize {
        self.joints.len() + self.elastic().len()
    }
    /// Names of the generalized coordinates: joint names, then `<motor coordinate>` names
    /// (`thetam<i>` style: the joint name with `m` inserted as in the seed, see [`motor_name`]).
    pub fn coordinate_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.joints.iter().map(|j| j.name.clone()).collect();
        for j in self.elastic() {
            v.push(motor_name(&self.joints[j].name));
        }
        v
    }
    /// The parent of each joint ([`Joint::parent`]).
    pub fn parents(&self) -> Vec<Option<usize>> {
        self.joints.iter().map(|j| j.parent).collect()
    }
    /// True when every joint is carried by the previous one (a serial chain).
    pub fn is_chain(&self) -> bool {
        self.joints
            .iter()
            .enumerate()
            .all(|(j, jt)| jt.parent == j.checked_sub(1))
    }
    /// True when joint `i` is `j` or one of its ancestors.
    pub fn supports(&self, i: usize, j: usize) -> bool {
        let mut k = Some(j);
        while let Some(x) = k {
            if x == i {
                return true;
            }
            k = self.joints[x].parent;
        }
        false
    }
    /// True for a floating base.
    pub fn is_floating(&self) -> bool {
        matches!(self.base, Base::Floating { .. })
    }
    /// Nominal values of all symbols (`None` if some symbol has none).
    pub fn nominal_values(&self) -> Option<Vec<f64>> {
        self.symbols.iter().map(|s| s.nominal).collect()
    }
}

/// Name of the motor coordinate of an elastic joint: `theta1` → `thetam1`, `q2` → `qm2`,
/// `elbow` → `elbow_m`.
pub fn motor_name(joint: &str) -> String {
    let digits = joint
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_digit())
        .count();
    if digits > 0 && digits < joint.len() {
        let (head, tail) = joint.split_at(joint.len() - digits);
        format!("{head}m{tail}")
    } else {
        format!("{joint}_m")
    }
}
