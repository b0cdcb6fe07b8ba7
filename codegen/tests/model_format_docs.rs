//! The annotated example of docs/model-format.md (`docs/example-arm.toml`) must load and derive,
//! and its dynamics must follow the conventions the document states. The reference here is
//! written from the document alone: forward kinematics from the DH, modified-DH and origin+axis
//! formulas, centres of mass and inertia tensors in link frames, rotors on the carrying link with
//! spin `r·θ`, then `M(q)` from the kinetic energy (Jacobians by central differences), `g(q)` as
//! the gradient of the potential energy, elastic forces `k(q − θm)` and friction on the actuated
//! coordinate. Every committed model must also still load.

use std::path::Path;

use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::expr::Number;
use robodyn_codegen::model::{self, Robot, Scalar};
use robodyn_codegen::numeric::Evaluator;

const EXAMPLE: &str = "../docs/example-arm.toml";

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

/// A rigid transform `x_parent = r x_child + p`.
#[derive(Clone, Copy)]
struct Tf {
    r: M3,
    p: V3,
}

fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}
fn mat_vec(a: &M3, v: &V3) -> V3 {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}
fn transpose(a: &M3) -> M3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Tf {
    fn id() -> Tf {
        Tf { r: I3, p: [0.0; 3] }
    }
    fn rot(r: M3) -> Tf {
        Tf { r, p: [0.0; 3] }
    }
    fn trans(p: V3) -> Tf {
        Tf { r: I3, p }
    }
    fn then(&self, o: &Tf) -> Tf {
        Tf {
            r: mat_mul(&self.r, &o.r),
            p: add(self.p, mat_vec(&self.r, &o.p)),
        }
    }
    fn point(&self, x: &V3) -> V3 {
        add(self.p, mat_vec(&self.r, x))
    }
}

fn rx(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}
fn ry(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}
fn rz(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}
/// URDF roll-pitch-yaw: `Rz(yaw) Ry(pitch) Rx(roll)`.
fn rpy(r: f64, p: f64, y: f64) -> M3 {
    mat_mul(&mat_mul(&rz(y), &ry(p)), &rx(r))
}

/// The example's nominal numbers, typed in from docs/example-arm.toml.
struct Arm {
    l2: f64,
    m: [f64; 4],
    iz4: f64,
    im: f64,
    k2: f64,
    k4: f64,
    fv2: f64,
    g0: f64,
    d1: f64,
    r: f64,
}

const ARM: Arm = Arm {
    l2: 0.3,
    m: [3.0, 2.0, 0.8, 0.4],
    iz4: 0.0008,
    im: 1.2e-4,
    k2: 800.0,
    k4: 50.0,
    fv2: 0.05,
    g0: 9.81,
    d1: 0.4,
    r: 100.0,
};

/// One rigid body of the reference: carried by link `link` (`None`: the base), with mass `m`,
/// centre `c` and inertia `i` (about the centre) in the link frame.
struct Body {
    link: Option<usize>,
    m: f64,
    c: V3,
    i: M3,
}

/// A rotor: on link `carrier` (`None`: the base) at the joint frame `frame` (in carrier link
/// coordinates; its z axis is the spin axis), spin = `ratio · q[coord]`.
struct Rotor {
    carrier: Option<usize>,
    frame: Tf,
    mass: f64,
    axial: f64,
    transverse: f64,
    ratio: f64,
    coord: usize,
}

