//! The derivative order of the elastic inverse dynamics under the complete rotor model: on a
//! planar chain of `n` elastic joints every rotor's spin couples with all the links before it,
//! so motor `j`'s acceleration enters the link equations of joints `1 … j−1`; solving outermost
//! first, `θ_j` needs `q⁽²⁽ⁿ⁻ʲ⁺¹⁾⁾` and `u₁` needs `q⁽²ⁿ⁺²⁾` (6 for the seed's 2R). The reduced
//! model needs `q⁽⁴⁾` whatever `n`. Past the generator's limit the function is refused with the
//! order named, and the rest of the model is still derived.

use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::jets::MAX_ELASTIC_ORDER;
use robodyn_codegen::model::parse_str;

/// A planar chain of `n` elastic joints, numeric parameters.
fn planar(n: usize, simplified: bool) -> String {
    let mut s = format!(
        "[model]\nname = \"planar_{n}r_elastic\"\ngravity = [0, -9.81, 0]\nsimplified_rotors = {simplified}\n"
    );
    for j in 0..n {
        let l = 0.3 + 0.05 * j as f64;
        s.push_str(&format!(
            "\n[[joints]]\nname = \"q{j}\"\ntype = \"revolute\"\ndh = {{ a = {l}, alpha = 0, d = 0, theta = 0 }}\nstiffness = {k}\nlink = {{ mass = {m}, com = [{c}, 0, 0], inertia = {{ izz = 0.02 }} }}\nmotor = {{ mass = 0.3, inertia = 0.004 }}\n",
            k = 100.0 + 10.0 * j as f64,
            m = 1.5 - 0.1 * j as f64,
            c = -l / 2.0,
        ));
    }
    s
}

fn elastic_order(n: usize, simplified: bool) -> (usize, Option<String>) {
    let text = planar(n, simplified);
    let robot = parse_str(&text, "planar.toml", "planar").expect("model parses");
    let d = Derivation::new(&robot).expect("derives");
    let e = d.jets.elastic.as_ref().expect("elastic model");
    assert_eq!(e.stiffness.len(), n);
    // only the reduced model keeps the link equations free of motor coordinates
    // (a single joint carries no other rotor)
    if e.unsupported.is_none() {
        assert_eq!(e.decoupled, simplified || n == 1, "{n} joints");
    }
    (e.order, e.unsupported.clone())
}

#[test]
fn complete_rotor_chains_need_two_more_derivatives_per_joint() {
    for n in 1..=4 {
        let (order, why) = elastic_order(n, false);
        assert_eq!(why, None, "{n} joints");
        assert_eq!(order, 2 * n + 2, "{n} joints");
    }
}

#[test]
fn the_reduced_model_needs_the_fourth_derivative() {
    for n in [1, 3, 5] {
        assert_eq!(elastic_order(n, true), (4, None), "{n} joints");
    }
}

#[test]
fn an_order_past_the_limit_is_refused_by_name() {
    let n = MAX_ELASTIC_ORDER / 2;
    let (order, why) = elastic_order(n, false);
    assert_eq!(order, 2 * n + 2);
    let why = why.expect("refused");
    assert!(why.contains(&format!("{order}th derivative")), "{why}");
    assert!(why.contains("simplified_rotors = true"), "{why}");
}
