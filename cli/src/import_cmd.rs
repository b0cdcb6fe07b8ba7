//! `robodyn import`: converts the serial chain between two links of a URDF (`--tip`), or its
//! whole tree below the base link (no `--tip`), into a robodyn model file (TOML), written to a
//! file or to standard output; or, given a robodyn model file and
//! `--symbolic-inertia`, rewrites its links' mass properties as symbolic parameters
//! ([`crate::symbolic_inertia`]).

use std::path::PathBuf;

use clap::Args;
use robodyn_codegen::model::urdf::{self, ImportOptions, UrdfSource};

/// Arguments of `robodyn import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The URDF file (or a robodyn model file `*.toml`, with `--symbolic-inertia` only).
    pub urdf: PathBuf,
    /// The base link (fixed to the world; default: the URDF's root link).
    #[arg(long)]
    pub base: Option<String>,
    /// The tip link: import the chain from the base to it (the tip becomes the frame `tool`);
    /// without it the whole tree below the base is imported, each moving leaf link a frame.
    #[arg(long)]
    pub tip: Option<String>,
    /// Hold a movable joint fixed at a value [rad or m], e.g. `--lock panda_finger_joint1=0`;
    /// repeat for several joints.
    #[arg(long = "lock", value_name = "JOINT=VALUE", value_parser = parse_lock)]
    pub locks: Vec<(String, f64)>,
    /// Make each link's mass, centre of mass and inertia symbolic parameters.
    #[arg(long)]
    pub symbolic_inertia: bool,
    /// Use angles within 1e-3 rad of a multiple of pi/4 (1.5708 for pi/2) as that exact multiple
    /// (writes `snap_angles = true` in the model; each snapped angle is reported).
    #[arg(long)]
    pub snap_angles: bool,
    /// Import joints with a URDF `<mimic>` as independent coordinates (Pinocchio's default);
    /// without it such a joint is an error naming it.
    #[arg(long)]
    pub independent_mimic: bool,
    /// Give the model a floating base: the base link (with every link fixed to it) becomes a
    /// free body, configuration `(position, quaternion x y z w, joints)`, velocity `(linear,
    /// angular in the base frame, joint rates)`, gravity in world coordinates.
    #[arg(long)]
    pub floating: bool,
    /// Model name (default: the URDF robot name as an identifier).
    #[arg(long)]
    pub name: Option<String>,
    /// Output file (default: standard output).
    #[arg(short = 'o', long = "output", value_name = "MODEL.toml")]
    pub output: Option<PathBuf>,
}

/// Parses `JOINT=VALUE` (the value a finite number).
fn parse_lock(text: &str) -> Result<(String, f64), String> {
    let Some((joint, value)) = text.split_once('=') else {
        return Err(format!("'{text}' is not of the form JOINT=VALUE"));
    };
    let joint = joint.trim();
    if joint.is_empty() {
        return Err(format!("'{text}' names no joint"));
    }
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("'{}' in '{text}' is not a number", value.trim()))?;
    if !value.is_finite() {
        return Err(format!("'{text}': the value must be finite"));
    }
    Ok((joint.to_string(), value))
}

/// The command line that reproduces this import, for the file header.
fn command_line(args: &ImportArgs) -> String {
    let mut parts = vec![
        "robodyn import".to_string(),
        args.urdf.display().to_string(),
    ];
    if let Some(base) = &args.base {
        parts.push(format!("--base {base}"));
    }
    if let Some(tip) = &args.tip {
        parts.push(format!("--tip {tip}"));
    }
    for (joint, value) in &args.locks {
        parts.push(format!("--lock {joint}={value}"));
    }
    if args.symbolic_inertia {
        parts.push("--symbolic-inertia".to_string());
    }
    if args.snap_angles {
        parts.push("--snap-angles".to_string());
    }
    if args.independent_mimic {
        parts.push("--independent-mimic".to_string());
    }
    if args.floating {
        parts.push("--floating".to_string());
    }
    if let Some(name) = &args.name {
        parts.push(format!("--name {name}"));
    }
    if let Some(out) = &args.output {
        parts.push(format!("-o {}", out.display()));
    }
    parts.join(" ")
}

