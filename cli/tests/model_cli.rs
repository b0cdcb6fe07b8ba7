//! `robodyn show`, `eval`, `generate`, `reduce` and the default command, through the built
//! binary: the printed formulas of `show` evaluate to the numbers of `eval`, `reduce` is
//! consistent with itself (its zero-force torque gives zero force), and errors are clean.

use robodyn_codegen::model::scalar::{Scalar, parse};
use serde_json::Value;
use std::collections::HashMap;
use std::process::{Command, Output};

fn robodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_robodyn"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run robodyn")
}

fn stdout(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&stdout(&robodyn(args))).expect("valid JSON")
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

#[test]
fn default_command_shows_the_seed_model() {
    let out = stdout(&robodyn(&[]));
    assert!(
        out.contains("coordinates: q = (theta1, theta2, thetam1, thetam2)"),
        "{out}"
    );
    assert!(out.contains("p = 5"), "{out}");
    assert!(out.contains("M14 = a5"), "{out}");
}

#[test]
fn show_formulas_evaluate_to_eval_numbers() {
    let q = [0.3, -1.1, 0.2, 0.5];
    let qs = format!("--q={}", q.map(|x| x.to_string()).join(","));
    let e = json(&["eval", "models/planar_2r_elastic.toml", &qs]);
    let mut env: HashMap<String, f64> = HashMap::new();
    for (k, v) in e["parameters"].as_object().expect("parameters") {
        env.insert(k.clone(), num(v));
    }
    for (i, v) in e["inertial"]["values"]
        .as_array()
        .expect("values")
        .iter()
        .enumerate()
    {
        env.insert(format!("a{}", i + 1), num(v));
    }
    for (i, n) in ["theta1", "theta2", "thetam1", "thetam2"]
        .iter()
        .enumerate()
    {
        env.insert(n.to_string(), q[i]);
    }
    let shown = stdout(&robodyn(&["show", "models/planar_2r_elastic.toml"]));
    let mut checked = 0;
    for line in shown.lines() {
        let t = line.trim();
        let Some(rest) = t.strip_prefix('M') else {
            continue;
        };
        let Some((ij, formula)) = rest.split_once(" = ") else {
            continue;
        };
        let (i, j) = (ij.as_bytes()[0] - b'1', ij.as_bytes()[1] - b'1');
        let expr = parse(formula, &mut |n| {
            env.get(n)
                .map(|&v| Scalar::Num(robodyn_codegen::expr::Number::Float(v)))
                .ok_or(robodyn_codegen::model::scalar::Unresolved::Unknown {
                    message: format!("unknown {n}"),
                    help: None,
                })
        })
        .expect("formula parses");
        let value = expr.eval(&|_| f64::NAN);
        let expected = num(&e["M"][i as usize][j as usize]);
        assert!(
            (value - expected).abs() < 1e-12,
            "M{ij}: show gives {value}, eval {expected}"
        );
        checked += 1;
    }
    assert_eq!(checked, 10, "every upper-triangle entry is printed");
}

