//! Scalar fields of a resolved model: a small expression tree over numbers, `pi` and symbolic
//! parameters (numeric and derived parameters are already substituted), with the parser for the
//! expression strings of model files (`"l1/2"`, `"-pi/2"`, `"0.5*m2 + mm2"`).

use crate::expr::{Arena, Id, Number, Var};

/// A resolved scalar expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Scalar {
    /// A constant (exact when the source was a decimal).
    Num(Number),
    /// π.
    Pi,
    /// A symbolic parameter, by index in `Robot::symbols`.
    Param(usize),
    /// `-x`.
    Neg(Box<Scalar>),
    /// `a + b`.
    Add(Box<Scalar>, Box<Scalar>),
    /// `a - b`.
    Sub(Box<Scalar>, Box<Scalar>),
    /// `a * b`.
    Mul(Box<Scalar>, Box<Scalar>),
    /// `a / b`.
    Div(Box<Scalar>, Box<Scalar>),
    /// `a ^ n` (integer exponent).
    Pow(Box<Scalar>, i32),
    /// `sin x`.
    Sin(Box<Scalar>),
    /// `cos x`.
    Cos(Box<Scalar>),
    /// `sqrt x`.
    Sqrt(Box<Scalar>),
}

impl Scalar {
    /// The integer `n`.
    pub fn int(n: i64) -> Self {
        Scalar::Num(Number::int(n))
    }
    /// Zero.
    pub fn zero() -> Self {
        Scalar::int(0)
    }
    /// True if this is the constant zero.
    pub fn is_zero(&self) -> bool {
        matches!(self, Scalar::Num(n) if n.is_zero())
    }

    /// Numerical value with symbolic parameters taken from `params`.
    pub fn eval(&self, params: &dyn Fn(usize) -> f64) -> f64 {
        match self {
            Scalar::Num(n) => n.to_f64(),
            Scalar::Pi => std::f64::consts::PI,
            Scalar::Param(i) => params(*i),
            Scalar::Neg(a) => -a.eval(params),
            Scalar::Add(a, b) => a.eval(params) + b.eval(params),
            Scalar::Sub(a, b) => a.eval(params) - b.eval(params),
            Scalar::Mul(a, b) => a.eval(params) * b.eval(params),
            Scalar::Div(a, b) => a.eval(params) / b.eval(params),
            Scalar::Pow(a, n) => a.eval(params).powi(*n),
            Scalar::Sin(a) => a.eval(params).sin(),
            Scalar::Cos(a) => a.eval(params).cos(),
            Scalar::Sqrt(a) => a.eval(params).sqrt(),
        }
    }

    /// True if the expression mentions a symbolic parameter.
    pub fn is_symbolic(&self) -> bool {
        match self {
            Scalar::Num(_) | Scalar::Pi => false,
            Scalar::Param(_) => true,
            Scalar::Neg(a)
            | Scalar::Pow(a, _)
            | Scalar::Sin(a)
            | Scalar::Cos(a)
            | Scalar::Sqrt(a) => a.is_symbolic(),
            Scalar::Add(a, b) | Scalar::Sub(a, b) | Scalar::Mul(a, b) | Scalar::Div(a, b) => {
                a.is_symbolic() || b.is_symbolic()
            }
        }
    }

    fn as_num(&self) -> Option<Number> {
        match self {
            Scalar::Num(n) => Some(*n),
            Scalar::Neg(a) => a.as_num().map(Number::neg),
            Scalar::Div(a, b) => a.as_num()?.div(b.as_num()?),
            Scalar::Mul(a, b) => Some(a.as_num()?.mul(b.as_num()?)),
            _ => None,
        }
    }

    /// The rational `k` if the expression is exactly `k·π`.
    fn pi_multiple(&self) -> Option<Number> {
        match self {
            Scalar::Pi => Some(Number::one()),
            Scalar::Num(n) if n.is_zero() => Some(Number::zero()),
            Scalar::Neg(a) => a.pi_multiple().map(Number::neg),
            Scalar::Mul(a, b) => match (a.as_num(), b.pi_multiple(), a.pi_multiple(), b.as_num()) {
                (Some(c), Some(k), _, _) | (_, _, Some(k), Some(c)) => Some(c.mul(k)),
                _ => None,
            },
            Scalar::Div(a, b) => match (a.pi_multiple(), b.as_num()) {
                (Some(k), Some(c)) => k.div(c),
                _ => None,
            },
            Scalar::Add(a, b) => Some(a.pi_multiple()?.add(b.pi_multiple()?)),
            Scalar::Sub(a, b) => Some(a.pi_multiple()?.add(b.pi_multiple()?.neg())),
            _ => None,
        }
    }
}

