//! `robodyn identify --consistent [--prior MODEL] [--write-model out.toml]`: physically
//! consistent link parameters for the identified coefficients (see
//! `robodyn::identification::consistent`), and the model file rewritten with them.
//!
//! Estimated: the links whose mass, centre of mass and six inertia entries are each a bare
//! parameter (as `robodyn import --symbolic-inertia` writes them, from a URDF or from a model
//! file whose links use expressions), and the bare-parameter rotor
//! inertias, stiffnesses and friction coefficients, all `≥ 0`, jointly with the fit's extra
//! columns (its friction columns `≥ 0`, offsets free). Every other parameter (lengths...) keeps
//! its value. The prior is the model's nominal values (after `--set`), or those of `--prior MODEL`
//! for the parameters it names.

use robodyn::identification::columns::Extra;
use robodyn::identification::consistent::{self, Consistent, Link};
use robodyn::identification::estimate::Fit;
use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::expr::{Var, eval::Program};
use robodyn_codegen::model::Scalar;

fn bare(s: &Scalar) -> Option<usize> {
    match s {
        Scalar::Param(i) => Some(*i),
        _ => None,
    }
}

/// What `--consistent` found.
pub struct Outcome {
    /// The solution.
    pub solution: Consistent,
    /// The estimated links: their names and where their mass properties sit among the
    /// parameters.
    pub links: Vec<Link>,
    /// Indices of the parameters that were estimated.
    pub estimated: Vec<usize>,
}

/// The parameter values of `--prior MODEL` for the parameters of `d` it names.
pub fn prior_values(
    d: &Derivation,
    values: &[f64],
    prior_model: Option<&str>,
) -> Result<Vec<f64>, String> {
    let mut v = values.to_vec();
    if let Some(path) = prior_model {
        let prior = crate::model_arg::load(path)?;
        for (i, s) in d.robot.symbols.iter().enumerate() {
            if let Some(p) = prior.symbols.iter().find(|p| p.name == s.name) {
                v[i] = p.nominal.ok_or_else(|| {
                    format!("{path}: parameter `{}` has no nominal value", p.name)
                })?;
            }
        }
    }
    Ok(v)
}

/// Solves for consistent parameters given the unconstrained `fit` (its first `p` coefficients
/// are the model's, then those of the `columns` it added).
pub fn solve(
    d: &Derivation,
    fit: &Fit,
    columns: &Extra,
    prior: Vec<f64>,
    regularization: f64,
) -> Result<Outcome, String> {
    let r = &d.robot;
    let mut links = Vec::new();
    for j in &r.joints {
        let l = &j.link;
        let mass = bare(&l.mass);
        let com: Option<Vec<usize>> = l.com.iter().map(bare).collect();
        let inertia: Option<Vec<usize>> = l.inertia.iter().map(bare).collect();
        if let (Some(mass), Some(com), Some(inertia)) = (mass, com, inertia) {
            links.push(Link {
                name: j.name.clone(),
                mass,
                com: [com[0], com[1], com[2]],
                inertia: [
                    inertia[0], inertia[1], inertia[2], inertia[3], inertia[4], inertia[5],
                ],
            });
        }
    }
    if links.is_empty() {
        return Err(format!(
            "{}: --consistent estimates links whose mass, centre of mass and inertia entries are parameters; \
             this model has none (`robodyn import {} --symbolic-inertia -o sym.toml` rewrites its links so, with the same dynamics; identify with that model)",
            r.path, r.path
        ));
    }
    let mut free = Vec::new();
    for j in &r.joints {
        let scalars = [
            j.motor.as_ref().map(|m| &m.inertia),
            j.stiffness.as_ref(),
            j.friction.viscous.as_ref(),
            j.friction.coulomb.as_ref(),
        ];
        free.extend(scalars.into_iter().flatten().filter_map(bare));
    }
    free.sort_unstable();
    free.dedup();
    let pm = d.dynamic.len();
    let np = prior.len();
    let p = fit.estimate.len();
    // the fit's extra columns (friction, offsets) are estimated jointly with the parameters:
    // they are appended to the parameter vector and are their own coefficients
    let info = fit
        .covariance
        .clone()
        .cholesky()
        .map(|c| c.inverse())
        .ok_or("the covariance of the estimate is not positive definite: --consistent needs a full-rank fit")?;
    // the closed forms compiled once (Derivation::coefficient_values compiles them per call)
    let program = Program::new(&d.arena, &d.dynamic.values);
    let coefficients = |x: &[f64]| {
        let mut a = program.eval(&|v| match v {
            Var::Param(i) => x[i as usize],
            _ => f64::NAN,
        });
        a.extend_from_slice(&x[np..]);
        a
    };
    let mut prior_all = prior;
    prior_all.extend_from_slice(&fit.estimate[pm..]);
    let extra: Vec<usize> = (np..np + p - pm).collect();
    // physically non-negative: the model's rotor inertias, stiffnesses and friction
    // coefficients, and the fit's friction columns (offsets may take either sign)
    let mut nonnegative = free.clone();
    nonnegative.extend(extra.iter().take(columns.friction()));
    let problem = consistent::Problem {
        coefficients: &coefficients,
        links: links.clone(),
        free: free.iter().chain(&extra).copied().collect(),
        nonnegative,
        prior: prior_all,
        estimate: fit.estimate.clone(),
        information: info,
        regularization,
    };
    // the solution's coefficients are the model's and the extra columns'
    let mut solution = consistent::solve(&problem).map_err(|e| e.to_string())?;
    solution.parameters.truncate(np);
    let mut estimated: Vec<usize> = links
        .iter()
        .flat_map(|l| std::iter::once(l.mass).chain(l.com).chain(l.inertia))
        .chain(free)
        .collect();
    estimated.sort_unstable();
    Ok(Outcome {
        solution,
        links,
        estimated,
    })
}

