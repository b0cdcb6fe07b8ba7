//! The oracle on kinematic trees (joints with a `parent` key), by checks that can fail if any part
//! of it still assumed a serial chain. Nothing here uses generated code (the generated trees are
//! compared with this oracle by the generic tests and with Pinocchio in `pinocchio_trees.rs`):
//! the models are written as model-file text and read with `robodyn_codegen::model::parse_str`.
//!
//! The tree: a yaw joint and a prismatic trunk on the base, three branches off the trunk (A:
//! elastic revolute then a modified-DH revolute; B: elastic prismatic then a standard-DH
//! revolute; C: a revolute without motor then a geared revolute), and a second root joint on the
//! base, numbered breadth-first so that no branch is contiguous. Origins, axes, centres of mass and
//! inertia tensors are generic (no zero, right angle or aligned axis), motors have every key, and
//! named frames sit on the base, the trunk and each branch's last link.
//!
//! Checks:
//! - body by body: `M(q)`, the body forces `M q̈ + c + g`, the kinetic and the gravitational
//!   energy of the tree are the sums over its bodies of the same quantities of serial chains, one
//!   per body, built from the base-to-body path with every other body removed (a rotor of joint k
//!   rides on k's parent link: its chain is the path to k with only k's motor), embedded in the
//!   tree's coordinates; measured bitwise equal, checked at 1e-14;
//! - structural zeros: `M_ab` is an exact zero whenever no body moves with both coordinates
//!   (from the parent links alone, `MultibodyModel::may_couple`) and non-zero otherwise; the
//!   Jacobian columns of links, rotors and named frames are exact zeros for the coordinates that
//!   do not move them and non-zero for those that do;
//! - a chain written with `parent` keys is bitwise the chain without them, and renumbering the
//!   tree (another order with every parent first) permutes every result (1e-14);
//! - the self-checks of every model (`oracle::checks`: M from the energy against Newton–Euler,
//!   g against the gradient of the potential, Newton–Euler against Lagrange's equations from
//!   finite differences of the kinetic energy, `Y_std π_std = τ` and the inertial columns against
//!   `M q̈`) on the tree, complete and simplified rotors, with friction;
//! - power balance: along the motion under a random torque (forward dynamics from the oracle's
//!   `M` and inverse dynamics), `d(T + U)/dt = q̇ᵀ τ` (see `energy_changes_at_the_input_power`
//!   for the tolerance);
//! - named frames: Jacobians and drift against finite differences of the frame poses.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use robodyn_codegen::model::{JointKind, Robot, parse_str};
use robodyn_tests::finite_difference::derivative;
use robodyn_tests::oracle::Oracle;
use robodyn_tests::oracle::checks::{SelfCheckErrors, self_check};
use robodyn_tests::sampling::{State, draw_state, rng};

/// One joint of a test model, as model-file text.
#[derive(Clone, Copy)]
struct Spec {
    name: &'static str,
    /// `None`: the base.
    parent: Option<&'static str>,
    kind: &'static str,
    /// The geometry keys (`origin` with `axis`, `dh` or `mdh`).
    geometry: &'static str,
    link: &'static str,
    motor: Option<&'static str>,
    stiffness: Option<&'static str>,
    friction: Option<&'static str>,
}

