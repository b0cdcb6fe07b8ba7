//! The step-by-step record of an SNS solve ([`Trace`]) and its readable rendering, so that a student
//! can follow the algorithm the way a worked exercise does.
//!
//! The kernel reports steps through a trace sink; the allocation-free path passes a null sink,
//! whose `record` never runs the closure that would build a step, so tracing costs nothing there.

use core::fmt;

use super::problem::Method;
use super::solution::Bound;

/// One step of a solve. Joint indices are 0-based here; the [`Display`](fmt::Display) rendering of
/// [`Trace`] numbers joints from 1, as exercises do.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TraceStep {
    /// `J` had numerical rank `rank < rows`: the task was compressed to its achievable part.
    Compressed {
        /// Task rows before compression.
        rows: usize,
        /// Numerical rank (rows kept).
        rank: usize,
    },
    /// An SNS iteration: the solution with the current saturations and the full task (`s = 1`),
    /// `u = u_N + (J W)⁺ (task − drift − J u_N)`.
    Iteration {
        /// 1-based iteration number.
        number: usize,
        /// Saturated joints with their bound and value, in the order they were saturated.
        saturated: Vec<(usize, Bound, f64)>,
        /// The candidate solution.
        u: Vec<f64>,
        /// Joints outside their bounds in `u`.
        violations: Vec<(usize, Bound)>,
    },
    /// Every joint of the candidate is within its bounds: the task is executed with `s = 1`.
    WithinBounds,
    /// The task scaling factor of the current saturation set: with `u(s) = a s + b`, the largest
    /// `s ≤ 1` keeping every joint within bounds (`None` if no `s ∈ [0, 1]` does), and the most
    /// critical joint (the one that limits `s` first).
    ScaleFactor {
        /// Largest admissible scale for this set, if any.
        scale: Option<f64>,
        /// The most critical joint.
        critical: usize,
        /// The bound it reaches.
        bound: Bound,
    },
    /// The scale just computed is the best seen so far; its solution is remembered.
    NewBest {
        /// The remembered scale.
        scale: f64,
    },
    /// A joint is saturated: removed from the free joints and fixed at its bound.
    Saturate {
        /// The joint.
        joint: usize,
        /// Which bound.
        bound: Bound,
        /// The bound value it is fixed at.
        value: f64,
    },
    /// The free joints can no longer span the task (`rank (J W) < rows`): the best remembered
    /// scaled solution is returned.
    RankLoss {
        /// Rank of the free-joint Jacobian.
        rank: usize,
        /// Rows of the task.
        rows: usize,
        /// The best scale remembered, if any.
        best: Option<f64>,
    },
    /// Scaled pseudoinverse: the unscaled solution `J⁺(task − drift)` and the scale applied.
    Scaled {
        /// `J⁺ (task − drift)`.
        unscaled: Vec<f64>,
        /// The scale chosen.
        scale: f64,
        /// The joint that limits the scale, if it is below 1.
        critical: Option<(usize, Bound)>,
    },
    /// The exact maximum scale, from the bounded-variable simplex over `(u, s)`.
    MaxScale {
        /// The maximum admissible scale.
        scale: f64,
        /// Simplex pivots used.
        pivots: usize,
    },
    /// The simplex proved that the feasible set at the maximum scale is a single point (every
    /// non-basic variable's reduced cost is nonzero), and basic SNS had already found it: it is
    /// the minimum-norm solution, and the minimum-norm stage is not needed.
    UniqueAtMaxScale,
    /// Start of the minimum-norm stage at a fixed scale, with its initial saturated set.
    MinimumNormStart {
        /// The scale, fixed from here on.
        scale: f64,
        /// Initially saturated joints.
        saturated: Vec<(usize, Bound)>,
    },
    /// KKT multipliers of the saturated joints at the current minimum-norm candidate. A
    /// non-negative multiplier means the bound really holds the joint back; a negative one means
    /// the joint is wrongly saturated.
    Multipliers {
        /// `(joint, bound, multiplier)` for every saturated joint.
        values: Vec<(usize, Bound, f64)>,
        /// The candidate solution.
        u: Vec<f64>,
    },
    /// A wrongly saturated joint (negative multiplier) is released.
    Release {
        /// The joint.
        joint: usize,
        /// The bound it leaves.
        bound: Bound,
        /// Its multiplier.
        multiplier: f64,
    },
    /// Moving toward the minimum-norm candidate, a free joint reached a bound after the fraction
    /// `step` of the move; it is saturated.
    Blocked {
        /// The joint.
        joint: usize,
        /// The bound it reached.
        bound: Bound,
        /// Fraction of the step taken, in `[0, 1)`.
        step: f64,
    },
    /// All multipliers are non-negative: the candidate has minimum norm.
    MinimumNorm {
        /// Its norm.
        norm: f64,
    },
    /// Start of priority level `level` (0-based) with `rows` task rows.
    Level {
        /// The level.
        level: usize,
        /// Its task rows.
        rows: usize,
    },
    /// No scale in `[0, 1]` is feasible for this level in the null space of the higher ones; it is
    /// skipped (the joint command is left unchanged).
    LevelSkipped {
        /// The level.
        level: usize,
    },
    /// The joint-space (posture) term projected into the remaining null space, with its scale.
    Posture {
        /// The scale of the projected posture motion.
        scale: f64,
    },
}

