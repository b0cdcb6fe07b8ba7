//! The coordinate-partition special case: some coordinates `q_b` are held at constant values
//! `q_b,d` (`h(q) = q_b − q_b,d`), the others `q_a` move freely.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::error::ConstraintError;
use super::terms::{check_mass, check_vector, finite_result};

/// A split of the coordinates `0..n` into free ones `a` and locked ones `b`, each kept in the
/// order given.
///
/// ```
/// use robodyn::constrained::CoordinatePartition;
/// let p = CoordinatePartition::new(&[0, 2], &[1])?;
/// assert_eq!((p.dof(), p.free(), p.locked()), (3, &[0, 2][..], &[1][..]));
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CoordinatePartition {
    free: Vec<usize>,
    locked: Vec<usize>,
}

impl CoordinatePartition {
    /// The partition with free coordinates `free` (`q_a`) and locked coordinates `locked`
    /// (`q_b`); together they must list every index of `0..n` exactly once, `n = |free| + |locked|`,
    /// and neither may be empty.
    pub fn new(free: &[usize], locked: &[usize]) -> Result<Self, ConstraintError> {
        if free.is_empty() {
            return Err(ConstraintError::EmptyPartitionSet { set: "free" });
        }
        if locked.is_empty() {
            return Err(ConstraintError::EmptyPartitionSet { set: "locked" });
        }
        let dof = free.len() + locked.len();
        let mut seen = vec![false; dof];
        for &index in free.iter().chain(locked) {
            if index >= dof {
                return Err(ConstraintError::PartitionIndexOutOfRange { index, dof });
            }
            if std::mem::replace(&mut seen[index], true) {
                return Err(ConstraintError::PartitionDuplicateIndex { index });
            }
        }
        // n distinct indices below n cover 0..n, so nothing is missing; keep the check explicit.
        if let Some(index) = seen.iter().position(|s| !s) {
            return Err(ConstraintError::PartitionMissingIndex { index });
        }
        Ok(Self {
            free: free.to_vec(),
            locked: locked.to_vec(),
        })
    }

    /// Number of coordinates `n = n_a + n_b`.
    pub fn dof(&self) -> usize {
        self.free.len() + self.locked.len()
    }

    /// Indices of the free coordinates `q_a`.
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// Indices of the locked coordinates `q_b`.
    pub fn locked(&self) -> &[usize] {
        &self.locked
    }

    /// The constraint Jacobian `A = ∂(q_b − q_b,d)/∂q`: row `i` is the unit row selecting
    /// `locked()[i]` (`(0 I)` when the locked coordinates come last). `Ȧ = 0`.
    pub fn jacobian(&self) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(self.locked.len(), self.dof());
        for (row, &col) in self.locked.iter().enumerate() {
            a[(row, col)] = 1.0;
        }
        a
    }

    /// The full n-vector with `a` at the free and `b` at the locked positions.
    pub fn scatter(
        &self,
        a: &DVector<f64>,
        b: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("free part", a, self.free.len())?;
        check_vector("locked part", b, self.locked.len())?;
        let mut full = DVector::zeros(self.dof());
        for (i, &idx) in self.free.iter().enumerate() {
            full[idx] = a[i];
        }
        for (i, &idx) in self.locked.iter().enumerate() {
            full[idx] = b[i];
        }
        Ok(full)
    }

    fn gather(&self, indices: &[usize], v: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(indices.len(), indices.iter().map(|&i| v[i]))
    }

    fn block(&self, rows: &[usize], cols: &[usize], m: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(rows.len(), cols.len(), |r, c| m[(rows[r], cols[c])])
    }
}

/// Free accelerations and multipliers of the partitioned model.
#[derive(Clone, Debug, PartialEq)]
pub struct PartitionedMotion {
    /// `q̈_a`, n_a-vector (`q̈_b = 0`).
    pub qdd_free: DVector<f64>,
    /// `λ`, n_b-vector: the generalized force the constraint applies on `q_b`.
    pub lambda: DVector<f64>,
}