/// `robodyn import MODEL.toml --symbolic-inertia`: the model with symbolic link inertias.
fn rewrite_model(args: &ImportArgs) -> Result<(), String> {
    let label = args.urdf.display().to_string();
    if !args.symbolic_inertia
        || args.base.is_some()
        || args.tip.is_some()
        || !args.locks.is_empty()
        || args.snap_angles
        || args.independent_mimic
        || args.floating
        || args.name.is_some()
    {
        return Err(format!(
            "{label}: a robodyn model file takes `--symbolic-inertia` (and `-o`) only: `robodyn import {label} --symbolic-inertia -o out.toml`"
        ));
    }
    let robot = crate::model_arg::load(&label)?;
    let text = std::fs::read_to_string(&args.urdf).map_err(|e| format!("{label}: {e}"))?;
    let new = crate::symbolic_inertia::rewrite(&text, &label, &robot)?;
    robodyn_codegen::model::parse_str(&new, &label, &robot.name)
        .map_err(|e| format!("the rewritten model does not parse: {e}"))?;
    match &args.output {
        Some(path) => {
            std::fs::write(path, new).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => crate::model_arg::emit(&new),
    }
}

/// Runs the import; the error is the message to print.
pub fn run(args: &ImportArgs) -> Result<(), String> {
    if args.urdf.extension().is_some_and(|x| x == "toml") {
        return rewrite_model(args);
    }
    if args.tip.is_some() && args.base.is_none() {
        return Err(format!(
            "{}: importing a chain needs --base LINK with --tip LINK (without --tip the whole tree is imported)",
            args.urdf.display()
        ));
    }
    let options = ImportOptions {
        symbolic_inertia: args.symbolic_inertia,
        name: args.name.clone(),
        snap_angles: args.snap_angles,
        independent_mimic: args.independent_mimic,
        floating: args.floating,
        ..ImportOptions::default()
    };
    let source = UrdfSource::Path(&args.urdf);
    let model = match (&args.base, &args.tip) {
        (Some(base), Some(tip)) => urdf::import(source, base, tip, &args.locks, &options),
        (base, _) => urdf::import_tree(source, base.as_deref(), &args.locks, &options),
    }
    .map_err(|e| e.to_string())?;
    let text = urdf::to_toml(
        &model,
        &args.urdf.display().to_string(),
        &command_line(args),
    )
    .map_err(|e| e.to_string())?;
    // angles near a multiple of pi/4: reported (and, with --snap-angles, what was snapped)
    let label = args.urdf.display().to_string();
    if let Ok(robot) = robodyn_codegen::model::parse_str(&text, &label, "imported") {
        for n in robodyn_codegen::model::angles::near_special(&robot) {
            eprintln!(
                "warning: {label}: {}: kept as written; `--snap-angles` uses the exact value",
                n.describe()
            );
        }
        for n in &robot.snapped {
            eprintln!(
                "warning: {label}: {}: snapped to {} (--snap-angles)",
                n.describe(),
                n.exact_text()
            );
        }
    }
    match &args.output {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => {
            crate::model_arg::emit(&text)?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lock_arguments_parse() {
        assert_eq!(parse_lock("finger=0.01"), Ok(("finger".to_string(), 0.01)));
        assert_eq!(parse_lock(" j = -1e-3 "), Ok(("j".to_string(), -0.001)));
        assert_eq!(
            parse_lock("finger"),
            Err("'finger' is not of the form JOINT=VALUE".to_string())
        );
        assert_eq!(parse_lock("=1"), Err("'=1' names no joint".to_string()));
        assert_eq!(
            parse_lock("j=open"),
            Err("'open' in 'j=open' is not a number".to_string())
        );
        assert_eq!(
            parse_lock("j=inf"),
            Err("'j=inf': the value must be finite".to_string())
        );
    }
}