/// `sin(kπ)` and `cos(kπ)` exactly when the angle is a multiple of 30°.
fn exact_trig(k: Number, cosine: bool) -> Option<Number> {
    let r = k.as_rational()?;
    let twelfths = r * num_rational::Ratio::from_integer(12);
    if !twelfths.is_integer() {
        return None;
    }
    // angle in units of 15°
    let t = twelfths.to_integer().rem_euclid(24);
    let deg = t * 15;
    let deg = if cosine { (deg + 90) % 360 } else { deg };
    Some(match deg {
        0 | 180 => Number::zero(),
        90 => Number::one(),
        270 => Number::int(-1),
        30 | 150 => Number::ratio(1, 2),
        210 | 330 => Number::ratio(-1, 2),
        _ => return None,
    })
}

/// Lowers a scalar into the expression arena (parameters become `Var::Param`).
pub fn lower(s: &Scalar, a: &mut Arena) -> Id {
    match s {
        Scalar::Num(n) => a.num(*n),
        Scalar::Pi => a.float(std::f64::consts::PI),
        Scalar::Param(i) => a.var(Var::Param(*i as u32)),
        Scalar::Neg(x) => {
            let x = lower(x, a);
            a.neg(x)
        }
        Scalar::Add(x, y) => {
            let (x, y) = (lower(x, a), lower(y, a));
            a.add2(x, y)
        }
        Scalar::Sub(x, y) => {
            let (x, y) = (lower(x, a), lower(y, a));
            a.sub(x, y)
        }
        Scalar::Mul(x, y) => {
            let (x, y) = (lower(x, a), lower(y, a));
            a.mul2(x, y)
        }
        Scalar::Div(x, y) => {
            let (x, y) = (lower(x, a), lower(y, a));
            // division by an exact zero is rejected when the expression is parsed.
            a.div(x, y).unwrap_or(x)
        }
        Scalar::Pow(x, n) => {
            let x = lower(x, a);
            if *n >= 0 {
                a.powi(x, *n as u32)
            } else {
                let p = a.powi(x, n.unsigned_abs());
                a.recip(p).unwrap_or(p)
            }
        }
        Scalar::Sin(x) | Scalar::Cos(x) => {
            let cosine = matches!(s, Scalar::Cos(_));
            if let Some(v) = x.pi_multiple().and_then(|k| exact_trig(k, cosine)) {
                return a.num(v);
            }
            let x = lower(x, a);
            if cosine { a.cos(x) } else { a.sin(x) }
        }
        Scalar::Sqrt(x) => {
            let x = lower(x, a);
            a.sqrt(x)
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(Number),
    Ident(String),
    Op(char),
}

/// Parses an expression string. `resolve` maps an identifier to its scalar (a symbolic parameter,
/// a numeric or derived one) or explains why it cannot. Errors carry the byte offset inside `text`.
pub fn parse(
    text: &str,
    resolve: &mut dyn FnMut(&str) -> Result<Scalar, String>,
) -> Result<Scalar, (usize, String)> {
    let toks = tokenize(text)?;
    if toks.is_empty() {
        return Err((0, "empty expression".into()));
    }
    let mut p = Parser {
        toks,
        pos: 0,
        resolve,
        len: text.len(),
    };
    let e = p.sum()?;
    if p.pos < p.toks.len() {
        return Err((
            p.toks[p.pos].0,
            "unexpected token after the end of the expression".into(),
        ));
    }
    Ok(e)
}

fn tokenize(text: &str) -> Result<Vec<(usize, Tok)>, (usize, String)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && i + 1 < b.len() && b[i + 1].is_ascii_digit()) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.' || b[i] == b'_') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let save = i;
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                if i < b.len() && b[i].is_ascii_digit() {
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let n = Number::parse_decimal(&text[start..i])
                .ok_or((start, format!("`{}` is not a number", &text[start..i])))?;
            out.push((start, Tok::Num(n)));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((start, Tok::Ident(text[start..i].to_string())));
        } else if "+-*/^()".contains(c) {
            out.push((i, Tok::Op(c)));
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            return Err((i, format!("unexpected character `{ch}` in expression")));
        }
    }
    Ok(out)
}

struct Parser<'r> {
    toks: Vec<(usize, Tok)>,
    pos: usize,
    resolve: &'r mut dyn FnMut(&str) -> Result<Scalar, String>,
    len: usize,
}

type PResult = Result<Scalar, (usize, String)>;

