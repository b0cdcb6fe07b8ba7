//! Reduction of a URDF tree to the moving bodies robodyn models: either the serial chain on the
//! path from the base link to a tip link (checking that nothing else moves with it), or the whole
//! tree below the base link (every unlocked one-dof joint, depth first with each link's child
//! joints by name, which is the order Pinocchio's URDF parser numbers them in). Fixed and locked
//! joints, and every rigidly attached subtree, are folded into the moving link that carries them.

use std::collections::HashMap;

use urdf_rs::{Joint, JointType, Link, Robot};

use super::error::UrdfImportError;
use super::rigid::{MassProps, Pose, Vec3, rotation_about_axis, rotation_from_rpy};

/// How a placement relates to the URDF text, so that unmodified origins are written back verbatim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exactness {
    /// Exactly the identity.
    Identity,
    /// Exactly one URDF `<origin xyz rpy>`, as written.
    Urdf(Vec3, Vec3),
    /// A product of several transforms, known only numerically.
    Composed,
}

/// A transform together with how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The numeric transform.
    pub pose: Pose,
    /// Whether it is a URDF origin as written.
    pub exact: Exactness,
}

impl Placement {
    const IDENTITY: Placement = Placement {
        pose: Pose::IDENTITY,
        exact: Exactness::Identity,
    };

    /// self·(origin)·(motion), where `motion` is `None` for a joint at its zero value.
    fn then_joint(&self, xyz: &Vec3, rpy: &Vec3, motion: Option<Pose>) -> Placement {
        let origin = Pose::from_xyz_rpy(xyz, rpy);
        let mut pose = self.pose.then(&origin);
        if let Some(m) = motion {
            pose = pose.then(&m);
        }
        let exact = match (self.exact, motion) {
            (Exactness::Identity, None) => Exactness::Urdf(*xyz, *rpy),
            _ => Exactness::Composed,
        };
        Placement { pose, exact }
    }

    /// Translation and roll-pitch-yaw: the URDF values themselves when unmodified.
    pub fn xyz_rpy(&self) -> (Vec3, Vec3) {
        match self.exact {
            Exactness::Identity => ([0.0; 3], [0.0; 3]),
            Exactness::Urdf(xyz, rpy) => (xyz, rpy),
            Exactness::Composed => self.pose.to_xyz_rpy(),
        }
    }
}

/// The kind of a moving joint of the chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    /// Revolute with position limits.
    Revolute,
    /// Revolute without position limits (URDF `continuous`).
    Continuous,
    /// Prismatic.
    Prismatic,
}

/// One moving joint of the reduced chain with the composite link it moves.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// The URDF joint name.
    pub urdf_name: String,
    /// Revolute, continuous or prismatic.
    pub kind: MotionKind,
    /// The moving joint whose link carries this one (index into [`Chain::joints`]; `None`: the
    /// base).
    pub parent: Option<usize>,
    /// Joint frame in the parent moving link's frame (or the base frame).
    pub origin: Placement,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// The URDF limits.
    pub limit: urdf_rs::JointLimit,
    /// The joint it mimics, when the URDF gives it a `<mimic>`.
    pub mimics: Option<String>,
    /// Composite mass properties in this joint's link frame.
    pub mass: MassProps,
    /// URDF links folded into this one (the joint's child link first).
    pub links: Vec<String>,
}

/// A URDF link that becomes a named frame.
#[derive(Debug, Clone)]
pub struct ChainFrame {
    /// The URDF link name (`None`: the tip of a chain, named `tool`).
    pub link: Option<String>,
    /// The moving joint whose link carries it (index into [`Chain::joints`]; `None`: the base).
    pub body: Option<usize>,
    /// The link frame in that body's frame.
    pub placement: Placement,
}

/// The moving bodies extracted from a URDF.
#[derive(Debug, Clone)]
pub struct Chain {
    /// The URDF robot name.
    pub robot_name: String,
    /// Moving joints from the base outwards (a parent before its children).
    pub joints: Vec<ChainJoint>,
    /// Named frames: the tip of a chain, or every leaf link of a tree that moves.
    pub frames: Vec<ChainFrame>,
    /// Mass of the base link and of every link fixed to it, in the base link's frame (the body
    /// of a floating base; a fixed base ignores it).
    pub base_mass: MassProps,
    /// The URDF links that make up the base body.
    pub base_links: Vec<String>,
}

