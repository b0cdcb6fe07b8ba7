//! The errors of URDF import, each naming the file and the offending link, joint or value.

use thiserror::Error;

/// Why a URDF could not be turned into a robodyn model file.
#[derive(Debug, Error)]
pub enum UrdfImportError {
    /// The file could not be read.
    #[error("cannot read URDF file {file}: {source}")]
    Read {
        /// The path as given.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML is malformed or does not follow the URDF schema.
    #[error("malformed URDF {file}: {message}")]
    Malformed {
        /// The URDF's name (path or label).
        file: String,
        /// What the parser or the structural check reported.
        message: String,
    },
    /// A link named by `--base`, `--tip` or a joint is not defined.
    #[error("{file}: link '{link}' ({role}) is not defined")]
    MissingLink {
        /// The URDF's name.
        file: String,
        /// The missing link.
        link: String,
        /// Who names it: "the base", "the tip", "the parent of joint 'j'", ...
        role: String,
    },
    /// The tip is not below the base in the kinematic tree.
    #[error("{file}: base link '{base}' and tip link '{tip}' are not connected: {detail}")]
    NotConnected {
        /// The URDF's name.
        file: String,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
        /// Which way the tree goes instead.
        detail: String,
    },
    /// A joint of a type robodyn cannot represent (floating, planar, spherical).
    #[error(
        "{file}: joint '{joint}' has type {kind}, which cannot be imported \
         (supported: revolute, continuous, prismatic, fixed){context}"
    )]
    UnsupportedJointType {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
        /// Where it sits, e.g. " (on the chain from 'a' to 'b')".
        context: String,
    },
    /// A movable joint off the chain that moves with a chain link and was not locked.
    #[error(
        "{file}: joint '{joint}' ({kind}) is off the chain but moves with it (its parent link \
         '{link}' is carried by joint '{carrier}'); pass --lock {joint}=VALUE to hold it at a \
         fixed value"
    )]
    UnlockedJoint {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
        /// Its parent link.
        link: String,
        /// The chain joint that moves that link.
        carrier: String,
    },
    /// A lock names no joint of the URDF.
    #[error("{file}: --lock names joint '{joint}', which is not defined")]
    UnknownLockJoint {
        /// The URDF's name.
        file: String,
        /// The unknown joint name.
        joint: String,
    },
    /// A lock names a fixed joint (nothing to lock).
    #[error(
        "{file}: --lock names joint '{joint}', which is fixed; only movable joints can be locked"
    )]
    LockOfFixedJoint {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
    },
    /// The same joint is locked twice.
    #[error("{file}: joint '{joint}' is locked more than once")]
    DuplicateLock {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
    },
    /// A lock value is NaN or infinite.
    #[error("{file}: the lock value of joint '{joint}' is {value}, not a finite number")]
    LockValue {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
        /// The value given.
        value: f64,
    },
    /// There is no movable joint between base and tip.
    #[error("{file}: there is no movable joint between base link '{base}' and tip link '{tip}'")]
    NoMovableJoint {
        /// The URDF's name.
        file: String,
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// Moving joints with a `<mimic>` element (coupled coordinates, which robodyn does not model).
    #[error("{file}: {} (a <mimic> couples a joint to another, which robodyn does not model); lock the mimicking joint with --lock JOINT=VALUE, or pass --independent-mimic to import it as an independent coordinate (as Pinocchio does by default)", joints.join(", "))]
    Mimic {
        /// The URDF's name.
        file: String,
        /// `'joint' mimics 'leader'` for each.
        joints: Vec<String>,
    },
    /// A whole-tree import without `--base` of a URDF that has no single root link.
    #[error("{file}: the URDF has {} root links ({}); pass --base LINK", roots.len(), roots.join(", "))]
    Roots {
        /// The URDF's name.
        file: String,
        /// The links that are no joint's child.
        roots: Vec<String>,
    },
    /// A whole-tree import found no movable joint below the base.
    #[error("{file}: there is no movable joint below base link '{base}'")]
    NoMovableJointBelow {
        /// The URDF's name.
        file: String,
        /// The base link.
        base: String,
    },
    /// A movable joint with a zero axis.
    #[error("{file}: joint '{joint}' has axis {axis:?}, which has zero length")]
    ZeroAxis {
        /// The URDF's name.
        file: String,
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A NaN or infinite number, or a negative mass.
    #[error("{file}: {what} is {value}, {problem}")]
    InvalidNumber {
        /// The URDF's name.
        file: String,
        /// Which number, e.g. "the mass of link 'l1'".
        what: String,
        /// The value.
        value: f64,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// Two generated parameter names coincide.
    #[error("{file}: the generated parameter name '{name}' is used twice; rename the joints")]
    NameClash {
        /// The URDF's name.
        file: String,
        /// The clashing name.
        name: String,
    },
    /// The model could not be written as TOML.
    #[error("cannot write the model as TOML: {0}")]
    Serialize(String),
}
