//! Printing expressions for people: plain text (`a1 + 2*a2*cos(theta2)`) and LaTeX
//! (`a_{1} + 2 a_{2} \cos\theta_{2}`). Variable names come from a caller-supplied namer.

use super::arena::{Arena, Id, Node, Var};
use super::number::Number;

/// Output flavour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Plain text with `*`, `^` and function-call syntax.
    Text,
    /// LaTeX math.
    Latex,
}

/// Renders `root`; `name` gives each variable's spelling in the chosen style.
pub fn render(arena: &Arena, root: Id, style: Style, name: &dyn Fn(Var) -> String) -> String {
    Printer { arena, style, name }.expr(root, 0)
}

struct Printer<'a> {
    arena: &'a Arena,
    style: Style,
    name: &'a dyn Fn(Var) -> String,
}

// precedence: 0 sum context, 1 product factor, 2 power base
impl Printer<'_> {
    fn expr(&self, id: Id, prec: u8) -> String {
        match self.arena.node(id) {
            Node::Num(n) => self.number(*n, prec),
            Node::Var(v) => (self.name)(*v),
            Node::Add(terms) => {
                let mut s = String::new();
                for (k, &t) in terms.iter().enumerate() {
                    let (neg, body) = self.signed_term(t);
                    if k == 0 {
                        if neg {
                            s.push('-');
                        }
                    } else {
                        s.push_str(if neg { " - " } else { " + " });
                    }
                    s.push_str(&body);
                }
                if prec > 0 { self.paren(&s) } else { s }
            }
            Node::Mul(_) => {
                let (neg, body) = self.signed_term(id);
                let s = if neg { format!("-{body}") } else { body };
                if prec > 1 || (neg && prec > 0) {
                    self.paren(&s)
                } else {
                    s
                }
            }
            Node::Share(x) => self.expr(*x, prec),
            Node::Sin(x) => self.func("sin", *x),
            Node::Cos(x) => self.func("cos", *x),
            Node::Sqrt(x) => match self.style {
                Style::Text => format!("sqrt({})", self.expr(*x, 0)),
                Style::Latex => format!("\\sqrt{{{}}}", self.expr(*x, 0)),
            },
            Node::Recip(x) => match self.style {
                Style::Text => format!("1/{}", self.expr(*x, 2)),
                Style::Latex => format!("\\frac{{1}}{{{}}}", self.expr(*x, 0)),
            },
            Node::Sign(x) => match self.style {
                Style::Text => format!("sign({})", self.expr(*x, 0)),
                Style::Latex => format!("\\operatorname{{sign}}({})", self.expr(*x, 0)),
            },
        }
    }

    /// A term of a sum without its sign: `(negative?, text)`.
    fn signed_term(&self, id: Id) -> (bool, String) {
        match self.arena.node(id) {
            Node::Num(n) if n.is_negative() => (true, self.number(n.neg(), 1)),
            Node::Mul(f) => {
                let mut factors: Vec<Id> = f.to_vec();
                let mut neg = false;
                let mut coef = String::new();
                if let Some(c) = self.arena.as_num(factors[0]) {
                    factors.remove(0);
                    let c = if c.is_negative() {
                        neg = true;
                        c.neg()
                    } else {
                        c
                    };
                    if !c.is_one() {
                        coef = self.number(c, 1);
                    }
                }
                let mut parts: Vec<String> = Vec::new();
                if !coef.is_empty() {
                    parts.push(coef);
                }
                let mut i = 0;
                while i < factors.len() {
                    let mut k = 1;
                    while i + k < factors.len() && factors[i + k] == factors[i] {
                        k += 1;
                    }
                    let base = self.expr(factors[i], if k > 1 { 2 } else { 1 });
                    parts.push(if k > 1 {
                        match self.style {
                            Style::Text => format!("{base}^{k}"),
                            Style::Latex => format!("{base}^{{{k}}}"),
                        }
                    } else {
                        base
                    });
                    i += k;
                }
                let sep = match self.style {
                    Style::Text => "*",
                    Style::Latex => " ",
                };
                (neg, parts.join(sep))
            }
            _ => (false, self.expr(id, 1)),
        }
    }

    fn func(&self, f: &str, x: Id) -> String {
        match self.style {
            Style::Text => format!("{f}({})", self.expr(x, 0)),
            Style::Latex => {
                let inner = self.expr(x, 0);
                if matches!(self.arena.node(x), Node::Var(_)) {
                    format!("\\{f} {inner}")
                } else {
                    format!("\\{f}({inner})")
                }
            }
        }
    }

    fn number(&self, n: Number, prec: u8) -> String {
        let s = match (self.style, n) {
            (Style::Latex, Number::Rational(r)) if !r.is_integer() => {
                let sign = if *r.numer() < 0 { "-" } else { "" };
                format!("{sign}\\frac{{{}}}{{{}}}", r.numer().abs(), r.denom())
            }
            _ => n.to_string(),
        };
        let needs = (n.is_negative() && prec > 0)
            || (prec > 1 && matches!(n, Number::Rational(r) if !r.is_integer()));
        if needs { self.paren(&s) } else { s }
    }

    fn paren(&self, s: &str) -> String {
        match self.style {
            Style::Text => format!("({s})"),
            Style::Latex => format!("\\left({s}\\right)"),
        }
    }
}
