//! Rigid-body arithmetic used by the URDF importer: rotations as 3×3 arrays, poses in the URDF
//! convention (translation, then roll-pitch-yaw), and mass properties with their transformation
//! and merging (parallel-axis theorem).
//!
//! The importer needs only these few operations, so they are written out here rather than
//! pulling a linear-algebra crate into the code generator.

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3×3 matrix, row-major (`m[row][col]`).
pub type Mat3 = [[f64; 3]; 3];

/// The 3×3 identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Matrix product a·b.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, entry) in row.iter_mut().enumerate() {
            *entry = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Transpose.
pub fn transpose(a: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            t[j][i] = v;
        }
    }
    t
}

/// Matrix-vector product a·v.
pub fn mat_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

fn add3(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Rotation R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF convention, fixed axes x, y, z).
pub fn rotation_from_rpy(rpy: &Vec3) -> Mat3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Roll, pitch, yaw of a rotation matrix, inverse of [`rotation_from_rpy`].
///
/// yaw = atan2(R10, R00); then with M = Rz(−yaw)·R = Ry(pitch)·Rx(roll):
/// roll = atan2(−M12, M11), pitch = atan2(−M20, M00). Every step is well conditioned, including
/// at pitch = ±π/2 where yaw and roll are not individually determined (any returned pair
/// reproduces R).
pub fn rpy_from_rotation(r: &Mat3) -> Vec3 {
    let yaw = r[1][0].atan2(r[0][0]);
    let m = mat_mul(&rotation_from_rpy(&[0.0, 0.0, -yaw]), r);
    let roll = (-m[1][2]).atan2(m[1][1]);
    let pitch = (-m[2][0]).atan2(m[0][0]);
    [roll, pitch, yaw]
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues):
/// R = I + sin θ [a]× + (1 − cos θ) [a]×².
pub fn rotation_about_axis(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = *axis;
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

/// A rigid transform: a point p in the child frame is `rotation · p + translation` in the parent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Orientation of the child axes in the parent frame.
    pub rotation: Mat3,
    /// Origin of the child frame in the parent frame.
    pub translation: Vec3,
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: IDENTITY,
        translation: [0.0; 3],
    };

    /// The URDF `<origin xyz rpy>` transform.
    pub fn from_xyz_rpy(xyz: &Vec3, rpy: &Vec3) -> Pose {
        Pose {
            rotation: rotation_from_rpy(rpy),
            translation: *xyz,
        }
    }

    /// Composition self·other (first self, then other expressed in self's child frame).
    pub fn then(&self, other: &Pose) -> Pose {
        Pose {
            rotation: mat_mul(&self.rotation, &other.rotation),
            translation: add3(
                &mat_vec(&self.rotation, &other.translation),
                &self.translation,
            ),
        }
    }

    /// The point p (child frame) in the parent frame.
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        add3(&mat_vec(&self.rotation, p), &self.translation)
    }

    /// Translation and roll-pitch-yaw of this pose.
    pub fn to_xyz_rpy(&self) -> (Vec3, Vec3) {
        (self.translation, rpy_from_rotation(&self.rotation))
    }
}

/// Mass, centre of mass and inertia tensor about the centre of mass, all in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass [m].
    pub com: Vec3,
    /// Inertia tensor about the centre of mass [kg·m²] (entries I_xy = −∫xy dm, ...).
    pub inertia: Mat3,
}

impl MassProps {
    /// No mass at all.
    pub const ZERO: MassProps = MassProps {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };

    /// The same body seen from a frame in which this one has pose `pose`:
    /// c' = R c + p, I' = R I Rᵀ.
    pub fn transformed(&self, pose: &Pose) -> MassProps {
        let r = &pose.rotation;
        MassProps {
            mass: self.mass,
            com: pose.apply(&self.com),
            inertia: mat_mul(&mat_mul(r, &self.inertia), &transpose(r)),
        }
    }

