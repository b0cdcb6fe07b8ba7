//! Identification of the minimal dynamic coefficients from logged motion: `τ = Y(q, q̇, q̈) a`
//! solved for `a` by least squares over many samples.
//!
//! The pipeline, one submodule per step:
//! 1. [`dataset`]: a log (time, positions, optional velocities and accelerations, torques) from
//!    slices or from CSV text with the `t`, `q.<coord>`, `qd.<coord>`, `qdd.<coord>`,
//!    `tau.<coord>` column convention; every malformed row or column is an error naming it.
//! 2. [`preprocess`]: zero-phase low-pass filtering ([`butterworth`], forward–backward) of
//!    positions, given derivatives and torques alike, central differences for the missing
//!    derivatives, end trimming and decimation, into uniformly sampled [`preprocess::Samples`].
//! 3. [`columns`]: the observation matrix: the model's regressor (any [`RegressorModel`]: a
//!    generated robot through [`Generated`], or a closure-like evaluator) followed by optional
//!    friction (viscous, Coulomb with an optional smooth sign) and torque-offset columns.
//! 4. [`estimate`]: ordinary or weighted least squares (per-coordinate noise variance from the
//!    residuals), standard deviations, relative standard deviations, the condition number of the
//!    column-scaled observation matrix, strongly correlated pairs, rank-deficiency diagnosis that
//!    names unexcited coefficients, and residuals on training and hold-out data.
//! 5. [`consistent`]: physically consistent link parameters (pseudo-inertia ⪰ 0) whose
//!    coefficients fit the estimate, by Levenberg–Marquardt on a log-Cholesky parametrization.
//! 6. [`excitation`]: periodic excitation trajectories (finite Fourier series) that start and
//!    end at rest, optimized for a well-conditioned observation matrix within position,
//!    velocity and acceleration limits.
//!
//! ```
//! use robodyn::identification::{RegressorModel, columns::Extra, dataset::Dataset,
//!     estimate::{identify, Options}, preprocess::{preprocess, Preprocess}};
//!
//! // A one-dof pendulum-like model τ = a1 q̈ + a2 sin q (coefficients ZZ, MX·g).
//! struct Pendulum;
//! impl RegressorModel for Pendulum {
//!     fn coordinates(&self) -> Vec<String> { vec!["q1".into()] }
//!     fn coefficient_names(&self) -> Vec<String> { vec!["ZZ".into(), "MXg".into()] }
//!     fn regressor(&self, q: &[f64], _qd: &[f64], qdd: &[f64], out: &mut [f64]) {
//!         out[0] = qdd[0];
//!         out[1] = q[0].sin();
//!     }
//! }
//! let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
//! let q: Vec<Vec<f64>> = t.iter().map(|t| vec![(2.0 * t).sin()]).collect();
//! let qdd: Vec<Vec<f64>> = t.iter().map(|t| vec![-4.0 * (2.0 * t).sin()]).collect();
//! let qd: Vec<Vec<f64>> = t.iter().map(|t| vec![2.0 * (2.0 * t).cos()]).collect();
//! let tau: Vec<Vec<f64>> = q.iter().zip(&qdd).map(|(q, a)| vec![0.3 * a[0] + 2.0 * q[0].sin()]).collect();
//! let data = Dataset::new(t, q, Some(qd), Some(qdd), tau).unwrap();
//! let samples = preprocess(&data, &Preprocess::none()).unwrap();
//! let fit = identify(&Pendulum, &Extra::none(), &samples, &Options::default()).unwrap();
//! assert!((fit.estimate[0] - 0.3).abs() < 1e-12 && (fit.estimate[1] - 2.0).abs() < 1e-12);
//! ```

pub mod butterworth;
pub mod columns;
pub mod consistent;
pub mod dataset;
pub mod error;
pub mod estimate;
pub mod excitation;
pub mod preprocess;

pub use error::IdentificationError;

use crate::model::{MassMatrix, Regressor};

/// A model whose torques are linear in its coefficients, `τ = Y(q, q̇, q̈) a`: what
/// identification needs from a robot. Generated robots provide it through [`Generated`]; the
/// command line implements it over a numerically evaluated model file.
pub trait RegressorModel {
    /// Names of the generalized coordinates, in order (`n` of them).
    fn coordinates(&self) -> Vec<String>;
    /// Names of the coefficients, in order (`p` of them).
    fn coefficient_names(&self) -> Vec<String>;
    /// Writes `Y(q, q̇, q̈)` (`n × p`, row-major) into `out` (length `n·p`).
    fn regressor(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]);
    /// How many of the coordinates a trajectory prescribes (the first ones): all of them for a
    /// rigid robot, the links of an elastic one, whose motors follow from the dynamics.
    fn prescribed(&self) -> usize {
        self.coordinates().len()
    }
    /// The highest derivative of the prescribed coordinates [`regressor_along`] needs.
    ///
    /// [`regressor_along`]: RegressorModel::regressor_along
    fn jet_order(&self) -> usize {
        2
    }
    /// `Y` along a motion of the prescribed coordinates given by its jet
    /// `[q, q̇, q̈, q⁽³⁾, …]` up to [`jet_order`](RegressorModel::jet_order) (`n × p` into
    /// `out`, every coordinate's row). The default is [`regressor`](RegressorModel::regressor).
    fn regressor_along(&self, jet: &[Vec<f64>], out: &mut [f64]) {
        self.regressor(&jet[0], &jet[1], &jet[2], out);
    }
}

/// A generated robot seen as a [`RegressorModel`]: `Generated::<_, N, P>(robot)`.
#[derive(Debug, Clone)]
pub struct Generated<R, const N: usize, const P: usize>(pub R);

impl<R, const N: usize, const P: usize> RegressorModel for Generated<R, N, P>
where
    R: Regressor<N, P> + MassMatrix<N>,
{
    fn coordinates(&self) -> Vec<String> {
        R::COORDINATES.iter().map(|s| s.to_string()).collect()
    }
    fn coefficient_names(&self) -> Vec<String> {
        R::COEFFICIENTS.iter().map(|s| s.to_string()).collect()
    }
    fn regressor(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let v = |x: &[f64]| nalgebra::SVector::<f64, N>::from_fn(|i, _| x[i]);
        let y = self.0.regressor(&v(q), &v(qd), &v(qdd));
        for i in 0..N {
            for k in 0..P {
                out[i * P + k] = y[(i, k)];
            }
        }
    }
}