/// The tree (see the module documentation), in its file order.
const TREE: [Spec; 9] = [
    Spec {
        name: "yaw",
        parent: None,
        kind: "revolute",
        geometry: "origin = { xyz = [0.03, -0.02, 0.11], rpy = [0.07, -0.05, 0.3] }\naxis = [0.1, -0.15, 0.98]",
        link: "{ mass = 3.1, com = [0.02, 0.015, 0.07], inertia = { ixx = 0.031, iyy = 0.027, izz = 0.019, ixy = 0.0012, ixz = -0.0021, iyz = 0.0009 } }",
        motor: Some("{ mass = 0.6, inertia = 3.1e-5, transverse_inertia = 1.7e-5, ratio = 40 }"),
        stiffness: None,
        friction: Some("{ viscous = 0.3, coulomb = 0.2 }"),
    },
    Spec {
        name: "trunk",
        parent: Some("yaw"),
        kind: "prismatic",
        geometry: "origin = { xyz = [0.05, 0.02, 0.2], rpy = [0.2, 0.1, -0.4] }\naxis = [0.2, 0.1, 0.97]",
        link: "{ mass = 2.4, com = [-0.03, 0.04, 0.12], inertia = { ixx = 0.045, iyy = 0.038, izz = 0.022, ixy = -0.0017, ixz = 0.0024, iyz = -0.0011 } }",
        motor: Some(
            "{ mass = 0.35, inertia = 1.2e-5, transverse_inertia = 0.8e-5, ratio = \"2*pi/0.01\" }",
        ),
        stiffness: None,
        friction: None,
    },
    Spec {
        name: "a1",
        parent: Some("trunk"),
        kind: "revolute",
        geometry: "origin = { xyz = [0.11, 0.07, 0.25], rpy = [0.6, -0.3, 0.2] }\naxis = [0.3, 0.9, 0.2]",
        link: "{ mass = 1.7, com = [0.12, 0.01, -0.03], inertia = { ixx = 0.012, iyy = 0.021, izz = 0.017, ixy = 0.0008, ixz = -0.0013, iyz = 0.0006 } }",
        motor: Some("{ mass = 0.42, inertia = 2.2e-5, transverse_inertia = 1.3e-5, ratio = 30 }"),
        stiffness: Some("600"),
        friction: Some("{ viscous = 0.05 }"),
    },
    Spec {
        name: "b1",
        parent: Some("trunk"),
        kind: "prismatic",
        geometry: "origin = { xyz = [-0.09, 0.12, 0.18], rpy = [-0.5, 0.4, 1.1] }\naxis = [0.8, -0.3, 0.5]",
        link: "{ mass = 1.2, com = [0.05, -0.06, 0.02], inertia = { ixx = 0.009, iyy = 0.011, izz = 0.014, ixy = -0.0007, ixz = 0.0009, iyz = 0.0012 } }",
        motor: Some(
            "{ mass = 0.3, inertia = 0.9e-5, transverse_inertia = 0.6e-5, ratio = \"2*pi/0.005\" }",
        ),
        stiffness: Some("9000"),
        friction: None,
    },
    Spec {
        name: "c1",
        parent: Some("trunk"),
        kind: "revolute",
        geometry: "origin = { xyz = [0.02, -0.13, 0.21], rpy = [1.2, 0.3, -0.7] }\naxis = [-0.4, 0.2, 0.9]",
        link: "{ mass = 0.9, com = [0.08, 0.03, 0.01], inertia = { ixx = 0.004, iyy = 0.007, izz = 0.006, ixy = 0.0004, ixz = 0.0003, iyz = -0.0005 } }",
        motor: None,
        stiffness: None,
        friction: None,
    },
    Spec {
        name: "a2",
        parent: Some("a1"),
        kind: "revolute",
        geometry: "mdh = { a = 0.24, alpha = -0.9, d = 0.04, theta = 0.2 }",
        link: "{ mass = 1.1, com = [0.1, -0.02, 0.03], inertia = { ixx = 0.006, iyy = 0.009, izz = 0.008, ixy = -0.0006, ixz = 0.0004, iyz = 0.0007 } }",
        motor: Some("{ mass = 0.25, inertia = 1.1e-5, transverse_inertia = 0.7e-5, ratio = 20 }"),
        stiffness: None,
        friction: None,
    },
    Spec {
        name: "b2",
        parent: Some("b1"),
        kind: "revolute",
        geometry: "dh = { a = 0.15, alpha = 0.7, d = 0.05, theta = 0.3 }",
        link: "{ mass = 0.8, com = [-0.07, 0.02, 0.015], inertia = { ixx = 0.003, iyy = 0.005, izz = 0.0045, ixy = 0.0003, ixz = -0.0004, iyz = 0.0002 } }",
        motor: Some("{ mass = 0.2, inertia = 0.8e-5, transverse_inertia = 0.5e-5, ratio = 25 }"),
        stiffness: None,
        friction: Some("{ coulomb = 0.1 }"),
    },
    Spec {
        name: "c2",
        parent: Some("c1"),
        kind: "revolute",
        geometry: "origin = { xyz = [0.16, 0.02, -0.03], rpy = [-0.3, 0.8, 0.25] }\naxis = [0.5, 0.5, 0.7]",
        link: "{ mass = 0.6, com = [0.05, 0.01, 0.02], inertia = { ixx = 0.002, iyy = 0.0025, izz = 0.003, ixy = -0.0002, ixz = 0.0001, iyz = 0.0003 } }",
        motor: Some("{ mass = 0.18, inertia = 0.6e-5, transverse_inertia = 0.4e-5, ratio = 15 }"),
        stiffness: None,
        friction: None,
    },
    Spec {
        name: "side",
        parent: None,
        kind: "revolute",
        geometry: "origin = { xyz = [-0.2, 0.15, 0.05], rpy = [0.4, -0.6, 0.9] }\naxis = [0.6, -0.7, 0.4]",
        link: "{ mass = 1.4, com = [0.09, -0.04, 0.06], inertia = { ixx = 0.011, iyy = 0.008, izz = 0.013, ixy = 0.0009, ixz = -0.0006, iyz = 0.0008 } }",
        motor: Some("{ mass = 0.28, inertia = 1.4e-5, transverse_inertia = 0.9e-5, ratio = 35 }"),
        stiffness: None,
        friction: None,
    },
];

