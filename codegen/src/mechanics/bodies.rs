//! The dynamic description that the recursive algorithms consume: per body its standard
//! parameters in its body frame (links with the rigid part of the rotors they carry), per joint
//! the rotor spin inertia and gear ratio, stiffness and friction, and gravity. The same type holds
//! physical values (expressions of model parameters) or symbols of grouped parameters.

use super::chain::Chain;
use super::inertia::Std;
use super::spatial::{self, Transform};
use crate::expr::{Arena, Id};
use crate::model::{Robot, scalar::lower};

/// The rotor of a joint: spin inertia and ratio (rotor angle = ratio × joint-side angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    /// Axial inertia (or its symbol).
    pub spin: Id,
    /// Reduction ratio.
    pub ratio: Id,
}

/// Inputs of the recursive dynamics algorithms.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// Body `j` parameters in body frame `j`.
    pub bodies: Vec<Std>,
    /// Rotor of joint `j`.
    pub rotors: Vec<Option<Rotor>>,
    /// Stiffness of joint `j` (elastic joints).
    pub stiffness: Vec<Option<Id>>,
    /// Viscous friction on the actuated coordinate of joint `j`.
    pub viscous: Vec<Option<Id>>,
    /// Coulomb friction on the actuated coordinate of joint `j`.
    pub coulomb: Vec<Option<Id>>,
    /// Gravity in the base frame.
    pub gravity: [Id; 3],
    /// Rotor kinetic energy without the carrier's angular velocity.
    pub simplified: bool,
    /// Generalized coordinate of the motor of joint `j`, for elastic joints.
    pub motor_coord: Vec<Option<usize>>,
    /// Number of generalized coordinates.
    pub nq: usize,
    /// The floating base body's parameters in the base frame (with the rigid part of the rotors
    /// it carries); `None` for a fixed base.
    pub base: Option<Std>,
}

impl Dynamics {
    /// The coordinate that the rotor of joint `j` spins with (its own motor coordinate when
    /// elastic, the joint coordinate otherwise).
    pub fn spin_coord(&self, j: usize) -> usize {
        self.motor_coord[j].unwrap_or(j)
    }
    /// The actuated coordinate of joint `j` (where friction acts).
    pub fn actuated_coord(&self, j: usize) -> usize {
        self.spin_coord(j)
    }
}

/// The physical dynamics of `robot`: every value an expression of its parameters.
pub fn physical(a: &mut Arena, robot: &Robot, chain: &Chain) -> Dynamics {
    let n = robot.joints.len();
    let elastic = robot.elastic();
    let mut motor_coord = vec![None; n];
    for (k, &j) in elastic.iter().enumerate() {
        motor_coord[j] = Some(n + k);
    }
    let mut bodies = Vec::with_capacity(n);
    for (j, joint) in robot.joints.iter().enumerate() {
        bodies.push(link_parameters(a, &joint.link, Some(&chain.post[j])));
    }
    // the floating base body, in its own frame
    let mut base = match &robot.base {
        crate::model::Base::Fixed => None,
        crate::model::Base::Floating { link } => Some(link_parameters(a, link, None)),
    };
    // rigid part of each rotor, on the body that carries it
    let mut rotors = vec![None; n];
    for (j, joint) in robot.joints.iter().enumerate() {
        let Some(mo) = &joint.motor else { continue };
        let mass = lower(&mo.mass, a);
        let axial = lower(&mo.inertia, a);
        let trans = lower(&mo.transverse, a);
        let ratio = lower(&mo.ratio, a);
        rotors[j] = Some(Rotor { spin: axial, ratio });
        if chain.parent[j].is_none() && base.is_none() {
            continue; // carried by the fixed base
        }
        let z = a.zero();
        let rigid = if robot.simplified_rotors {
            Std::from_com(a, mass, [z; 3], [z; 6])
        } else {
            Std::from_com(a, mass, [z; 3], [trans, trans, axial, z, z, z])
        };
        let at: Transform = chain.c[j];
        let moved = rigid.moved(a, &at);
        match (chain.parent[j], &mut base) {
            (Some(carrier), _) => bodies[carrier] = bodies[carrier].plus(a, &moved),
            (None, Some(b)) => *b = b.plus(a, &moved),
            (None, None) => {}
        }
    }
    let opt = |a: &mut Arena, s: &Option<crate::model::Scalar>| s.as_ref().map(|x| lower(x, a));
    let stiffness = robot.joints.iter().map(|j| opt(a, &j.stiffness)).collect();
    let viscous = robot
        .joints
        .iter()
        .map(|j| opt(a, &j.friction.viscous))
        .collect();
    let coulomb = robot
        .joints
        .iter()
        .map(|j| opt(a, &j.friction.coulomb))
        .collect();
    let gravity = [
        lower(&robot.gravity[0], a),
        lower(&robot.gravity[1], a),
        lower(&robot.gravity[2], a),
    ];
    Dynamics {
        bodies,
        rotors,
        stiffness,
        viscous,
        coulomb,
        gravity,
        simplified: robot.simplified_rotors,
        motor_coord,
        nq: robot.dof(),
        base,
    }
}

/// Standard parameters of `l` in body axes: its link frame is `post` in the body frame (the
/// identity when `None`: the base, whose body frame is its link frame).
fn link_parameters(a: &mut Arena, l: &crate::model::Link, post: Option<&Transform>) -> Std {
    let m = lower(&l.mass, a);
    let c_l = [
        lower(&l.com[0], a),
        lower(&l.com[1], a),
        lower(&l.com[2], a),
    ];
    let ic: Vec<Id> = l.inertia.iter().map(|s| lower(s, a)).collect();
    let t = [
        [ic[0], ic[3], ic[4]],
        [ic[3], ic[1], ic[5]],
        [ic[4], ic[5], ic[2]],
    ];
    match post {
        // centre and inertia in body axes
        Some(post) => {
            let c = post.point(a, &c_l);
            let rt = spatial::mat_mul(a, &post.r, &t);
            let rtr = spatial::mat_mul(a, &rt, &spatial::transpose(&post.r));
            let ic_b = [
                rtr[0][0], rtr[1][1], rtr[2][2], rtr[0][1], rtr[0][2], rtr[1][2],
            ];
            Std::from_com(a, m, c, ic_b)
        }
        None => Std::from_com(a, m, c_l, [ic[0], ic[1], ic[2], ic[3], ic[4], ic[5]]),
    }
}