/// The model file's text with the nominal values of `values` (name, value) replaced. Handles
/// `[parameters.NAME]` tables with a `nominal = ...` line and `NAME = { nominal = ..., ... }`
/// entries of `[parameters]`.
pub fn rewrite_nominals(text: &str, values: &[(String, f64)]) -> Result<String, String> {
    let mut out = String::with_capacity(text.len());
    let mut table = String::new();
    let mut done = vec![false; values.len()];
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            table = trimmed
                .trim_end()
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            out.push_str(line);
            continue;
        }
        let mut replaced = None;
        for (k, (name, v)) in values.iter().enumerate() {
            let in_own_table =
                table == format!("parameters.{name}") && trimmed.starts_with("nominal");
            let inline = table == "parameters"
                && trimmed.split(['=', ' ']).next() == Some(name.as_str())
                && trimmed.contains("nominal");
            if in_own_table || inline {
                replaced = Some(replace_nominal(line, *v).ok_or_else(|| {
                    format!(
                        "cannot rewrite the nominal value of `{name}` in `{}`",
                        line.trim()
                    )
                })?);
                done[k] = true;
                break;
            }
        }
        out.push_str(replaced.as_deref().unwrap_or(line));
    }
    if let Some(k) = done.iter().position(|d| !d) {
        return Err(format!(
            "the model file has no nominal value for `{}` to rewrite",
            values[k].0
        ));
    }
    Ok(out)
}

/// Replaces the number after the first `nominal =` of `line`.
fn replace_nominal(line: &str, v: f64) -> Option<String> {
    let at = line.find("nominal")?;
    let eq = at + line[at..].find('=')?;
    let rest = &line[eq + 1..];
    let start = rest.len() - rest.trim_start().len();
    let end = rest[start..]
        .find([',', '}', '#', '\n', '\r'])
        .map_or(rest.len(), |e| start + e);
    let number = rest[start..end].trim_end();
    Some(format!(
        "{} {v:?}{}",
        &line[..=eq],
        &rest[start + number.len()..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_values_are_rewritten_in_both_forms() {
        let text = "[parameters]\nm1 = { nominal = 2.0, doc = \"mass\" }\nl = { nominal = 1 }\n\n[parameters.j_m]\nnominal = 3.7\ndoc = \"x\"\n";
        let out = rewrite_nominals(text, &[("m1".into(), 2.5), ("j_m".into(), 0.125)]).unwrap();
        assert_eq!(
            out,
            "[parameters]\nm1 = { nominal = 2.5, doc = \"mass\" }\nl = { nominal = 1 }\n\n[parameters.j_m]\nnominal = 0.125\ndoc = \"x\"\n"
        );
        assert!(
            rewrite_nominals(text, &[("zz".into(), 1.0)])
                .unwrap_err()
                .contains("`zz`")
        );
    }
}
