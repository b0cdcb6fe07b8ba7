//! The seed's Exercise 1 (Robotics II, 11 July 2018): the planar 2R arm with elastic joints and
//! motors on the joint axes, coordinates `q = (θ1, θ2, θm1, θm2)`, no gear reduction.
//!
//! - `M(q)` of `planar_2r_elastic` equals the Hessian of the kinetic energy written here from the
//!   planar geometry: centres of mass `p_c1 = dc1 (c1, s1)`, `p_c2 = l1 (c1, s1) + dc2 (c12, s12)`,
//!   rotor 1 fixed at the base origin, rotor 2 at `l1 (c1, s1)`; link angular rates `θ̇1`,
//!   `θ̇1 + θ̇2`; rotor angular rates `θ̇m1` and `θ̇1 + θ̇m2` (rotor 2 is carried by link 1), or
//!   `θ̇m2` alone under the simplifying assumption (1) (`planar_2r_elastic_simplified`). The
//!   Hessian of a quadratic form is exact by polarization; tolerance 1e-12 relative to
//!   `sqrt(M_ii M_jj)` (round-off).
//! - `P_INERTIAL = 5`, and the generated inertial coefficients span the same space as the seed's
//!   `a1 … a5` with `a1 = I1 + m1 dc1² + I2 + m2 dc2² + m2 l1² + Im2 + mm2 l1²` (the printed
//!   solution omits `m2 dc2²`): over random inertial draws at fixed `l1`, the rows of both
//!   coefficient sets are related by one invertible linear map (equal ranks 5 of each set and of
//!   both together). The printed `a1` is checked to fail this, so the check discriminates.

use nalgebra::{DMatrix, Vector2};
use robodyn_tests::compare::{assert_inertia_close, dmat, svec};
use robodyn_tests::oracle::load_robot;
use robodyn_tests::rank::numerical_rank;
use robodyn_tests::sampling::{draw_parameters, draw_parameters_keeping, draw_state, rng};
use robodyn_tests::{
    GeneratedModel, planar_2r_elastic as full, planar_2r_elastic_simplified as simplified,
};

/// The seed's parameters, by name, from a parameter vector in model-file order.
struct Seed {
    l1: f64,
    dc1: f64,
    dc2: f64,
    m1: f64,
    m2: f64,
    i1: f64,
    i2: f64,
    mm2: f64,
    im1: f64,
    im2: f64,
}

impl Seed {
    fn new(names: &[&str], v: &[f64]) -> Self {
        let get = |n: &str| {
            v[names
                .iter()
                .position(|x| *x == n)
                .unwrap_or_else(|| panic!("no parameter {n}"))]
        };
        Seed {
            l1: get("l1"),
            dc1: get("dc1"),
            dc2: get("dc2"),
            m1: get("m1"),
            m2: get("m2"),
            i1: get("I1"),
            i2: get("I2"),
            mm2: get("mm2"),
            im1: get("Im1"),
            im2: get("Im2"),
        }
    }

    /// Kinetic energy from the planar geometry.
    fn kinetic_energy(&self, q: &[f64], qd: &[f64], simplified: bool) -> f64 {
        let (t1, t2) = (q[0], q[1]);
        let (d1, d2, dm1, dm2) = (qd[0], qd[1], qd[2], qd[3]);
        let n1 = Vector2::new(-t1.sin(), t1.cos());
        let n12 = Vector2::new(-(t1 + t2).sin(), (t1 + t2).cos());
        // velocities: d/dt of dc1 u1, l1 u1 + dc2 u12, l1 u1
        let v_c1 = n1 * (self.dc1 * d1);
        let v_c2 = n1 * (self.l1 * d1) + n12 * (self.dc2 * (d1 + d2));
        let v_r2 = n1 * (self.l1 * d1);
        let link = 0.5 * self.m1 * v_c1.norm_squared()
            + 0.5 * self.i1 * d1 * d1
            + 0.5 * self.m2 * v_c2.norm_squared()
            + 0.5 * self.i2 * (d1 + d2).powi(2);
        let rotor2_rate = if simplified { dm2 } else { d1 + dm2 };
        let rotors = 0.5 * self.im1 * dm1 * dm1
            + 0.5 * self.mm2 * v_r2.norm_squared()
            + 0.5 * self.im2 * rotor2_rate.powi(2);
        link + rotors
    }

