//! URDF import: turns the serial chain between two links of a URDF into a robodyn [`ModelFile`].
//!
//! Rules:
//! - the chain is the path of joints from the base link down to the tip link; its revolute,
//!   continuous (written as revolute) and prismatic joints become `[[joints]]`, in order;
//! - fixed joints are merged: the child link's mass properties are folded into the moving link
//!   that carries it (rotation and parallel-axis theorem), and the fixed transform is composed
//!   into the next joint's origin; fixed subtrees off the chain are merged the same way;
//! - a locked joint (`locks`, e.g. gripper fingers) is treated as fixed at the given value
//!   (radians or metres along its axis), together with its subtree;
//! - any other movable joint whose subtree moves with a chain link is an error asking for
//!   `--lock NAME=VALUE`; mechanisms rigidly mounted on the base itself are ignored (they exert
//!   no force on the chain's coordinates), and so is everything outside the base's subtree;
//! - the tip link becomes the frame `tool`, attached to the last moving joint's link;
//! - a link without `<inertial>` has mass 0;
//! - with [`ImportOptions::symbolic_inertia`], each link's mass, centre of mass and inertia become
//!   symbolic parameters `<joint>_m`, `<joint>_cx`, `_cy`, `_cz`, `<joint>_ixx`, `_iyy`, `_izz`,
//!   `_ixy`, `_ixz`, `_iyz` with the URDF's (merged) values as nominal values.
//!
//! Joint names become coordinate names after [`names::identifier`]. Origins copied unchanged from
//! the URDF keep their exact text values; composed ones are written as xyz plus roll-pitch-yaw
//! with full round-trip precision. URDF carries no gravity: the base z axis is taken as up
//! ([`ImportOptions::gravity`]). URDF `<dynamics>` damping and friction are not imported.
//!
//! ```
//! use robodyn_codegen::model::urdf::{import, ImportOptions, UrdfSource};
//! let urdf = r#"<robot name="arm">
//!   <link name="base"/>
//!   <link name="l1"><inertial><mass value="2"/><origin xyz="0.5 0 0"/>
//!     <inertia ixx="0" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>
//!     <axis xyz="0 0 1"/></joint>
//! </robot>"#;
//! let model = import(UrdfSource::Text { text: urdf, name: "arm.urdf" }, "base", "l1", &[],
//!                    &ImportOptions::default()).unwrap();
//! assert_eq!(model.joints.len(), 1);
//! assert_eq!(model.joints[0].get_ref().name.get_ref(), "j1");
//! ```

mod chain;
mod error;
pub mod names;
pub mod nesting;
pub mod rigid;

use std::path::Path;

use indexmap::IndexMap;
use toml::Spanned;

pub use error::UrdfImportError;

use self::chain::{Chain, ChainJoint, Extent, MotionKind};
use self::rigid::Vec3;
use super::file::{
    BaseSpec, FrameSpec, InertiaSpec, JointSpec, LimitsSpec, LinkSpec, ModelFile, ModelSection,
    OriginSpec, ParamSpec, SScalar, Scalar, SymbolSpec,
};

/// Where the URDF comes from.
#[derive(Debug, Clone, Copy)]
pub enum UrdfSource<'a> {
    /// A file to read.
    Path(&'a Path),
    /// URDF text, with a name used in messages and in the model's `source`.
    Text {
        /// The XML.
        text: &'a str,
        /// A label for messages (a file name).
        name: &'a str,
    },
}

/// Choices of [`import`].
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Make each link's mass, centre of mass and inertia symbolic parameters.
    pub symbolic_inertia: bool,
    /// Model name; default: the URDF robot name as an identifier.
    pub name: Option<String>,
    /// Gravity in the base frame [m/s²]; default `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Write `snap_angles = true` into the model: angles near a multiple of π/4 (the URDF's
    /// 1.5708) are then used as that exact multiple (see [`crate::model::angles`]).
    pub snap_angles: bool,
    /// Import joints with a URDF `<mimic>` as independent coordinates (what Pinocchio's URDF
    /// parser does by default); otherwise such a joint is an error naming it (lock it, or
    /// choose this).
    pub independent_mimic: bool,
    /// Give the model a floating base (`[base] type = "floating"`) whose body is the base link
    /// with every link fixed to it; gravity is then in world coordinates.
    pub floating: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            symbolic_inertia: false,
            name: None,
            gravity: [0.0, 0.0, -9.81],
            snap_angles: false,
            independent_mimic: false,
            floating: false,
        }
    }
}

