//! Model-specific expectations for the test-only models of `tests/models/` and the PUMA 560:
//! the block structure of the simplified elastic-joint model, and the reference base-parameter
//! counts (planar nR: 3n with gravity in the plane, 3n − 2 with gravity along the joint axes;
//! PUMA 560 with generic inertial parameters: 36 with gravity, 34 for the inertial term, and with
//! one rotor inertia per joint 40 and 38).
//! That these counts are the numerical ranks of the standard regressor is checked for every
//! model by `base_parameters`.

use robodyn::model::MassMatrix;
use robodyn_tests::compare::svec;
use robodyn_tests::oracle::load_robot;
use robodyn_tests::sampling::{draw_parameters, draw_state, rng};
use robodyn_tests::{
    GeneratedModel, planar_2r_elastic, planar_2r_elastic_simplified, planar_3r_gravity_in_plane,
    planar_3r_gravity_normal, puma560, puma560_motors,
};

#[test]
fn simplified_rotors_give_a_block_diagonal_inertia_matrix() {
    use planar_2r_elastic::Planar2rElastic as C;
    use planar_2r_elastic_simplified::{P, P_INERTIAL, Planar2rElasticSimplified as S};
    let robot = load_robot(<S as GeneratedModel<4, P, P_INERTIAL>>::MODEL_FILE);
    let mut rng = rng(14);
    for _ in 0..100 {
        let v = draw_parameters(&robot, &mut rng);
        let s = draw_state(&robot, &mut rng);
        let q = svec::<4>(&s.q);
        let m = <S as GeneratedModel<4, P, P_INERTIAL>>::from_values(&v).mass_matrix(&q);
        let im = |n: &str| {
            v[planar_2r_elastic_simplified::PARAMETERS
                .iter()
                .position(|x| *x == n)
                .unwrap_or(usize::MAX)]
        };
        // link block (0..2) and motor block (2..4) do not couple; the motor block is diag(Im1, Im2)
        for i in 0..2 {
            for j in 2..4 {
                assert_eq!(
                    m[(i, j)],
                    0.0,
                    "M{}{} = {} at q = {:?}",
                    i + 1,
                    j + 1,
                    m[(i, j)],
                    s.q
                );
                assert_eq!(
                    m[(j, i)],
                    0.0,
                    "M{}{} = {} at q = {:?}",
                    j + 1,
                    i + 1,
                    m[(j, i)],
                    s.q
                );
            }
        }
        assert_eq!(m[(2, 3)], 0.0);
        assert_eq!(m[(3, 2)], 0.0);
        assert!((m[(2, 2)] - im("Im1")).abs() <= 1e-15 * im("Im1"));
        assert!((m[(3, 3)] - im("Im2")).abs() <= 1e-15 * im("Im2"));
        // the complete model keeps M14 = M41 = Im2 (rotor 2 is carried by link 1)
        let mc = <C as GeneratedModel<
            4,
            { planar_2r_elastic::P },
            { planar_2r_elastic::P_INERTIAL },
        >>::from_values(&v)
        .mass_matrix(&q);
        assert!(
            (mc[(0, 3)] - im("Im2")).abs() <= 1e-15 * im("Im2"),
            "complete model M14 = {}",
            mc[(0, 3)]
        );
        assert!((mc[(3, 0)] - im("Im2")).abs() <= 1e-15 * im("Im2"));
        // the link blocks differ only by rotor 2's spin inertia seen by link 1 (½ Im2 θ̇1² in the
        // complete model's ½ Im2 (θ̇1 + θ̇m2)²)
        for i in 0..2 {
            for j in 0..2 {
                let expected = if (i, j) == (0, 0) { im("Im2") } else { 0.0 };
                let scale = (mc[(i, i)] * mc[(j, j)]).sqrt();
                assert!(
                    (mc[(i, j)] - m[(i, j)] - expected).abs() <= 1e-14 * scale,
                    "link block ({i},{j})"
                );
            }
        }
    }
    assert_eq!(
        <S as MassMatrix<4>>::COORDINATES,
        ["theta1", "theta2", "thetam1", "thetam2"]
    );
}

#[test]
fn planar_3r_base_parameter_counts() {
    let n = 3;
    assert_eq!(
        planar_3r_gravity_in_plane::P,
        3 * n,
        "gravity in the plane: 3n"
    );
    assert_eq!(
        planar_3r_gravity_normal::P,
        3 * n - 2,
        "gravity along the joint axes: 3n - 2"
    );
    assert_eq!(planar_3r_gravity_in_plane::P_INERTIAL, 3 * n - 2);
    assert_eq!(planar_3r_gravity_normal::P_INERTIAL, 3 * n - 2);
}

#[test]
fn puma560_base_parameter_counts() {
    assert_eq!(puma560::NQ, 6);
    assert_eq!(
        puma560::PARAMETERS.len(),
        60,
        "ten generic symbolic inertial parameters per link"
    );
    assert_eq!(
        puma560::P,
        36,
        "PUMA 560 with gravity, generic inertial parameters"
    );
    assert_eq!(
        puma560::P_INERTIAL,
        34,
        "PUMA 560 inertial term (gravity off)"
    );
}

#[test]
fn puma560_with_motors_base_parameter_counts() {
    assert_eq!(puma560_motors::NQ, 6, "rigid joints: no motor coordinates");
    assert_eq!(
        puma560_motors::P,
        40,
        "PUMA 560 with rotor inertias, gravity on"
    );
    assert_eq!(
        puma560_motors::P_INERTIAL,
        38,
        "PUMA 560 with rotor inertias, inertial term"
    );
}