    /// `M_ii = 2 T(e_i)`, `M_ij = T(e_i + e_j) − T(e_i) − T(e_j)`.
    fn hessian(&self, q: &[f64], simplified: bool) -> DMatrix<f64> {
        let t = |v: &[f64]| self.kinetic_energy(q, v, simplified);
        let e = |i: usize| {
            let mut v = [0.0; 4];
            v[i] = 1.0;
            v
        };
        DMatrix::from_fn(4, 4, |i, j| {
            if i == j {
                2.0 * t(&e(i))
            } else {
                let mut v = e(i);
                v[j] = 1.0;
                t(&v) - t(&e(i)) - t(&e(j))
            }
        })
    }

    /// The seed's coefficients with the correct `a1` (or the printed one).
    fn coefficients(&self, printed: bool) -> [f64; 5] {
        let a3 = self.i2 + self.m2 * self.dc2 * self.dc2;
        let a1 = self.i1
            + self.m1 * self.dc1 * self.dc1
            + a3
            + self.m2 * self.l1 * self.l1
            + self.im2
            + self.mm2 * self.l1 * self.l1
            - if printed {
                self.m2 * self.dc2 * self.dc2
            } else {
                0.0
            };
        [a1, self.m2 * self.l1 * self.dc2, a3, self.im1, self.im2]
    }
}

fn hessian_matches<R: GeneratedModel<4, P, PM>, const P: usize, const PM: usize>(simplified: bool) {
    let robot = load_robot(R::MODEL_FILE);
    let mut rng = rng(20_180_711);
    for trial in 0..50 {
        let v = draw_parameters(&robot, &mut rng);
        let seed = Seed::new(&full::PARAMETERS, &v);
        let s = draw_state(&robot, &mut rng);
        let m = dmat(&R::from_values(&v).mass_matrix(&svec::<4>(&s.q)));
        let h = seed.hessian(&s.q, simplified);
        assert_inertia_close(
            "M vs planar kinetic-energy Hessian",
            &m,
            &h,
            1e-12,
            &format!("{} trial {trial}, q = {:?}, params = {v:?}", R::NAME, s.q),
        );
    }
}

#[test]
fn mass_matrix_is_the_hessian_of_the_planar_kinetic_energy() {
    hessian_matches::<full::Planar2rElastic, { full::P }, { full::P_INERTIAL }>(false);
    assert_eq!(full::PARAMETERS, simplified::PARAMETERS);
    hessian_matches::<
        simplified::Planar2rElasticSimplified,
        { simplified::P },
        { simplified::P_INERTIAL },
    >(true);
}

#[test]
fn five_inertial_coefficients_spanning_the_seed_coefficients() {
    assert_eq!(full::P_INERTIAL, 5);
    assert_eq!(simplified::P_INERTIAL, 5);
    let robot =
        load_robot(<full::Planar2rElastic as GeneratedModel<4, { full::P }, 5>>::MODEL_FILE);
    let mut rng = rng(5);
    let base = draw_parameters(&robot, &mut rng);
    // fixed l1 (and the other geometry); every inertial parameter, dc1 and dc2 redrawn
    let keep: Vec<bool> = full::PARAMETERS
        .iter()
        .map(|n| matches!(*n, "l1" | "l2"))
        .collect();
    let draws = 12;
    let (mut gen_rows, mut seed_rows, mut printed_rows) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..draws {
        let v = draw_parameters_keeping(&robot, &mut rng, Some((&keep, &base)));
        let seed = Seed::new(&full::PARAMETERS, &v);
        let r = <full::Planar2rElastic as GeneratedModel<4, { full::P }, 5>>::from_values(&v);
        gen_rows.push(r.inertial_coefficients().as_slice().to_vec());
        seed_rows.push(seed.coefficients(false).to_vec());
        printed_rows.push(seed.coefficients(true).to_vec());
    }
    let rows = |sets: &[&Vec<Vec<f64>>]| {
        let cols: usize = sets.iter().map(|s| s[0].len()).sum();
        DMatrix::from_fn(draws, cols, |i, j| {
            let mut j = j;
            for s in sets {
                if j < s[i].len() {
                    return s[i][j];
                }
                j -= s[i].len();
            }
            unreachable!()
        })
    };
    let rank = |m: DMatrix<f64>| numerical_rank(&m, 1e-12, 1e-9).rank;
    assert_eq!(
        rank(rows(&[&gen_rows])),
        5,
        "generated coefficients vary independently"
    );
    assert_eq!(
        rank(rows(&[&seed_rows])),
        5,
        "seed coefficients vary independently"
    );
    assert_eq!(
        rank(rows(&[&gen_rows, &seed_rows])),
        5,
        "generated and seed coefficients span the same space"
    );
    assert_eq!(
        rank(rows(&[&gen_rows, &printed_rows])),
        6,
        "the printed a1 (without m2 dc2^2) is not in the span"
    );
}