/// Imports the chain from link `base` to link `tip`, holding each `(joint, value)` of `locks`
/// fixed. See the module documentation for the rules.
pub fn import(
    source: UrdfSource<'_>,
    base: &str,
    tip: &str,
    locks: &[(String, f64)],
    options: &ImportOptions,
) -> Result<ModelFile, UrdfImportError> {
    import_extent(source, Some(base), Extent::Chain(tip), locks, options)
}

/// Imports the whole tree below link `base` (default: the URDF's root link), holding each
/// `(joint, value)` of `locks` fixed: every other revolute, continuous and prismatic joint
/// becomes a coordinate, depth first with each link's child joints by name (Pinocchio's order),
/// and every leaf link that moves becomes a frame named after it.
pub fn import_tree(
    source: UrdfSource<'_>,
    base: Option<&str>,
    locks: &[(String, f64)],
    options: &ImportOptions,
) -> Result<ModelFile, UrdfImportError> {
    import_extent(source, base, Extent::Tree, locks, options)
}

fn import_extent(
    source: UrdfSource<'_>,
    base: Option<&str>,
    extent: Extent<'_>,
    locks: &[(String, f64)],
    options: &ImportOptions,
) -> Result<ModelFile, UrdfImportError> {
    let (text, file) = match source {
        UrdfSource::Path(path) => {
            let file = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|source| UrdfImportError::Read {
                file: file.clone(),
                source,
            })?;
            (text, file)
        }
        UrdfSource::Text { text, name } => (text.to_string(), name.to_string()),
    };
    let depth = nesting::depth(&text);
    if depth > nesting::MAX_DEPTH {
        return Err(UrdfImportError::Malformed {
            file,
            message: format!(
                "XML elements nested more than {} levels deep",
                nesting::MAX_DEPTH
            ),
        });
    }
    let robot = parse_urdf(&text).map_err(|message| UrdfImportError::Malformed {
        file: file.clone(),
        message,
    })?;
    let base = match base {
        Some(b) => b.to_string(),
        None => match chain::roots(&robot).as_slice() {
            [root] => root.clone(),
            roots => {
                return Err(UrdfImportError::Roots {
                    file,
                    roots: roots.to_vec(),
                });
            }
        },
    };
    let chain = chain::extract(&robot, &file, &base, extent, locks)?;
    if !options.independent_mimic {
        let mimics: Vec<String> = chain
            .joints
            .iter()
            .filter_map(|j| {
                let leader = j.mimics.as_ref()?;
                Some(format!("'{}' mimics '{leader}'", j.urdf_name))
            })
            .collect();
        if !mimics.is_empty() {
            return Err(UrdfImportError::Mimic {
                file,
                joints: mimics,
            });
        }
    }
    build_model(&chain, &file, &base, extent, locks, options)
}

/// `urdf_rs::read_from_string`, with a panic inside it (its XML layer, RustyXML 0.3, panics with
/// "No namespace prefix bound" when it re-serializes a root element declaring `xmlns:xmlns`)
/// turned into an error message like its other failures.
fn parse_urdf(text: &str) -> Result<urdf_rs::Robot, String> {
    // Only the shared `&str` crosses the boundary and nothing is observed after a panic.
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        urdf_rs::read_from_string(text)
    })) {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(e.to_string()),
        Err(payload) => {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown reason".to_string());
            Err(format!("the XML parser failed: {why}"))
        }
    }
}

/// The model as TOML text, opening with comment lines naming the URDF and the command that
/// produced it.
pub fn to_toml(model: &ModelFile, urdf: &str, command: &str) -> Result<String, UrdfImportError> {
    let body = toml::to_string(model).map_err(|e| UrdfImportError::Serialize(e.to_string()))?;
    let one_line = |s: &str| s.replace(['\n', '\r'], " ");
    Ok(format!(
        "# Generated by `robodyn import` from the URDF {}; edit the URDF and re-run rather than\n\
         # editing this file.\n# Command: {}\n\n{body}",
        one_line(urdf),
        one_line(command)
    ))
}

fn spanned<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

/// A float scalar, with −0 written as 0.
fn num(x: f64) -> SScalar {
    spanned(Scalar::Float(if x == 0.0 { 0.0 } else { x }))
}

fn vec3(v: &Vec3) -> Spanned<Vec<SScalar>> {
    spanned(v.iter().map(|&x| num(x)).collect())
}

fn finite_positive(x: f64) -> Option<SScalar> {
    (x.is_finite() && x > 0.0).then(|| num(x))
}

