//! A model file seen by identification: its regressor `Y(q, q̇, q̈)` evaluated numerically from
//! the derivation (no compiled code), the identification layout of its coordinates (which are
//! actuated, which are motor coordinates of elastic joints), and the closed forms of its
//! coefficients as text. Shared by `robodyn identify` and `robodyn excite`.

use indicatif::ProgressBar;
use robodyn::identification::RegressorModel;
use robodyn::identification::dataset::Layout;
use robodyn_codegen::derivation::Derivation;
use robodyn_codegen::expr::eval::Program;
use robodyn_codegen::expr::print::{Style, render};
use robodyn_codegen::expr::{Var, poly};
use robodyn_codegen::numeric::Evaluator;

/// The regressor of a derived model at fixed parameter values; counts evaluations on an
/// optional progress bar.
pub struct EvaluatedModel<'d> {
    ev: Evaluator<'d>,
    d: &'d Derivation,
    progress: Option<ProgressBar>,
    /// The elastic inverse dynamics and the derivative order it needs, for elastic models.
    elastic: Option<(Program, usize)>,
}

impl<'d> EvaluatedModel<'d> {
    /// The model `d` at parameter values `params`.
    pub fn new(d: &'d Derivation, params: Vec<f64>) -> Self {
        let ev = Evaluator::new(d, params);
        let elastic = d
            .jets
            .elastic
            .as_ref()
            .filter(|e| e.unsupported.is_none())
            .map(|e| (ev.elastic_program(), e.order));
        EvaluatedModel {
            ev,
            d,
            progress: None,
            elastic,
        }
    }

    /// Every coordinate's `(q, q̇, q̈)` along the link jet `[q, q̇, q̈, …]` of an elastic model
    /// (the motors' from the exact elastic inverse dynamics); the jet itself for a rigid one.
    pub fn full_motion(&self, jet: &[Vec<f64>]) -> [Vec<f64>; 3] {
        let Some((program, order)) = &self.elastic else {
            return [jet[0].clone(), jet[1].clone(), jet[2].clone()];
        };
        let refs: Vec<&[f64]> = jet[..=*order].iter().map(Vec::as_slice).collect();
        let v = self.ev.elastic_inverse_dynamics(program, &refs);
        let e = self.d.robot.elastic().len();
        std::array::from_fn(|k| {
            let mut x = jet[k].clone();
            x.extend_from_slice(&v[k * e..(k + 1) * e]);
            x
        })
    }

    /// Ticks `bar` once per regressor evaluation.
    pub fn with_progress(mut self, bar: Option<ProgressBar>) -> Self {
        self.progress = bar;
        self
    }

    /// Values of the coefficients at the parameter values.
    pub fn coefficient_values(&self) -> &[f64] {
        self.ev.coefficients()
    }

    /// The coordinates' layout: elastic joints' link coordinates are not actuated (their `tau`
    /// is zero in free motion), their motor coordinates are.
    pub fn layout(&self) -> Layout {
        let r = &self.d.robot;
        let elastic = r.elastic();
        let joints = r.joints.len();
        let n = r.dof();
        Layout {
            coordinates: r.coordinate_names(),
            actuated: (0..n)
                .map(|i| i >= joints || !elastic.contains(&i))
                .collect(),
            motor: (0..n).map(|i| i >= joints).collect(),
        }
    }

    /// The closed form of each coefficient in the model parameters, as text (a long one is
    /// summarized; `robodyn show` prints the same forms).
    pub fn closed_forms(&self) -> Vec<String> {
        let mut arena = self.d.arena.clone();
        let names: Vec<String> = self
            .d
            .robot
            .symbols
            .iter()
            .map(|s| s.name.clone())
            .collect();
        self.d
            .dynamic
            .values
            .iter()
            .map(|&e| match poly::expand(&mut arena, e, 48) {
                Ok(p) => {
                    let shown = poly::to_expr(&mut arena, &p);
                    render(&arena, shown, Style::Text, &|v| match v {
                        Var::Param(i) => names[i as usize].clone(),
                        other => format!("{other:?}"),
                    })
                }
                Err(_) => "(long: see `robodyn show`)".to_string(),
            })
            .collect()
    }
}

impl RegressorModel for EvaluatedModel<'_> {
    fn coordinates(&self) -> Vec<String> {
        self.d.robot.coordinate_names()
    }
    fn coefficient_names(&self) -> Vec<String> {
        self.d.dynamic.names.clone()
    }
    fn regressor(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let y = self.ev.regressor(q, qd, qdd);
        for (dst, v) in out.iter_mut().zip(y.iter().flatten()) {
            *dst = *v;
        }
        if let Some(bar) = &self.progress {
            bar.inc(1);
        }
    }
    fn prescribed(&self) -> usize {
        match self.elastic {
            Some(_) => self.d.robot.joints.len(),
            None => self.d.robot.dof(),
        }
    }
    fn jet_order(&self) -> usize {
        self.elastic.as_ref().map_or(2, |e| e.1)
    }
    fn regressor_along(&self, jet: &[Vec<f64>], out: &mut [f64]) {
        let [q, qd, qdd] = self.full_motion(jet);
        self.regressor(&q, &qd, &qdd, out);
    }
}
