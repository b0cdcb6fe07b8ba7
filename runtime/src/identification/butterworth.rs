//! Digital Butterworth low-pass filters (bilinear transform with prewarping, as second-order
//! sections) and zero-phase forward–backward filtering.
//!
//! Design: the analog prototype's poles `Ωc·exp(iπ(2k + n + 1)/(2n))` with the prewarped cutoff
//! `Ωc = 2 fs tan(π fc / fs)` map through `z = (2 fs + s)/(2 fs − s)`; each conjugate pair (and the
//! real pole of an odd order) becomes a section with its zeros at `z = −1`, scaled to unit gain at
//! DC. The magnitude response is then `|H(e^{iω})|² = 1 / (1 + (tan(ω/2) / tan(ωc/2))^{2n})`, and
//! forward–backward filtering squares it with zero phase.
//!
//! [`Butterworth::filtfilt`] pads both ends with the odd reflection of the signal (`2x₀ − x_k`)
//! and starts every section in its steady state for the ramp through the first two padded
//! values, so a constant or a linear ramp passes through without end transients.

use super::error::IdentificationError;

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Numerator.
    pub b: [f64; 3],
    /// Denominator `a1`, `a2` (`a0 = 1`).
    pub a: [f64; 2],
}

/// A digital Butterworth low-pass filter.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    /// The cascade of sections.
    pub sections: Vec<Section>,
}

impl Butterworth {
    /// Order `order` (1–16), cutoff `cutoff` Hz (−3 dB of one pass), sampling rate `rate` Hz.
    pub fn low_pass(order: usize, cutoff: f64, rate: f64) -> Result<Self, IdentificationError> {
        if !(1..=16).contains(&order) {
            return Err(IdentificationError::BadOption {
                option: "filter order".into(),
                value: order as f64,
                message: "must be between 1 and 16".into(),
            });
        }
        if !(rate.is_finite() && rate > 0.0) {
            return Err(IdentificationError::BadOption {
                option: "sampling rate".into(),
                value: rate,
                message: "must be a positive number of Hz".into(),
            });
        }
        if !(cutoff.is_finite() && cutoff > 0.0 && cutoff < 0.5 * rate) {
            return Err(IdentificationError::BadOption {
                option: "cutoff".into(),
                value: cutoff,
                message: format!(
                    "must be between 0 and the Nyquist frequency {} Hz",
                    0.5 * rate
                ),
            });
        }
        let n = order as f64;
        let fs2 = 2.0 * rate;
        let wc = fs2 * (std::f64::consts::PI * cutoff / rate).tan();
        let mut sections = Vec::new();
        for k in 0..order / 2 {
            let theta = std::f64::consts::PI * (2.0 * k as f64 + n + 1.0) / (2.0 * n);
            let (re, im) = (wc * theta.cos(), wc * theta.sin());
            // z = (fs2 + s) / (fs2 - s)
            let (nr, ni) = (fs2 + re, im);
            let (dr, di) = (fs2 - re, -im);
            let den = dr * dr + di * di;
            let zr = (nr * dr + ni * di) / den;
            let zi = (ni * dr - nr * di) / den;
            let a1 = -2.0 * zr;
            let a2 = zr * zr + zi * zi;
            let g = (1.0 + a1 + a2) / 4.0;
            sections.push(Section {
                b: [g, 2.0 * g, g],
                a: [a1, a2],
            });
        }
        if order % 2 == 1 {
            let z = (fs2 - wc) / (fs2 + wc);
            let g = (1.0 - z) / 2.0;
            sections.push(Section {
                b: [g, g, 0.0],
                a: [-z, 0.0],
            });
        }
        Ok(Butterworth { sections })
    }

    /// Complex frequency response at normalized angular frequency `w` (rad/sample), as (re, im).
    pub fn response(&self, w: f64) -> (f64, f64) {
        let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let mut h = (1.0, 0.0);
        for s in &self.sections {
            let num = (
                s.b[0] + s.b[1] * c1 + s.b[2] * c2,
                s.b[1] * s1 + s.b[2] * s2,
            );
            let den = (1.0 + s.a[0] * c1 + s.a[1] * c2, s.a[0] * s1 + s.a[1] * s2);
            let d2 = den.0 * den.0 + den.1 * den.1;
            h = mul(mul(h, num), (den.0 / d2, -den.1 / d2));
        }
        h
    }

    /// Samples of reflection padding at each end of [`Butterworth::filtfilt`].
    pub fn pad_length(&self) -> usize {
        3 * (2 * self.sections.len() + 1)
    }

    /// One causal pass (direct form II transposed), each section started in the steady state of
    /// the ramp `x[0] + k (x[1] − x[0])` (for a section of unit DC gain and DC group delay `g`
    /// samples, the output `u_k − g δ`), so the start of a smooth signal leaves no first-order
    /// transient.
    fn pass(&self, x: &mut [f64]) {
        if x.len() < 2 {
            return;
        }
        let (mut u0, delta) = (x[0], x[1] - x[0]);
        for s in &self.sections {
            let [b0, b1, b2] = s.b;
            let [a1, a2] = s.a;
            let g = (b1 + 2.0 * b2) / (b0 + b1 + b2) - (a1 + 2.0 * a2) / (1.0 + a1 + a2);
            let y0 = u0 - g * delta;
            let y1 = y0 + delta;
            let mut z1 = y0 - b0 * u0;
            let mut z2 = y1 - b0 * (u0 + delta) - b1 * u0 + a1 * y0;
            for v in x.iter_mut() {
                let u = *v;
                let y = b0 * u + z1;
                z1 = b1 * u - a1 * y + z2;
                z2 = b2 * u - a2 * y;
                *v = y;
            }
            u0 = y0;
        }
    }

