//! Symbolic grouping of standard parameters, from the leaves of the tree to the base (the
//! generalization of Khalil & Gautier's rules to any joint placed on a body-frame z axis).
//!
//! A part of body `j`'s parameters that is invariant under the motion of joint `j` moves exactly
//! like its parent body `λ(j)` and is therefore merged into it (through the fixed transform `C_j`):
//! - revolute: the mass, the axial first moment `MZ`, and `YY·(1 − e_z e_zᵀ)` (leaving
//!   `XXR = XX − YY`); kept: `XXR, XY, XZ, YZ, ZZR, MX, MY`;
//! - prismatic: the whole inertia tensor; kept: `M, MX, MY, MZ`.
//!
//! Parameters of the first body merged into the fixed base vanish. What is left, and not
//! identically zero, becomes one *grouped parameter*: a symbol `Var::Coef(k)` with a closed form
//! in the model's parameters. Remaining dependencies (parallel axes, gravity, structural zeros of
//! the geometry) are found numerically by [`super::base`].

use crate::expr::poly::{self, TooLarge};
use crate::expr::{Arena, Id, Var, eval::Program};
use crate::mechanics::bodies::{Dynamics, Rotor};
use crate::mechanics::chain::Chain;
use crate::mechanics::inertia::Std;
use crate::model::{JointKind, Robot};

/// What a grouped parameter is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A standard parameter component of a body (index into `inertia::STD_NAMES`).
    Body {
        /// Body (joint) index.
        body: usize,
        /// Component.
        component: usize,
    },
    /// A standard parameter component of the floating base body (index into
    /// `inertia::STD_NAMES`).
    Base {
        /// Component.
        component: usize,
    },
    /// Axial rotor inertia of a joint's motor.
    Rotor(usize),
    /// Stiffness of a joint.
    Stiffness(usize),
    /// Viscous friction of a joint.
    Viscous(usize),
    /// Coulomb friction of a joint.
    Coulomb(usize),
}

/// The grouped parameters of a robot.
#[derive(Debug, Clone)]
pub struct Grouped {
    /// Human-readable names (`ZZR1`, `MX2`, `Im2`, `K1`, …), 1-based joint numbers.
    pub names: Vec<String>,
    /// Closed forms (expressions of `Var::Param` and constants), expanded.
    pub values: Vec<Id>,
    /// What each one is.
    pub kinds: Vec<Kind>,
    /// The dynamics with each grouped parameter replaced by its symbol `Var::Coef(k)`.
    pub symbolic: Dynamics,
}

/// Component names after grouping, per joint kind, in the preferred basis order.
fn order(kind: JointKind) -> &'static [(usize, &'static str)] {
    // indices into STD order: M, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ
    match kind {
        JointKind::Revolute => &[
            (9, "ZZR"),
            (1, "MX"),
            (2, "MY"),
            (4, "XXR"),
            (5, "XY"),
            (7, "XZ"),
            (8, "YZ"),
            (3, "MZ"),
            (0, "M"),
            (6, "YY"),
        ],
        JointKind::Prismatic => &[
            (0, "M"),
            (1, "MX"),
            (2, "MY"),
            (3, "MZ"),
            (9, "ZZ"),
            (4, "XX"),
            (6, "YY"),
            (5, "XY"),
            (7, "XZ"),
            (8, "YZ"),
        ],
    }
}

/// The leaves-to-base merging of invariant parts (each into the parent body): each body's
/// parameters after grouping, in its body frame (linear in the input parameters), and those of
/// the floating base `base` (`None`: a fixed base, where what reaches it vanishes).
pub fn transfer(
    a: &mut Arena,
    chain: &Chain,
    input: &[Std],
    mut base: Option<Std>,
) -> (Vec<Std>, Option<Std>) {
    let n = chain.len();
    let mut bodies = input.to_vec();
    let z = a.zero();
    for j in (0..n).rev() {
        let b = bodies[j];
        let (kept, transfer) = match chain.kinds[j] {
            JointKind::Revolute => {
                let yy = b.i[1];
                let xxr = a.sub(b.i[0], yy);
                (
                    Std {
                        m: z,
                        h: [b.h[0], b.h[1], z],
                        i: [xxr, z, b.i[2], b.i[3], b.i[4], b.i[5]],
                    },
                    Std {
                        m: b.m,
                        h: [z, z, b.h[2]],
                        i: [yy, yy, z, z, z, z],
                    },
                )
            }
            JointKind::Prismatic => (
                Std {
                    m: b.m,
                    h: b.h,
                    i: [z; 6],
                },
                Std {
                    m: z,
                    h: [z; 3],
                    i: b.i,
                },
            ),
        };
        bodies[j] = kept;
        match (chain.parent[j], &mut base) {
            (Some(p), _) => {
                let moved = transfer.moved(a, &chain.c[j]);
                bodies[p] = bodies[p].plus(a, &moved);
            }
            (None, Some(b)) => {
                let moved = transfer.moved(a, &chain.c[j]);
                *b = b.plus(a, &moved);
            }
            (None, None) => {}
        }
    }
    (bodies, base)
}