/// Which bodies to extract.
#[derive(Debug, Clone, Copy)]
pub enum Extent<'a> {
    /// The path from the base to this tip link.
    Chain(&'a str),
    /// Every moving joint below the base.
    Tree,
}

fn kind_name(kind: &JointType) -> &'static str {
    match kind {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

fn motion_kind(kind: &JointType) -> Option<MotionKind> {
    match kind {
        JointType::Revolute => Some(MotionKind::Revolute),
        JointType::Continuous => Some(MotionKind::Continuous),
        JointType::Prismatic => Some(MotionKind::Prismatic),
        _ => None,
    }
}

struct Tree<'a> {
    file: &'a str,
    links: HashMap<&'a str, &'a Link>,
    parent_joint: HashMap<&'a str, &'a Joint>,
    children: HashMap<&'a str, Vec<&'a Joint>>,
    joints: HashMap<&'a str, &'a Joint>,
}

fn malformed(file: &str, message: String) -> UrdfImportError {
    UrdfImportError::Malformed {
        file: file.to_string(),
        message,
    }
}

fn check_finite(
    file: &str,
    what: impl Fn() -> String,
    values: &[f64],
) -> Result<(), UrdfImportError> {
    for &value in values {
        if !value.is_finite() {
            return Err(UrdfImportError::InvalidNumber {
                file: file.to_string(),
                what: what(),
                value,
                problem: "not a finite number",
            });
        }
    }
    Ok(())
}