    /// Zero-phase forward–backward filtering of `x`; needs more samples than
    /// [`Butterworth::pad_length`].
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, IdentificationError> {
        let pad = self.pad_length();
        if x.len() <= pad {
            return Err(IdentificationError::TooFewSamples {
                found: x.len(),
                needed: pad + 1,
                why: "for forward-backward filtering".into(),
            });
        }
        let (first, last) = (x[0], x[x.len() - 1]);
        let mut y = Vec::with_capacity(x.len() + 2 * pad);
        y.extend((1..=pad).rev().map(|k| 2.0 * first - x[k]));
        y.extend_from_slice(x);
        y.extend((1..=pad).map(|k| 2.0 * last - x[x.len() - 1 - k]));
        self.pass(&mut y);
        y.reverse();
        self.pass(&mut y);
        y.reverse();
        Ok(y[pad..pad + x.len()].to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The Butterworth magnitude squared of the bilinear design at `f` Hz.
    fn magnitude2(order: usize, fc: f64, fs: f64, f: f64) -> f64 {
        let r = (PI * f / fs).tan() / (PI * fc / fs).tan();
        1.0 / (1.0 + r.powi(2 * order as i32))
    }

    #[test]
    fn response_is_the_butterworth_magnitude() {
        for order in 1..=8 {
            let (fc, fs) = (20.0, 1000.0);
            let f = Butterworth::low_pass(order, fc, fs).unwrap();
            for freq in [0.0, 1.0, 5.0, 20.0, 35.0, 100.0, 400.0] {
                let (re, im) = f.response(2.0 * PI * freq / fs);
                let got = re * re + im * im;
                let want = magnitude2(order, fc, fs, freq);
                assert!(
                    (got - want).abs() < 1e-12 * want.max(1e-300) + 1e-15,
                    "order {order} f {freq}: {got} vs {want}"
                );
            }
            // −3 dB at the cutoff
            let (re, im) = f.response(2.0 * PI * fc / fs);
            assert!(((re * re + im * im).sqrt() - 0.5f64.sqrt()).abs() < 1e-12);
            // stable: every pole inside the unit circle
            for s in &f.sections {
                assert!(s.a[1].abs() < 1.0 && s.a[0].abs() < 1.0 + s.a[1]);
            }
        }
    }

    #[test]
    fn second_order_matches_the_textbook_coefficients() {
        // fc = fs/4: K = tan(π/4) = 1, b = [1, 2, 1]/(2 + √2), a1 = 0, a2 = (2 − √2)/(2 + √2)
        let f = Butterworth::low_pass(2, 250.0, 1000.0).unwrap();
        let s = f.sections[0];
        let d = 2.0 + 2f64.sqrt();
        for (got, want) in s.b.iter().zip([1.0 / d, 2.0 / d, 1.0 / d]) {
            assert!((got - want).abs() < 1e-15);
        }
        assert!(s.a[0].abs() < 1e-15);
        assert!((s.a[1] - (2.0 - 2f64.sqrt()) / d).abs() < 1e-15);
    }

    #[test]
    fn filtfilt_scales_a_sinusoid_without_phase() {
        let (fs, fc, order) = (1000.0, 20.0, 4);
        let f = Butterworth::low_pass(order, fc, fs).unwrap();
        for freq in [2.0, 15.0, 20.0, 30.0] {
            let x: Vec<f64> = (0..8000)
                .map(|i| (2.0 * PI * freq * i as f64 / fs + 0.3).sin())
                .collect();
            let y = f.filtfilt(&x).unwrap();
            let gain = magnitude2(order, fc, fs, freq);
            // away from the ends, y = |H|² x exactly (zero phase)
            let worst = (2000..6000)
                .map(|i| (y[i] - gain * x[i]).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "f = {freq}: {worst}");
        }
    }

    #[test]
    fn filtfilt_keeps_constants_and_ramps_to_the_ends() {
        let f = Butterworth::low_pass(4, 10.0, 200.0).unwrap();
        let x: Vec<f64> = (0..300).map(|i| 2.5 - 0.01 * i as f64).collect();
        let y = f.filtfilt(&x).unwrap();
        let worst = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-11, "{worst}");
    }

    #[test]
    fn bad_options_and_short_signals_are_errors() {
        assert!(
            Butterworth::low_pass(4, 600.0, 1000.0)
                .unwrap_err()
                .to_string()
                .contains("Nyquist")
        );
        assert!(Butterworth::low_pass(0, 10.0, 1000.0).is_err());
        assert!(Butterworth::low_pass(2, f64::NAN, 1000.0).is_err());
        let f = Butterworth::low_pass(4, 10.0, 1000.0).unwrap();
        assert_eq!(f.pad_length(), 15);
        assert!(matches!(
            f.filtfilt(&[1.0; 15]),
            Err(IdentificationError::TooFewSamples { .. })
        ));
    }
}
