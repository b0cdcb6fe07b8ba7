//! Physically consistent parameters: link masses, centres of mass and inertia tensors whose
//! minimal coefficients fit the identified ones, with every link's pseudo-inertia
//!
//! `J = [[Σ, h], [hᵀ, m]]`, `Σ = ½ tr(I_o) 1 − I_o`, `h = m c`
//!
//! (`I_o` the inertia about the link-frame origin) positive semi-definite: mass ≥ 0, inertia
//! positive semi-definite and the triangle inequalities, all at once (Wensing, Kim, Slotine,
//! "Linear matrix inequalities for physically consistent inertial parameter identification",
//! RA-L 2018).
//!
//! Method: the log-Cholesky parametrization (Rucker, Wensing, "Smooth parameterization of rigid
//! body inertia", RA-L 2022), `J = U Uᵀ` with
//! `U = e^α [[e^{d1}, s12, s13, t1], [0, e^{d2}, s23, t2], [0, 0, e^{d3}, t3], [0, 0, 0, 1]]`,
//! ten unconstrained numbers per link, so every iterate is consistent; Levenberg–Marquardt on
//! the residuals `Lᵀ (a(θ) − â)` (`L Lᵀ` the information matrix of the estimate `â`, i.e. the
//! least-squares cost of the coefficients in units of the noise) and `√λ (θ − θ_prior)`, the
//! regularization towards a prior that also picks a point in the directions the data cannot
//! see. Continuation in `λ`: it starts at the data cost at the prior and is divided by 100 per
//! stage down to the requested value, each stage warm-started. Other parameters (rotor
//! inertias, stiffnesses, friction) are estimated in units of their prior values, those marked
//! `nonnegative` kept `≥ 0` by projecting each step on the bound. Jacobians by central
//! differences.
//!
//! Polish: where the optimum puts a link on the boundary of the cone (a pseudo-inertia of lower
//! rank), the log-Cholesky coordinates would have to reach −∞ and Levenberg–Marquardt stalls
//! short of it. The solution is then refined in the convex problem itself: in the
//! pseudo-inertia entries the coefficients are affine, and accelerated projected gradient
//! (FISTA with restarts; eigenvalues clamped at zero, bounds clamped) converges to the optimum
//! of the data cost. Its gradient lies in the span the data sees, so the prior's choice in the
//! other directions is kept.

use super::error::IdentificationError;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};

/// Levenberg–Marquardt iterations at most, per continuation stage.
const MAX_ITERATIONS: usize = 2000;

/// Where one link's mass properties sit in the model's parameter vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name for messages.
    pub name: String,
    /// Mass.
    pub mass: usize,
    /// Centre of mass (x, y, z).
    pub com: [usize; 3],
    /// Inertia tensor about the centre of mass, `[xx, yy, zz, xy, xz, yz]` (tensor entries).
    pub inertia: [usize; 6],
}

/// A consistent-parameter problem.
pub struct Problem<'a> {
    /// Model coefficients `a` from the model's parameter vector.
    pub coefficients: &'a dyn Fn(&[f64]) -> Vec<f64>,
    /// The links whose mass properties are estimated.
    pub links: Vec<Link>,
    /// Other parameters estimated without the pseudo-inertia constraint (rotor inertias,
    /// stiffnesses, friction...).
    pub free: Vec<usize>,
    /// Those of `free` that must stay `≥ 0` (friction coefficients, rotor inertias,
    /// stiffnesses): a bound the Levenberg–Marquardt steps are projected on.
    pub nonnegative: Vec<usize>,
    /// Prior parameter values (also the values of the parameters that are neither).
    pub prior: Vec<f64>,
    /// The unconstrained estimate `â` of the model coefficients.
    pub estimate: Vec<f64>,
    /// Its information matrix (inverse covariance).
    pub information: DMatrix<f64>,
    /// Weight `λ` of the regularization towards the prior.
    pub regularization: f64,
}

/// The consistent estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Consistent {
    /// Parameter values.
    pub parameters: Vec<f64>,
    /// Their model coefficients.
    pub coefficients: Vec<f64>,
    /// `(a − â)ᵀ Info (a − â)`: the least-squares cost the constraint adds (in units of σ²).
    pub cost: f64,
    /// Smallest eigenvalue of each link's pseudo-inertia.
    pub min_eigenvalue: Vec<f64>,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// Pseudo-inertia of mass `m`, centre of mass `c` and inertia `ic` about it.
