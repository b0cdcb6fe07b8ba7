//! Numeric constants of the expression engine: exact rationals (i128) where possible, `f64` where
//! an operation leaves the rationals (a decimal from a URDF stays exact; `sin(0.3)` does not).
//!
//! Arithmetic on two rationals stays exact unless it overflows, in which case it falls back to
//! floating point; any operation with a float gives a float.

use num_rational::Ratio;
use num_traits::{CheckedAdd, CheckedDiv, CheckedMul, One, Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::fmt;

/// An exact rational or a float. Floats are never NaN inside the engine (callers check).
#[derive(Debug, Clone, Copy)]
pub enum Number {
    /// An exact rational number.
    Rational(Ratio<i128>),
    /// A floating-point number.
    Float(f64),
}

// Exact arithmetic with a float fallback; named methods keep call sites explicit about it.
#[allow(clippy::should_implement_trait)]
impl Number {
    /// The integer `n`.
    pub fn int(n: i64) -> Self {
        Number::Rational(Ratio::from_integer(n as i128))
    }
    /// `p / q` (q ≠ 0).
    pub fn ratio(p: i128, q: i128) -> Self {
        Number::Rational(Ratio::new(p, q))
    }
    /// Zero.
    pub fn zero() -> Self {
        Number::int(0)
    }
    /// One.
    pub fn one() -> Self {
        Number::int(1)
    }
    /// A float, converted to an exact rational when it is an integer of moderate size.
    pub fn float(x: f64) -> Self {
        if x.fract() == 0.0 && x.abs() < 1e15 {
            Number::int(x as i64)
        } else {
            Number::Float(x)
        }
    }
    /// Parses a decimal literal exactly (`"0.333"`, `"-1.5e-3"`, `"12"`); `None` if it is not one.
    pub fn parse_decimal(text: &str) -> Option<Self> {
        let t = text.trim().replace('_', "");
        let (mantissa, exp) = match t.find(['e', 'E']) {
            Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
            None => (&t[..], 0),
        };
        let (neg, digits) = match mantissa.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, mantissa.strip_prefix('+').unwrap_or(mantissa)),
        };
        let (int_part, frac_part) = match digits.find('.') {
            Some(i) => (&digits[..i], &digits[i + 1..]),
            None => (digits, ""),
        };
        if int_part.is_empty() && frac_part.is_empty() {
            return None;
        }
        if !int_part
            .chars()
            .chain(frac_part.chars())
            .all(|c| c.is_ascii_digit())
        {
            return None;
        }
        let all: String = format!("{int_part}{frac_part}");
        let exact = (|| {
            let mut num: i128 = all.parse().ok()?;
            if neg {
                num = -num;
            }
            let scale = exp - frac_part.len() as i32;
            if scale.unsigned_abs() > 30 {
                return None;
            }
            let pow = 10i128.checked_pow(scale.unsigned_abs())?;
            Some(if scale >= 0 {
                Ratio::from_integer(num.checked_mul(pow)?)
            } else {
                Ratio::new(num, pow)
            })
        })();
        match exact {
            Some(r) => Some(Number::Rational(r)),
            None => t.parse::<f64>().ok().map(Number::Float),
        }
    }
    /// The value as `f64`.
    pub fn to_f64(self) -> f64 {
        match self {
            Number::Rational(r) => {
                r.numer().to_f64().unwrap_or(f64::NAN) / r.denom().to_f64().unwrap_or(f64::NAN)
            }
            Number::Float(x) => x,
        }
    }
    /// True for an exact zero or a float zero.
    pub fn is_zero(self) -> bool {
        match self {
            Number::Rational(r) => r.is_zero(),
            Number::Float(x) => x == 0.0,
        }
    }
    /// True for exactly one.
    pub fn is_one(self) -> bool {
        match self {
            Number::Rational(r) => r.is_one(),
            Number::Float(x) => x == 1.0,
        }
    }
    /// True for exactly minus one.
    pub fn is_minus_one(self) -> bool {
        match self {
            Number::Rational(r) => r == -Ratio::one(),
            Number::Float(x) => x == -1.0,
        }
    }
    /// True if negative.
    pub fn is_negative(self) -> bool {
        match self {
            Number::Rational(r) => r.is_negative(),
            Number::Float(x) => x < 0.0,
        }
    }
    /// The exact rational, if this is one.
    pub fn as_rational(self) -> Option<Ratio<i128>> {
        match self {
            Number::Rational(r) => Some(r),
            Number::Float(_) => None,
        }
    }
    /// Sum.
    pub fn add(self, o: Number) -> Number {
        match (self, o) {
            // the same normalized values as the general sum, without its gcd and lcm
            (Number::Rational(a), Number::Rational(b)) if a.is_zero() => Number::Rational(b),
            (Number::Rational(a), Number::Rational(b)) if b.is_zero() => Number::Rational(a),
            (Number::Rational(a), Number::Rational(b)) if a.is_integer() && b.is_integer() => {
                i128::checked_add(*a.numer(), *b.numer())
                    .map(|n| Number::Rational(Ratio::from_integer(n)))
                    .unwrap_or_else(|| Number::Float(self.to_f64() + o.to_f64()))
            }
            (Number::Rational(a), Number::Rational(b)) => a
                .checked_add(&b)
                .map(Number::Rational)
                .unwrap_or_else(|| Number::Float(self.to_f64() + o.to_f64())),
            _ => Number::float(self.to_f64() + o.to_f64()),
        }
    }
    /// Product.
    pub fn mul(self, o: Number) -> Number {
        match (self, o) {
            // the same normalized values as the general product, without its gcds
            (Number::Rational(a), Number::Rational(b)) if a.is_integer() && b.is_integer() => {
                i128::checked_mul(*a.numer(), *b.numer())
                    .map(|n| Number::Rational(Ratio::from_integer(n)))
                    .unwrap_or_else(|| Number::Float(self.to_f64() * o.to_f64()))
            }
            (Number::Rational(a), Number::Rational(b)) => a
                .checked_mul(&b)
                .map(Number::Rational)
                .unwrap_or_else(|| Number::Float(self.to_f64() * o.to_f64())),
            _ => {
                if self.is_zero() || o.is_zero() {
                    Number::zero()
                } else {
                    Number::float(self.to_f64() * o.to_f64())
                }
            }
        }
    }
    /// Negation.
    pub fn neg(self) -> Number {
        match self {
            Number::Rational(a) => Number::Rational(-a),
            Number::Float(x) => Number::Float(-x),
        }
    }
    /// Quotient; `None` when dividing by zero.
    pub fn div(self, o: Number) -> Option<Number> {
        if o.is_zero() {
            return None;
        }
        Some(match (self, o) {
            (Number::Rational(a), Number::Rational(b)) => a
                .checked_div(&b)
                .map(Number::Rational)
                .unwrap_or_else(|| Number::Float(self.to_f64() / o.to_f64())),
            _ => Number::float(self.to_f64() / o.to_f64()),
        })
    }
    /// Integer power (exact for rationals when it does not overflow).
    pub fn powi(self, n: i32) -> Option<Number> {
        if n < 0 {
            return Number::one().div(self.powi(-n)?);
        }
        let mut acc = Number::one();
        for _ in 0..n {
            acc = acc.mul(self);
        }
        Some(acc)
    }
    /// A total order used for canonical sorting (by value, rationals before floats on ties).
    pub fn total_cmp(&self, o: &Number) -> Ordering {
        self.to_f64()
            .total_cmp(&o.to_f64())
            .then_with(|| self.kind_rank().cmp(&o.kind_rank()))
    }
    fn kind_rank(&self) -> u8 {
        match self {
            Number::Rational(_) => 0,
            Number::Float(_) => 1,
        }
    }
    /// A key for hashing and equality: rationals by value, floats by bit pattern.
    pub fn key(&self) -> NumberKey {
        match self {
            Number::Rational(r) => NumberKey::Rational(*r.numer(), *r.denom()),
            Number::Float(x) => NumberKey::Float(if *x == 0.0 { 0 } else { x.to_bits() }),
        }
    }
}