/// Receives the steps of a solve.
pub(crate) trait TraceSink {
    /// Whether steps are recorded at all (lets the kernel skip work needed only for the trace).
    const ENABLED: bool;
    /// Records the step built by `step` (not called when disabled).
    fn record<F: FnOnce() -> TraceStep>(&mut self, step: F);
}

/// The sink of the allocation-free path: records nothing.
pub(crate) struct NoTrace;

impl TraceSink for NoTrace {
    const ENABLED: bool = false;
    #[inline(always)]
    fn record<F: FnOnce() -> TraceStep>(&mut self, _step: F) {}
}

impl TraceSink for Vec<TraceStep> {
    const ENABLED: bool = true;
    fn record<F: FnOnce() -> TraceStep>(&mut self, step: F) {
        self.push(step());
    }
}

/// The full record of a solve: the problem size, bounds, every step and the final result.
///
/// `Display` renders it as text; joints are numbered from 1 there.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The method run.
    pub method: Method,
    /// Task rows.
    pub rows: usize,
    /// Joints.
    pub joints: usize,
    /// Lower bounds.
    pub lower: Vec<f64>,
    /// Upper bounds.
    pub upper: Vec<f64>,
    /// The steps, in order.
    pub steps: Vec<TraceStep>,
    /// Final solution and scale.
    pub result: Option<(Vec<f64>, f64)>,
}

/// A number with at most 4 decimals, trailing zeros trimmed (`-0` shown as `0`).
pub fn format_number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let ax = x.abs();
    if ax != 0.0 && !(1e-4..1e7).contains(&ax) {
        return format!("{x:.4e}");
    }
    let mut s = format!("{x:.4}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// A vector, entries below `1e-12 ×` its largest entry shown as 0 (round-off, not information).
fn vector(v: &[f64]) -> String {
    let big = v.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    let parts: Vec<String> = v
        .iter()
        .map(|&x| format_number(if x.abs() <= 1e-12 * big { 0.0 } else { x }))
        .collect();
    format!("({})", parts.join(", "))
}

impl fmt::Display for Trace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let title = match self.method {
            Method::Basic => "Basic SNS (saturation in the null space)",
            Method::Optimal => "Optimal SNS (maximum scale, then minimum norm)",
            Method::ScaledPseudoinverse => "Scaled pseudoinverse",
        };
        writeln!(
            f,
            "{title}: task with {} rows, {} joints (joints numbered from 1).",
            self.rows, self.joints
        )?;
        let bounds: Vec<String> = (0..self.joints)
            .map(|i| {
                format!(
                    "[{}, {}]",
                    format_number(self.lower[i]),
                    format_number(self.upper[i])
                )
            })
            .collect();
        writeln!(f, "Bounds: {}", bounds.join(" "))?;
        for step in &self.steps {
            self.step(f, step)?;
        }
        if let Some((u, s)) = &self.result {
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            writeln!(
                f,
                "Result: u = {}, s = {}, ‖u‖ = {}.",
                vector(u),
                format_number(*s),
                format_number(norm)
            )?;
        }
        Ok(())
    }
}

impl Trace {
    fn bound_value(&self, joint: usize, bound: Bound) -> f64 {
        match bound {
            Bound::Lower => self.lower[joint],
            Bound::Upper => self.upper[joint],
        }
    }

