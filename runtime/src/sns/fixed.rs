//! The allocation-free SNS path for fixed sizes (`M` task rows, `N` joints, `1 ≤ M ≤ N`), for
//! real-time loops.
//!
//! [`FixedSolver`] owns all its working memory as arrays sized by the const generics and runs the
//! very same kernel as the dynamic [`solve`](super::solve) (same code, same arithmetic, so the same
//! results bit for bit); it never touches the heap and records no trace.
//!
//! ```
//! use robodyn::nalgebra::{SMatrix, SVector};
//! use robodyn::sns::{FixedSolver, Method, Options};
//!
//! let j = SMatrix::<f64, 2, 4>::from_row_slice(&[-0.4, -0.4, -0.2, 0.0, 0.0, -0.2, -0.2, -0.2]);
//! let limits = SVector::<f64, 4>::new(9.0, 6.0, 4.0, 2.0);
//! let mut solver = FixedSolver::<2, 4>::new(Options::default());
//! let sol = solver
//!     .solve(&j, &SVector::<f64, 2>::new(5.0, 0.0), None, &(-limits), &limits, Method::Basic)
//!     .unwrap();
//! assert_eq!(sol.scale, 1.0);
//! assert!((sol.u - SVector::<f64, 4>::new(-9.0, -5.0, 3.0, 2.0)).norm() < 1e-12);
//! ```

use nalgebra::{SMatrix, SVector};

use super::error::SnsError;
use super::kernel::{TaskInput, solve_task};
use super::linalg::norm2;
use super::problem::{Method, Options};
use super::scratch::{Arenas, arena_lengths};
use super::solution::JointStatus;
use super::trace::NoTrace;

/// The result of a fixed-size solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedSolution<const N: usize> {
    /// The joint command, exactly within the bounds.
    pub u: SVector<f64, N>,
    /// The task scale `s ∈ [0, 1]`.
    pub scale: f64,
    /// Each joint's status in `u` (at a bound or free), with the tolerance of
    /// [`AT_BOUND_TOLERANCE`](super::AT_BOUND_TOLERANCE).
    pub status: [JointStatus; N],
    /// `‖u‖`.
    pub norm: f64,
    /// Numerical rank of `J`.
    pub rank: usize,
    /// `‖J u + drift − s · task‖`.
    pub task_residual: f64,
}

/// An SNS solver with all working memory inline (about `8 (6 M N + 32 N)` bytes).
#[derive(Debug, Clone)]
pub struct FixedSolver<const M: usize, const N: usize> {
    big: [[[f64; M]; 6]; N],
    small: [[f64; 24]; N],
    index: [[usize; 4]; N],
    status: [[JointStatus; 5]; N],
    options: Options,
}

impl<const M: usize, const N: usize> FixedSolver<M, N> {
    const SIZES_OK: () = {
        assert!(M >= 1, "an SNS task needs at least one row");
        assert!(M <= N, "an SNS task cannot have more rows than joints");
        let (big, small, index, status) = arena_lengths(M, N);
        assert!(big <= 6 * M * N && small <= 24 * N && index <= 4 * N && status <= 5 * N);
    };

    /// A solver with the given options (the `trace` option is ignored: this path records nothing).
    /// Fails to compile unless `1 ≤ M ≤ N`.
    pub fn new(options: Options) -> Self {
        let () = Self::SIZES_OK;
        Self {
            big: [[[0.0; M]; 6]; N],
            small: [[0.0; 24]; N],
            index: [[0; 4]; N],
            status: [[JointStatus::Free; 5]; N],
            options,
        }
    }

    /// The options in use.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Solves `J u + drift = s · task`, `lower ≤ u ≤ upper`, with `method`, without allocating.
    ///
    /// Same semantics and errors as [`solve`](super::solve).
    pub fn solve(
        &mut self,
        jacobian: &SMatrix<f64, M, N>,
        task: &SVector<f64, M>,
        drift: Option<&SVector<f64, M>>,
        lower: &SVector<f64, N>,
        upper: &SVector<f64, N>,
        method: Method,
    ) -> Result<FixedSolution<N>, SnsError> {
        let input = TaskInput {
            m: M,
            n: N,
            jacobian: jacobian.as_slice(),
            task: task.as_slice(),
            drift: drift.map(|d| d.as_slice()),
            lower: lower.as_slice(),
            upper: upper.as_slice(),
            allow_wide: false,
        };
        let mut u = SVector::<f64, N>::zeros();
        let mut status = [JointStatus::Free; N];
        let arenas = Arenas {
            big: self.big.as_flattened_mut().as_flattened_mut(),
            small: self.small.as_flattened_mut(),
            i: self.index.as_flattened_mut(),
            s: self.status.as_flattened_mut(),
        };
        let options = Options {
            trace: false,
            ..self.options
        };
        let outcome = solve_task(
            &input,
            method,
            &options,
            arenas,
            u.as_mut_slice(),
            &mut status,
            &mut NoTrace,
        )?;
        Ok(FixedSolution {
            norm: norm2(u.as_slice()),
            u,
            scale: outcome.scale,
            status,
            rank: outcome.rank,
            task_residual: outcome.task_residual,
        })
    }
}
