//! Scalar fields of a resolved model: a small expression tree over numbers, `pi` and symbolic
//! parameters (numeric and derived parameters are already substituted), with the parser for the
//! expression strings of model files (`"l1/2"`, `"-pi/2"`, `"0.5*m2 + mm2"`).

use crate::expr::{Arena, Id, Number, Var};
use std::ops::Range;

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

    /// Number of nodes of the tree.
    pub fn size(&self) -> usize {
        match self {
            Scalar::Num(_) | Scalar::Pi | Scalar::Param(_) => 1,
            Scalar::Neg(a)
            | Scalar::Pow(a, _)
            | Scalar::Sin(a)
            | Scalar::Cos(a)
            | Scalar::Sqrt(a) => 1 + a.size(),
            Scalar::Add(a, b) | Scalar::Sub(a, b) | Scalar::Mul(a, b) | Scalar::Div(a, b) => {
                1 + a.size() + b.size()
            }
        }
    }

    /// Depth of the tree (a leaf has depth 1).
    pub fn depth(&self) -> usize {
        match self {
            Scalar::Num(_) | Scalar::Pi | Scalar::Param(_) => 1,
            Scalar::Neg(a)
            | Scalar::Pow(a, _)
            | Scalar::Sin(a)
            | Scalar::Cos(a)
            | Scalar::Sqrt(a) => 1 + a.depth(),
            Scalar::Add(a, b) | Scalar::Sub(a, b) | Scalar::Mul(a, b) | Scalar::Div(a, b) => {
                1 + a.depth().max(b.depth())
            }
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

/// A token with its byte range in the expression text.
type Token = (Range<usize>, Tok);

/// The three functions of the expression language.
pub const FUNCTIONS: [&str; 3] = ["sin", "cos", "sqrt"];

/// Deepest nesting of parentheses, signs and function calls accepted (deeper input is rejected
/// with an error instead of exhausting the stack).
pub const MAX_DEPTH: usize = 64;

/// Most tokens accepted in one expression (the resolved tree is walked recursively later).
pub const MAX_TOKENS: usize = 1000;

/// Largest resolved scalar, in nodes (derived parameters substituted): bounds the memory and time
/// of models whose parameters double at every definition (`p2 = "p1*p1"`, ...).
pub const MAX_NODES: usize = 10_000;

/// Deepest resolved scalar tree (derived parameters substituted): bounds the recursion of every
/// later pass over scalars (evaluation, lowering, cloning).
pub const MAX_RESOLVED_DEPTH: usize = 256;

/// Why an identifier of an expression has no value (the answer of the `resolve` callback).
#[derive(Debug, Clone, PartialEq)]
pub enum Unresolved {
    /// It is not a parameter: what to say, and optionally how to fix it.
    Unknown {
        /// The message.
        message: String,
        /// A help line.
        help: Option<String>,
    },
    /// It is a parameter whose own definition is wrong; that was reported where it is defined,
    /// so the expression fails without a second message.
    Reported,
}

/// Why an expression string could not be parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum ParseError {
    /// A problem at a byte range of the expression text.
    At {
        /// Byte range inside the text (at least one byte when the text is not empty).
        range: Range<usize>,
        /// What is wrong.
        message: String,
        /// How to fix it.
        help: Option<String>,
    },
    /// The expression uses a parameter whose definition was already reported as wrong.
    Reported,
}

impl ParseError {
    fn at(range: Range<usize>, message: impl Into<String>) -> Self {
        ParseError::At {
            range,
            message: message.into(),
            help: None,
        }
    }
    fn with_help(self, h: impl Into<String>) -> Self {
        match self {
            ParseError::At { range, message, .. } => ParseError::At {
                range,
                message,
                help: Some(h.into()),
            },
            ParseError::Reported => ParseError::Reported,
        }
    }
}

/// The parameter names an expression refers to, in order of appearance (with repetitions):
/// every identifier except `pi` and the function names in call position. Unreadable text gives
/// the names before the first bad character.
pub fn identifiers(text: &str) -> Vec<String> {
    let toks = match tokenize(text) {
        Ok(t) => t,
        Err((_, partial)) => partial,
    };
    let mut out = Vec::new();
    for (k, (_, tok)) in toks.iter().enumerate() {
        if let Tok::Ident(name) = tok {
            let call = matches!(toks.get(k + 1), Some((_, Tok::Op('('))));
            if name != "pi" && !call {
                out.push(name.clone());
            }
        }
    }
    out
}

/// True if `s` is zero once lowered: an exact zero constant, a trigonometric value that
/// [`lower`] makes exact (`sin(pi)`), or a symbolic combination that cancels (`l1 - l1`).
fn lowers_to_zero(s: &Scalar) -> bool {
    let mut a = Arena::new();
    let id = lower(s, &mut a);
    a.is_zero(id)
}

/// Parses an expression string. `resolve` maps an identifier to its scalar (a symbolic parameter,
/// a numeric or derived one) or says why it cannot. Errors carry a byte range inside `text`.
///
/// Grammar: `sum := product (('+' | '-') product)*`, `product := unary (('*' | '/') unary)*`,
/// `unary := ('-' | '+') unary | power`, `power := atom ('^' '-'? integer)?`,
/// `atom := number | 'pi' | name | ('sin' | 'cos' | 'sqrt') '(' sum ')' | '(' sum ')'`.
/// So `-x^2 = -(x^2)`, `a/b*c = (a/b)*c`, and exponents are integer literals in −16..=16.
pub fn parse(
    text: &str,
    resolve: &mut dyn FnMut(&str) -> Result<Scalar, Unresolved>,
) -> Result<Scalar, ParseError> {
    let toks = tokenize(text).map_err(|(e, _)| e)?;
    if toks.is_empty() {
        return Err(ParseError::at(
            0..text.len(),
            "empty expression: expected a number or a formula such as \"l1/2\"",
        ));
    }
    let too_long = toks.len() > MAX_TOKENS;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        nodes: 0,
        resolve,
        len: text.len(),
    };
    // Parsing is bounded by the nesting limit, so a nesting error is found (and reported at its
    // place) before the length limit applies.
    let e = p.sum()?;
    if too_long {
        return Err(ParseError::at(
            0..text.len(),
            format!("expression longer than {MAX_TOKENS} tokens"),
        )
        .with_help("split it into derived parameters"));
    }
    let depth = e.depth();
    if depth > MAX_RESOLVED_DEPTH {
        return Err(ParseError::at(
            0..text.len(),
            format!("expression is {depth} levels deep once its parameters are substituted (at most {MAX_RESOLVED_DEPTH})"),
        )
        .with_help("split it into fewer nested derived parameters"));
    }
    if let Some((r, tok)) = p.toks.get(p.pos).cloned() {
        return Err(match tok {
            Tok::Op(')') => ParseError::at(r, "unmatched `)`"),
            Tok::Op(c) => ParseError::at(r, format!("unexpected `{c}`")),
            Tok::Num(_) | Tok::Ident(_) => {
                let word = &text[r.clone()];
                ParseError::at(r, format!("expected an operator before `{word}`"))
                    .with_help("products are written with `*`, as in `2*l1`")
            }
        });
    }
    Ok(e)
}