impl<'a> Tree<'a> {
    fn new(robot: &'a Robot, file: &'a str) -> Result<Tree<'a>, UrdfImportError> {
        let mut links = HashMap::new();
        for link in &robot.links {
            if links.insert(link.name.as_str(), link).is_some() {
                return Err(malformed(
                    file,
                    format!("link '{}' is defined twice", link.name),
                ));
            }
        }
        let mut joints = HashMap::new();
        let mut parent_joint: HashMap<&str, &Joint> = HashMap::new();
        let mut children: HashMap<&str, Vec<&Joint>> = HashMap::new();
        for joint in &robot.joints {
            if joints.insert(joint.name.as_str(), joint).is_some() {
                return Err(malformed(
                    file,
                    format!("joint '{}' is defined twice", joint.name),
                ));
            }
            for (link, role) in [(&joint.parent.link, "parent"), (&joint.child.link, "child")] {
                if !links.contains_key(link.as_str()) {
                    return Err(UrdfImportError::MissingLink {
                        file: file.to_string(),
                        link: link.clone(),
                        role: format!("the {role} of joint '{}'", joint.name),
                    });
                }
            }
            if let Some(other) = parent_joint.insert(joint.child.link.as_str(), joint) {
                return Err(malformed(
                    file,
                    format!(
                        "link '{}' is the child of two joints, '{}' and '{}'",
                        joint.child.link, other.name, joint.name
                    ),
                ));
            }
            children
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(joint);
        }
        Ok(Tree {
            file,
            links,
            parent_joint,
            children,
            joints,
        })
    }

    fn require_link(&self, name: &str, role: &str) -> Result<(), UrdfImportError> {
        if self.links.contains_key(name) {
            Ok(())
        } else {
            Err(UrdfImportError::MissingLink {
                file: self.file.to_string(),
                link: name.to_string(),
                role: role.to_string(),
            })
        }
    }

    /// The links from `from` up to the root, `from` first.
    fn ancestry(&self, from: &'a str) -> Result<Vec<&'a str>, UrdfImportError> {
        let mut path = vec![from];
        let mut link = from;
        while let Some(joint) = self.parent_joint.get(link) {
            link = joint.parent.link.as_str();
            if path.len() > self.links.len() {
                return Err(malformed(
                    self.file,
                    format!("the joints form a cycle through link '{link}'"),
                ));
            }
            path.push(link);
        }
        Ok(path)
    }

    /// Joints from the base down to the tip, or why there is no such path.
    fn chain(&self, base: &str, tip: &str) -> Result<Vec<&'a Joint>, UrdfImportError> {
        let up = self.ancestry(self.links[tip].name.as_str())?;
        let Some(pos) = up.iter().position(|&l| l == base) else {
            let base_up = self.ancestry(self.links[base].name.as_str())?;
            let root = up.last().copied().unwrap_or(tip);
            let detail = if base_up.contains(&tip) {
                "the base is below the tip (swap --base and --tip)".to_string()
            } else if base_up.last().copied() != Some(root) {
                format!(
                    "they belong to separate trees rooted at '{root}' and '{}'",
                    base_up.last().copied().unwrap_or(base)
                )
            } else {
                format!(
                    "the tip is not below the base; the path from the root '{root}' to the tip \
                     is {}",
                    up.iter().rev().copied().collect::<Vec<_>>().join(" -> ")
                )
            };
            return Err(UrdfImportError::NotConnected {
                file: self.file.to_string(),
                base: base.to_string(),
                tip: tip.to_string(),
                detail,
            });
        };
        let mut joints: Vec<&Joint> = up[..pos].iter().map(|l| self.parent_joint[l]).collect();
        joints.reverse();
        Ok(joints)
    }

    /// Every joint below `base`, depth first, each link's child joints by name (the caller
    /// sorts them into moving, fixed, locked and unsupported, as for a chain's path).
    fn subtree(&self, base: &str) -> Result<Vec<&'a Joint>, UrdfImportError> {
        let kids = |link: &str| -> Vec<&'a Joint> {
            let mut k: Vec<&Joint> = self.children.get(link).cloned().unwrap_or_default();
            // reversed: the stack pops the first name first
            k.sort_by(|x, y| y.name.cmp(&x.name));
            k
        };
        let mut order: Vec<&Joint> = Vec::new();
        let mut todo = kids(base);
        while let Some(joint) = todo.pop() {
            if order.len() > self.joints.len() {
                return Err(malformed(
                    self.file,
                    format!("the joints form a cycle through link '{base}'"),
                ));
            }
            order.push(joint);
            todo.extend(kids(joint.child.link.as_str()));
        }
        Ok(order)
    }

    /// The joint axis scaled to unit length (unchanged when it has unit length already).
    fn unit_axis(&self, joint: &Joint) -> Result<Vec3, UrdfImportError> {
        let a = joint.axis.xyz.0;
        check_finite(
            self.file,
            || format!("the axis of joint '{}'", joint.name),
            &a,
        )?;
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if norm == 0.0 {
            return Err(UrdfImportError::ZeroAxis {
                file: self.file.to_string(),
                joint: joint.name.clone(),
                axis: a,
            });
        }
        if norm == 1.0 {
            Ok(a)
        } else {
            Ok([a[0] / norm, a[1] / norm, a[2] / norm])
        }
    }

    fn check_origin(&self, joint: &Joint) -> Result<(), UrdfImportError> {
        let what = || format!("the origin of joint '{}'", joint.name);
        check_finite(self.file, what, &joint.origin.xyz.0)?;
        check_finite(self.file, what, &joint.origin.rpy.0)
    }

    /// Mass properties of a URDF link in its own frame.
    fn link_mass(&self, link: &Link) -> Result<MassProps, UrdfImportError> {
        let inertial = &link.inertial;
        let i = &inertial.inertia;
        let what = || format!("the inertial of link '{}'", link.name);
        check_finite(self.file, what, &inertial.origin.xyz.0)?;
        check_finite(self.file, what, &inertial.origin.rpy.0)?;
        check_finite(
            self.file,
            what,
            &[
                inertial.mass.value,
                i.ixx,
                i.iyy,
                i.izz,
                i.ixy,
                i.ixz,
                i.iyz,
            ],
        )?;
        if inertial.mass.value < 0.0 {
            return Err(UrdfImportError::InvalidNumber {
                file: self.file.to_string(),
                what: format!("the mass of link '{}'", link.name),
                value: inertial.mass.value,
                problem: "negative",
            });
        }
        let own = MassProps {
            mass: inertial.mass.value,
            com: [0.0; 3],
            inertia: [
                [i.ixx, i.ixy, i.ixz],
                [i.ixy, i.iyy, i.iyz],
                [i.ixz, i.iyz, i.izz],
            ],
        };
        Ok(own.transformed(&Pose {
            rotation: rotation_from_rpy(&inertial.origin.rpy.0),
            translation: inertial.origin.xyz.0,
        }))
    }
}

/// What a link of the base's subtree is attached to.
#[derive(Clone, Copy)]
struct Attachment {
    /// 0: rigidly attached to the base; k ≥ 1: moves with the k-th moving joint's link.
    body: usize,
    /// The link frame in that body's frame.
    placement: Placement,
}