/// Groups the physical parameters of `phys`.
pub fn group(a: &mut Arena, robot: &Robot, chain: &Chain, phys: &Dynamics) -> Grouped {
    let n = chain.len();
    let (bodies, base) = transfer(a, chain, &phys.bodies, phys.base);
    let z = a.zero();
    let mut names = Vec::new();
    let mut values = Vec::new();
    let mut kinds = Vec::new();
    let nominal = sample_params(robot);
    let mut push = |a: &mut Arena, name: String, value: Id, kind: Kind| -> Option<Id> {
        let expanded = match poly::expand(a, value, 20_000) {
            Ok(p) => {
                if p.is_zero() {
                    return None;
                }
                poly::to_expr(a, &p)
            }
            Err(TooLarge) => {
                if numerically_zero(a, value, &nominal) {
                    return None;
                }
                value
            }
        };
        let k = names.len() as u32;
        names.push(name);
        values.push(expanded);
        kinds.push(kind);
        Some(a.var(Var::Coef(k)))
    };
    let mut sym_bodies = Vec::with_capacity(n);
    for (j, b) in bodies.iter().enumerate() {
        let arr = b.to_array();
        let mut out = [z; 10];
        for &(c, name) in order(chain.kinds[j]) {
            if let Some(s) = push(
                a,
                format!("{name}{}", j + 1),
                arr[c],
                Kind::Body {
                    body: j,
                    component: c,
                },
            ) {
                out[c] = s;
            }
        }
        sym_bodies.push(Std::from_array(out));
    }
    // the floating base: nothing to merge it into, every component kept
    let sym_base = base.map(|b| {
        let arr = b.to_array();
        let mut out = [z; 10];
        for (c, name) in crate::mechanics::inertia::STD_NAMES.iter().enumerate() {
            if let Some(s) = push(a, format!("{name}0"), arr[c], Kind::Base { component: c }) {
                out[c] = s;
            }
        }
        Std::from_array(out)
    });
    let mut rotors = vec![None; n];
    for j in 0..n {
        if let Some(r) = phys.rotors[j] {
            if let Some(s) = push(a, format!("Im{}", j + 1), r.spin, Kind::Rotor(j)) {
                rotors[j] = Some(Rotor {
                    spin: s,
                    ratio: r.ratio,
                });
            }
        }
    }
    let mut opt = |a: &mut Arena,
                   v: &[Option<Id>],
                   label: &str,
                   kind: fn(usize) -> Kind|
     -> Vec<Option<Id>> {
        (0..n)
            .map(|j| v[j].and_then(|x| push(a, format!("{label}{}", j + 1), x, kind(j))))
            .collect()
    };
    let stiffness = opt(a, &phys.stiffness, "K", Kind::Stiffness);
    let viscous = opt(a, &phys.viscous, "FV", Kind::Viscous);
    let coulomb = opt(a, &phys.coulomb, "FC", Kind::Coulomb);
    let symbolic = Dynamics {
        bodies: sym_bodies,
        rotors,
        stiffness,
        viscous,
        coulomb,
        gravity: phys.gravity,
        simplified: phys.simplified,
        motor_coord: phys.motor_coord.clone(),
        nq: phys.nq,
        base: sym_base,
    };
    Grouped {
        names,
        values,
        kinds,
        symbolic,
    }
}

/// Parameter values for numerical zero tests: nominal where given, otherwise a fixed generic value.
fn sample_params(robot: &Robot) -> Vec<Vec<f64>> {
    let mut rng = crate::regressor::base::SplitMix(0x5EED_F9A0_u64);
    (0..3)
        .map(|_| {
            robot
                .symbols
                .iter()
                .map(|_| rng.uniform(0.5, 1.5))
                .collect()
        })
        .collect()
}

fn numerically_zero(a: &Arena, value: Id, samples: &[Vec<f64>]) -> bool {
    let prog = Program::new(a, &[value]);
    samples.iter().all(|s| {
        let v = prog.eval(&|var| match var {
            Var::Param(i) => s[i as usize],
            _ => 0.0,
        })[0];
        v.abs() < 1e-12
    })
}