fn sym(xx: f64, yy: f64, zz: f64, xy: f64, xz: f64, yz: f64) -> M3 {
    [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
}

/// Link frames `L_1..L_4` in the base, from the document's formulas.
fn link_frames(q: &[f64]) -> [Tf; 4] {
    let a = &ARM;
    let pi = std::f64::consts::PI;
    // q1: standard DH  Rz(theta + q) Tz(d) Tx(a) Rx(alpha), theta = 0, d = d1, a = 0, alpha = -pi/2
    let l1 = Tf::rot(rz(q[0]))
        .then(&Tf::trans([0.0, 0.0, a.d1]))
        .then(&Tf::rot(rx(-pi / 2.0)));
    // theta2: modified DH  Rx(alpha) Tx(a) Rz(theta + q) Tz(d), theta = -pi/2
    let l2 = l1.then(&Tf::rot(rz(-pi / 2.0 + q[1])));
    // slide: origin xyz = [l2, 0, 0], rpy = 0, moves q along the axis x
    let l3 = l2
        .then(&Tf::trans([a.l2, 0.0, 0.0]))
        .then(&Tf::trans([q[2], 0.0, 0.0]));
    // wrist: origin xyz = [0.05, 0, 0], rpy = [0, pi/2, 0], turns about z
    let l4 = l3
        .then(&Tf {
            r: rpy(0.0, pi / 2.0, 0.0),
            p: [0.05, 0.0, 0.0],
        })
        .then(&Tf::rot(rz(q[3])));
    [l1, l2, l3, l4]
}

fn bodies() -> Vec<Body> {
    let a = &ARM;
    let i2 = a.m[1] * a.l2 * a.l2 / 12.0;
    vec![
        Body {
            link: Some(0),
            m: a.m[0],
            c: [0.0, a.d1 / 2.0, 0.0],
            i: sym(0.045, 0.006, 0.045, 0.0, 0.0, 0.0),
        },
        Body {
            link: Some(1),
            m: a.m[1],
            c: [a.l2 / 2.0, 0.0, 0.0],
            i: sym(0.0003, i2, i2, 0.0002, -0.0001, 0.0005),
        },
        Body {
            link: Some(2),
            m: a.m[2],
            c: [-0.05, 0.0, 0.0],
            i: sym(0.0001, 0.0008, 0.0008, 0.0, 0.0, 0.0),
        },
        Body {
            link: Some(3),
            m: a.m[3],
            c: [0.0, 0.0, 0.01],
            i: sym(0.0, 0.0, a.iz4, 0.0, 0.0, 0.0),
        },
    ]
}

/// Rotors where the document puts them: the fixed part of each joint's transform, before the
/// joint motion, on the preceding link.
fn rotors() -> Vec<Rotor> {
    let a = &ARM;
    let pi = std::f64::consts::PI;
    vec![
        // joint 1 (standard DH): at the base frame, spinning about z0
        Rotor {
            carrier: None,
            frame: Tf::id(),
            mass: 0.5,
            axial: a.im,
            transverse: 0.0,
            ratio: a.r,
            coord: 0,
        },
        // joint 2 (modified DH, alpha = a = 0): at the origin of link frame 1, about z1;
        // elastic, so it spins with thetam2 (coordinate 4)
        Rotor {
            carrier: Some(0),
            frame: Tf::rot(rz(-pi / 2.0)),
            mass: 0.6,
            axial: a.im,
            transverse: 0.00008,
            ratio: a.r,
            coord: 4,
        },
        // joint 3 (origin + axis x): at the joint origin, spin axis along x of link frame 2
        Rotor {
            carrier: Some(1),
            frame: Tf {
                r: ry(pi / 2.0), // any rotation taking z to x
                p: [a.l2, 0.0, 0.0],
            },
            mass: 0.3,
            axial: 0.00002,
            transverse: 0.0,
            ratio: 2.0 * pi / 0.005,
            coord: 2,
        },
        // joint 4 (origin, rpy pitch pi/2): at the joint origin on link 3, about the joint z;
        // elastic: spins with wrist_m (coordinate 5)
        Rotor {
            carrier: Some(2),
            frame: Tf {
                r: rpy(0.0, pi / 2.0, 0.0),
                p: [0.05, 0.0, 0.0],
            },
            mass: 0.0,
            axial: a.im,
            transverse: 0.0,
            ratio: 50.0,
            coord: 5,
        },
    ]
}

fn frame_of(link: Option<usize>, q: &[f64]) -> Tf {
    match link {
        None => Tf::id(),
        Some(j) => link_frames(q)[j],
    }
}

const NQ: usize = 6;
const H: f64 = 1e-6;

/// Central-difference Jacobian (3 × NQ, column-major as `[col][row]`) of a point function.
fn point_jacobian(f: &dyn Fn(&[f64]) -> V3, q: &[f64]) -> Vec<V3> {
    (0..NQ)
        .map(|i| {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[i] += H;
            qm[i] -= H;
            let (a, b) = (f(&qp), f(&qm));
            [0, 1, 2].map(|k| (a[k] - b[k]) / (2.0 * H))
        })
        .collect()
}

/// Angular-velocity Jacobian of a frame: column i is vee(dR/dq_i · Rᵀ).
fn angular_jacobian(f: &dyn Fn(&[f64]) -> M3, q: &[f64]) -> Vec<V3> {
    let r = f(q);
    (0..NQ)
        .map(|i| {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[i] += H;
            qm[i] -= H;
            let (a, b) = (f(&qp), f(&qm));
            let dr: M3 = [0, 1, 2].map(|x| [0, 1, 2].map(|y| (a[x][y] - b[x][y]) / (2.0 * H)));
            let w = mat_mul(&dr, &transpose(&r));
            [w[2][1], w[0][2], w[1][0]]
        })
        .collect()
}

/// `Σ Jᵢᵀ A Jⱼ` added into `m`.
fn add_quadratic(m: &mut [Vec<f64>], j: &[V3], a: &M3) {
    for (r, jr) in j.iter().enumerate() {
        let ajr = mat_vec(a, jr);
        for (c, jc) in j.iter().enumerate() {
            m[r][c] += dot(jc, &ajr);
        }
    }
}

/// The reference inertia matrix from the kinetic energy.
fn reference_mass_matrix(q: &[f64]) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; NQ]; NQ];
    for b in bodies() {
        let c = b.c;
        let link = b.link;
        let jv = point_jacobian(&|q| frame_of(link, q).point(&c), q);
        add_quadratic(
            &mut m,
            &jv,
            &[[b.m, 0.0, 0.0], [0.0, b.m, 0.0], [0.0, 0.0, b.m]],
        );
        let jw = angular_jacobian(&|q| frame_of(link, q).r, q);
        let r = frame_of(link, q).r;
        let iw = mat_mul(&mat_mul(&r, &b.i), &transpose(&r));
        add_quadratic(&mut m, &jw, &iw);
    }
    for rt in rotors() {
        let frame = rt.frame;
        let carrier = rt.carrier;
        let at = move |q: &[f64]| frame_of(carrier, q).then(&frame);
        let jv = point_jacobian(&|q| at(q).p, q);
        let mm = rt.mass;
        add_quadratic(
            &mut m,
            &jv,
            &[[mm, 0.0, 0.0], [0.0, mm, 0.0], [0.0, 0.0, mm]],
        );
        // rotor angular velocity: carrier's, plus ratio · (spin coordinate rate) about the axis
        let mut jw = angular_jacobian(&|q| frame_of(carrier, q).r, q);
        let t = at(q);
        let axis = [t.r[0][2], t.r[1][2], t.r[2][2]];
        for k in 0..3 {
            jw[rt.coord][k] += rt.ratio * axis[k];
        }
        // balanced, symmetric rotor: I = transverse·1 + (axial − transverse)·a aᵀ
        let iw: M3 = [0, 1, 2].map(|x| {
            [0, 1, 2].map(|y| {
                let e = if x == y { rt.transverse } else { 0.0 };
                e + (rt.axial - rt.transverse) * axis[x] * axis[y]
            })
        });
        add_quadratic(&mut m, &jw, &iw);
    }
    m
}