pub fn pseudo_inertia(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix4<f64> {
    let io = ic + Matrix3::identity() * (m * c.norm_squared()) - c * c.transpose() * m;
    let sigma = Matrix3::identity() * (0.5 * io.trace()) - io;
    let h = c * m;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    j.fixed_view_mut::<3, 1>(0, 3).copy_from(&h);
    j.fixed_view_mut::<1, 3>(3, 0).copy_from(&h.transpose());
    j[(3, 3)] = m;
    j
}

/// Mass, centre of mass and inertia about it from a pseudo-inertia with `J₄₄ > 0`.
pub fn mass_properties(j: &Matrix4<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let m = j[(3, 3)];
    let h = j.fixed_view::<3, 1>(0, 3).into_owned();
    let sigma = j.fixed_view::<3, 3>(0, 0).into_owned();
    let io = Matrix3::identity() * sigma.trace() - sigma;
    let c = h / m;
    let ic = io - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
    (m, c, ic)
}

fn link_values(l: &Link, p: &[f64]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let [xx, yy, zz, xy, xz, yz] = l.inertia.map(|i| p[i]);
    (
        p[l.mass],
        Vector3::new(p[l.com[0]], p[l.com[1]], p[l.com[2]]),
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
    )
}

/// Writes a link's mass, centre of mass and inertia about it into the parameter vector `v`.
fn set_link(v: &mut [f64], l: &Link, m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) {
    v[l.mass] = m;
    for i in 0..3 {
        v[l.com[i]] = c[i];
    }
    let e = [
        ic[(0, 0)],
        ic[(1, 1)],
        ic[(2, 2)],
        ic[(0, 1)],
        ic[(0, 2)],
        ic[(1, 2)],
    ];
    for (i, val) in l.inertia.iter().zip(e) {
        v[*i] = val;
    }
}

/// `J = U Uᵀ` from the ten log-Cholesky numbers.
fn from_log_cholesky(t: &[f64]) -> Matrix4<f64> {
    let mut u = Matrix4::new(
        t[1].exp(),
        t[4],
        t[6],
        t[7],
        0.0,
        t[2].exp(),
        t[5],
        t[8],
        0.0,
        0.0,
        t[3].exp(),
        t[9],
        0.0,
        0.0,
        0.0,
        1.0,
    );
    u *= t[0].exp();
    u * u.transpose()
}

/// The log-Cholesky numbers of a positive definite `J`.
fn to_log_cholesky(j: &Matrix4<f64>) -> Option<[f64; 10]> {
    // J = U Uᵀ with U upper triangular: the Cholesky factor of J with rows and columns reversed
    let rev = Matrix4::from_fn(|r, c| j[(3 - r, 3 - c)]);
    let l = rev.cholesky()?.l();
    let u = Matrix4::from_fn(|r, c| l[(3 - r, 3 - c)]);
    let s = u[(3, 3)];
    let v = u / s;
    Some([
        s.ln(),
        v[(0, 0)].ln(),
        v[(1, 1)].ln(),
        v[(2, 2)].ln(),
        v[(0, 1)],
        v[(1, 2)],
        v[(0, 2)],
        v[(0, 3)],
        v[(1, 3)],
        v[(2, 3)],
    ])
}

struct Map<'a> {
    p: &'a Problem<'a>,
}

impl Map<'_> {
    fn dim(&self) -> usize {
        10 * self.p.links.len() + self.p.free.len()
    }
    fn parameters(&self, x: &[f64]) -> Vec<f64> {
        let mut v = self.p.prior.clone();
        for (k, l) in self.p.links.iter().enumerate() {
            let (m, c, ic) = mass_properties(&from_log_cholesky(&x[10 * k..10 * k + 10]));
            set_link(&mut v, l, m, &c, &ic);
        }
        let base = 10 * self.p.links.len();
        for (k, &i) in self.p.free.iter().enumerate() {
            v[i] = x[base + k] * self.free_scale(i);
        }
        v
    }
    fn free_scale(&self, i: usize) -> f64 {
        self.p.prior[i].abs().max(1e-6)
    }
}