/// The reduced dynamics when `q_b ≡ q_b,d` (seed exercise: Robotics II, 11 July 2018, ex. 4).
///
/// With `A = (0 I)` the choice `D = (I 0)` gives `(A; D)⁻¹ = (E F)` with `E = (0; I)`,
/// `F = (I; 0)`, `v = q̇_a`, `Ḟ = 0`, and the general reduced model collapses to
///
/// ```text
/// M_aa q̈_a + n_a = τ_a                       (reduced model, n_a equations)
/// λ = M_abᵀ q̈_a + n_b − τ_b                  (constraint force on q_b)
/// ```
///
/// where `M_aa`, `M_ab`, `n_a`, `n_b` are the blocks of `M` and `n` **evaluated by the caller at
/// `q = (q_a, q_b,d)`, `q̇ = (q̇_a, 0)`** (this type cannot check that). From these:
///
/// ```text
/// zero-force torque:  τ_b = M_abᵀ M_aa⁻¹ (τ_a − n_a) + n_b          ⇒ λ = 0
/// control law:        τ_a = M_aa a + n_a,  τ_b = M_abᵀ a + n_b − λ_d  ⇒ q̈_a = a, λ = λ_d
/// ```
///
/// ```
/// use robodyn::constrained::{CoordinatePartition, PartitionedModel};
/// use robodyn::nalgebra::{DMatrix, DVector};
/// let p = CoordinatePartition::new(&[0], &[1])?;
/// let model = PartitionedModel::new(&p, &DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]), &DVector::from_vec(vec![1.0, -1.0]))?;
/// let motion = model.forward_dynamics(&DVector::from_vec(vec![3.0, 0.0]))?;
/// assert!((motion.qdd_free[0] - 1.0).abs() < 1e-15);        // (3 − 1) / 2
/// assert!((motion.lambda[0] - (0.5 - 1.0)).abs() < 1e-15); // 0.5·1 − 1 − 0
/// # Ok::<(), robodyn::constrained::ConstraintError>(())
/// ```
#[derive(Clone, Debug)]
pub struct PartitionedModel {
    partition: CoordinatePartition,
    m_aa: DMatrix<f64>,
    m_ab: DMatrix<f64>,
    n_a: DVector<f64>,
    n_b: DVector<f64>,
    m_aa_factor: Cholesky<f64, Dyn>,
}

impl PartitionedModel {
    /// Extracts the blocks of `mass` (`M`, n×n, symmetric positive definite) and `bias`
    /// (`n(q, q̇)`, n-vector), both evaluated at `q_b = q_b,d`, `q̇_b = 0`.
    pub fn new(
        partition: &CoordinatePartition,
        mass: &DMatrix<f64>,
        bias: &DVector<f64>,
    ) -> Result<Self, ConstraintError> {
        let n = check_mass(mass)?;
        if n != partition.dof() {
            return Err(ConstraintError::DimensionMismatch {
                what: "M",
                expected: (partition.dof(), partition.dof()),
                found: mass.shape(),
            });
        }
        check_vector("n", bias, n)?;
        let (a, b) = (partition.free(), partition.locked());
        let m_aa = partition.block(a, a, mass);
        let m_aa_factor = m_aa
            .clone()
            .cholesky()
            .ok_or(ConstraintError::NotPositiveDefinite { what: "M_aa" })?;
        Ok(Self {
            m_ab: partition.block(a, b, mass),
            n_a: partition.gather(a, bias),
            n_b: partition.gather(b, bias),
            m_aa,
            m_aa_factor,
            partition: partition.clone(),
        })
    }

    /// The partition.
    pub fn partition(&self) -> &CoordinatePartition {
        &self.partition
    }

    /// `M_aa`, the reduced inertia.
    pub fn reduced_mass(&self) -> &DMatrix<f64> {
        &self.m_aa
    }

    /// `M_ab`, the coupling block (n_a × n_b).
    pub fn coupling_mass(&self) -> &DMatrix<f64> {
        &self.m_ab
    }

    /// `n_a`, the reduced non-inertial terms.
    pub fn reduced_bias(&self) -> &DVector<f64> {
        &self.n_a
    }

    /// `n_b`, the non-inertial terms on the locked coordinates.
    pub fn locked_bias(&self) -> &DVector<f64> {
        &self.n_b
    }

    /// Forward dynamics for the full force vector `τ` (n-vector, in coordinate order):
    /// `q̈_a = M_aa⁻¹ (τ_a − n_a)`, `λ = M_abᵀ q̈_a + n_b − τ_b`.
    pub fn forward_dynamics(
        &self,
        tau: &DVector<f64>,
    ) -> Result<PartitionedMotion, ConstraintError> {
        check_vector("τ", tau, self.partition.dof())?;
        let tau_a = self.partition.gather(self.partition.free(), tau);
        let qdd_free = finite_result("q̈_a", self.m_aa_factor.solve(&(tau_a - &self.n_a)))?;
        let lambda = self.multipliers(&qdd_free, tau)?;
        Ok(PartitionedMotion { qdd_free, lambda })
    }