/// Potential energy of gravity: `U = −Σ m g·p` with `g = (0, 0, −g0)`.
fn potential(q: &[f64]) -> f64 {
    let g = [0.0, 0.0, -ARM.g0];
    let mut u = 0.0;
    for b in bodies() {
        u -= b.m * dot(&g, &frame_of(b.link, q).point(&b.c));
    }
    for rt in rotors() {
        u -= rt.mass * dot(&g, &frame_of(rt.carrier, q).then(&rt.frame).p);
    }
    u
}

fn states() -> Vec<Vec<f64>> {
    // a fixed, irregular set of configurations (no symmetry to hide sign errors)
    vec![
        vec![0.3, -0.7, 0.05, 1.1, -0.68, 1.2],
        vec![-1.9, 1.4, 0.12, -2.5, 1.37, -2.4],
        vec![2.6, 0.2, 0.0, 0.4, 0.25, 0.3],
    ]
}

fn load_example() -> Robot {
    model::load(Path::new(EXAMPLE)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn example_resolves_as_documented() {
    let robot = load_example();
    assert_eq!(robot.name, "example_arm");
    assert_eq!(
        robot.coordinate_names(),
        ["q1", "theta2", "slide", "wrist", "thetam2", "wrist_m"]
    );
    let names: Vec<&str> = robot.symbols.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["l2", "m1", "m2", "m3", "m4", "Iz4", "Im", "k2", "k4", "fv2"]
    );
    assert_eq!(robot.symbols[2].nominal, Some(2.0));
    assert_eq!(
        robot.symbols[0].doc.as_deref(),
        Some("length of link 2 (shoulder to slide) [m]")
    );
    // decimals are exact rationals: ixy = 0.0002 is 1/5000, not the nearest double
    let ixy = &robot.joints[1].link.inertia[3];
    assert_eq!(*ixy, Scalar::Num(Number::ratio(1, 5000)));
    assert_eq!(robot.joints[0].limits.upper, Some(std::f64::consts::PI));
    assert_eq!(robot.joints[2].limits.acceleration, Some(1.0));
    assert_eq!(robot.frames.len(), 2);
    assert_eq!(robot.frames[0].parent, Some(3));
    assert_eq!(robot.frames[1].parent, None);
    assert!(!robot.simplified_rotors);
}

#[test]
fn example_dynamics_follow_the_documented_conventions() {
    let robot = load_example();
    let d = Derivation::new(&robot).unwrap_or_else(|e| panic!("{e}"));
    let params = robot
        .nominal_values()
        .expect("every parameter has a nominal value");
    let ev = Evaluator::new(&d, params);
    let zero = vec![0.0; NQ];
    for q in states() {
        // M(q) from the kinetic energy
        let m = ev.mass_matrix(&q);
        let m_ref = reference_mass_matrix(&q);
        for i in 0..NQ {
            for j in 0..NQ {
                assert!(
                    (m[i][j] - m_ref[i][j]).abs() < 1e-6,
                    "M[{i}][{j}] at {q:?}: {} vs reference {}",
                    m[i][j],
                    m_ref[i][j]
                );
            }
        }
        // g(q) = ∂U/∂q
        let g = ev.gravity(&q);
        for i in 0..NQ {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += H;
            qm[i] -= H;
            let dudq = (potential(&qp) - potential(&qm)) / (2.0 * H);
            assert!(
                (g[i] - dudq).abs() < 1e-6,
                "g[{i}] at {q:?}: {} vs dU/dq {dudq}",
                g[i]
            );
        }
        // elastic forces: +k(θ − θm) on the link row, −k(θ − θm) on the motor row
        let tau0 = ev.inverse_dynamics(&q, &zero, &zero);
        let e2 = ARM.k2 * (q[1] - q[4]);
        let e4 = ARM.k4 * (q[3] - q[5]);
        let expected = [0.0, e2, 0.0, e4, -e2, -e4];
        for i in 0..NQ {
            let got = tau0[i] - g[i];
            assert!(
                (got - expected[i]).abs() < 1e-9,
                "elastic force {i} at {q:?}: {got} vs {}",
                expected[i]
            );
        }
        // friction: odd in the velocities, on the actuated coordinate (q1 itself; thetam2 for
        // the elastic shoulder); Coriolis terms are even and cancel in τ(q̇) − τ(−q̇)
        let qd = [0.7, -0.4, 0.1, 0.9, 1.3, -0.2];
        let qd_neg: Vec<f64> = qd.iter().map(|v| -v).collect();
        let tp = ev.inverse_dynamics(&q, &qd, &zero);
        let tm = ev.inverse_dynamics(&q, &qd_neg, &zero);
        let friction = [
            0.1 * qd[0] + 0.5 * qd[0].signum(),
            0.0,
            0.0,
            0.0,
            ARM.fv2 * qd[4],
            0.0,
        ];
        for i in 0..NQ {
            let got = (tp[i] - tm[i]) / 2.0;
            assert!(
                (got - friction[i]).abs() < 1e-9,
                "friction {i} at {q:?}: {got} vs {}",
                friction[i]
            );
        }
    }
}

#[test]
fn every_committed_model_loads() {
    let mut n = 0;
    for e in std::fs::read_dir("../models").expect("models/ exists") {
        let p = e.expect("directory entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            model::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 3, "found only {n} models");
}

#[test]
fn the_document_shows_the_example_verbatim() {
    let doc = std::fs::read_to_string("../docs/model-format.md").expect("docs/model-format.md");
    let file = std::fs::read_to_string(EXAMPLE).expect("docs/example-arm.toml");
    let begin = "<!-- example-arm.toml begin -->\n```toml\n";
    let end = "```\n<!-- example-arm.toml end -->";
    let start = doc.find(begin).expect("begin marker") + begin.len();
    let stop = doc[start..].find(end).expect("end marker") + start;
    assert_eq!(
        &doc[start..stop],
        file,
        "docs/model-format.md must show docs/example-arm.toml verbatim"
    );
}

#[test]
fn the_document_quotes_a_real_report() {
    let doc = std::fs::read_to_string("../docs/model-format.md").expect("docs/model-format.md");
    let report = std::fs::read_to_string("tests/invalid/undefined_parameter.stderr")
        .expect("expected report");
    assert!(
        doc.contains(&format!("```text\n{report}```")),
        "the sample report in docs/model-format.md must be tests/invalid/undefined_parameter.stderr"
    );
}
