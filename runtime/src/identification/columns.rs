//! The observation matrix: rows `Y(q, q̇, q̈)` of the model followed by the optional columns that
//! identification adds, per chosen coordinate `j` (row `j` only):
//! - viscous friction `fv.<coord>`: `q̇_j`;
//! - Coulomb friction `fc.<coord>`: `sign(q̇_j)`, or the smooth `tanh(q̇_j / ε)` when a velocity
//!   scale `ε` is given;
//! - torque offset `offset.<coord>`: `1`.

use super::RegressorModel;

/// Which extra columns to append after the model's coefficients (coordinate indices).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Extra {
    /// Coordinates with a viscous-friction column.
    pub viscous: Vec<usize>,
    /// Coordinates with a Coulomb-friction column.
    pub coulomb: Vec<usize>,
    /// Velocity scale `ε` [rad/s or m/s] of the smooth sign `tanh(q̇/ε)` (`None`: `sign`).
    pub smooth_sign: Option<f64>,
    /// Coordinates with a constant torque offset.
    pub offset: Vec<usize>,
}

impl Extra {
    /// No extra column.
    pub fn none() -> Self {
        Extra::default()
    }

    /// Number of extra columns.
    pub fn len(&self) -> usize {
        self.viscous.len() + self.coulomb.len() + self.offset.len()
    }

    /// Number of friction columns: the first extra columns, viscous then Coulomb (offsets
    /// follow them).
    pub fn friction(&self) -> usize {
        self.viscous.len() + self.coulomb.len()
    }

    /// True without extra columns.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Names of the extra columns, in order.
    pub fn names(&self, coordinates: &[String]) -> Vec<String> {
        let tag = |p: &str, js: &[usize]| {
            js.iter()
                .map(|&j| format!("{p}.{}", coordinates[j]))
                .collect::<Vec<_>>()
        };
        let mut v = tag("fv", &self.viscous);
        v.extend(tag("fc", &self.coulomb));
        v.extend(tag("offset", &self.offset));
        v
    }

    fn sign(&self, v: f64) -> f64 {
        match self.smooth_sign {
            Some(eps) => (v / eps).tanh(),
            None => crate::model::sign(v),
        }
    }
}

/// A model's regressor with the extra columns: `n` rows, `p` columns per sample.
pub struct Observation<'a> {
    model: &'a dyn RegressorModel,
    extra: &'a Extra,
    /// Coordinate names.
    pub coordinates: Vec<String>,
    /// Column (coefficient) names.
    pub names: Vec<String>,
    p_model: usize,
}

impl<'a> Observation<'a> {
    /// The observation rows of `model` with `extra`.
    pub fn new(model: &'a dyn RegressorModel, extra: &'a Extra) -> Self {
        let coordinates = model.coordinates();
        let mut names = model.coefficient_names();
        let p_model = names.len();
        names.extend(extra.names(&coordinates));
        Observation {
            model,
            extra,
            coordinates,
            names,
            p_model,
        }
    }

    /// Number of coordinates `n`.
    pub fn n(&self) -> usize {
        self.coordinates.len()
    }

    /// Number of columns `p`.
    pub fn p(&self) -> usize {
        self.names.len()
    }

    /// Writes the `n × p` rows (row-major) of one sample into `out`.
    pub fn rows(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
        scratch: &mut Vec<f64>,
    ) {
        let (n, p, pm) = (self.n(), self.p(), self.p_model);
        scratch.resize(n * pm, 0.0);
        self.model.regressor(q, qd, qdd, scratch);
        out.fill(0.0);
        for i in 0..n {
            out[i * p..i * p + pm].copy_from_slice(&scratch[i * pm..(i + 1) * pm]);
        }
        let mut k = pm;
        for &j in &self.extra.viscous {
            out[j * p + k] = qd[j];
            k += 1;
        }
        for &j in &self.extra.coulomb {
            out[j * p + k] = self.extra.sign(qd[j]);
            k += 1;
        }
        for &j in &self.extra.offset {
            out[j * p + k] = 1.0;
            k += 1;
        }
    }

    /// Predicted generalized forces `Y a` at one sample.
    pub fn predict(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        a: &[f64],
        scratch: &mut (Vec<f64>, Vec<f64>),
    ) -> Vec<f64> {
        let (n, p) = (self.n(), self.p());
        scratch.0.resize(n * p, 0.0);
        self.rows(q, qd, qdd, &mut scratch.0, &mut scratch.1);
        (0..n)
            .map(|i| {
                scratch.0[i * p..(i + 1) * p]
                    .iter()
                    .zip(a)
                    .map(|(y, a)| y * a)
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Two;
    impl RegressorModel for Two {
        fn coordinates(&self) -> Vec<String> {
            vec!["x".into(), "y".into()]
        }
        fn coefficient_names(&self) -> Vec<String> {
            vec!["m".into()]
        }
        fn regressor(&self, _q: &[f64], _qd: &[f64], qdd: &[f64], out: &mut [f64]) {
            out[0] = qdd[0];
            out[1] = qdd[1];
        }
    }

    #[test]
    fn extra_columns_follow_the_model_columns() {
        let extra = Extra {
            viscous: vec![1],
            coulomb: vec![0, 1],
            smooth_sign: None,
            offset: vec![0],
        };
        let obs = Observation::new(&Two, &extra);
        assert_eq!(obs.names, ["m", "fv.y", "fc.x", "fc.y", "offset.x"]);
        let mut out = vec![f64::NAN; 10];
        obs.rows(
            &[0.0, 0.0],
            &[-2.0, 0.5],
            &[3.0, 4.0],
            &mut out,
            &mut Vec::new(),
        );
        assert_eq!(out, [3.0, 0.0, -1.0, 0.0, 1.0, 4.0, 0.5, 0.0, 1.0, 0.0]);
        let smooth = Extra {
            smooth_sign: Some(0.5),
            ..extra
        };
        let obs = Observation::new(&Two, &smooth);
        obs.rows(
            &[0.0, 0.0],
            &[-2.0, 0.5],
            &[3.0, 4.0],
            &mut out,
            &mut Vec::new(),
        );
        assert_eq!(out[2], (-4.0f64).tanh());
        assert_eq!(out[8], 1.0f64.tanh());
        let tau = obs.predict(
            &[0.0, 0.0],
            &[-2.0, 0.5],
            &[3.0, 4.0],
            &[1.0, 2.0, 3.0, 4.0, 5.0],
            &mut Default::default(),
        );
        assert_eq!(
            tau,
            vec![
                3.0 + 3.0 * (-4.0f64).tanh() + 5.0,
                4.0 + 1.0 + 4.0 * 1.0f64.tanh()
            ]
        );
    }
}