fn limits(joint: &ChainJoint) -> Option<Spanned<LimitsSpec>> {
    let l = &joint.limit;
    let bounded = joint.kind != MotionKind::Continuous
        && l.lower.is_finite()
        && l.upper.is_finite()
        && l.lower < l.upper;
    let spec = LimitsSpec {
        lower: bounded.then(|| num(l.lower)),
        upper: bounded.then(|| num(l.upper)),
        velocity: finite_positive(l.velocity),
        acceleration: finite_positive(l.acceleration),
        effort: finite_positive(l.effort),
    };
    let empty = spec.lower.is_none()
        && spec.velocity.is_none()
        && spec.acceleration.is_none()
        && spec.effort.is_none();
    (!empty).then(|| spanned(spec))
}

struct Parameters<'a> {
    file: &'a str,
    map: IndexMap<String, Spanned<ParamSpec>>,
}

impl Parameters<'_> {
    /// A symbolic parameter named `name`, returned as the scalar that refers to it.
    fn symbol(
        &mut self,
        name: String,
        nominal: f64,
        doc: String,
    ) -> Result<SScalar, UrdfImportError> {
        let spec = ParamSpec::Symbol(SymbolSpec {
            nominal: Some(if nominal == 0.0 { 0.0 } else { nominal }),
            doc: Some(doc),
        });
        if self.map.insert(name.clone(), spanned(spec)).is_some() {
            return Err(UrdfImportError::NameClash {
                file: self.file.to_string(),
                name,
            });
        }
        Ok(spanned(Scalar::Expr(name)))
    }
}

/// The ten mass-property parameters `--symbolic-inertia` makes per link: the suffix of
/// `<joint>_<suffix>` and what it is (model link frame; inertia about the centre of mass).
pub const INERTIA_PARAMETERS: [(&str, &str); 10] = [
    ("m", "mass [kg]"),
    ("cx", "centre of mass x [m]"),
    ("cy", "centre of mass y [m]"),
    ("cz", "centre of mass z [m]"),
    ("ixx", "inertia I_xx about the centre of mass [kg m^2]"),
    ("iyy", "inertia I_yy about the centre of mass [kg m^2]"),
    ("izz", "inertia I_zz about the centre of mass [kg m^2]"),
    ("ixy", "inertia I_xy about the centre of mass [kg m^2]"),
    ("ixz", "inertia I_xz about the centre of mass [kg m^2]"),
    ("iyz", "inertia I_yz about the centre of mass [kg m^2]"),
];

/// The doc of a `--symbolic-inertia` parameter: the link it belongs to and, for a URDF import,
/// the URDF links folded into it (the moving link first; see [`folded_links`]).
pub fn inertia_parameter_doc(
    coordinate: &str,
    urdf_links: Option<&[String]>,
    what: &str,
) -> String {
    match urdf_links {
        Some(l) => format!(
            "Link moved by {coordinate} (URDF {}): {what}, link frame",
            l.join(" + ")
        ),
        None => format!("Link moved by {coordinate}: {what}, link frame"),
    }
}

/// The URDF links named in a doc written by [`inertia_parameter_doc`].
pub fn folded_links(doc: &str) -> Option<Vec<String>> {
    let start = doc.find("(URDF ")? + "(URDF ".len();
    let end = start + doc[start..].find(')')?;
    let names: Vec<String> = doc[start..end]
        .split(" + ")
        .map(|s| s.trim().to_string())
        .collect();
    (!names.iter().any(String::is_empty)).then_some(names)
}

/// The `[model] source` an import writes for the URDF at `file`.
fn source_text(file: &str, robot_name: &str) -> String {
    format!("URDF {file} (robot '{robot_name}'), imported by robodyn import")
}

/// The URDF path in a `[model] source` that an import wrote.
pub fn source_file(source: &str) -> Option<&str> {
    source.strip_prefix("URDF ")?.split(" (robot '").next()
}

fn link_spec(
    joint: &ChainJoint,
    coordinate: &str,
    params: &mut Option<Parameters<'_>>,
) -> Result<LinkSpec, UrdfImportError> {
    mass_spec(&joint.mass, coordinate, &joint.links, params)
}

/// The `link = { ... }` of mass properties `m`, whose symbols (with `--symbolic-inertia`) are
/// named after `coordinate` and documented with the URDF `links` they merge.
fn mass_spec(
    m: &rigid::MassProps,
    coordinate: &str,
    links: &[String],
    params: &mut Option<Parameters<'_>>,
) -> Result<LinkSpec, UrdfImportError> {
    let i = &m.inertia;
    let values = [
        m.mass, m.com[0], m.com[1], m.com[2], i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2],
    ];
    let mut field = |k: usize| {
        let (suffix, what) = INERTIA_PARAMETERS[k];
        match params {
            Some(p) => p.symbol(
                format!("{coordinate}_{suffix}"),
                values[k],
                inertia_parameter_doc(coordinate, Some(links), what),
            ),
            None => Ok(num(values[k])),
        }
    };
    let mass = field(0)?;
    let com = spanned(vec![field(1)?, field(2)?, field(3)?]);
    let inertia = InertiaSpec {
        ixx: Some(field(4)?),
        iyy: Some(field(5)?),
        izz: Some(field(6)?),
        ixy: Some(field(7)?),
        ixz: Some(field(8)?),
        iyz: Some(field(9)?),
    };
    Ok(LinkSpec {
        mass: Some(mass),
        com: Some(com),
        inertia: Some(spanned(inertia)),
    })
}

