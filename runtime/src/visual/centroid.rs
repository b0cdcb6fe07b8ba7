//! Interaction matrices of sets of points: the stacked 2n×6 matrix and the matrix of the centroid.

use nalgebra::DMatrix;

use super::error::VisualError;
use super::point_feature::{
    ImagePlane, ImagePoint, InteractionMatrix, check_point, finite_matrix, matrix_unchecked,
};

/// Interaction matrix of the image centroid `(ū, v̄) = (1/n) Σ (u_i, v_i)` of `n` point features:
///
/// ```text
/// J̄ = (1/n) Σ_i J(u_i, v_i, Z_i)
///
///   = ⎡ −λ⟨1/Z⟩     0      ⟨u/Z⟩    ⟨uv⟩/λ          −λ − ⟨u²⟩/λ    v̄ ⎤
///     ⎣    0     −λ⟨1/Z⟩   ⟨v/Z⟩    λ + ⟨v²⟩/λ      −⟨uv⟩/λ       −ū ⎦
/// ```
///
/// where `⟨·⟩` is the mean over the points (λ = 1 in normalized coordinates). It depends on every
/// `u_i`, `v_i` and `Z_i`, and in general differs from `J(ū, v̄, Z̄)`: the means of `1/Z`, `u/Z`,
/// `uv` and `u²` are not the corresponding functions of the means.
///
/// ```
/// use robodyn::visual::{ImagePlane, ImagePoint, centroid_interaction_matrix};
/// let pts = [ImagePoint::new(-10.0, 0.0, 1.0), ImagePoint::new(10.0, 0.0, 2.0)];
/// let j = centroid_interaction_matrix(&pts, ImagePlane::Pixels { focal: 100.0 })?;
/// assert!((j[(0, 0)] + 75.0).abs() < 1e-12); // −λ (1/1 + 1/2)/2, not −λ/1.5
/// # Ok::<(), robodyn::visual::VisualError>(())
/// ```
pub fn centroid_interaction_matrix(
    points: &[ImagePoint],
    plane: ImagePlane,
) -> Result<InteractionMatrix, VisualError> {
    check_points(points, plane, "point")?;
    let sum = points.iter().fold(InteractionMatrix::zeros(), |acc, p| {
        acc + matrix_unchecked(p, plane)
    });
    finite_matrix(sum / points.len() as f64)
}

/// The 2n×6 interaction matrix of the feature vector `s = (u_1, v_1, …, u_n, v_n)`: rows `2i` and
/// `2i + 1` hold the interaction matrix of point `i`.
///
/// ```
/// use robodyn::visual::{ImagePlane, ImagePoint, stacked_interaction_matrix};
/// let pts = [ImagePoint::new(0.1, 0.2, 1.0), ImagePoint::new(-0.1, 0.0, 2.0)];
/// let j = stacked_interaction_matrix(&pts, ImagePlane::Normalized)?;
/// assert_eq!(j.shape(), (4, 6));
/// assert!((j[(2, 0)] + 0.5).abs() < 1e-15); // −1/Z of the second point
/// # Ok::<(), robodyn::visual::VisualError>(())
/// ```
pub fn stacked_interaction_matrix(
    points: &[ImagePoint],
    plane: ImagePlane,
) -> Result<DMatrix<f64>, VisualError> {
    check_points(points, plane, "point")?;
    let j = stacked_unchecked(points, plane);
    if j.iter().all(|x| x.is_finite()) {
        Ok(j)
    } else {
        Err(VisualError::NonFiniteResult {
            what: "stacked interaction matrix",
        })
    }
}

/// Validates the plane and every point of a non-empty list.
pub(super) fn check_points(
    points: &[ImagePoint],
    plane: ImagePlane,
    set: &'static str,
) -> Result<(), VisualError> {
    plane.validate()?;
    if points.is_empty() {
        return Err(VisualError::NoPoints);
    }
    points
        .iter()
        .enumerate()
        .try_for_each(|(index, p)| check_point(p, plane, set, index))
}

/// The stacked matrix of already validated points.
pub(super) fn stacked_unchecked(points: &[ImagePoint], plane: ImagePlane) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(2 * points.len(), 6);
    for (i, p) in points.iter().enumerate() {
        j.fixed_view_mut::<2, 6>(2 * i, 0)
            .copy_from(&matrix_unchecked(p, plane));
    }
    j
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn empty_and_invalid_point_lists_are_rejected() {
        let plane = ImagePlane::Pixels { focal: 500.0 };
        assert_eq!(
            centroid_interaction_matrix(&[], plane),
            Err(VisualError::NoPoints)
        );
        assert_eq!(
            stacked_interaction_matrix(&[], plane),
            Err(VisualError::NoPoints)
        );
        let pts = [
            ImagePoint::new(1.0, 2.0, 1.0),
            ImagePoint::new(1.0, 2.0, 0.0),
        ];
        assert_eq!(
            centroid_interaction_matrix(&pts, plane),
            Err(VisualError::InvalidDepth {
                set: "point",
                index: 1,
                depth: 0.0
            })
        );
    }
}
