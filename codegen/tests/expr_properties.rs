//! Property tests of the symbolic engine (`robodyn_codegen::expr`) on random expression trees over
//! three variables, built through the arena's smart constructors (which fold constants, flatten,
//! sort, collect like terms and rewrite `sin² + cos²`).
//!
//! The reference for every property is the tree itself, evaluated directly in `f64` with the
//! textbook formulas, never the engine:
//! - the folded DAG evaluates to the tree's value;
//! - `poly::expand` followed by `poly::to_expr` keeps the value;
//! - `Differentiator::diff` matches the complex-step derivative of the tree (exact to rounding)
//!   and, where it has converged, a Richardson-extrapolated central difference;
//! - `Substitution` matches evaluating the tree with the variable replaced by the value of the
//!   substituted tree;
//! - the emitted straight-line program (`emit::straight_line`, with its shared partial sums,
//!   weights and factors) of several trees at once evaluates to each tree's value, never costs
//!   more operations than the unrewritten program, and is the same program when built twice;
//! - building the same tree twice (or with the operands of every `+` and `·` swapped) gives the
//!   same `Id`.
//!
//! Tolerances are relative to a scale `S` of each tree, a bound on the magnitude of its terms
//! (sums and products of absolute values, with bounded functions counting as at least their
//! argument's scale), so that cancellation in a sum is not mistaken for an error.

use proptest::prelude::*;
use robodyn_codegen::emit::straight_line::StraightLine;
use robodyn_codegen::expr::eval::Program;
use robodyn_codegen::expr::poly;
use robodyn_codegen::expr::transform::{Differentiator, Substitution};
use robodyn_codegen::expr::{Arena, Id, Var};

/// The variables of the trees.
const VARS: [Var; 3] = [Var::Q(0), Var::Qd(1), Var::Param(0)];

/// A random expression, in the operations the brief names.
#[derive(Debug, Clone)]
enum Tree {
    Var(usize),
    /// The constant `k/2`.
    Half(i32),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Neg(Box<Tree>),
    Sin(Box<Tree>),
    Cos(Box<Tree>),
    /// `√(a² + b²)`.
    SqrtSquares(Box<Tree>, Box<Tree>),
    /// `1 / (1 + a²)`.
    RecipOnePlusSquare(Box<Tree>),
    /// `a^n`.
    Powi(Box<Tree>, u32),
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        3 => (0..VARS.len()).prop_map(Tree::Var),
        1 => (-6i32..=6).prop_map(Tree::Half),
    ];
    leaf.prop_recursive(5, 40, 2, |inner| {
        let b = |t: Tree| Box::new(t);
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Tree::Add(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Tree::Sub(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Tree::Mul(b(x), b(y))),
            inner.clone().prop_map(move |x| Tree::Neg(b(x))),
            inner.clone().prop_map(move |x| Tree::Sin(b(x))),
            inner.clone().prop_map(move |x| Tree::Cos(b(x))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Tree::SqrtSquares(b(x), b(y))),
            inner
                .clone()
                .prop_map(move |x| Tree::RecipOnePlusSquare(b(x))),
            (inner, 0u32..=4).prop_map(move |(x, n)| Tree::Powi(b(x), n)),
        ]
    })
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    [-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0]
}

/// Builds the tree through the arena's smart constructors. `swap` swaps the operands of every
/// commutative operation.
fn build(t: &Tree, a: &mut Arena, swap: bool) -> Id {
    let two = |x: &Tree, y: &Tree, a: &mut Arena| {
        let (x, y) = (build(x, a, swap), build(y, a, swap));
        if swap { (y, x) } else { (x, y) }
    };
    match t {
        Tree::Var(i) => a.var(VARS[*i]),
        Tree::Half(k) => a.num(robodyn_codegen::expr::Number::ratio(i128::from(*k), 2)),
        Tree::Add(x, y) => {
            let (x, y) = two(x, y, a);
            a.add2(x, y)
        }
        Tree::Sub(x, y) => {
            let (x, y) = (build(x, a, swap), build(y, a, swap));
            a.sub(x, y)
        }
        Tree::Mul(x, y) => {
            let (x, y) = two(x, y, a);
            a.mul2(x, y)
        }
        Tree::Neg(x) => {
            let x = build(x, a, swap);
            a.neg(x)
        }
        Tree::Sin(x) => {
            let x = build(x, a, swap);
            a.sin(x)
        }
        Tree::Cos(x) => {
            let x = build(x, a, swap);
            a.cos(x)
        }
        Tree::SqrtSquares(x, y) => {
            let (x, y) = two(x, y, a);
            let (x2, y2) = (a.powi(x, 2), a.powi(y, 2));
            let s = if swap { a.add2(y2, x2) } else { a.add2(x2, y2) };
            a.sqrt(s)
        }
        Tree::RecipOnePlusSquare(x) => {
            let x = build(x, a, swap);
            let x2 = a.powi(x, 2);
            let one = a.one();
            let d = if swap {
                a.add2(x2, one)
            } else {
                a.add2(one, x2)
            };
            a.recip(d).expect("1 + x² is not the constant zero")
        }
        Tree::Powi(x, n) => {
            let x = build(x, a, swap);
            a.powi(x, *n)
        }
    }
}