/// Named frames: (name, parent joint or `base`, xyz, rpy).
const FRAMES: [(&str, &str, [f64; 3], [f64; 3]); 6] = [
    ("fixed", "base", [0.3, -0.1, 0.02], [0.1, 0.2, -0.3]),
    ("hub", "trunk", [0.01, 0.05, 0.3], [-0.2, 0.5, 0.1]),
    ("tool_a", "a2", [0.12, -0.03, 0.05], [0.3, -0.1, 0.6]),
    ("tool_b", "b2", [0.08, 0.04, -0.02], [-0.7, 0.2, 0.4]),
    ("tool_c", "c2", [0.1, 0.02, 0.03], [0.15, 0.35, -0.45]),
    ("side_tip", "side", [0.2, 0.01, -0.04], [0.0, 0.3, 0.2]),
];

/// How to write a model.
#[derive(Clone, Copy)]
struct Options {
    simplified_rotors: bool,
    friction: bool,
    /// Write every joint's `parent` key (else omit them all: a serial chain).
    parent_keys: bool,
    frames: bool,
}

const TREE_OPTIONS: Options = Options {
    simplified_rotors: false,
    friction: true,
    parent_keys: true,
    frames: true,
};

/// Model-file text of `joints`.
fn text(joints: &[Spec], o: Options) -> String {
    let mut s = format!(
        "[model]\nname = \"tree\"\ngravity = [0.4, -0.7, -9.81]\nsimplified_rotors = {}\n",
        o.simplified_rotors
    );
    for j in joints {
        s += &format!(
            "\n[[joints]]\nname = \"{}\"\ntype = \"{}\"\n",
            j.name, j.kind
        );
        if o.parent_keys {
            s += &format!("parent = \"{}\"\n", j.parent.unwrap_or("base"));
        }
        s += &format!("{}\nlink = {}\n", j.geometry, j.link);
        if let Some(m) = j.motor {
            s += &format!("motor = {m}\n");
        }
        if let Some(k) = j.stiffness {
            s += &format!("stiffness = {k}\n");
        }
        if let (true, Some(f)) = (o.friction, j.friction) {
            s += &format!("friction = {f}\n");
        }
    }
    if o.frames {
        for (name, parent, xyz, rpy) in FRAMES {
            if parent == "base" || joints.iter().any(|j| j.name == parent) {
                s += &format!(
                    "\n[[frames]]\nname = \"{name}\"\nparent = \"{parent}\"\nxyz = {xyz:?}\nrpy = {rpy:?}\n"
                );
            }
        }
    }
    s
}