    fn step(&self, f: &mut fmt::Formatter<'_>, step: &TraceStep) -> fmt::Result {
        match step {
            TraceStep::Compressed { rows, rank } => writeln!(
                f,
                "J has numerical rank {rank} < {rows}: only the part of the task in the range of J \
                 can be executed; working on {rank} compressed rows."
            ),
            TraceStep::Iteration {
                number,
                saturated,
                u,
                violations,
            } => {
                if saturated.is_empty() {
                    writeln!(f, "Step {number}: no joint saturated.")?;
                } else {
                    let list: Vec<String> = saturated
                        .iter()
                        .map(|(j, _, v)| format!("joint {} = {}", j + 1, format_number(*v)))
                        .collect();
                    writeln!(f, "Step {number}: saturated {}.", list.join(", "))?;
                }
                writeln!(
                    f,
                    "  u = u_N + (J W)⁺ (task − drift − J u_N) = {}",
                    vector(u)
                )?;
                for &(j, b) in violations {
                    writeln!(
                        f,
                        "  joint {} violates its {} bound {} (u = {})",
                        j + 1,
                        b.name(),
                        format_number(self.bound_value(j, b)),
                        format_number(u[j])
                    )?;
                }
                Ok(())
            }
            TraceStep::WithinBounds => writeln!(
                f,
                "  all joints within their bounds: the task is executed with s = 1."
            ),
            TraceStep::ScaleFactor {
                scale,
                critical,
                bound,
            } => match scale {
                Some(s) => writeln!(
                    f,
                    "  task scaling factor for this saturation set: s = {} (joint {} reaches its {} \
                     bound first)",
                    format_number(*s),
                    critical + 1,
                    bound.name()
                ),
                None => writeln!(
                    f,
                    "  no scale in [0, 1] is admissible for this saturation set (most critical: \
                     joint {}, {} bound)",
                    critical + 1,
                    bound.name()
                ),
            },
            TraceStep::NewBest { scale } => {
                writeln!(f, "  best scaling so far: s = {}", format_number(*scale))
            }
            TraceStep::Saturate {
                joint,
                bound,
                value,
            } => writeln!(
                f,
                "  saturate joint {} at its {} bound {}",
                joint + 1,
                bound.name(),
                format_number(*value)
            ),
            TraceStep::RankLoss { rank, rows, best } => match best {
                Some(s) => writeln!(
                    f,
                    "  the free joints span only rank {rank} < {rows}: return the best scaled \
                     solution, s = {}.",
                    format_number(*s)
                ),
                None => writeln!(
                    f,
                    "  the free joints span only rank {rank} < {rows}, and no admissible scale was \
                     found."
                ),
            },
            TraceStep::Scaled {
                unscaled,
                scale,
                critical,
            } => {
                writeln!(
                    f,
                    "Unscaled solution J⁺ (task − drift) = {}",
                    vector(unscaled)
                )?;
                match critical {
                    Some((j, b)) => writeln!(
                        f,
                        "  largest admissible scale s = {} (1/s = {}), set by joint {} at its {} \
                         bound",
                        format_number(*scale),
                        format_number(1.0 / scale),
                        j + 1,
                        b.name()
                    ),
                    None => writeln!(f, "  within bounds: s = {}", format_number(*scale)),
                }
            }
            TraceStep::MaxScale { scale, pivots } => writeln!(
                f,
                "Maximum admissible task scale (simplex over u and s, {pivots} pivots): s = {}",
                format_number(*scale)
            ),
            TraceStep::UniqueAtMaxScale => writeln!(
                f,
                "  only one joint command achieves this scale (every move off the saturations \
                 lowers s), and basic SNS found it: it is the minimum-norm solution."
            ),
            TraceStep::MinimumNormStart { scale, saturated } => {
                let list: Vec<String> = saturated
                    .iter()
                    .map(|(j, b)| format!("joint {} ({})", j + 1, b.name()))
                    .collect();
                let list = if list.is_empty() {
                    "none".to_string()
                } else {
                    list.join(", ")
                };
                writeln!(
                    f,
                    "Minimum-norm stage at s = {}; saturated: {list}.",
                    format_number(*scale)
                )
            }
            TraceStep::Multipliers { values, u } => {
                writeln!(f, "  candidate u = {}", vector(u))?;
                if values.is_empty() {
                    return writeln!(f, "  no saturated joint: nothing to check.");
                }
                for (j, b, mu) in values {
                    writeln!(
                        f,
                        "  KKT multiplier of joint {} ({} bound): {} {}",
                        j + 1,
                        b.name(),
                        format_number(*mu),
                        if *mu >= 0.0 {
                            "≥ 0: bound holds the joint back"
                        } else {
                            "< 0: wrongly saturated"
                        }
                    )?;
                }
                Ok(())
            }
            TraceStep::Release {
                joint,
                bound,
                multiplier,
            } => writeln!(
                f,
                "  release joint {} from its {} bound (multiplier {})",
                joint + 1,
                bound.name(),
                format_number(*multiplier)
            ),
            TraceStep::Blocked { joint, bound, step } => writeln!(
                f,
                "  moving toward the minimum-norm candidate, joint {} reaches its {} bound after \
                 {} of the step: saturate it",
                joint + 1,
                bound.name(),
                format_number(*step)
            ),
            TraceStep::MinimumNorm { norm } => writeln!(
                f,
                "  all multipliers non-negative: minimum norm ‖u‖ = {}.",
                format_number(*norm)
            ),
            TraceStep::Level { level, rows } => {
                writeln!(f, "Priority level {} ({rows} rows):", level + 1)
            }
            TraceStep::LevelSkipped { level } => writeln!(
                f,
                "  level {} infeasible in the null space of the higher levels: skipped.",
                level + 1
            ),
            TraceStep::Posture { scale } => writeln!(
                f,
                "Posture term projected into the remaining null space, scale {}.",
                format_number(*scale)
            ),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::format_number;

    #[test]
    fn numbers_are_trimmed() {
        assert_eq!(format_number(2.0), "2");
        assert_eq!(format_number(-9.777_777), "-9.7778");
        assert_eq!(format_number(0.48), "0.48");
        assert_eq!(format_number(-0.0), "0");
        assert_eq!(format_number(1e-10), "1.0000e-10");
    }
}