fn build_model(
    chain: &Chain,
    file: &str,
    base: &str,
    extent: Extent<'_>,
    locks: &[(String, f64)],
    options: &ImportOptions,
) -> Result<ModelFile, UrdfImportError> {
    let coordinates =
        names::distinct_identifiers(chain.joints.iter().map(|j| j.urdf_name.as_str()));
    let mut params = options.symbolic_inertia.then(|| Parameters {
        file,
        map: IndexMap::new(),
    });
    let mut joints = Vec::with_capacity(chain.joints.len());
    for (k, (joint, coordinate)) in chain.joints.iter().zip(&coordinates).enumerate() {
        let (xyz, rpy) = joint.origin.xyz_rpy();
        let kind = match joint.kind {
            MotionKind::Revolute | MotionKind::Continuous => "revolute",
            MotionKind::Prismatic => "prismatic",
        };
        let axis = joint.axis;
        joints.push(spanned(JointSpec {
            name: spanned(coordinate.clone()),
            kind: spanned(kind.to_string()),
            // omitted for the previous joint (every joint of a chain)
            parent: (joint.parent != k.checked_sub(1)).then(|| {
                spanned(
                    joint
                        .parent
                        .map_or_else(|| "base".to_string(), |p| coordinates[p].clone()),
                )
            }),
            dh: None,
            mdh: None,
            origin: Some(spanned(OriginSpec {
                xyz: Some(vec3(&xyz)),
                rpy: Some(vec3(&rpy)),
            })),
            axis: Some(vec3(&axis)),
            stiffness: None,
            friction: None,
            limits: limits(joint),
            link: spanned(link_spec(joint, coordinate, &mut params)?),
            motor: None,
        }));
    }
    let frame_names = names::distinct_identifiers(
        chain
            .frames
            .iter()
            .map(|f| f.link.as_deref().unwrap_or("tool")),
    );
    let frames = chain
        .frames
        .iter()
        .zip(frame_names)
        .map(|(f, name)| {
            let (xyz, rpy) = f.placement.xyz_rpy();
            spanned(FrameSpec {
                name: spanned(name),
                parent: spanned(
                    f.body
                        .map_or_else(|| "base".to_string(), |b| coordinates[b].clone()),
                ),
                xyz: Some(vec3(&xyz)),
                rpy: Some(vec3(&rpy)),
            })
        })
        .collect();

    let name = options
        .name
        .clone()
        .unwrap_or_else(|| names::identifier(&chain.robot_name));
    let locked = if locks.is_empty() {
        String::new()
    } else {
        let list: Vec<String> = locks.iter().map(|(j, v)| format!("{j} = {v}")).collect();
        format!("; locked: {}", list.join(", "))
    };
    let description = match extent {
        Extent::Chain(tip) => format!(
            "URDF robot '{}', chain {base} -> {tip} ({} joints{locked})",
            chain.robot_name,
            chain.joints.len()
        ),
        Extent::Tree => format!(
            "URDF robot '{}', tree below {base} ({} joints{locked}{})",
            chain.robot_name,
            chain.joints.len(),
            if options.floating {
                "; floating base"
            } else {
                ""
            }
        ),
    };
    let source = source_text(file, &chain.robot_name);
    let base = match options.floating {
        true => Some(spanned(BaseSpec {
            kind: Some(spanned("floating".to_string())),
            link: Some(spanned(mass_spec(
                &chain.base_mass,
                "base",
                &chain.base_links,
                &mut params,
            )?)),
        })),
        false => None,
    };
    Ok(ModelFile {
        model: ModelSection {
            name: Some(spanned(name)),
            description: Some(description),
            source: Some(source),
            gravity: Some(vec3(&options.gravity)),
            simplified_rotors: None,
            snap_angles: options.snap_angles.then_some(true),
            forward_dynamics: None,
            forward_dynamics_derivatives: None,
        },
        parameters: params.map(|p| p.map).unwrap_or_default(),
        joints,
        frames,
        base,
    })
}

#[cfg(test)]
mod tests;
