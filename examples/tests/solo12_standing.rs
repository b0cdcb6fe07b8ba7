//! The solo12 standing example against the laws of statics, not against the code's own
//! construction: at every base offset of a short sweep the contact forces carry the weight
//! (Σ f = m g ẑ), their moment about the centre of mass vanishes (Σ (p_i − c) × f_i = 0), the feet
//! stay where they were put, the constrained forward dynamics under the torques holds the robot
//! still, and moving the base forward moves load from the hind to the front legs.

use nalgebra::Vector3;
use robodyn_examples::solo12::Solo12;
use robodyn_examples::solo12_standing::{G, feet_of, nominal, sweep};

#[test]
fn contact_forces_balance_gravity_about_the_centre_of_mass() {
    let robot = Solo12::default();
    let stance = nominal(&robot);
    let samples = sweep(&robot, &[-0.03, 0.0, 0.03]).expect("sweep");
    let weight = robot.total_mass() * G;
    assert!(weight > 10.0, "solo12 weighs about 2.5 kg: {weight}");
    for s in &samples {
        let f = &s.support.forces;
        let total: Vector3<f64> = f.iter().sum();
        assert!(
            (total - Vector3::new(0.0, 0.0, weight)).amax() < 1e-9 * weight,
            "offset {}: total force {total:?}",
            s.offset
        );
        let feet = feet_of(&robot, &s.q);
        let moment: Vector3<f64> = (0..4).map(|k| (feet[k] - s.com).cross(&f[k])).sum();
        assert!(
            moment.amax() < 1e-9 * weight,
            "offset {}: moment {moment:?}",
            s.offset
        );
        for (k, (now, then)) in feet.iter().zip(&stance.feet).enumerate() {
            assert!((now - then).amax() < 1e-10, "foot {k} moved");
        }
        assert!(s.support.acceleration < 1e-9, "{}", s.support.acceleration);
        assert!(
            s.support.force_gap < 1e-9 * weight,
            "{}",
            s.support.force_gap
        );
    }
    // forward: the front legs (FL, FR) carry more than the hind ones (HL, HR)
    let front = |s: &robodyn_examples::solo12_standing::Sample| {
        s.support.forces[0][2] + s.support.forces[1][2]
    };
    assert!(front(&samples[2]) > front(&samples[1]) && front(&samples[1]) > front(&samples[0]));
    assert!(front(&samples[2]) > 0.5 * weight);
}