/// Direct `f64` evaluation of the tree.
fn value(t: &Tree, x: &[f64; 3]) -> f64 {
    match t {
        Tree::Var(i) => x[*i],
        Tree::Half(k) => f64::from(*k) / 2.0,
        Tree::Add(p, q) => value(p, x) + value(q, x),
        Tree::Sub(p, q) => value(p, x) - value(q, x),
        Tree::Mul(p, q) => value(p, x) * value(q, x),
        Tree::Neg(p) => -value(p, x),
        Tree::Sin(p) => value(p, x).sin(),
        Tree::Cos(p) => value(p, x).cos(),
        Tree::SqrtSquares(p, q) => (value(p, x).powi(2) + value(q, x).powi(2)).sqrt(),
        Tree::RecipOnePlusSquare(p) => 1.0 / (1.0 + value(p, x).powi(2)),
        Tree::Powi(p, n) => value(p, x).powi(*n as i32),
    }
}

/// The error scale `S` of the tree at `x` (see the module documentation).
fn scale(t: &Tree, x: &[f64; 3]) -> f64 {
    match t {
        Tree::Var(i) => x[*i].abs(),
        Tree::Half(k) => f64::from(*k).abs() / 2.0,
        Tree::Add(p, q) | Tree::Sub(p, q) => scale(p, x) + scale(q, x),
        Tree::Mul(p, q) => scale(p, x) * scale(q, x),
        Tree::Neg(p) => scale(p, x),
        Tree::Sin(p) | Tree::Cos(p) | Tree::RecipOnePlusSquare(p) => scale(p, x).max(1.0),
        Tree::SqrtSquares(p, q) => scale(p, x).hypot(scale(q, x)),
        Tree::Powi(p, n) => scale(p, x).powi(*n as i32),
    }
}

/// The smallest `a² + b²` under a square root of the tree at `x` (the derivative of `√` is
/// singular at zero).
fn min_sqrt_argument(t: &Tree, x: &[f64; 3]) -> f64 {
    match t {
        Tree::Var(_) | Tree::Half(_) => f64::INFINITY,
        Tree::Add(p, q) | Tree::Sub(p, q) | Tree::Mul(p, q) => {
            min_sqrt_argument(p, x).min(min_sqrt_argument(q, x))
        }
        Tree::Neg(p)
        | Tree::Sin(p)
        | Tree::Cos(p)
        | Tree::RecipOnePlusSquare(p)
        | Tree::Powi(p, _) => min_sqrt_argument(p, x),
        Tree::SqrtSquares(p, q) => (value(p, x).powi(2) + value(q, x).powi(2))
            .min(min_sqrt_argument(p, x))
            .min(min_sqrt_argument(q, x)),
    }
}

/// Replaces variable `i` of the tree by `by`.
fn substitute(t: &Tree, i: usize, by: &Tree) -> Tree {
    let s = |p: &Tree| Box::new(substitute(p, i, by));
    match t {
        Tree::Var(j) if *j == i => by.clone(),
        Tree::Var(_) | Tree::Half(_) => t.clone(),
        Tree::Add(p, q) => Tree::Add(s(p), s(q)),
        Tree::Sub(p, q) => Tree::Sub(s(p), s(q)),
        Tree::Mul(p, q) => Tree::Mul(s(p), s(q)),
        Tree::Neg(p) => Tree::Neg(s(p)),
        Tree::Sin(p) => Tree::Sin(s(p)),
        Tree::Cos(p) => Tree::Cos(s(p)),
        Tree::SqrtSquares(p, q) => Tree::SqrtSquares(s(p), s(q)),
        Tree::RecipOnePlusSquare(p) => Tree::RecipOnePlusSquare(s(p)),
        Tree::Powi(p, n) => Tree::Powi(s(p), *n),
    }
}