/// The tokens, or the error together with the tokens read before it.
fn tokenize(text: &str) -> Result<Vec<Token>, (ParseError, Vec<Token>)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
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
            let word = &text[start..i];
            match Number::parse_decimal(word) {
                Some(n) if n.to_f64().is_finite() => out.push((start..i, Tok::Num(n))),
                Some(_) => {
                    let e = ParseError::at(start..i, format!("`{word}` is too large a number"));
                    return Err((e, out));
                }
                None => {
                    let e = ParseError::at(start..i, format!("`{word}` is not a number"));
                    return Err((e, out));
                }
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((start..i, Tok::Ident(text[start..i].to_string())));
        } else if "+-*/^()".contains(c) {
            out.push((i..i + 1, Tok::Op(c)));
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            let e = ParseError::at(
                i..i + ch.len_utf8(),
                format!("unexpected character `{ch}` in expression"),
            )
            .with_help("expressions use numbers, parameter names, `pi`, `+ - * / ^`, parentheses, `sin`, `cos` and `sqrt`");
            return Err((e, out));
        }
    }
    Ok(out)
}

struct Parser<'r> {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Nodes brought in by resolved parameters so far (against [`MAX_NODES`]).
    nodes: usize,
    resolve: &'r mut dyn FnMut(&str) -> Result<Scalar, Unresolved>,
    len: usize,
}

