//! Thousands of seeded random problems (m ∈ 1..=6, n ∈ m..=m+4; feasible and infeasible; with
//! and without drift; bounds that contain or exclude zero), every method checked against the
//! independent references of `common`: a standard-form simplex for the maximum scale, brute-force
//! enumeration of the minimum-norm QP (n ≤ 6) and an LP certificate of the KKT conditions (all n).
//! Basic SNS's shortfall against the maximum scale is measured and printed.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)] // test code: unwraps of known-good values, index loops over parallel arrays

mod common;

use common::{
    Kind, RandomProblem, enumerated_min_norm, kkt_violation, random_problem, reference_max_scale,
    vertex_max_scale,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robodyn::nalgebra::{DMatrix, DVector};
use robodyn::sns::{Method, Options, SnsError, Solution, solve};

const TASK_TOL: f64 = 1e-10;
const SCALE_TOL: f64 = 1e-10;
const NORM_TOL: f64 = 1e-9;
const KKT_TOL: f64 = 1e-8;

/// Bounds hold exactly, the task equation holds, s ∈ [0, 1].
fn check_solution(p: &RandomProblem, sol: &Solution, what: &str) {
    assert!(
        (0.0..=1.0).contains(&sol.scale),
        "{what}: scale {}",
        sol.scale
    );
    for i in 0..p.lo.len() {
        assert!(
            sol.u[i] >= p.lo[i] && sol.u[i] <= p.hi[i],
            "{what}: joint {i} = {} outside [{}, {}]",
            sol.u[i],
            p.lo[i],
            p.hi[i]
        );
    }
    let r = &p.j * &sol.u + p.drift() - &p.x * sol.scale;
    assert!(r.amax() <= TASK_TOL, "{what}: task residual {}", r.amax());
    assert!(sol.task_residual <= TASK_TOL);
    assert!((sol.norm - sol.u.norm()).abs() <= 1e-12 * (1.0 + sol.norm));
}

/// The scaled pseudoinverse recomputed independently: u(s) = J⁺(s x − d), the largest s ≤ 1 in
/// bounds found by per-joint ratios.
fn reference_scaled(p: &RandomProblem) -> Option<(f64, DVector<f64>)> {
    let pinv = p.j.clone().pseudo_inverse(1e-14).unwrap();
    let a = &pinv * &p.x;
    let b = -(&pinv * p.drift());
    let (mut smin, mut smax) = (0.0_f64, 1.0_f64);
    for i in 0..a.len() {
        if a[i] == 0.0 {
            if b[i] < p.lo[i] - 1e-12 || b[i] > p.hi[i] + 1e-12 {
                return None;
            }
            continue;
        }
        let (l, h) = ((p.lo[i] - b[i]) / a[i], (p.hi[i] - b[i]) / a[i]);
        let (l, h) = if a[i] > 0.0 { (l, h) } else { (h, l) };
        smin = smin.max(l);
        smax = smax.min(h);
    }
    (smax >= smin - 1e-12).then(|| (smax, &a * smax + &b))
}

#[derive(Default)]
struct Stats {
    problems: usize,
    feasible: usize,
    infeasible: usize,
    full_scale: usize,
    basic_short: usize,
    basic_short_sum: f64,
    basic_short_max: f64,
    basic_none: usize,
    basic_full_not_min_norm: usize,
    basic_full: usize,
    basic_excess_norm_max: f64,
    scaled_short: usize,
    enumerated: usize,
    max_scale_error: f64,
    max_norm_error: f64,
    max_kkt: f64,
    max_task_residual: f64,
    plain_feasible: usize,
    plain_short: usize,
    plain_short_sum: f64,
    plain_short_max: f64,
}

fn task_residual(p: &RandomProblem, sol: &Solution) -> f64 {
    (&p.j * &sol.u + p.drift() - &p.x * sol.scale).amax()
}

fn run_problem(p: &RandomProblem, stats: &mut Stats) {
    let n = p.lo.len();
    let problem = p.problem();
    let opts = Options::default();
    let reference = reference_max_scale(&p.j, &p.x, &p.drift(), &p.lo, &p.hi);
    stats.problems += 1;

    let optimal = solve(&problem, Method::Optimal, &opts);
    let basic = solve(&problem, Method::Basic, &opts);
    let scaled = solve(&problem, Method::ScaledPseudoinverse, &opts);

    let Some((s_ref, _)) = reference else {
        stats.infeasible += 1;
        assert_eq!(
            optimal,
            Err(SnsError::Infeasible),
            "optimal on an infeasible problem"
        );
        assert!(
            basic.is_err() && scaled.is_err(),
            "heuristics succeeded on an infeasible problem"
        );
        return;
    };
    stats.feasible += 1;
    if s_ref >= 1.0 - SCALE_TOL {
        stats.full_scale += 1;
    }

    // Optimal: exact maximum scale and minimum norm at that scale.
    let opt = optimal
        .unwrap_or_else(|e| panic!("optimal failed on a feasible problem: {e} ({:?})", p.kind));
    check_solution(p, &opt, "optimal");
    stats.max_task_residual = stats.max_task_residual.max(task_residual(p, &opt));
    assert!(
        (opt.scale - s_ref).abs() <= SCALE_TOL,
        "optimal scale {} vs LP {}",
        opt.scale,
        s_ref
    );
    stats.max_scale_error = stats.max_scale_error.max((opt.scale - s_ref).abs());
    let kkt = kkt_violation(&p.j, opt.u.as_slice(), &p.lo, &p.hi);
    stats.max_kkt = stats.max_kkt.max(kkt / (1.0 + opt.norm));
    assert!(kkt <= KKT_TOL * (1.0 + opt.norm), "KKT violation {kkt}");
    let t = &p.x * s_ref - p.drift();
    let min_norm = if n <= 6 {
        stats.enumerated += 1;
        let best = enumerated_min_norm(&p.j, &t, &p.lo, &p.hi)
            .expect("enumeration found no feasible point");
        assert!(
            (opt.norm - best).abs() <= NORM_TOL * (1.0 + best),
            "optimal norm {} vs enumeration {}",
            opt.norm,
            best
        );
        stats.max_norm_error = stats
            .max_norm_error
            .max((opt.norm - best).abs() / (1.0 + best));
        Some(best)
    } else {
        None
    };

    // Basic: feasible output, never above the maximum; measure the shortfall.
    match basic {
        Ok(sol) => {
            check_solution(p, &sol, "basic");
            stats.max_task_residual = stats.max_task_residual.max(task_residual(p, &sol));
            assert!(
                sol.scale <= s_ref + SCALE_TOL,
                "basic scale {} above LP max {}",
                sol.scale,
                s_ref
            );
            let short = s_ref - sol.scale;
            if p.kind == Kind::Plain {
                stats.plain_feasible += 1;
                if short > SCALE_TOL {
                    stats.plain_short += 1;
                    stats.plain_short_sum += short;
                    stats.plain_short_max = stats.plain_short_max.max(short);
                }
            }
            if short > SCALE_TOL {
                stats.basic_short += 1;
                stats.basic_short_sum += short;
                stats.basic_short_max = stats.basic_short_max.max(short);
            }
            if sol.scale == 1.0 && s_ref >= 1.0 - SCALE_TOL {
                stats.basic_full += 1;
                assert!(
                    sol.norm >= opt.norm - NORM_TOL * (1.0 + opt.norm),
                    "basic below the minimum norm"
                );
                if let Some(best) = min_norm {
                    assert!(sol.norm >= best - NORM_TOL * (1.0 + best));
                }
                let excess = sol.norm - opt.norm;
                if excess > NORM_TOL * (1.0 + opt.norm) {
                    stats.basic_full_not_min_norm += 1;
                    stats.basic_excess_norm_max =
                        stats.basic_excess_norm_max.max(excess / opt.norm);
                }
            }
        }
        Err(SnsError::NoAdmissibleScale { .. }) => {
            assert_ne!(
                p.kind,
                Kind::Plain,
                "basic cannot fail with 0 inside the bounds and no drift"
            );
            stats.basic_none += 1;
        }
        Err(e) => panic!("basic failed: {e}"),
    }

    // Scaled pseudoinverse: matches its independent recomputation.
    match (scaled, reference_scaled(p)) {
        (Ok(sol), Some((s, u))) => {
            check_solution(p, &sol, "scaled");
            stats.max_task_residual = stats.max_task_residual.max(task_residual(p, &sol));
            // Two different pseudoinverse computations (pivoted QR here, SVD in the reference) on
            // Jacobians with condition numbers up to 1e4 agree to about ε·κ², not to the 1e-10 of an
            // exact LP optimum.
            assert!(
                (sol.scale - s).abs() <= 1e-8,
                "scaled {} vs reference {}",
                sol.scale,
                s
            );
            assert!((&sol.u - u).amax() <= 1e-8);
            assert!(sol.scale <= s_ref + SCALE_TOL);
            if s_ref - sol.scale > SCALE_TOL {
                stats.scaled_short += 1;
            }
        }
        (Err(SnsError::NoAdmissibleScale { .. }), None) => {}
        (got, want) => panic!(
            "scaled mismatch: {:?} vs reference {:?}",
            got.map(|s| s.scale),
            want.map(|w| w.0)
        ),
    }
}

#[test]
fn reference_simplex_agrees_with_vertex_enumeration() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut checked = 0;
    for case in 0..300 {
        let m = rng.gen_range(1..=3);
        let n = m + rng.gen_range(0..=2);
        let kind = [Kind::Plain, Kind::FeasibleDrift, Kind::Shifted][case % 3];
        let p = random_problem(&mut rng, m, n, kind);
        let lp = reference_max_scale(&p.j, &p.x, &p.drift(), &p.lo, &p.hi).map(|r| r.0);
        let brute = vertex_max_scale(&p.j, &p.x, &p.drift(), &p.lo, &p.hi);
        match (lp, brute) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-8, "{a} vs {b}"),
            (None, None) => {}
            other => panic!("reference LP and enumeration disagree: {other:?}"),
        }
        checked += 1;
    }
    assert_eq!(checked, 300);
}

