//! Loading the MODEL argument of a subcommand: a model file path, or `default` for the bundled
//! seed model (embedded in the binary, so it works from any directory). Also parses the vector
//! and `NAME=VALUE` options shared by `eval`, `sns` and `reduce`.

use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::model::{self, Robot};

/// The default model's text (the seed's elastic 2R).
pub const DEFAULT_MODEL: &str = include_str!("../../models/planar_2r_elastic.toml");
/// The label used for the default model in messages.
pub const DEFAULT_LABEL: &str = "models/planar_2r_elastic.toml";

/// Reads and resolves a model (`default` means the bundled seed model).
pub fn load(path: &str) -> Result<Robot, String> {
    if path == "default" {
        return model::parse_str(DEFAULT_MODEL, DEFAULT_LABEL, "planar_2r_elastic")
            .map_err(|e| e.to_string());
    }
    model::load(std::path::Path::new(path)).map_err(|e| e.to_string())
}

/// Reads, resolves and derives a model.
pub fn derive(path: &str) -> Result<Derivation, String> {
    let robot = load(path)?;
    Derivation::new(&robot).map_err(|e| e.to_string())
}

/// Parses `a,b,c` into numbers; `what` names the option in messages.
pub fn parse_vector(text: &str, what: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| s.trim())
        .enumerate()
        .map(|(i, s)| {
            let v: f64 = s
                .parse()
                .map_err(|_| format!("{what}: component {} is `{s}`, not a number", i + 1))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!(
                    "{what}: component {} is {v}, not a finite number",
                    i + 1
                ))
            }
        })
        .collect()
}

/// Parses a vector option that must have `n` components (`None` gives zeros).
pub fn vector_of(
    text: Option<&str>,
    n: usize,
    what: &str,
    names: &[String],
) -> Result<Vec<f64>, String> {
    match text {
        None => Ok(vec![0.0; n]),
        Some(t) => {
            let v = parse_vector(t, what)?;
            if v.len() != n {
                return Err(format!(
                    "{what} has {} components but the model has {n} coordinates ({})",
                    v.len(),
                    names.join(", ")
                ));
            }
            Ok(v)
        }
    }
}

/// Parameter values: nominal values overridden by `--set NAME=VALUE`.
pub fn parameter_values(robot: &Robot, sets: &[String]) -> Result<Vec<f64>, String> {
    let mut vals: Vec<Option<f64>> = robot.symbols.iter().map(|s| s.nominal).collect();
    for s in sets {
        let (name, value) = s
            .split_once('=')
            .ok_or_else(|| format!("--set `{s}`: expected NAME=VALUE"))?;
        let i = robot
            .symbols
            .iter()
            .position(|p| p.name == name.trim())
            .ok_or_else(|| {
                let known: Vec<&str> = robot.symbols.iter().map(|p| p.name.as_str()).collect();
                format!(
                    "--set `{s}`: the model has no symbolic parameter `{}` (parameters: {})",
                    name.trim(),
                    known.join(", ")
                )
            })?;
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("--set `{s}`: `{}` is not a number", value.trim()))?;
        if !v.is_finite() {
            return Err(format!("--set `{s}`: {v} is not a finite number"));
        }
        vals[i] = Some(v);
    }
    let missing: Vec<&str> = robot
        .symbols
        .iter()
        .zip(&vals)
        .filter(|(_, v)| v.is_none())
        .map(|(s, _)| s.name.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "parameters without a nominal value need --set NAME=VALUE: {}",
            missing.join(", ")
        ));
    }
    Ok(vals.into_iter().flatten().collect())
}

/// Writes `text` to standard output; a closed pipe (`robodyn generate m.toml | head`) ends the
/// output quietly instead of panicking.
pub fn emit(text: &str) -> Result<(), String> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("cannot write to standard output: {e}")),
    }
}