    /// `λ = M_abᵀ q̈_a + n_b − τ_b` for free accelerations `q̈_a` and the full force `τ`.
    pub fn multipliers(
        &self,
        qdd_free: &DVector<f64>,
        tau: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("q̈_a", qdd_free, self.partition.free().len())?;
        check_vector("τ", tau, self.partition.dof())?;
        let tau_b = self.partition.gather(self.partition.locked(), tau);
        finite_result("λ", self.m_ab.transpose() * qdd_free + &self.n_b - tau_b)
    }

    /// The full force vector with the given `τ_a` and `τ_b = M_abᵀ M_aa⁻¹ (τ_a − n_a) + n_b`, for
    /// which the constraint force vanishes (`λ = 0`).
    pub fn zero_force_torque(
        &self,
        tau_free: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("τ_a", tau_free, self.partition.free().len())?;
        let qdd_free = self.m_aa_factor.solve(&(tau_free - &self.n_a));
        let tau_b = self.m_ab.transpose() * qdd_free + &self.n_b;
        finite_result("τ", self.partition.scatter(tau_free, &tau_b)?)
    }

    /// The feedback-linearizing law `τ_a = M_aa a + n_a`, `τ_b = M_abᵀ a + n_b − λ_d`, giving
    /// `q̈_a = a` and `λ = λ_d`; returned as the full force vector.
    ///
    /// (The printed seed solution writes `+ λ_d`; with `λ = M_abᵀ q̈_a + n_b − τ_b` that would give
    /// `λ = −λ_d`. This is the partitioned form of the general `τ = M q̈_d + n − Aᵀ λ_d`.)
    pub fn control_law(
        &self,
        acceleration: &DVector<f64>,
        lambda_desired: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        check_vector("a", acceleration, self.partition.free().len())?;
        check_vector("λ_d", lambda_desired, self.partition.locked().len())?;
        let tau_a = &self.m_aa * acceleration + &self.n_a;
        let tau_b = self.m_ab.transpose() * acceleration + &self.n_b - lambda_desired;
        finite_result("τ", self.partition.scatter(&tau_a, &tau_b)?)
    }

    /// The full acceleration `q̈` (zeros at the locked coordinates).
    pub fn full_acceleration(
        &self,
        qdd_free: &DVector<f64>,
    ) -> Result<DVector<f64>, ConstraintError> {
        self.partition
            .scatter(qdd_free, &DVector::zeros(self.partition.locked().len()))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn bad_partitions_are_named() {
        assert_eq!(
            CoordinatePartition::new(&[], &[0]),
            Err(ConstraintError::EmptyPartitionSet { set: "free" })
        );
        assert_eq!(
            CoordinatePartition::new(&[0], &[]),
            Err(ConstraintError::EmptyPartitionSet { set: "locked" })
        );
        assert_eq!(
            CoordinatePartition::new(&[0, 3], &[1]),
            Err(ConstraintError::PartitionIndexOutOfRange { index: 3, dof: 3 })
        );
        assert_eq!(
            CoordinatePartition::new(&[0, 1], &[1]),
            Err(ConstraintError::PartitionDuplicateIndex { index: 1 })
        );
        let p = CoordinatePartition::new(&[2, 0], &[1]).unwrap();
        assert_eq!(
            p.jacobian(),
            DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 0.0])
        );
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
        assert!(matches!(
            PartitionedModel::new(&p, &m, &DVector::from_vec(vec![0.0, 0.0])),
            Err(ConstraintError::DimensionMismatch { what: "M", .. })
        ));
        let m3 = DMatrix::identity(3, 3);
        let model =
            PartitionedModel::new(&p, &m3, &DVector::from_vec(vec![0.0, 0.0, 0.0])).unwrap();
        assert!(matches!(
            model.forward_dynamics(&DVector::from_vec(vec![0.0, f64::NAN, 0.0])),
            Err(ConstraintError::NonFinite {
                what: "τ",
                row: 1,
                ..
            })
        ));
        assert!(matches!(
            model.control_law(&DVector::from_vec(vec![0.0]), &DVector::from_vec(vec![0.0])),
            Err(ConstraintError::DimensionMismatch { what: "a", .. })
        ));
    }
}