fn parse(text: &str) -> Robot {
    parse_str(text, "tree.toml", "tree").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn oracle(joints: &[Spec], o: Options) -> (Robot, Oracle) {
    let robot = parse(&text(joints, o));
    let oracle = Oracle::new(&robot, &[]);
    (robot, oracle)
}

fn states(robot: &Robot, seed: u64, count: usize) -> Vec<State> {
    let mut r = rng(seed);
    (0..count).map(|_| draw_state(robot, &mut r)).collect()
}

fn dv(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

/// Worst `|a_ij − b_ij| / sqrt(|b_ii b_jj|)`.
fn inertia_error(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..b.nrows() {
        for j in 0..b.ncols() {
            let scale = (b[(i, i)] * b[(j, j)]).abs().sqrt().max(f64::MIN_POSITIVE);
            worst = worst.max((a[(i, j)] - b[(i, j)]).abs() / scale);
        }
    }
    worst
}

#[test]
fn the_tree_resolves_as_written() {
    let (robot, o) = oracle(&TREE, TREE_OPTIONS);
    let idx = |n: &str| TREE.iter().position(|j| j.name == n);
    let want: Vec<Option<usize>> = TREE.iter().map(|j| j.parent.and_then(idx)).collect();
    assert_eq!(robot.parents(), want);
    assert!(!robot.is_chain());
    assert_eq!(o.dof(), 11, "9 joints and the motors of a1 and b1");
    assert_eq!(o.model.children(Some(1)), vec![2, 3, 4]);
    assert_eq!(o.model.children(None), vec![0, 8]);
    assert_eq!(o.model.path(7), vec![0, 1, 4, 7]);
    for i in 0..TREE.len() {
        for j in 0..TREE.len() {
            assert_eq!(o.model.supports(i, j), robot.supports(i, j), "{i} {j}");
        }
    }
    // the trunk carries the rotors of a1 and b1 (c1 has none), link a1 the rotor of a2
    let m = |j: usize| o.model.joints[j].motor.map_or(0.0, |m| m.mass);
    let carried = |j: usize| o.link_with_carried_rotors(j).mass - o.model.joints[j].link.mass;
    for (j, want) in [
        (1, m(2) + m(3)),
        (0, m(1)),
        (2, m(5)),
        (3, m(6)),
        (4, m(7)),
        (7, 0.0),
    ] {
        assert!(
            (carried(j) - want).abs() < 1e-15,
            "link {j} carries {}",
            carried(j)
        );
    }
}

/// The serial chain of one body of the tree and where its coordinates go in the tree's.
struct BodyChain {
    what: String,
    oracle: Oracle,
    /// Tree coordinate of each chain coordinate.
    embed: Vec<usize>,
}

/// One chain per body of the tree, in the order of `Oracle::body_kinetic_energies`.
fn body_chains(tree: &Oracle, o: Options) -> Vec<BodyChain> {
    let model = &tree.model;
    let chain_options = Options {
        parent_keys: false,
        frames: false,
        friction: false,
        ..o
    };
    let massless = "{ mass = 0 }";
    let strip = |k: usize| Spec {
        link: massless,
        motor: None,
        stiffness: None,
        friction: None,
        parent: None,
        ..TREE[k]
    };
    let mut out = Vec::new();
    // link b: the path to b, every link massless but b's, no motor
    for (b, spec) in TREE.iter().enumerate() {
        let path = model.path(b);
        let joints: Vec<Spec> = path
            .iter()
            .map(|&k| {
                if k == b {
                    Spec {
                        link: spec.link,
                        ..strip(k)
                    }
                } else {
                    strip(k)
                }
            })
            .collect();
        out.push(BodyChain {
            what: format!("link {}", spec.name),
            oracle: oracle(&joints, chain_options).1,
            embed: path,
        });
    }
    // the rotor of c: the path to c, every link massless, only c's motor (and spring, for the
    // motor coordinate), so that it rides on c's parent link as in the tree
    for (c, spec) in TREE.iter().enumerate() {
        if spec.motor.is_none() {
            continue;
        }
        let path = model.path(c);
        let joints: Vec<Spec> = path
            .iter()
            .map(|&k| {
                if k == c {
                    Spec {
                        motor: spec.motor,
                        stiffness: spec.stiffness,
                        ..strip(k)
                    }
                } else {
                    strip(k)
                }
            })
            .collect();
        let mut embed = path;
        if let Some(mc) = model.joints[c].motor_coordinate {
            embed.push(mc);
        }
        let chain = oracle(&joints, chain_options).1;
        assert_eq!(chain.dof(), embed.len());
        out.push(BodyChain {
            what: format!("rotor {}", spec.name),
            oracle: chain,
            embed,
        });
    }
    out
}

fn restrict(x: &[f64], embed: &[usize]) -> Vec<f64> {
    embed.iter().map(|&k| x[k]).collect()
}

#[test]
fn every_body_contributes_what_its_serial_chain_does() {
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for simplified_rotors in [false, true] {
        let o = Options {
            simplified_rotors,
            ..TREE_OPTIONS
        };
        let (robot, tree) = oracle(&TREE, o);
        let chains = body_chains(&tree, o);
        let n = tree.dof();
        for (k, s) in states(&robot, 11 + u64::from(simplified_rotors), 8)
            .iter()
            .enumerate()
        {
            let ctx = format!("simplified_rotors = {simplified_rotors}, state {k}: {s:?}");
            let mut m_sum = DMatrix::zeros(n, n);
            let mut f_sum = DVector::zeros(n);
            let mut t_sum = 0.0;
            let mut u_sum = 0.0;
            // a simplified rotor has two entries (its mass and its spin), every other body one
            let energies = tree.body_kinetic_energies(&s.q, &s.qd);
            let per_body = |b: usize| {
                if simplified_rotors && b >= TREE.len() {
                    2
                } else {
                    1
                }
            };
            assert_eq!(
                energies.len(),
                (0..chains.len()).map(per_body).sum::<usize>()
            );
            let mut entry = 0;
            for (b, c) in chains.iter().enumerate() {
                let tree_energy: f64 = energies[entry..entry + per_body(b)].iter().sum();
                entry += per_body(b);
                let (q, qd, qdd) = (
                    restrict(&s.q, &c.embed),
                    restrict(&s.qd, &c.embed),
                    restrict(&s.qdd, &c.embed),
                );
                let mb = c.oracle.mass_matrix(&q);
                let fb = c.oracle.body_forces(&q, &qd, &qdd, true);
                for (i, &ti) in c.embed.iter().enumerate() {
                    f_sum[ti] += fb[i];
                    for (j, &tj) in c.embed.iter().enumerate() {
                        m_sum[(ti, tj)] += mb[(i, j)];
                    }
                }
                let tb = c.oracle.kinetic_energy(&q, &qd);
                assert!(
                    (tb - tree_energy).abs() <= 1e-14 * tb.abs(),
                    "{}: kinetic energy {tb:e} in its chain, {tree_energy:e} in the tree ({ctx})",
                    c.what
                );
                t_sum += tb;
                u_sum += c.oracle.gravity_potential(&q);
            }
            let m = tree.mass_matrix(&s.q);
            let em = inertia_error(&m_sum, &m);
            assert!(em <= 1e-14, "M: sum over bodies differs by {em:e} ({ctx})");
            let f = tree.body_forces(&s.q, &s.qd, &s.qdd, true);
            let ef = (&f_sum - &f).amax() / f.amax();
            assert!(
                ef <= 1e-14,
                "body forces: sum over bodies differs by {ef:e} ({ctx})\n{f_sum}\n{f}"
            );
            let t = tree.kinetic_energy(&s.q, &s.qd);
            let u = tree.gravity_potential(&s.q);
            let ee = ((t_sum - t).abs() / t).max((u_sum - u).abs() / u.abs());
            assert!(
                ee <= 1e-14,
                "energies: sum over bodies differs by {ee:e} ({ctx})"
            );
            worst = (worst.0.max(em), worst.1.max(ef), worst.2.max(ee));
        }
    }
    eprintln!(
        "tree vs sum of body chains: M {:.1e}, body forces {:.1e}, energies {:.1e}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn entries_of_coordinates_on_different_branches_are_exact_zeros() {
    for simplified_rotors in [false, true] {
        let o = Options {
            simplified_rotors,
            ..TREE_OPTIONS
        };
        let (robot, tree) = oracle(&TREE, o);
        let model = &tree.model;
        let n = tree.dof();
        let nj = model.joints.len();
        let mut counted = 0usize;
        for s in states(&robot, 21 + u64::from(simplified_rotors), 5) {
            let ctx = format!("simplified_rotors = {simplified_rotors}, q = {:?}", s.q);
            let m = tree.mass_matrix(&s.q);
            for a in 0..n {
                for b in 0..n {
                    let scale = (m[(a, a)] * m[(b, b)]).sqrt();
                    // a prismatic joint moves a rotor without turning it: the balanced rotor's
                    // spin does not couple with it, although both move the rotor
                    let spin_slide = |x: usize, y: usize| {
                        x >= nj && y < nj && robot.joints[y].kind == JointKind::Prismatic
                    };
                    if spin_slide(a, b) || spin_slide(b, a) {
                        continue;
                    }
                    if model.may_couple(a, b) {
                        assert!(
                            m[(a, b)].abs() > 1e-9 * scale,
                            "M({a},{b}) = {:e} should couple ({ctx})",
                            m[(a, b)]
                        );
                    } else {
                        assert_eq!(m[(a, b)], 0.0, "M({a},{b}) ({ctx})");
                        counted += 1;
                    }
                }
            }
            // Jacobians: exact zeros for the coordinates that do not move the body
            let jac = tree.jacobians(&s.q);
            for j in 0..nj {
                for k in 0..n {
                    let moves = k < nj && model.supports(k, j);
                    let (v, w) = (jac.links[j].v.column(k), jac.links[j].w.column(k));
                    if moves {
                        assert!(
                            v.norm() > 1e-9 || w.norm() > 1e-9,
                            "link {j} column {k} ({ctx})"
                        );
                        // a prismatic joint does not turn its link
                        assert_eq!(
                            w.norm() == 0.0,
                            robot.joints[k].kind == JointKind::Prismatic,
                            "link {j} column {k} ({ctx})"
                        );
                    } else {
                        assert!(
                            v.iter().chain(w.iter()).all(|x| *x == 0.0),
                            "link {j} column {k} ({ctx})"
                        );
                    }
                }
                let Some(rj) = jac.rotors[j].as_ref() else {
                    continue;
                };
                let spin = model.joints[j].actuated_coordinate(j);
                for k in 0..n {
                    let carried = k < nj && model.parent(j).is_some_and(|p| model.supports(k, p));
                    let (v, w) = (rj.v.column(k), rj.w.column(k));
                    if carried {
                        assert!(
                            v.norm() > 1e-9 || w.norm() > 1e-9,
                            "rotor {j} column {k} ({ctx})"
                        );
                    } else if k == spin {
                        assert!(v.iter().all(|x| *x == 0.0), "rotor {j} column {k} ({ctx})");
                        assert!(w.norm() > 1e-9, "rotor {j} spin column {k} ({ctx})");
                    } else {
                        assert!(
                            v.iter().chain(w.iter()).all(|x| *x == 0.0),
                            "rotor {j} column {k} ({ctx})"
                        );
                    }
                }
            }
            for (f, frame) in model.frames.iter().enumerate() {
                let jf = tree.frame_jacobian(f, &s.q);
                for k in 0..n {
                    let moves = k < nj && frame.parent.is_some_and(|p| model.supports(k, p));
                    let c = jf.column(k);
                    if moves {
                        assert!(c.norm() > 1e-9, "frame {} column {k} ({ctx})", frame.name);
                    } else {
                        assert!(
                            c.iter().all(|x| *x == 0.0),
                            "frame {} column {k} ({ctx})",
                            frame.name
                        );
                    }
                }
            }
        }
        // the test is not vacuous: each pair of branches (and the second root) has zeros
        assert!(counted > 0);
        for (a, b) in [
            (2, 3),
            (2, 4),
            (3, 4),
            (5, 6),
            (5, 7),
            (6, 7),
            (0, 8),
            (9, 4),
            (10, 2),
        ] {
            assert!(!model.may_couple(a, b), "{a} {b}");
        }
        for (a, b) in [(0, 7), (1, 5), (2, 5), (3, 6), (4, 7)] {
            assert!(model.may_couple(a, b), "{a} {b}");
        }
        // the rotors of a1 and b1 ride on the trunk: θm(a1), θm(b1) couple with the trunk's
        // joints, not with a1 or b1 themselves; with simplified rotors, with nothing but
        // themselves
        for (a, b) in [(9, 0), (9, 1), (10, 0), (10, 1)] {
            assert_eq!(model.may_couple(a, b), !simplified_rotors, "{a} {b}");
        }
        for (a, b) in [(9, 2), (10, 3), (9, 10)] {
            assert!(!model.may_couple(a, b), "{a} {b}");
        }
    }
}

/// A serial chain with motors, an elastic joint and friction (a branch of the tree and more).
fn chain_specs() -> Vec<Spec> {
    let mut joints: Vec<Spec> = [0, 1, 2, 5].iter().map(|&k| TREE[k]).collect();
    joints.push(Spec {
        name: "roll",
        parent: Some("a2"),
        ..TREE[7]
    });
    joints
}

#[test]
fn a_chain_with_parent_keys_is_the_chain_without() {
    let joints = chain_specs();
    let frames = Options {
        frames: true,
        ..TREE_OPTIONS
    };
    for simplified_rotors in [false, true] {
        let with = Options {
            simplified_rotors,
            parent_keys: true,
            ..frames
        };
        let without = Options {
            parent_keys: false,
            ..with
        };
        let (rw, ow) = oracle(&joints, with);
        let (rn, on) = oracle(&joints, without);
        assert!(rw.is_chain() && rn.is_chain());
        assert_eq!(rw.parents(), rn.parents());
        assert!(!ow.model.frames.is_empty());
        for s in states(&rw, 31 + u64::from(simplified_rotors), 4) {
            assert_eq!(ow.mass_matrix(&s.q), on.mass_matrix(&s.q));
            assert_eq!(
                ow.inverse_dynamics(&s.q, &s.qd, &s.qdd),
                on.inverse_dynamics(&s.q, &s.qd, &s.qdd)
            );
            assert_eq!(ow.gravity(&s.q), on.gravity(&s.q));
            assert_eq!(ow.coriolis(&s.q, &s.qd), on.coriolis(&s.q, &s.qd));
            assert_eq!(
                ow.standard_regressor(&s.q, &s.qd, &s.qdd, true),
                on.standard_regressor(&s.q, &s.qd, &s.qdd, true)
            );
            assert_eq!(ow.standard_values(), on.standard_values());
            assert_eq!(ow.jacobians(&s.q), on.jacobians(&s.q));
            for f in 0..ow.model.frames.len() {
                assert_eq!(ow.frame_jacobian(f, &s.q), on.frame_jacobian(f, &s.q));
                assert_eq!(ow.frame_pose(f, &s.q), on.frame_pose(f, &s.q));
            }
        }
    }
}

#[test]
fn renumbering_the_tree_permutes_every_result() {
    // depth-first instead of breadth-first: yaw, trunk, c1, c2, b1, b2, side, a1, a2
    let order = [0, 1, 4, 7, 3, 6, 8, 2, 5];
    let renumbered: Vec<Spec> = order.iter().map(|&k| TREE[k]).collect();
    let (robot, tree) = oracle(&TREE, TREE_OPTIONS);
    let (_, other) = oracle(&renumbered, TREE_OPTIONS);
    let n = tree.dof();
    // coordinate i of `other` is coordinate perm[i] of `tree`; motor coordinates follow the
    // elastic joints in file order
    let mut perm: Vec<usize> = order.to_vec();
    for &k in &order {
        if let Some(mc) = tree.model.joints[k].motor_coordinate {
            perm.push(mc);
        }
    }
    assert_eq!(perm.len(), n);
    let mut worst: f64 = 0.0;
    for s in states(&robot, 41, 6) {
        let pick = |x: &[f64]| -> Vec<f64> { perm.iter().map(|&k| x[k]).collect() };
        let (q, qd, qdd) = (pick(&s.q), pick(&s.qd), pick(&s.qdd));
        let m = tree.mass_matrix(&s.q);
        let mp = DMatrix::from_fn(n, n, |i, j| m[(perm[i], perm[j])]);
        let e = inertia_error(&other.mass_matrix(&q), &mp);
        let tau = tree.inverse_dynamics(&s.q, &s.qd, &s.qdd);
        let taup = dv(&pick(tau.as_slice()));
        let et = (other.inverse_dynamics(&q, &qd, &qdd) - &taup).amax() / taup.amax();
        let t = tree.kinetic_energy(&s.q, &s.qd);
        let ek = (other.kinetic_energy(&q, &qd) - t).abs() / t;
        let u = tree.potential_energy(&s.q);
        let eu = (other.potential_energy(&q) - u).abs() / u.abs();
        // frames are in the same order in both files; their Jacobian columns permute
        let mut ej: f64 = 0.0;
        for f in 0..tree.model.frames.len() {
            let j = tree.frame_jacobian(f, &s.q);
            let jp = DMatrix::from_fn(6, n, |r, c| j[(r, perm[c])]);
            ej = ej.max((other.frame_jacobian(f, &q) - jp).amax());
            let (p, pp) = (tree.frame_pose(f, &s.q), other.frame_pose(f, &q));
            ej = ej.max((p.p - pp.p).amax()).max((p.r - pp.r).amax());
        }
        // link j of `other` is link order[j] of `tree`
        let (jt, jo) = (tree.jacobians(&s.q), other.jacobians(&q));
        for (j, &k) in order.iter().enumerate() {
            let a = DMatrix::from_fn(3, n, |r, c| jt.links[k].v[(r, perm[c])]);
            let b = DMatrix::from_fn(3, n, |r, c| jt.links[k].w[(r, perm[c])]);
            ej = ej
                .max((&jo.links[j].v - a).amax())
                .max((&jo.links[j].w - b).amax());
        }
        for (what, err) in [("M", e), ("tau", et), ("T", ek), ("U", eu), ("J", ej)] {
            assert!(
                err <= 1e-14,
                "{what} differs by {err:e} after renumbering, q = {:?}",
                s.q
            );
        }
        worst = worst.max(e).max(et).max(ek).max(eu).max(ej);
    }
    eprintln!("renumbered tree: worst relative difference {worst:.1e}");
}

#[test]
fn the_oracle_checks_itself_on_the_tree() {
    let mut worst = SelfCheckErrors::default();
    for simplified_rotors in [false, true] {
        let o = Options {
            simplified_rotors,
            ..TREE_OPTIONS
        };
        let (robot, tree) = oracle(&TREE, o);
        for (k, s) in states(&robot, 51 + u64::from(simplified_rotors), 6)
            .iter()
            .enumerate()
        {
            let e = self_check(
                &tree,
                s,
                &format!("tree, simplified_rotors = {simplified_rotors}, state {k}"),
            );
            worst = worst.max(e);
        }
    }
    eprintln!(
        "self-checks on the tree: M {:.1e}, g {:.1e}, Lagrange {:.1e}, regressor {:.1e}, inertial regressor {:.1e}",
        worst.mass_matrix, worst.gravity, worst.lagrange, worst.regressor, worst.inertial_regressor
    );
}

#[test]
fn frame_jacobians_and_drift_match_finite_differences_of_the_poses() {
    let (robot, tree) = oracle(&TREE, TREE_OPTIONS);
    let n = tree.dof();
    let mut worst: f64 = 0.0;
    let vee = |w: &Matrix3<f64>| {
        Vector3::new(
            0.5 * (w[(2, 1)] - w[(1, 2)]),
            0.5 * (w[(0, 2)] - w[(2, 0)]),
            0.5 * (w[(1, 0)] - w[(0, 1)]),
        )
    };
    let h = 1e-3;
    for s in states(&robot, 61, 5) {
        let along = |dir: &[f64], t: f64| -> Vec<f64> {
            s.q.iter().zip(dir).map(|(x, d)| x + t * d).collect()
        };
        for f in 0..tree.model.frames.len() {
            let j = tree.frame_jacobian(f, &s.q);
            let r0 = tree.frame_pose(f, &s.q).r;
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let dp = derivative(|t| tree.frame_pose(f, &along(&e, t)).p, h);
                let dr = derivative(|t| tree.frame_pose(f, &along(&e, t)).r, h);
                let w = vee(&(dr * r0.transpose()));
                for r in 0..3 {
                    worst = worst.max((j[(r, k)] - dp[r]).abs());
                    worst = worst.max((j[(r + 3, k)] - w[r]).abs());
                }
            }
            let fd = derivative(|t| tree.frame_jacobian(f, &along(&s.qd, t)) * dv(&s.qd), h);
            worst = worst.max((tree.frame_jacobian_dot_qdot(f, &s.q, &s.qd) - fd).amax());
        }
    }
    // fourth-order differences, h = 1e-3: truncation ~ h⁴/30 ≈ 3e-14 times the fifth derivative
    // (lever arms below 1 m, rates below 2), round-off ~ ε/h ≈ 2e-13
    assert!(
        worst < 1e-9,
        "frame Jacobians vs finite differences: {worst:e}"
    );
    eprintln!("frame Jacobians and drift vs finite differences: {worst:.1e}");
}

/// Worst energy drift `|E(t) − E(0)|` of RK4 over `steps` of `dt`, and the largest energy
/// exchanged (`max T`, `max |U − U(0)|`).
/// Power balance on the tree: along the motion that the oracle's forces produce under a random
/// torque, `q̈ = M⁻¹ (τ − h(q, q̇))` (no friction; gravity and the springs act through `h` and
/// the potential), the total energy changes at the rate of the input power,
/// `d(T + U)/dt = q̇ᵀ τ`. The time derivative is a central difference of the oracle's energies
/// along `q(t) = q + t q̇ + t² q̈ / 2`, `q̇(t) = q̇ + t q̈` (whose first derivative at `t = 0` is
/// exactly the motion's), fourth order with step 3e-5 s: with the fastest spring mode near
/// 300 rad/s the truncation is `(ω h)⁴ / 30 ≈ 2e-10` of the rates involved, round-off about
/// `ε E / h ≈ 5e-9` of them at most (measured 3e-10 in all); the bound is 1e-8. A force that is
/// not the gradient of the energies the oracle computes (a wrong carrier in one of the two, say)
/// breaks the balance by the power it does. Both rotor models, 12 states.
#[test]
fn energy_changes_at_the_input_power() {
    for simplified_rotors in [false, true] {
        let o = Options {
            simplified_rotors,
            friction: false,
            ..TREE_OPTIONS
        };
        let (robot, tree) = oracle(&TREE, o);
        let n = tree.dof();
        let zeros = vec![0.0; n];
        let mut worst = 0.0f64;
        for (k, s) in states(&robot, 71 + u64::from(simplified_rotors), 12)
            .iter()
            .enumerate()
        {
            let tau: Vec<f64> = (0..n)
                .map(|i| ((i * 7 + k * 3) % 11) as f64 - 5.0)
                .collect();
            let h = tree.inverse_dynamics(&s.q, &s.qd, &zeros);
            let rhs = dv(&tau) - h;
            let qdd = tree
                .mass_matrix(&s.q)
                .cholesky()
                .expect("M positive definite")
                .solve(&rhs);
            let energy = |t: f64| {
                let q: Vec<f64> = (0..n)
                    .map(|i| s.q[i] + t * s.qd[i] + 0.5 * t * t * qdd[i])
                    .collect();
                let v: Vec<f64> = (0..n).map(|i| s.qd[i] + t * qdd[i]).collect();
                tree.kinetic_energy(&q, &v) + tree.potential_energy(&q)
            };
            let rate = derivative(energy, 3e-5);
            let power: f64 = (0..n).map(|i| s.qd[i] * tau[i]).sum();
            // the scale of the power flows: input power and kinetic-energy rate magnitudes
            let scale = (0..n)
                .map(|i| (s.qd[i] * tau[i]).abs() + (s.qd[i] * rhs[i]).abs())
                .sum::<f64>()
                .max(1.0);
            let e = (rate - power).abs() / scale;
            worst = worst.max(e);
            assert!(
                e < 1e-8,
                "state {k} (simplified_rotors = {simplified_rotors}): dE/dt {rate} vs input power {power} (relative {e:e})"
            );
        }
        eprintln!(
            "power balance, simplified_rotors = {simplified_rotors}: worst relative {worst:.2e}"
        );
    }
}