type PResult = Result<Scalar, ParseError>;

impl Parser<'_> {
    fn peek_op(&self) -> Option<char> {
        match self.toks.get(self.pos) {
            Some((_, Tok::Op(c))) => Some(*c),
            _ => None,
        }
    }
    /// The range of the current token (an empty range at the end of the text when there is none).
    fn here(&self) -> Range<usize> {
        self.toks
            .get(self.pos)
            .map_or(self.len..self.len, |t| t.0.clone())
    }
    /// Enters one level of nesting opened by the token at `opener` (a sign, `(`, or a call).
    fn descend(&mut self, opener: Range<usize>) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError::at(
                opener,
                format!("expression nested more than {MAX_DEPTH} levels deep"),
            ));
        }
        Ok(())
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
            let from = self.here().start;
            let rhs = self.unary()?;
            let to = self.toks.get(self.pos - 1).map_or(self.len, |t| t.0.end);
            if op == '/' && lowers_to_zero(&rhs) {
                return Err(ParseError::at(from..to, "division by zero")
                    .with_help("the divisor is exactly zero"));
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
            Some(op @ ('-' | '+')) => {
                let sign = self.here();
                self.pos += 1;
                self.descend(sign)?;
                let x = self.unary()?;
                self.depth -= 1;
                Ok(if op == '-' { Scalar::Neg(x.into()) } else { x })
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> PResult {
        let start = self.here().start;
        let base = self.atom()?;
        if self.peek_op() == Some('^') {
            self.pos += 1;
            let at = self.here();
            let neg = self.peek_op() == Some('-');
            if neg {
                self.pos += 1;
            }
            return match self.toks.get(self.pos).cloned() {
                Some((r, Tok::Num(n)))
                    if n.as_rational()
                        .is_some_and(|r| r.is_integer() && r.numer().abs() <= 16) =>
                {
                    let k = n.as_rational().map_or(0, |r| *r.numer() as i32);
                    self.pos += 1;
                    if neg && lowers_to_zero(&base) {
                        return Err(ParseError::at(start..r.end, "division by zero")
                            .with_help("a negative power of zero"));
                    }
                    Ok(Scalar::Pow(base.into(), if neg { -k } else { k }))
                }
                Some((r, _)) => Err(ParseError::at(
                    at.start..r.end,
                    "exponents must be integer literals between -16 and 16",
                )
                .with_help("write `sqrt(x)` for a square root, `x*x` or `x^2` for a square")),
                None => Err(ParseError::at(
                    at,
                    "expression ends where an exponent was expected",
                )),
            };
        }
        Ok(base)
    }
    fn atom(&mut self) -> PResult {
        let at = self.here();
        let Some((_, tok)) = self.toks.get(self.pos).cloned() else {
            return Err(ParseError::at(
                at,
                "expression ends where a value was expected",
            ));
        };
        self.pos += 1;
        match tok {
            Tok::Num(n) => Ok(Scalar::Num(n)),
            Tok::Op('(') => {
                self.descend(at.clone())?;
                let e = self.sum()?;
                self.close(at)?;
                self.depth -= 1;
                Ok(e)
            }
            Tok::Op(c) => Err(ParseError::at(
                at,
                format!("unexpected `{c}` where a value was expected"),
            )),
            Tok::Ident(name) => {
                if self.peek_op() == Some('(') {
                    let open = self.here();
                    if !FUNCTIONS.contains(&name.as_str()) {
                        return Err(ParseError::at(at, format!("unknown function `{name}`"))
                            .with_help("the functions are `sin`, `cos` and `sqrt`; products are written with `*`"));
                    }
                    self.pos += 1;
                    self.descend(open.clone())?;
                    let arg = self.sum()?;
                    self.close(open)?;
                    self.depth -= 1;
                    return Ok(match name.as_str() {
                        "sin" => Scalar::Sin(arg.into()),
                        "cos" => Scalar::Cos(arg.into()),
                        _ => Scalar::Sqrt(arg.into()),
                    });
                }
                if name == "pi" {
                    return Ok(Scalar::Pi);
                }
                let v = (self.resolve)(&name).map_err(|u| match u {
                    Unresolved::Unknown { message, help } => ParseError::At {
                        range: at.clone(),
                        message,
                        help,
                    },
                    Unresolved::Reported => ParseError::Reported,
                })?;
                self.nodes = self.nodes.saturating_add(v.size());
                if self.nodes > MAX_NODES {
                    return Err(ParseError::at(at, format!("expression has more than {MAX_NODES} nodes once its parameters are substituted"))
                        .with_help("parameters are substituted as trees: avoid definitions that repeat a parameter many times over"));
                }
                Ok(v)
            }
        }
    }
    /// Expects `)` closing the `(` at `open`.
    fn close(&mut self, open: Range<usize>) -> Result<(), ParseError> {
        match self.toks.get(self.pos) {
            Some((_, Tok::Op(')'))) => {
                self.pos += 1;
                Ok(())
            }
            None => {
                Err(ParseError::at(open, "this `(` is never closed")
                    .with_help("add the missing `)`"))
            }
            Some((r, _)) => Err(ParseError::at(r.clone(), "expected `)`")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> PResult {
        parse(s, &mut |n| match n {
            "l1" => Ok(Scalar::Param(0)),
            "bad" => Err(Unresolved::Reported),
            _ => Err(Unresolved::Unknown {
                message: format!("unknown parameter `{n}`"),
                help: None,
            }),
        })
    }

    fn range(s: &str) -> Range<usize> {
        match p(s) {
            Err(ParseError::At { range, .. }) => range,
            other => panic!("expected an error at a range for {s:?}, got {other:?}"),
        }
    }

    #[test]
    fn parses_and_evaluates() {
        let e = p("-l1/2 + 3*(l1 - 1)^2").expect("parses");
        let v = e.eval(&|_| 2.0);
        assert!((v - (-1.0 + 3.0)).abs() < 1e-15);
        // precedence: -x^2 = -(x^2), a/b*c = (a/b)*c
        let e = p("-l1^2").expect("parses");
        assert_eq!(e.eval(&|_| 3.0), -9.0);
        let e = p("l1/2*4").expect("parses");
        assert_eq!(e.eval(&|_| 3.0), 6.0);
    }

    #[test]
    fn errors_point_at_the_problem() {
        assert_eq!(range("l1 + l9"), 5..7);
        assert_eq!(range("l1 / 0"), 5..6);
        assert_eq!(range("l1 / (2 - 2)"), 5..12);
        assert_eq!(range("l1 / (l1 - l1)"), 5..14);
        assert_eq!(range("1 / sin(pi)"), 4..11);
        assert_eq!(range("(l1 - l1)^-2"), 0..12);
        assert_eq!(range("l1 +"), 4..4);
        assert_eq!(range("2 $ 3"), 2..3);
        assert_eq!(range("2 l1"), 2..4);
        assert_eq!(range("tan(l1)"), 0..3);
        assert_eq!(range("(l1 + 1"), 0..1);
        assert_eq!(range("l1^0.5"), 3..6);
        assert_eq!(range(""), 0..0);
        assert_eq!(range("1e999"), 0..5);
        assert_eq!(p("2*bad + l9"), Err(ParseError::Reported));
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let deep = format!("{}1{}", "(".repeat(10_000), ")".repeat(10_000));
        assert!(matches!(p(&deep), Err(ParseError::At { .. })));
        let signs = format!("{}1", "-".repeat(10_000));
        assert!(matches!(p(&signs), Err(ParseError::At { .. })));
        let long = vec!["l1"; 1001].join("+");
        assert!(matches!(p(&long), Err(ParseError::At { .. })));
        let ok = format!("{}l1{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
        assert!(p(&ok).is_ok());
    }

    #[test]
    fn identifiers_skip_pi_and_function_names() {
        assert_eq!(
            identifiers("sin(q) + pi*l1 - sqrt(m) / tan(x) + l1 $ z"),
            ["q", "l1", "m", "x", "l1"]
        );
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
        let c = lower(&p("cos(2*pi/3)").expect("parses"), &mut a);
        assert_eq!(a.as_num(c), Some(Number::ratio(-1, 2)));
    }
}