#[test]
fn random_problems_against_independent_references() {
    let mut rng = ChaCha8Rng::seed_from_u64(20_180_711);
    let mut stats = Stats::default();
    let mut per_kind = [0usize; 3];
    let cases: usize = std::env::var("SNS_RANDOM_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000);
    for case in 0..cases {
        let m = rng.gen_range(1..=6);
        let n = m + rng.gen_range(0..=4);
        let kind = match case % 5 {
            0 | 1 => Kind::Plain,
            2 | 3 => Kind::FeasibleDrift,
            _ => Kind::Shifted,
        };
        per_kind[kind as usize] += 1;
        let p = random_problem(&mut rng, m, n, kind);
        run_problem(&p, &mut stats);
    }
    let s = &stats;
    println!(
        "SNS random comparison: {} problems ({} plain, {} with feasible drift, {} shifted bounds)",
        s.problems, per_kind[0], per_kind[1], per_kind[2]
    );
    println!(
        "  feasible {} (of which s_max = 1: {}), infeasible {}; min-norm enumeration on {}",
        s.feasible, s.full_scale, s.infeasible, s.enumerated
    );
    println!(
        "  basic SNS below the LP maximum scale: {} of {} feasible ({:.1}%), mean shortfall {:.4}, max {:.4}; found nothing: {}",
        s.basic_short,
        s.feasible,
        100.0 * s.basic_short as f64 / s.feasible as f64,
        if s.basic_short > 0 {
            s.basic_short_sum / s.basic_short as f64
        } else {
            0.0
        },
        s.basic_short_max,
        s.basic_none
    );
    println!(
        "  basic SNS at s = 1 but above the minimum norm: {} of {} ({:.1}%), max relative excess {:.3}",
        s.basic_full_not_min_norm,
        s.basic_full,
        100.0 * s.basic_full_not_min_norm as f64 / s.basic_full.max(1) as f64,
        s.basic_excess_norm_max
    );
    println!(
        "  of which plain problems (no drift, 0 within bounds): {} of {} ({:.1}%), mean shortfall {:.4}, max {:.4}",
        s.plain_short,
        s.plain_feasible,
        100.0 * s.plain_short as f64 / s.plain_feasible.max(1) as f64,
        if s.plain_short > 0 {
            s.plain_short_sum / s.plain_short as f64
        } else {
            0.0
        },
        s.plain_short_max
    );
    println!(
        "  scaled pseudoinverse below the LP maximum: {} of {}",
        s.scaled_short, s.feasible
    );
    println!(
        "  optimal vs references: max |s − s_LP| {:.1e}, max relative norm error {:.1e}, max KKT violation {:.1e}; max task residual (all methods) {:.1e}",
        s.max_scale_error, s.max_norm_error, s.max_kkt, s.max_task_residual
    );
    assert_eq!(s.problems, cases);
    assert!(
        s.infeasible > 0
            && s.feasible > s.infeasible
            && s.full_scale > 0
            && s.full_scale < s.feasible
    );
}

#[test]
fn one_row_tasks_match_a_closed_form_maximum() {
    // m = 1 without drift and with 0 inside the bounds: the reachable task values form the interval
    // [Σ min(J_i lo_i, J_i hi_i), Σ max(J_i lo_i, J_i hi_i)], so s_max = min(1, reach / |x|).
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..500 {
        let n = rng.gen_range(1..=6);
        let p = random_problem(&mut rng, 1, n, Kind::Plain);
        let (mut reach_lo, mut reach_hi) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = (p.j[(0, i)] * p.lo[i], p.j[(0, i)] * p.hi[i]);
            reach_lo += a.min(b);
            reach_hi += a.max(b);
        }
        let x = p.x[0];
        let expected = if x > 0.0 {
            (reach_hi / x).min(1.0)
        } else if x < 0.0 {
            (reach_lo / x).min(1.0)
        } else {
            1.0
        };
        let sol = solve(&p.problem(), Method::Optimal, &Options::default()).unwrap();
        assert!(
            (sol.scale - expected).abs() < 1e-12,
            "{} vs {}",
            sol.scale,
            expected
        );
        let _ = DMatrix::<f64>::zeros(1, 1);
    }
}