fn bad(message: String) -> IdentificationError {
    IdentificationError::BadOption {
        option: "consistent parameters".into(),
        value: f64::NAN,
        message,
    }
}

/// Minimizes `‖r(x)‖²` from `x` (`m` residuals) by Levenberg–Marquardt with central-difference
/// Jacobians; returns the point and the iterations done. It stops when a step lowers the cost
/// by less than `flat_tol` relative.
fn levenberg_marquardt(
    residual: &dyn Fn(&[f64]) -> DVector<f64>,
    mut x: Vec<f64>,
    m: usize,
    flat_tol: f64,
    nonnegative: &[bool],
) -> (Vec<f64>, usize) {
    let n = x.len();
    let mut r = residual(&x);
    let mut cost = r.norm_squared();
    let mut mu: f64 = 1e-3;
    let mut iterations = 0;
    for it in 0..MAX_ITERATIONS {
        iterations = it + 1;
        let mut jac = DMatrix::zeros(m, n);
        for k in 0..n {
            let h = 1e-6 * x[k].abs().max(1.0);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            // one-sided at a bound, so that no residual is evaluated outside it
            let col = if nonnegative[k] && xm[k] < 0.0 {
                (residual(&xp) - &r) / h
            } else {
                (residual(&xp) - residual(&xm)) / (2.0 * h)
            };
            jac.set_column(k, &col);
        }
        // Marquardt scaling by the column norms (floored). One SVD of the scaled Jacobian
        // J D⁻¹ = U S Vᵀ per iteration gives the damped step for every μ,
        // D⁻¹ V diag(s / (s² + μ)) Uᵀ r (the normal equations would square a condition number
        // that is huge when the data are nearly noise free).
        let norms = DVector::from_fn(n, |k, _| jac.column(k).norm());
        let top = norms.max();
        let scale = norms.map(|v| v.max(1e-8 * top).max(1e-300));
        for k in 0..n {
            let mut c = jac.column_mut(k);
            c /= scale[k];
        }
        // With more residuals than unknowns, J D⁻¹ = Q R first (Householder, backward
        // stable), then the SVD of the square R = U S Vᵀ: the same S and V, and Uᵀ(Qᵀr) for
        // Uᵀr, at well under the cost of the tall SVD.
        let (square, qtr) = if m > n {
            let qr = jac.qr();
            let mut qtr = r.clone();
            qr.q_tr_mul(&mut qtr);
            (qr.r(), qtr.rows(0, n).into_owned())
        } else {
            (jac, r.clone())
        };
        let svd = square.svd(true, true);
        let (Some(u), Some(vt)) = (&svd.u, &svd.v_t) else {
            break;
        };
        let sv = &svd.singular_values;
        let tol = 1e-13 * sv.max();
        let utr = u.transpose() * &qtr;
        let mut improved = false;
        while mu < 1e16 {
            let coef = DVector::from_fn(sv.len(), |i, _| {
                let s = sv[i];
                if s > tol {
                    s / (s * s + mu) * utr[i]
                } else {
                    0.0
                }
            });
            let step = (vt.transpose() * coef).component_div(&scale);
            // a trust region in the log-Cholesky coordinates: no factor above e per step
            let big = step.amax();
            if big.is_nan() || big > 1.0 {
                mu *= 4.0;
                continue;
            }
            let xn: Vec<f64> = x
                .iter()
                .zip(step.iter())
                .zip(nonnegative)
                .map(|((x, s), &nn)| if nn { (x - s).max(0.0) } else { x - s })
                .collect();
            let rn = residual(&xn);
            let cn = rn.norm_squared();
            if cn.is_finite() && cn < cost {
                let small = step.norm() <= 1e-12 * (1.0 + DVector::from_column_slice(&x).norm());
                let flat = cost - cn <= flat_tol * cost;
                x = xn;
                r = rn;
                cost = cn;
                mu = (mu / 3.0).max(1e-12);
                improved = !(small || flat);
                break;
            }
            mu *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (x, iterations)
}

/// Accelerated projected-gradient iterations of the polish, at most.
const POLISH_ITERATIONS: usize = 300_000;

/// The ten entries of a pseudo-inertia's upper triangle, row by row, the off-diagonal ones
/// times √2: coordinates in which the Euclidean norm is the Frobenius norm of the matrix, so
/// that clamping eigenvalues is the Euclidean projection on the cone.
fn upper(j: &Matrix4<f64>) -> [f64; 10] {
    let mut out = [0.0; 10];
    let mut k = 0;
    for r in 0..4 {
        for c in r..4 {
            out[k] = if r == c {
                j[(r, c)]
            } else {
                j[(r, c)] * std::f64::consts::SQRT_2
            };
            k += 1;
        }
    }
    out
}

fn from_upper(u: &[f64]) -> Matrix4<f64> {
    let mut j = Matrix4::zeros();
    let mut k = 0;
    for r in 0..4 {
        for c in r..4 {
            let v = if r == c {
                u[k]
            } else {
                u[k] / std::f64::consts::SQRT_2
            };
            j[(r, c)] = v;
            j[(c, r)] = v;
            k += 1;
        }
    }
    j
}

/// The nearest positive semi-definite matrix (eigenvalues clamped at 0).
fn psd_projection(j: &Matrix4<f64>) -> Matrix4<f64> {
    let e = j.symmetric_eigen();
    let d = e.eigenvalues.map(|v| v.max(0.0));
    e.eigenvectors * Matrix4::from_diagonal(&d) * e.eigenvectors.transpose()
}

/// The convex problem behind the log-Cholesky one, solved from its solution. In the
/// pseudo-inertia entries `z` (and the free parameters) the coefficients are affine, so the
/// data cost `‖Lᵀ (a(z) − â)‖²` is a convex quadratic and the constraint set a product of
/// positive semi-definite cones and half-lines: accelerated projected gradient (FISTA with
/// restarts) converges to the optimum, where the log-Cholesky coordinates of a link on the
/// cone's boundary would have to reach −∞. The gradient lies in the span the data sees, so the
/// prior's choice in the directions it does not see is kept. `None` when a link has no mass
/// (its parameters are not defined) or nothing improves.
fn polish(problem: &Problem, start: &[f64], lt: &DMatrix<f64>) -> Option<Vec<f64>> {
    let nl = problem.links.len();
    let nz = 10 * nl + problem.free.len();
    let pm = problem.estimate.len();
    let mut z0 = Vec::with_capacity(nz);
    for l in &problem.links {
        let (m, c, ic) = link_values(l, start);
        if m.is_nan() || m <= 0.0 {
            return None;
        }
        z0.extend(upper(&pseudo_inertia(m, &c, &ic)));
    }
    z0.extend(problem.free.iter().map(|&i| start[i]));
    let params = |z: &[f64]| -> Option<Vec<f64>> {
        let mut v = start.to_vec();
        for (k, l) in problem.links.iter().enumerate() {
            let j = from_upper(&z[10 * k..10 * k + 10]);
            if j[(3, 3)].is_nan() || j[(3, 3)] <= 0.0 {
                return None;
            }
            let (m, c, ic) = mass_properties(&j);
            set_link(&mut v, l, m, &c, &ic);
        }
        for (k, &i) in problem.free.iter().enumerate() {
            v[i] = z[10 * nl + k];
        }
        Some(v)
    };
    let coef = |z: &[f64]| -> Option<DVector<f64>> {
        let a = (problem.coefficients)(&params(z)?);
        Some(DVector::from_vec(a))
    };
    // the affine map, exactly (central differences of an affine function)
    let a0 = coef(&z0)?;
    let mut g = DMatrix::zeros(pm, nz);
    for k in 0..nz {
        let h = 1e-3
            * z0[k]
                .abs()
                .max(1e-3 * z0.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        let (mut zp, mut zm) = (z0.clone(), z0.clone());
        zp[k] += h;
        zm[k] -= h;
        let col = (coef(&zp)? - coef(&zm)?) / (2.0 * h);
        g.set_column(k, &col);
    }
    let est = DVector::from_column_slice(&problem.estimate);
    let w = lt * &g;
    let r0 = lt * (&a0 - &est);
    // cost(z0 + d) = dᵀ H d / 2 + bᵀ d + ‖r0‖², H = 2 wᵀw, b = 2 wᵀ r0
    let hess = w.transpose() * &w * 2.0;
    let lin = w.transpose() * &r0 * 2.0;
    let c0 = r0.norm_squared();
    let z0v = DVector::from_column_slice(&z0);
    let cost_grad = |z: &DVector<f64>| {
        let d = z - &z0v;
        let hd = &hess * &d;
        (0.5 * d.dot(&hd) + lin.dot(&d) + c0, hd + &lin)
    };
    let lipschitz = hess.symmetric_eigenvalues().max();
    if !(lipschitz.is_finite() && lipschitz > 0.0) {
        return None;
    }
    let nonneg: Vec<bool> = problem
        .free
        .iter()
        .map(|i| problem.nonnegative.contains(i))
        .collect();
    let project = |z: &mut DVector<f64>| {
        for k in 0..nl {
            let j = psd_projection(&from_upper(&z.as_slice()[10 * k..10 * k + 10]));
            z.rows_mut(10 * k, 10).copy_from_slice(&upper(&j));
        }
        for (k, &nn) in nonneg.iter().enumerate() {
            if nn {
                z[10 * nl + k] = z[10 * nl + k].max(0.0);
            }
        }
    };
    let mut z = z0v.clone();
    let mut y = z.clone();
    let mut t = 1.0f64;
    let mut best = c0;
    let mut checkpoint = c0;
    let mut restarted = false;
    for it in 1..=POLISH_ITERATIONS {
        let (_, grad) = cost_grad(&y);
        let mut zn = &y - grad / lipschitz;
        project(&mut zn);
        let (cn, _) = cost_grad(&zn);
        if cn > best {
            if restarted {
                break; // not even a plain projected-gradient step helps: converged
            }
            // restart the momentum
            y = z.clone();
            t = 1.0;
            restarted = true;
            continue;
        }
        restarted = false;
        let tn = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
        y = &zn + (&zn - &z) * ((t - 1.0) / tn);
        z = zn;
        t = tn;
        best = cn;
        // stop when a thousand iterations gain less than 1e-13 of the cost
        if it % 1000 == 0 {
            if checkpoint - best <= 1e-13 * best {
                break;
            }
            checkpoint = best;
        }
    }
    if best.is_nan() || best >= c0 {
        return None;
    }
    params(z.as_slice())
}

/// Solves the consistent-parameter problem.
pub fn solve(problem: &Problem) -> Result<Consistent, IdentificationError> {
    let pm = problem.estimate.len();
    if problem.information.nrows() != pm || problem.information.ncols() != pm {
        return Err(bad(format!("information matrix is not {pm} x {pm}")));
    }
    let info = (&problem.information + problem.information.transpose()) * 0.5;
    let chol = info.clone().cholesky().ok_or_else(|| {
        bad("the information matrix of the estimate is not positive definite".into())
    })?;
    let lt = chol.l().transpose();
    let map = Map { p: problem };
    let n = map.dim();
    // prior point in the unconstrained coordinates
    let mut x0 = Vec::with_capacity(n);
    for l in &problem.links {
        let (m, c, ic) = link_values(l, &problem.prior);
        if m.is_nan() || m <= 0.0 {
            return Err(bad(format!(
                "link {}: the prior mass {m} is not positive",
                l.name
            )));
        }
        let mut j = pseudo_inertia(m, &c, &ic);
        // a prior on the boundary (a point mass, a rod) is moved just inside
        let eps = 1e-9 * (m + j.trace());
        let mut t = to_log_cholesky(&j);
        for _ in 0..20 {
            if t.is_some() {
                break;
            }
            let mineig = j.symmetric_eigenvalues().min();
            j += Matrix4::identity() * (eps - mineig.min(0.0) * 1.01);
            t = to_log_cholesky(&j);
        }
        x0.extend(t.ok_or_else(|| {
            bad(format!(
                "link {}: the prior's pseudo-inertia is not usable",
                l.name
            ))
        })?);
    }
    for &i in &problem.free {
        let x = problem.prior[i] / map.free_scale(i);
        x0.push(if problem.nonnegative.contains(&i) {
            x.max(0.0)
        } else {
            x
        });
    }
    let bounded: Vec<bool> = (0..n)
        .map(|k| {
            k >= 10 * problem.links.len()
                && problem
                    .nonnegative
                    .contains(&problem.free[k - 10 * problem.links.len()])
        })
        .collect();
    let residual = |x: &[f64], lambda: f64| -> DVector<f64> {
        let a = (problem.coefficients)(&map.parameters(x));
        let d = DVector::from_iterator(pm, a.iter().zip(&problem.estimate).map(|(a, e)| a - e));
        let data = &lt * d;
        let mut r = DVector::zeros(pm + n);
        r.rows_mut(0, pm).copy_from(&data);
        let w = lambda.sqrt();
        for k in 0..n {
            r[pm + k] = w * (x[k] - x0[k]);
        }
        r
    };
    // continuation: the prior's weight starts comparable to the data cost at the prior and is
    // divided by 100 per stage down to the requested λ, each stage warm-started
    let target = problem.regularization.max(0.0);
    let start = residual(&x0, 0.0).norm_squared() / n.max(1) as f64;
    let mut stages = vec![target];
    let mut l = start;
    while l > target * 100.0 && stages.len() < 40 {
        stages.insert(stages.len() - 1, l);
        l /= 100.0;
    }
    let mut x = x0.clone();
    let mut iterations = 0;
    for (k, &lambda) in stages.iter().enumerate() {
        // intermediate stages only need to get close; the last converges fully
        let flat_tol = if k + 1 == stages.len() { 1e-12 } else { 1e-6 };
        let (xs, its) = levenberg_marquardt(
            &|x: &[f64]| residual(x, lambda),
            x,
            pm + n,
            flat_tol,
            &bounded,
        );
        x = xs;
        iterations += its;
    }
    let parameters =
        polish(problem, &map.parameters(&x), &lt).unwrap_or_else(|| map.parameters(&x));
    let coefficients = (problem.coefficients)(&parameters);
    let d = DVector::from_iterator(
        pm,
        coefficients
            .iter()
            .zip(&problem.estimate)
            .map(|(a, e)| a - e),
    );
    let data_cost = (d.transpose() * &info * &d)[(0, 0)];
    let min_eigenvalue = problem
        .links
        .iter()
        .map(|l| {
            let (m, c, ic) = link_values(l, &parameters);
            pseudo_inertia(m, &c, &ic).symmetric_eigenvalues().min()
        })
        .collect();
    Ok(Consistent {
        parameters,
        coefficients,
        cost: data_cost,
        min_eigenvalue,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_cholesky_round_trip_and_pseudo_inertia_round_trip() {
        let c = Vector3::new(0.1, -0.05, 0.2);
        let ic = Matrix3::new(
            0.02, 0.001, -0.002, 0.001, 0.03, 0.0005, -0.002, 0.0005, 0.025,
        );
        let j = pseudo_inertia(2.5, &c, &ic);
        let (m, c2, ic2) = mass_properties(&j);
        assert!((m - 2.5).abs() < 1e-14 && (c2 - c).norm() < 1e-14 && (ic2 - ic).norm() < 1e-14);
        let t = to_log_cholesky(&j).unwrap();
        assert!((from_log_cholesky(&t) - j).norm() < 1e-13);
        // a solid box a×b×c of mass m: J = m/12 diag(a², b², c², 12)... with c = 0
        let (a, b, cc, mass) = (0.3f64, 0.2f64, 0.1f64, 3.0);
        let ibox = Matrix3::from_diagonal(&Vector3::new(
            b * b + cc * cc,
            a * a + cc * cc,
            a * a + b * b,
        )) * (mass / 12.0);
        let jb = pseudo_inertia(mass, &Vector3::zeros(), &ibox);
        let want = Matrix4::from_diagonal(&nalgebra::Vector4::new(a * a, b * b, cc * cc, 12.0))
            * (mass / 12.0);
        assert!((jb - want).norm() < 1e-15);
    }

    #[test]
    fn a_violated_triangle_inequality_has_a_negative_eigenvalue() {
        // Ixx > Iyy + Izz is impossible for a rigid body
        let ic = Matrix3::from_diagonal(&Vector3::new(0.5, 0.1, 0.1));
        let j = pseudo_inertia(1.0, &Vector3::zeros(), &ic);
        assert!(j.symmetric_eigenvalues().min() < 0.0);
    }

    /// One body: coefficients (m, m cx, Izz at the origin) from parameters (m, cx, cy, cz, I).
    fn one_body(p: &[f64]) -> Vec<f64> {
        vec![p[0], p[0] * p[1], p[6] + p[0] * (p[1] * p[1] + p[2] * p[2])]
    }

    fn link() -> Link {
        Link {
            name: "l".into(),
            mass: 0,
            com: [1, 2, 3],
            inertia: [4, 5, 6, 7, 8, 9],
        }
    }

    #[test]
    fn consistent_estimate_keeps_a_consistent_fit() {
        // the estimate comes from a consistent body: the constrained fit reproduces it
        let truth = [2.0, 0.1, 0.0, 0.0, 0.01, 0.012, 0.02, 0.0, 0.0, 0.0];
        let mut prior = truth.to_vec();
        prior[0] = 2.4;
        prior[6] = 0.03;
        let p = Problem {
            coefficients: &one_body,
            links: vec![link()],
            free: vec![],
            nonnegative: vec![],
            prior,
            estimate: one_body(&truth),
            information: DMatrix::identity(3, 3) * 1e28,
            regularization: 1e-6,
        };
        let s = solve(&p).unwrap();
        for (got, want) in s.coefficients.iter().zip(one_body(&truth)) {
            assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
        }
        assert!(s.min_eigenvalue[0] >= -1e-9);
    }

    /// One body and a viscous coefficient `fv` (parameter 10) seen directly as a coefficient.
    fn body_and_friction(p: &[f64]) -> Vec<f64> {
        let mut a = one_body(p);
        a.push(p[10]);
        a
    }

    #[test]
    fn a_negative_friction_estimate_is_held_at_zero() {
        let truth = [2.0, 0.1, 0.0, 0.0, 0.01, 0.012, 0.02, 0.0, 0.0, 0.0, 0.0];
        let mut estimate = one_body(&truth);
        // noise drove the friction estimate below zero; the body part is consistent
        estimate.push(-0.03);
        let problem = |nonnegative: Vec<usize>| Problem {
            coefficients: &body_and_friction,
            links: vec![link()],
            free: vec![10],
            nonnegative,
            prior: {
                let mut v = truth.to_vec();
                v[10] = 0.05;
                v
            },
            estimate: estimate.clone(),
            information: DMatrix::identity(4, 4) * 1e6,
            regularization: 1e-9,
        };
        let free = solve(&problem(vec![])).unwrap();
        assert!(
            (free.parameters[10] + 0.03).abs() < 1e-6,
            "unconstrained: {}",
            free.parameters[10]
        );
        let bounded = solve(&problem(vec![10])).unwrap();
        assert!(
            bounded.parameters[10] >= 0.0 && bounded.parameters[10] < 1e-6,
            "bounded: {}",
            bounded.parameters[10]
        );
        // the bound costs exactly the squared distance to it, in units of the noise
        assert!(
            (bounded.cost - 0.03f64.powi(2) * 1e6).abs() < 1e-3 * 900.0,
            "{}",
            bounded.cost
        );
        for (got, want) in bounded.coefficients[..3].iter().zip(one_body(&truth)) {
            assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
        }
    }

    #[test]
    fn inconsistent_estimate_is_projected_onto_consistent_bodies() {
        // estimate with negative mass: the fit keeps the mass at the boundary, J ⪰ 0
        let prior = vec![1.0, 0.1, 0.0, 0.0, 0.01, 0.01, 0.01, 0.0, 0.0, 0.0];
        let p = Problem {
            coefficients: &one_body,
            links: vec![link()],
            free: vec![],
            nonnegative: vec![],
            prior,
            estimate: vec![-0.5, 0.05, 0.02],
            information: DMatrix::identity(3, 3),
            regularization: 1e-8,
        };
        let s = solve(&p).unwrap();
        assert!(
            s.parameters[0] > 0.0 && s.parameters[0] < 0.05,
            "{:?}",
            s.parameters
        );
        assert!(s.min_eigenvalue[0] >= -1e-9);
        assert!(s.cost > 0.2);
    }
}