    /// The composite of two bodies given in the same frame:
    /// m = m₁ + m₂, c = (m₁c₁ + m₂c₂)/m and, with dᵢ = cᵢ − c,
    /// I = Σ Iᵢ + mᵢ(|dᵢ|² E − dᵢdᵢᵀ) (parallel-axis theorem). With m = 0 the centre of mass is
    /// taken as the origin and the inertias are simply added.
    /// Merging with [`MassProps::ZERO`] returns the other operand unchanged (bit for bit).
    pub fn merged(&self, other: &MassProps) -> MassProps {
        if *other == MassProps::ZERO {
            return *self;
        }
        if *self == MassProps::ZERO {
            return *other;
        }
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 {
            [0, 1, 2].map(|k| (self.mass * self.com[k] + other.mass * other.com[k]) / mass)
        } else {
            [0.0; 3]
        };
        let mut inertia = [[0.0; 3]; 3];
        for part in [self, other] {
            let d = [0, 1, 2].map(|k| part.com[k] - com[k]);
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            for i in 0..3 {
                for j in 0..3 {
                    let shift = if i == j { d2 } else { 0.0 } - d[i] * d[j];
                    inertia[i][j] += part.inertia[i][j] + part.mass * shift;
                }
            }
        }
        MassProps { mass, com, inertia }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_diff(a: &Mat3, b: &Mat3) -> f64 {
        let mut m: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                m = m.max((a[i][j] - b[i][j]).abs());
            }
        }
        m
    }

    fn rx(t: f64) -> Mat3 {
        let (s, c) = t.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
    }
    fn ry(t: f64) -> Mat3 {
        let (s, c) = t.sin_cos();
        [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    }
    fn rz(t: f64) -> Mat3 {
        let (s, c) = t.sin_cos();
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn rpy_is_rz_ry_rx() {
        let rpy = [0.3, -1.1, 2.5];
        let expected = mat_mul(&mat_mul(&rz(rpy[2]), &ry(rpy[1])), &rx(rpy[0]));
        assert!(max_diff(&rotation_from_rpy(&rpy), &expected) < 1e-15);
    }

    #[test]
    fn rpy_round_trip_including_gimbal_lock() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let cases = [
            [0.3, -1.1, 2.5],
            [3.0, 0.2, -3.0],
            [0.7, half_pi, 0.4],
            [0.7, -half_pi, -2.0],
            [1.0, half_pi - 1e-9, 0.5],
            [0.0, std::f64::consts::PI, 0.0],
            [-half_pi, 0.0, 3.0],
        ];
        for rpy in cases {
            let r = rotation_from_rpy(&rpy);
            let back = rotation_from_rpy(&rpy_from_rotation(&r));
            assert!(
                max_diff(&r, &back) < 1e-15,
                "{rpy:?}: {}",
                max_diff(&r, &back)
            );
        }
    }

    #[test]
    fn rodrigues_matches_elementary_rotations() {
        let t = 0.83;
        assert!(max_diff(&rotation_about_axis(&[1.0, 0.0, 0.0], t), &rx(t)) < 1e-15);
        assert!(max_diff(&rotation_about_axis(&[0.0, 1.0, 0.0], t), &ry(t)) < 1e-15);
        assert!(max_diff(&rotation_about_axis(&[0.0, 0.0, -1.0], t), &rz(-t)) < 1e-15);
    }

    #[test]
    fn pose_composition_applies_inner_first() {
        let a = Pose::from_xyz_rpy(&[1.0, 2.0, 3.0], &[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let b = Pose::from_xyz_rpy(&[1.0, 0.0, 0.0], &[0.0, 0.0, 0.0]);
        // b's origin is 1 along a's x axis, which points along the parent's y axis.
        let p = a.then(&b).apply(&[0.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 3.0).abs() < 1e-15 && p[2] == 3.0);
    }

    #[test]
    fn two_point_masses_merge_into_a_dumbbell() {
        // Masses 1 and 3 at x = 0 and x = 4: centre at x = 3, I_yy = I_zz = 1·9 + 3·1 = 12.
        let a = MassProps {
            mass: 1.0,
            com: [0.0, 0.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let b = MassProps {
            mass: 3.0,
            com: [4.0, 0.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let m = a.merged(&b);
        assert_eq!(m.mass, 4.0);
        assert_eq!(m.com, [3.0, 0.0, 0.0]);
        assert_eq!(
            m.inertia,
            [[0.0, 0.0, 0.0], [0.0, 12.0, 0.0], [0.0, 0.0, 12.0]]
        );
    }

    #[test]
    fn off_axis_point_masses_give_products_of_inertia() {
        // Masses 2 at (1, 1, 0) and 2 at (−1, −1, 0): centre at the origin,
        // I = Σ m(|r|²E − r rᵀ) = 4·[[1, −1, 0], [−1, 1, 0], [0, 0, 2]].
        let a = MassProps {
            mass: 2.0,
            com: [1.0, 1.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let b = MassProps {
            mass: 2.0,
            com: [-1.0, -1.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let m = a.merged(&b);
        assert_eq!(m.com, [0.0, 0.0, 0.0]);
        assert_eq!(
            m.inertia,
            [[4.0, -4.0, 0.0], [-4.0, 4.0, 0.0], [0.0, 0.0, 8.0]]
        );
    }

    #[test]
    fn transformed_rotates_the_tensor() {
        // A rod along x (I = diag(0, 1, 1)) turned 90° about z lies along y: diag(1, 0, 1).
        let rod = MassProps {
            mass: 1.0,
            com: [1.0, 0.0, 0.0],
            inertia: [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        let pose = Pose::from_xyz_rpy(&[0.0, 0.0, 1.0], &[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let t = rod.transformed(&pose);
        let expected = [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(max_diff(&t.inertia, &expected) < 1e-15);
        assert!((t.com[0]).abs() < 1e-15 && (t.com[1] - 1.0).abs() < 1e-15 && t.com[2] == 1.0);
    }

    #[test]
    fn massless_merge_adds_inertia_and_puts_com_at_origin() {
        let a = MassProps {
            mass: 0.0,
            com: [5.0, 0.0, 0.0],
            inertia: [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        };
        let b = MassProps {
            mass: 0.0,
            com: [0.0, 3.0, 0.0],
            inertia: [[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.0]],
        };
        let m = a.merged(&b);
        assert_eq!(m.com, [0.0; 3]);
        assert_eq!(
            m.inertia,
            [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.0]]
        );
        // Merging with ZERO is exact.
        assert_eq!(a.merged(&MassProps::ZERO), a);
        assert_eq!(MassProps::ZERO.merged(&b), b);
    }
}