fn eval_dag(a: &Arena, id: Id, x: &[f64; 3]) -> f64 {
    Program::new(a, &[id]).eval(&|v| VARS.iter().position(|&w| w == v).map_or(f64::NAN, |i| x[i]))
        [0]
}

/// A complex number, for the complex-step derivative.
#[derive(Debug, Clone, Copy)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    fn real(re: f64) -> Self {
        Complex { re, im: 0.0 }
    }
    fn add(self, o: Self) -> Self {
        Complex {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }
    fn sub(self, o: Self) -> Self {
        Complex {
            re: self.re - o.re,
            im: self.im - o.im,
        }
    }
    fn mul(self, o: Self) -> Self {
        Complex {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
    fn neg(self) -> Self {
        Complex {
            re: -self.re,
            im: -self.im,
        }
    }
    /// `sin(a + ib) = sin a cosh b + i cos a sinh b`.
    fn sin(self) -> Self {
        Complex {
            re: self.re.sin() * self.im.cosh(),
            im: self.re.cos() * self.im.sinh(),
        }
    }
    /// `cos(a + ib) = cos a cosh b − i sin a sinh b`.
    fn cos(self) -> Self {
        Complex {
            re: self.re.cos() * self.im.cosh(),
            im: -self.re.sin() * self.im.sinh(),
        }
    }
    /// Principal square root of a number with a positive real part (no cancellation in the
    /// imaginary part: `im = b / (2 re)`).
    fn sqrt(self) -> Self {
        let re = ((self.re.hypot(self.im) + self.re) / 2.0).sqrt();
        Complex {
            re,
            im: self.im / (2.0 * re),
        }
    }
    fn recip(self) -> Self {
        let d = self.re * self.re + self.im * self.im;
        Complex {
            re: self.re / d,
            im: -self.im / d,
        }
    }
}

/// The tree evaluated in complex arithmetic.
fn complex_value(t: &Tree, x: &[Complex; 3]) -> Complex {
    match t {
        Tree::Var(i) => x[*i],
        Tree::Half(k) => Complex::real(f64::from(*k) / 2.0),
        Tree::Add(p, q) => complex_value(p, x).add(complex_value(q, x)),
        Tree::Sub(p, q) => complex_value(p, x).sub(complex_value(q, x)),
        Tree::Mul(p, q) => complex_value(p, x).mul(complex_value(q, x)),
        Tree::Neg(p) => complex_value(p, x).neg(),
        Tree::Sin(p) => complex_value(p, x).sin(),
        Tree::Cos(p) => complex_value(p, x).cos(),
        Tree::SqrtSquares(p, q) => {
            let (a, b) = (complex_value(p, x), complex_value(q, x));
            a.mul(a).add(b.mul(b)).sqrt()
        }
        Tree::RecipOnePlusSquare(p) => {
            let a = complex_value(p, x);
            Complex::real(1.0).add(a.mul(a)).recip()
        }
        Tree::Powi(p, n) => {
            let a = complex_value(p, x);
            (0..*n).fold(Complex::real(1.0), |acc, _| acc.mul(a))
        }
    }
}

/// `∂f/∂x_i` by the complex step, `Im f(x + i h e_i) / h` with `h = 1e-20`: no subtraction, so
/// exact to rounding (error O(h²)), however fast `f` varies.
fn complex_step(t: &Tree, x: &[f64; 3], i: usize) -> f64 {
    let h = 1e-20;
    let mut z = x.map(Complex::real);
    z[i].im = h;
    complex_value(t, &z).im / h
}

/// `∂f/∂x_i` by central differences with one Richardson step (error O(h⁴)), and the difference
/// from the same estimate at step `h/2` (a measure of its own error).
fn central_difference(t: &Tree, x: &[f64; 3], i: usize, h: f64) -> (f64, f64) {
    let d = |h: f64| {
        let (mut xp, mut xm) = (*x, *x);
        xp[i] += h;
        xm[i] -= h;
        (value(t, &xp) - value(t, &xm)) / (2.0 * h)
    };
    let richardson = |h: f64| (4.0 * d(h / 2.0) - d(h)) / 3.0;
    let (coarse, fine) = (richardson(h), richardson(h / 2.0));
    (fine, (fine - coarse).abs())
}

proptest! {
    // 1024 cases per property; `PROPTEST_CASES=N` searches longer.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1024),
        ..ProptestConfig::default()
    })]

    #[test]
    fn folded_dag_evaluates_like_the_tree(t in tree(), x in point()) {
        let mut a = Arena::new();
        let id = build(&t, &mut a, false);
        let (got, want) = (eval_dag(&a, id, &x), value(&t, &x));
        let tol = 1e-9 * scale(&t, &x).max(1.0);
        prop_assert!((got - want).abs() <= tol, "dag {got} vs tree {want} (tol {tol})");
    }

    #[test]
    fn expansion_keeps_the_value(t in tree(), x in point()) {
        let mut a = Arena::new();
        let id = build(&t, &mut a, false);
        // Past the term budget the engine falls back to the DAG form: nothing to compare.
        if let Ok(p) = poly::expand(&mut a, id, 2000) {
            let back = poly::to_expr(&mut a, &p);
            let (got, want) = (eval_dag(&a, back, &x), value(&t, &x));
            let tol = 1e-9 * scale(&t, &x).max(1.0);
            prop_assert!((got - want).abs() <= tol, "expanded {got} vs tree {want} (tol {tol})");
        }
    }

    #[test]
    fn derivative_matches_complex_step_and_central_differences(
        t in tree(), x in point(), i in 0..VARS.len()
    ) {
        prop_assume!(min_sqrt_argument(&t, &x) > 1e-4);
        let mut a = Arena::new();
        let id = build(&t, &mut a, false);
        let d = Differentiator::new(VARS[i]).diff(&mut a, id);
        let got = eval_dag(&a, d, &x);
        let scale = scale(&t, &x).max(1.0);
        // the complex step is exact to rounding: tight
        let exact = complex_step(&t, &x, i);
        let tol = 1e-9 * scale.max(exact.abs());
        prop_assert!((got - exact).abs() <= tol, "diff {got} vs complex step {exact} (tol {tol})");
        // central differences, wherever they have converged (fast oscillations such as
        // cos(x⁴·y⁴) need far smaller steps than 1e-3)
        let (fd, fd_error) = central_difference(&t, &x, i, 1e-3);
        if fd_error <= 1e-9 * scale.max(fd.abs()) {
            let tol = 1e-6 * scale.max(got.abs());
            prop_assert!((got - fd).abs() <= tol, "diff {got} vs finite difference {fd} (tol {tol})");
        }
    }

    #[test]
    fn substitution_matches_evaluation(t in tree(), by in tree(), x in point(), i in 0..VARS.len()) {
        let mut a = Arena::new();
        let id = build(&t, &mut a, false);
        let by_id = build(&by, &mut a, false);
        let var = VARS[i];
        let map = move |_: &mut Arena, v: Var| (v == var).then_some(by_id);
        let s = Substitution::new(&map).apply(&mut a, id);
        let direct = substitute(&t, i, &by);
        let (got, want) = (eval_dag(&a, s, &x), value(&direct, &x));
        let tol = 1e-9 * scale(&direct, &x).max(1.0);
        prop_assert!((got - want).abs() <= tol, "substituted {got} vs tree {want} (tol {tol})");
    }

    #[test]
    fn same_tree_same_id(t in tree()) {
        let mut a = Arena::new();
        let first = build(&t, &mut a, false);
        let len = a.len();
        let second = build(&t, &mut a, false);
        prop_assert_eq!(first, second);
        prop_assert_eq!(a.len(), len, "the second build created nodes");
    }

    #[test]
    fn commuted_tree_same_id(t in tree()) {
        let mut a = Arena::new();
        let first = build(&t, &mut a, false);
        let swapped = build(&t, &mut a, true);
        prop_assert_eq!(first, swapped);
    }

    #[test]
    fn straight_line_program_evaluates_like_the_trees(
        ts in proptest::collection::vec(tree(), 1..6),
        x in point(),
    ) {
        let mut a = Arena::new();
        let ids: Vec<Id> = ts.iter().map(|t| build(t, &mut a, false)).collect();
        let prog = StraightLine::new(&a, &ids);
        let env = |v: Var| x[VARS.iter().position(|w| *w == v).expect("tree variable")];
        let got = prog.eval(&env);
        for (t, g) in ts.iter().zip(&got) {
            let want = value(t, &x);
            let tol = 1e-9 * scale(t, &x).max(1.0);
            prop_assert!((g - want).abs() <= tol, "program {g} vs tree {want} (tol {tol})");
        }
        let plain = StraightLine::from_arena(&a, &ids).count();
        let opt = prog.count();
        prop_assert!(opt.mul + opt.add <= plain.mul + plain.add, "{opt:?} costs more than {plain:?}");
        let again = StraightLine::new(&a, &ids);
        prop_assert_eq!(&again.ops, &prog.ops);
        prop_assert_eq!(&again.outputs, &prog.outputs);
    }
}