/// The root links of the URDF: links that are no joint's child.
pub fn roots(robot: &Robot) -> Vec<String> {
    let children: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    robot
        .links
        .iter()
        .filter(|l| !children.contains(l.name.as_str()))
        .map(|l| l.name.clone())
        .collect()
}

/// Extracts the bodies of `extent` below `base`, with `locks` holding movable joints fixed.
pub fn extract(
    robot: &Robot,
    file: &str,
    base: &str,
    extent: Extent<'_>,
    locks: &[(String, f64)],
) -> Result<Chain, UrdfImportError> {
    let tree = Tree::new(robot, file)?;
    tree.require_link(base, "the base")?;
    if let Extent::Chain(tip) = extent {
        tree.require_link(tip, "the tip")?;
    }

    let mut locked: HashMap<&str, f64> = HashMap::new();
    for (name, value) in locks {
        let Some(joint) = tree.joints.get(name.as_str()) else {
            return Err(UrdfImportError::UnknownLockJoint {
                file: file.to_string(),
                joint: name.clone(),
            });
        };
        match joint.joint_type {
            JointType::Fixed => {
                return Err(UrdfImportError::LockOfFixedJoint {
                    file: file.to_string(),
                    joint: name.clone(),
                });
            }
            JointType::Floating | JointType::Planar | JointType::Spherical => {
                return Err(UrdfImportError::UnsupportedJointType {
                    file: file.to_string(),
                    joint: name.clone(),
                    kind: kind_name(&joint.joint_type).to_string(),
                    context: " (a lock holds a one-dof joint only)".to_string(),
                });
            }
            _ => {}
        }
        if !value.is_finite() {
            return Err(UrdfImportError::LockValue {
                file: file.to_string(),
                joint: name.clone(),
                value: *value,
            });
        }
        if locked.insert(name.as_str(), *value).is_some() {
            return Err(UrdfImportError::DuplicateLock {
                file: file.to_string(),
                joint: name.clone(),
            });
        }
    }

    let path = match extent {
        Extent::Chain(tip) => tree.chain(base, tip)?,
        Extent::Tree => tree.subtree(base)?,
    };
    let mut chain_joints: Vec<ChainJoint> = Vec::new();
    let mut body_of_joint: HashMap<&str, usize> = HashMap::new();
    for joint in &path {
        if locked.contains_key(joint.name.as_str()) {
            continue;
        }
        if let Some(kind) = motion_kind(&joint.joint_type) {
            let axis = tree.unit_axis(joint)?;
            chain_joints.push(ChainJoint {
                urdf_name: joint.name.clone(),
                kind,
                parent: None,
                origin: Placement::IDENTITY,
                axis,
                limit: joint.limit.clone(),
                mimics: joint.mimic.as_ref().map(|m| m.joint.clone()),
                mass: MassProps::ZERO,
                links: Vec::new(),
            });
            body_of_joint.insert(joint.name.as_str(), chain_joints.len());
        } else if joint.joint_type != JointType::Fixed {
            return Err(UrdfImportError::UnsupportedJointType {
                file: file.to_string(),
                joint: joint.name.clone(),
                kind: kind_name(&joint.joint_type).to_string(),
                context: match extent {
                    Extent::Chain(tip) => format!(" (on the chain from '{base}' to '{tip}')"),
                    Extent::Tree => format!(" (in the tree below '{base}')"),
                },
            });
        }
    }
    if chain_joints.is_empty() {
        return Err(match extent {
            Extent::Chain(tip) => UrdfImportError::NoMovableJoint {
                file: file.to_string(),
                base: base.to_string(),
                tip: tip.to_string(),
            },
            Extent::Tree => UrdfImportError::NoMovableJointBelow {
                file: file.to_string(),
                base: base.to_string(),
            },
        });
    }

    // Walk the base's subtree, attaching every link to the moving body that carries it.
    let mut attached: HashMap<&str, Attachment> = HashMap::new();
    let mut stack: Vec<&str> = vec![tree.links[base].name.as_str()];
    attached.insert(
        stack[0],
        Attachment {
            body: 0,
            placement: Placement::IDENTITY,
        },
    );
    // The link of each body, for error messages.
    let mut body_link: Vec<&str> = vec![base];
    for joint in &path {
        if body_of_joint.contains_key(joint.name.as_str()) {
            body_link.push(joint.child.link.as_str());
        }
    }
    while let Some(link) = stack.pop() {
        let parent = attached[link];
        let Some(kids) = tree.children.get(link) else {
            continue;
        };
        let mut next: Vec<&str> = Vec::new();
        for joint in kids {
            let child = joint.child.link.as_str();
            tree.check_origin(joint)?;
            let (xyz, rpy) = (&joint.origin.xyz.0, &joint.origin.rpy.0);
            let attachment = if let Some(&body) = body_of_joint.get(joint.name.as_str()) {
                let entry = &mut chain_joints[body - 1];
                entry.origin = parent.placement.then_joint(xyz, rpy, None);
                entry.parent = parent.body.checked_sub(1);
                Attachment {
                    body,
                    placement: Placement::IDENTITY,
                }
            } else if joint.joint_type == JointType::Fixed {
                Attachment {
                    body: parent.body,
                    placement: parent.placement.then_joint(xyz, rpy, None),
                }
            } else if let Some(&value) = locked.get(joint.name.as_str()) {
                let axis = tree.unit_axis(joint)?;
                let motion = if value == 0.0 {
                    None
                } else if joint.joint_type == JointType::Prismatic {
                    Some(Pose {
                        rotation: super::rigid::IDENTITY,
                        translation: [axis[0] * value, axis[1] * value, axis[2] * value],
                    })
                } else {
                    Some(Pose {
                        rotation: rotation_about_axis(&axis, value),
                        translation: [0.0; 3],
                    })
                };
                Attachment {
                    body: parent.body,
                    placement: parent.placement.then_joint(xyz, rpy, motion),
                }
            } else if parent.body == 0 {
                // A mechanism rigidly mounted on the base and moving on its own: it exerts no
                // force on the chain's coordinates, so it is left out.
                continue;
            } else if motion_kind(&joint.joint_type).is_some() {
                return Err(UrdfImportError::UnlockedJoint {
                    file: file.to_string(),
                    joint: joint.name.clone(),
                    kind: kind_name(&joint.joint_type).to_string(),
                    link: link.to_string(),
                    carrier: chain_joints[parent.body - 1].urdf_name.clone(),
                });
            } else {
                return Err(UrdfImportError::UnsupportedJointType {
                    file: file.to_string(),
                    joint: joint.name.clone(),
                    kind: kind_name(&joint.joint_type).to_string(),
                    context: format!(
                        " (its parent link '{link}' is carried by joint '{}')",
                        chain_joints[parent.body - 1].urdf_name
                    ),
                });
            };
            attached.insert(child, attachment);
            next.push(child);
        }
        // Reversed so that the depth-first walk follows the file order.
        stack.extend(next.into_iter().rev());
    }

    // Fold the mass of every link into its body, in file order for reproducible sums.
    let mut base_mass = MassProps::ZERO;
    let mut base_links = Vec::new();
    for link in &robot.links {
        let Some(att) = attached.get(link.name.as_str()) else {
            continue;
        };
        if att.body == 0 {
            let own = tree.link_mass(link)?;
            base_mass = base_mass.merged(&own.transformed(&att.placement.pose));
            base_links.push(link.name.clone());
            continue;
        }
        let own = tree.link_mass(link)?;
        let entry = &mut chain_joints[att.body - 1];
        entry.mass = entry.mass.merged(&own.transformed(&att.placement.pose));
        entry.links.push(link.name.clone());
    }
    for (k, entry) in chain_joints.iter_mut().enumerate() {
        // The joint's own child link first.
        if let Some(pos) = entry.links.iter().position(|l| l == body_link[k + 1]) {
            let own = entry.links.remove(pos);
            entry.links.insert(0, own);
        }
    }

    let frames = match extent {
        Extent::Chain(tip) => {
            let at = attached[tip];
            vec![ChainFrame {
                link: None,
                body: at.body.checked_sub(1),
                placement: at.placement,
            }]
        }
        // every leaf link that moves, in file order
        Extent::Tree => robot
            .links
            .iter()
            .filter(|l| {
                tree.children
                    .get(l.name.as_str())
                    .is_none_or(|k| k.is_empty())
            })
            .filter_map(|l| {
                let at = attached.get(l.name.as_str())?;
                let body = at.body.checked_sub(1)?;
                Some(ChainFrame {
                    link: Some(l.name.clone()),
                    body: Some(body),
                    placement: at.placement,
                })
            })
            .collect(),
    };
    Ok(Chain {
        robot_name: robot.name.clone(),
        joints: chain_joints,
        frames,
        base_mass,
        base_links,
    })
}
