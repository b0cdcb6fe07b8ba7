//! Numerical evaluation of expressions: a [`Program`] is the reachable part of the arena for a set
//! of outputs, flattened into a straight-line list that evaluates with any variable assignment.
//! Used by `robodyn eval`, by the numerical base-parameter analysis and by tests.

use super::arena::{Arena, Id, Node, Var};

/// A compiled straight-line evaluator for some outputs of an arena.
#[derive(Debug, Clone)]
pub struct Program {
    ops: Vec<Op>,
    outputs: Vec<usize>,
}

#[derive(Debug, Clone)]
enum Op {
    Num(f64),
    Var(Var),
    Add(Vec<usize>),
    Mul(Vec<usize>),
    Sin(usize),
    Cos(usize),
    Sqrt(usize),
    Recip(usize),
    Sign(usize),
    Copy(usize),
}

impl Program {
    /// Compiles the outputs `roots`.
    pub fn new(arena: &Arena, roots: &[Id]) -> Self {
        let order = arena.reachable(roots);
        let mut slot = vec![usize::MAX; arena.len()];
        let mut ops = Vec::with_capacity(order.len());
        for (k, &id) in order.iter().enumerate() {
            slot[id.index()] = k;
            let s = |x: &Id| slot[x.index()];
            ops.push(match arena.node(id) {
                Node::Num(n) => Op::Num(n.to_f64()),
                Node::Var(v) => Op::Var(*v),
                Node::Add(c) => Op::Add(c.iter().map(s).collect()),
                Node::Mul(c) => Op::Mul(c.iter().map(s).collect()),
                Node::Sin(x) => Op::Sin(s(x)),
                Node::Cos(x) => Op::Cos(s(x)),
                Node::Sqrt(x) => Op::Sqrt(s(x)),
                Node::Recip(x) => Op::Recip(s(x)),
                Node::Sign(x) => Op::Sign(s(x)),
                Node::Share(x) => Op::Copy(s(x)),
            });
        }
        let outputs = roots.iter().map(|r| slot[r.index()]).collect();
        Program { ops, outputs }
    }

    /// Evaluates every output with variables taken from `env`.
    pub fn eval(&self, env: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let mut v = vec![0.0; self.ops.len()];
        self.eval_into(env, &mut v);
        self.outputs.iter().map(|&o| v[o]).collect()
    }

    /// Evaluates into a caller-provided scratch buffer (resized as needed); returns the outputs.
    pub fn eval_into(&self, env: &dyn Fn(Var) -> f64, v: &mut Vec<f64>) -> Vec<f64> {
        v.resize(self.ops.len(), 0.0);
        for k in 0..self.ops.len() {
            v[k] = match &self.ops[k] {
                Op::Num(x) => *x,
                Op::Var(var) => env(*var),
                Op::Add(c) => c.iter().map(|&i| v[i]).sum(),
                Op::Mul(c) => c.iter().map(|&i| v[i]).product(),
                Op::Sin(x) => v[*x].sin(),
                Op::Cos(x) => v[*x].cos(),
                Op::Sqrt(x) => v[*x].sqrt(),
                Op::Recip(x) => 1.0 / v[*x],
                Op::Copy(x) => v[*x],
                Op::Sign(x) => {
                    let a = v[*x];
                    if a > 0.0 {
                        1.0
                    } else if a < 0.0 {
                        -1.0
                    } else {
                        0.0
                    }
                }
            };
        }
        self.outputs.iter().map(|&o| v[o]).collect()
    }
}

/// Evaluates a single expression (convenience for tests and small tasks).
pub fn eval_one(arena: &Arena, root: Id, env: &dyn Fn(Var) -> f64) -> f64 {
    Program::new(arena, &[root]).eval(env)[0]
}