#[test]
fn eval_has_every_documented_key() {
    let e = json(&[
        "eval",
        "models/planar_4r.toml",
        "--q=0,1.5707963267948966,0,1.5707963267948966",
        "--qd=1,0,0,-1",
        "--qdd=0,1,0,0",
    ]);
    for k in [
        "coordinates",
        "M",
        "tau",
        "c",
        "g",
        "inertial",
        "dynamic",
        "frames",
    ] {
        assert!(e.get(k).is_some(), "missing key {k}");
    }
    for k in ["names", "values", "Y_M"] {
        assert!(e["inertial"].get(k).is_some(), "missing inertial.{k}");
    }
    for k in ["names", "values", "Y"] {
        assert!(e["dynamic"].get(k).is_some(), "missing dynamic.{k}");
    }
    let tool = &e["frames"]["tool"];
    for k in ["position", "rotation", "J", "Jdot_qd"] {
        assert!(tool.get(k).is_some(), "missing frames.tool.{k}");
    }
    // Y a = tau, through the JSON alone
    let y = e["dynamic"]["Y"].as_array().expect("Y");
    let a: Vec<f64> = e["dynamic"]["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(num)
        .collect();
    for (i, row) in y.iter().enumerate() {
        let s: f64 = row
            .as_array()
            .expect("row")
            .iter()
            .zip(&a)
            .map(|(y, a)| num(y) * a)
            .sum();
        assert!((s - num(&e["tau"][i])).abs() < 1e-12);
    }
}

#[test]
fn set_overrides_a_parameter_and_unknown_names_are_reported() {
    let a = json(&["eval", "models/planar_2r_elastic.toml", "--set", "m2=3.0"]);
    assert_eq!(num(&a["parameters"]["m2"]), 3.0);
    let out = robodyn(&[
        "eval",
        "models/planar_2r_elastic.toml",
        "--set",
        "mass2=3.0",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no symbolic parameter `mass2`") && err.contains("m2"),
        "{err}"
    );
    let out = robodyn(&["eval", "models/planar_2r_elastic.toml", "--q=1,2"]);
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("--q has 2 components but the model has 4 coordinates")
    );
    let out = robodyn(&["eval", "models/planar_2r_elastic.toml", "--q=1,nan,0,0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("component 2"));
}

#[test]
fn reduce_zero_force_torque_gives_zero_force() {
    let base = [
        "reduce",
        "models/planar_4r.toml",
        "--fix",
        "q3,q4",
        "--q=0.1,0.2,0.3,0.4",
        "--qd=1,-1,0,0",
    ];
    let mut args: Vec<&str> = base.to_vec();
    args.push("--tau=1,0.5,0,0");
    let r = json(&args);
    let qdd: Vec<f64> = r["qdd"].as_array().expect("qdd").iter().map(num).collect();
    assert_eq!(qdd.len(), 4);
    assert_eq!((qdd[2], qdd[3]), (0.0, 0.0));
    let tz: Vec<f64> = r["tau_zero_force"]
        .as_array()
        .expect("tau")
        .iter()
        .map(num)
        .collect();
    assert_eq!((tz[0], tz[1]), (1.0, 0.5));
    let t = format!(
        "--tau={}",
        tz.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    );
    let mut args2: Vec<&str> = base.to_vec();
    args2.push(&t);
    let r2 = json(&args2);
    for l in r2["lambda"].as_array().expect("lambda") {
        assert!(num(l).abs() < 1e-12, "λ = {l}");
    }
    // the free accelerations do not depend on τ_b
    let qdd2: Vec<f64> = r2["qdd"].as_array().expect("qdd").iter().map(num).collect();
    assert!((qdd2[0] - qdd[0]).abs() < 1e-12 && (qdd2[1] - qdd[1]).abs() < 1e-12);
    // a moving fixed coordinate is an input error
    let out = robodyn(&[
        "reduce",
        "models/planar_4r.toml",
        "--fix",
        "q3",
        "--qd=0,0,1,0",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fixed coordinate `q3`"));
}

#[test]
fn generate_draws_no_progress_when_stderr_is_not_a_terminal_or_quiet() {
    // stderr is a pipe here: no bar, no escape codes, with or without --quiet
    let plain = robodyn(&["generate", "models/panda.toml"]);
    let quiet = robodyn(&["generate", "models/panda.toml", "--quiet"]);
    for o in [&plain, &quiet] {
        assert!(o.status.success());
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_eq!(plain.stdout, quiet.stdout, "--quiet changes only the bar");
}

/// `robodyn generate` of the Panda under a pseudo-terminal (`script` of util-linux): returns
/// what the terminal received.
fn on_a_terminal(quiet: bool) -> String {
    let out = std::env::temp_dir().join(format!(
        "robodyn-progress-{}-{quiet}.rs",
        std::process::id()
    ));
    let cmd = format!(
        "{} generate models/panda.toml -o {}{}",
        env!("CARGO_BIN_EXE_robodyn"),
        out.display(),
        if quiet { " --quiet" } else { "" }
    );
    let o = Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("`script` (util-linux) runs the command on a pseudo-terminal");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = std::fs::read_to_string(&out).expect("the module was written");
    assert!(written.contains("pub mod panda {"));
    let _ = std::fs::remove_file(&out);
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn generate_draws_a_progress_bar_on_a_terminal_unless_quiet() {
    let terminal = on_a_terminal(false);
    assert!(terminal.contains("generating panda"), "{terminal:?}");
    let quiet = on_a_terminal(true);
    assert!(!quiet.contains("generating"), "{quiet:?}");
}

#[test]
fn generate_writes_the_module_and_is_deterministic() {
    let a = stdout(&robodyn(&["generate", "models/planar_4r.toml"]));
    let b = stdout(&robodyn(&["generate", "models/planar_4r.toml"]));
    assert_eq!(a, b);
    assert!(a.starts_with("// @generated by robodyn-codegen"));
    assert!(a.contains("pub mod planar_4r {"));
    assert!(
        !a.contains("/work/") && !a.contains("/home/") && !a.contains("/tmp/"),
        "no absolute path"
    );
}

/// `show --fix` on a floating base: the base stays free (its six velocity coordinates lead the
/// free block), the blocks have the sizes of the reduced model, and the base's linear block is
/// the total mass of everything that moves with it (links, base, rotors: 3.1 + 1.2 + 0.3 + 0.8 +
/// 0.2 kg in the model file), whatever is held fixed.
#[test]
fn show_fix_on_a_floating_base_keeps_the_base_free() {
    let text = stdout(&robodyn(&[
        "show",
        "tests/models/floating_2r_elastic.toml",
        "--fix",
        "j2",
    ]));
    let head = text.lines().next().expect("heading");
    assert!(
        head.contains("(floating base)") && head.contains("q_b = (j2)"),
        "{head}"
    );
    assert!(
        head.contains("base_vx") && head.contains("j1, jm1, jm2) free"),
        "{head}"
    );
    // 6 base + 3 free velocity coordinates, 1 fixed
    let count = |prefix: &str| {
        text.lines()
            .filter(|l| l.trim_start().starts_with(prefix))
            .count()
    };
    assert_eq!(count("M_aa["), 9 * 10 / 2);
    assert_eq!(count("M_ab["), 9);
    assert_eq!(count("n_a["), 9);
    assert_eq!(count("n_b["), 1);
    for k in 1..=3 {
        let line = format!("  M_aa[{k}][{k}] = 28/5");
        assert!(text.lines().any(|l| l == line), "no `{line}` in\n{text}");
    }
    let latex = stdout(&robodyn(&[
        "show",
        "tests/models/floating_2r_elastic.toml",
        "--fix",
        "j2",
        "--format",
        "latex",
    ]));
    assert!(latex.contains("M_{aa,11} &= \\frac{28}{5}"));
    let out = robodyn(&[
        "show",
        "tests/models/floating_2r_elastic.toml",
        "--fix",
        "j9",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`j9` is not a coordinate"));
}