impl Parser<'_> {
    fn peek_op(&self) -> Option<char> {
        match self.toks.get(self.pos) {
            Some((_, Tok::Op(c))) => Some(*c),
            _ => None,
        }
    }
    fn at(&self) -> usize {
        self.toks.get(self.pos).map_or(self.len, |t| t.0)
    }
    fn sum(&mut self) -> PResult {
        let mut lhs = self.product()?;
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            let rhs = self.product()?;
            lhs = if op == '+' {
                Scalar::Add(lhs.into(), rhs.into())
            } else {
                Scalar::Sub(lhs.into(), rhs.into())
            };
        }
        Ok(lhs)
    }
    fn product(&mut self) -> PResult {
        let mut lhs = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek_op() {
            self.pos += 1;
            let at = self.at();
            let rhs = self.unary()?;
            if op == '/' && rhs.as_num().is_some_and(|n| n.is_zero()) {
                return Err((at, "division by zero".into()));
            }
            lhs = if op == '*' {
                Scalar::Mul(lhs.into(), rhs.into())
            } else {
                Scalar::Div(lhs.into(), rhs.into())
            };
        }
        Ok(lhs)
    }
    fn unary(&mut self) -> PResult {
        match self.peek_op() {
            Some('-') => {
                self.pos += 1;
                Ok(Scalar::Neg(self.unary()?.into()))
            }
            Some('+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> PResult {
        let base = self.atom()?;
        if self.peek_op() == Some('^') {
            self.pos += 1;
            let at = self.at();
            let neg = self.peek_op() == Some('-');
            if neg {
                self.pos += 1;
            }
            return match self.toks.get(self.pos) {
                Some((_, Tok::Num(n)))
                    if n.as_rational()
                        .is_some_and(|r| r.is_integer() && r.numer().abs() <= 16) =>
                {
                    let k = n.as_rational().map_or(0, |r| *r.numer() as i32);
                    self.pos += 1;
                    Ok(Scalar::Pow(base.into(), if neg { -k } else { k }))
                }
                _ => Err((
                    at,
                    "exponents must be integer literals between -16 and 16".into(),
                )),
            };
        }
        Ok(base)
    }
    fn atom(&mut self) -> PResult {
        let at = self.at();
        let Some((_, tok)) = self.toks.get(self.pos).cloned() else {
            return Err((at, "expression ends where a value was expected".into()));
        };
        self.pos += 1;
        match tok {
            Tok::Num(n) => Ok(Scalar::Num(n)),
            Tok::Op('(') => {
                let e = self.sum()?;
                self.close()?;
                Ok(e)
            }
            Tok::Op(c) => Err((at, format!("unexpected `{c}` where a value was expected"))),
            Tok::Ident(name) => {
                if self.peek_op() == Some('(') && matches!(name.as_str(), "sin" | "cos" | "sqrt") {
                    self.pos += 1;
                    let arg = self.sum()?;
                    self.close()?;
                    return Ok(match name.as_str() {
                        "sin" => Scalar::Sin(arg.into()),
                        "cos" => Scalar::Cos(arg.into()),
                        _ => Scalar::Sqrt(arg.into()),
                    });
                }
                if name == "pi" {
                    return Ok(Scalar::Pi);
                }
                (self.resolve)(&name).map_err(|m| (at, m))
            }
        }
    }
    fn close(&mut self) -> Result<(), (usize, String)> {
        if self.peek_op() != Some(')') {
            return Err((self.at(), "expected `)`".into()));
        }
        self.pos += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> PResult {
        parse(s, &mut |n| {
            if n == "l1" {
                Ok(Scalar::Param(0))
            } else {
                Err(format!("unknown parameter `{n}`"))
            }
        })
    }

    #[test]
    fn parses_and_evaluates() {
        let e = p("-l1/2 + 3*(l1 - 1)^2").expect("parses");
        let v = e.eval(&|_| 2.0);
        assert!((v - (-1.0 + 3.0)).abs() < 1e-15);
    }

    #[test]
    fn errors_point_at_the_problem() {
        assert_eq!(
            p("l1 + l9").unwrap_err(),
            (5, "unknown parameter `l9`".to_string())
        );
        assert_eq!(p("l1 / 0").unwrap_err().0, 5);
        assert!(p("l1 +").is_err());
        assert!(p("2 $ 3").unwrap_err().1.contains('$'));
        assert!(p("").is_err());
    }

    #[test]
    fn exact_trig_of_pi_multiples() {
        let mut a = Arena::new();
        let c = lower(&p("cos(pi/2)").expect("parses"), &mut a);
        assert!(a.is_zero(c));
        let s = lower(&p("sin(-pi/6)").expect("parses"), &mut a);
        assert_eq!(a.as_num(s), Some(Number::ratio(-1, 2)));
        let s = lower(&p("sin(3*pi/2)").expect("parses"), &mut a);
        assert_eq!(a.as_num(s), Some(Number::int(-1)));
    }
}