/// Hashable identity of a [`Number`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NumberKey {
    /// Numerator and denominator (normalized).
    Rational(i128, i128),
    /// Bit pattern of the float.
    Float(u64),
}

impl PartialEq for Number {
    fn eq(&self, o: &Self) -> bool {
        self.key() == o.key()
    }
}
impl Eq for Number {}
impl std::hash::Hash for Number {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.key().hash(h)
    }
}

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Rational(r) if r.is_integer() => write!(f, "{}", r.numer()),
            Number::Rational(r) => write!(f, "{}/{}", r.numer(), r.denom()),
            Number::Float(x) => write!(f, "{}", fmt_float(*x)),
        }
    }
}

/// Shortest round-trip text of a float, always with a decimal point or exponent.
pub fn fmt_float(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E', 'N', 'i']) {
        s
    } else {
        format!("{s}.0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(
            Number::parse_decimal("0.333"),
            Some(Number::ratio(333, 1000))
        );
        assert_eq!(
            Number::parse_decimal("-1.5e-3"),
            Some(Number::ratio(-3, 2000))
        );
        assert_eq!(Number::parse_decimal("12"), Some(Number::int(12)));
        assert_eq!(Number::parse_decimal("abc"), None);
        assert_eq!(
            Number::parse_decimal("1e400").map(|n| n.to_f64()),
            Some(f64::INFINITY)
        );
    }

    #[test]
    fn overflow_falls_back_to_float() {
        let big = Number::ratio(i128::MAX / 3, 7);
        let p = big.mul(big);
        assert!(matches!(p, Number::Float(_)));
        assert!((p.to_f64() / (big.to_f64() * big.to_f64()) - 1.0).abs() < 1e-12);
    }
}
