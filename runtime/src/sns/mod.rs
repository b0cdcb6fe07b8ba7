//! SNS: redundancy resolution under hard joint bounds by *Saturation in the Null Space*
//! (F. Flacco, A. De Luca, O. Khatib, "Control of redundant robots under hard joint constraints:
//! Saturation in the null space", IEEE T-RO 2015; ICRA 2012).
//!
//! Given a task Jacobian `J` (`m × n`, `m ≤ n`), a desired task `x` (velocity `ẋ`, or acceleration
//! `ẍ` with the drift `J̇ q̇`) and joint bounds `lower ≤ u ≤ upper`, find a joint command `u` within
//! the bounds that executes the task, scaled down by a factor `s ∈ (0, 1]` only when it cannot be
//! executed in full:
//!
//! `J u + drift = s · x`.
//!
//! Methods ([`Method`]):
//! - [`Method::Basic`], the original SNS loop (fast heuristic; see [`basic`]).
//! - [`Method::Optimal`], the largest possible `s` and the minimum-norm `u` at that `s`.
//! - [`Method::ScaledPseudoinverse`], `u = J⁺(s x − drift)` with the largest admissible `s`.
//!
//! Also: strict task priorities with a joint-space posture term ([`priority`]), bound shaping
//! from position, velocity and acceleration limits over a sampling period ([`bounds`]), an
//! allocation-free fixed-size solver for real-time loops ([`fixed`]), and a readable trace of
//! every step ([`trace`]).
//!
//! [`solve`] keeps its working memory in a per-thread buffer that grows to the largest problem
//! the thread has solved, so repeated solves allocate only their result (`u` and the saturation
//! list).
//!
//! ```
//! use robodyn::nalgebra::{DMatrix, DVector};
//! use robodyn::sns::{Bounds, Method, Problem, solve, Options};
//!
//! // A planar 4R arm at q = (0, π/2, 0, π/2), link length 0.2, asked for ẍ = (5, 0) at rest.
//! let j = DMatrix::from_row_slice(2, 4, &[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
//! let bounds = Bounds::symmetric(&[9.0, 6.0, 4.0, 2.0]).unwrap();
//! let problem = Problem::new(j, DVector::from_vec(vec![5.0, 0.0]), bounds).unwrap();
//! let sol = solve(&problem, Method::Optimal, &Options::default()).unwrap();
//! assert_eq!(sol.scale, 1.0);
//! let expected = [-9.0, -5.0, 3.0, 2.0];
//! assert!(sol.u.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12));
//! assert_eq!(sol.saturated_joints(), vec![0, 3]);
//! ```

// The numerical kernels index several arrays (matrix columns, bounds, states) in lockstep;
// index loops say that more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

mod active_set;
pub mod basic;
pub mod bounds;
mod error;
pub mod fixed;
mod kernel;
mod linalg;
mod max_scale;
pub mod optimal;
pub mod priority;
mod problem;
pub mod scaled;
mod scaling;
mod scratch;
mod solution;
pub mod trace;

pub use bounds::{JointLimits, ShapingPolicy};
pub use error::SnsError;
pub use fixed::{FixedSolution, FixedSolver};
pub use priority::{LevelOutcome, LevelStatus, PriorityProblem, PrioritySolution, TaskLevel};
pub use problem::{Bounds, Method, Options, Problem};
pub use solution::{AT_BOUND_TOLERANCE, Bound, JointStatus, Saturation, Solution};
pub use trace::{Trace, TraceStep};

use core::cell::RefCell;
use kernel::{TaskInput, solve_task};
use scratch::HeapArenas;

/// Joint counts up to which the dynamic path keeps the joint states on the stack.
const INLINE_JOINTS: usize = 16;
use solution::JointStatus as Status;

/// Solves a single-task problem with `method`.
///
/// Errors: [`SnsError::Infeasible`] when no scale in `[0, 1]` is admissible (decided exactly by the
/// optimal method), [`SnsError::NoAdmissibleScale`] when a heuristic method found none, and the
/// validation errors of [`Options::validate`].
pub fn solve(problem: &Problem, method: Method, options: &Options) -> Result<Solution, SnsError> {
    let (m, n) = (problem.rows(), problem.joints());
    let input = TaskInput {
        m,
        n,
        jacobian: problem.jacobian().as_slice(),
        task: problem.task().as_slice(),
        drift: problem.drift().map(|d| d.as_slice()),
        lower: problem.bounds().lower().as_slice(),
        upper: problem.bounds().upper().as_slice(),
        allow_wide: false,
    };
    solve_input(&input, method, options)
}

/// The dynamic path over any [`TaskInput`] (also used by the priority solver).
pub(crate) fn solve_input(
    input: &TaskInput,
    method: Method,
    options: &Options,
) -> Result<Solution, SnsError> {
    // working memory: the thread's arenas, reused from solve to solve (the kernel carves its
    // buffers afresh and never reads what a previous solve left); fresh ones if they are in use
    THREAD_ARENAS.with(|cell| match cell.try_borrow_mut() {
        Ok(mut arenas) => {
            arenas.fit(input.m, input.n);
            solve_with(input, method, options, arenas.arenas())
        }
        Err(_) => solve_with(
            input,
            method,
            options,
            HeapArenas::new(input.m, input.n).arenas(),
        ),
    })
}

std::thread_local! {
    /// The dynamic path's working memory, one set per thread, grown to the largest problem seen.
    static THREAD_ARENAS: RefCell<HeapArenas> = RefCell::new(HeapArenas::default());
}

fn solve_with(
    input: &TaskInput,
    method: Method,
    options: &Options,
    arenas: scratch::Arenas<'_>,
) -> Result<Solution, SnsError> {
    let n = input.n;
    let mut u = vec![0.0; n];
    let mut status_inline = [Status::Free; INLINE_JOINTS];
    let mut status_heap;
    let status: &mut [Status] = if n <= INLINE_JOINTS {
        &mut status_inline[..n]
    } else {
        status_heap = vec![Status::Free; n];
        &mut status_heap
    };
    let (outcome, steps) = if options.trace {
        let mut steps = Vec::new();
        let out = solve_task(input, method, options, arenas, &mut u, status, &mut steps)?;
        (out, Some(steps))
    } else {
        let out = solve_task(
            input,
            method,
            options,
            arenas,
            &mut u,
            status,
            &mut trace::NoTrace,
        )?;
        (out, None)
    };
    let saturated = status
        .iter()
        .enumerate()
        .filter_map(|(joint, s)| s.bound().map(|bound| Saturation { joint, bound }))
        .collect();
    let trace = steps.map(|steps| Trace {
        method,
        rows: input.m,
        joints: n,
        lower: input.lower.to_vec(),
        upper: input.upper.to_vec(),
        steps,
        result: Some((u.clone(), outcome.scale)),
    });
    let norm = linalg::norm2(&u);
    Ok(Solution {
        u: nalgebra::DVector::from_vec(u),
        scale: outcome.scale,
        saturated,
        norm,
        rank: outcome.rank,
        task_residual: outcome.task_residual,
        method,
        trace,
    })
}

impl Problem {
    /// Solves with `method` and default [`Options`].
    pub fn solve(&self, method: Method) -> Result<Solution, SnsError> {
        solve(self, method, &Options::default())
    }
}
