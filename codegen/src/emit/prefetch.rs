//! Straight-line programs built ahead of the lowering that asks for them, on every core.
//!
//! Building and optimizing a function's [`StraightLine`] program is most of the emission's
//! time, and each one depends only on the (read-only) arena and the function's outputs. A module
//! is therefore assembled twice ([`twice`]): the first pass only records which output sets it
//! lowers ([`super::code::lower`] returns stand-ins), the programs of all of them are then built
//! in parallel, and the second pass lowers with them. Each program is what
//! [`StraightLine::new`] gives, whatever thread built it, so the output does not depend on the
//! number of cores.

use super::straight_line::StraightLine;
use crate::expr::{Arena, Id};
use rustc_hash::FxHashMap as HashMap;
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Where a module's lowering stands: not prefetching, recording its requests, or serving the
/// programs built for them (shared by the clones of a [`super::code::Flavor`]).
#[derive(Clone, Default)]
pub struct Prefetch(Rc<RefCell<State>>);

#[derive(Default)]
enum State {
    #[default]
    Off,
    Record(Vec<Vec<Id>>),
    /// Each program with the number of lowerings still to ask for it.
    Serve(HashMap<Vec<Id>, (StraightLine, usize)>),
}

impl std::fmt::Debug for Prefetch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = match &*self.0.borrow() {
            State::Off => "off",
            State::Record(_) => "recording",
            State::Serve(_) => "serving",
        };
        f.debug_tuple("Prefetch").field(&state).finish()
    }
}

/// What a lowering does with its request.
pub(crate) enum Request {
    /// Only recorded (first pass): return a stand-in.
    Recorded,
    /// The program, built ahead.
    Ready(StraightLine),
    /// Not prefetched: build it now.
    Build,
}

impl Prefetch {
    /// Records, serves or declines the program for `outputs`.
    pub(crate) fn request(&self, outputs: &[Id]) -> Request {
        let mut state = self.0.borrow_mut();
        match &mut *state {
            State::Off => Request::Build,
            State::Record(wanted) => {
                wanted.push(outputs.to_vec());
                Request::Recorded
            }
            State::Serve(ready) => {
                let Some((line, left)) = ready.get_mut(outputs) else {
                    return Request::Build;
                };
                if *left > 1 {
                    *left -= 1;
                    return Request::Ready(line.clone());
                }
                match ready.remove(outputs) {
                    Some((line, _)) => Request::Ready(line),
                    None => Request::Build,
                }
            }
        }
    }
}

/// Runs `build` twice as the module documentation says (once when only one core is available).
pub(crate) fn twice<T, E>(
    prefetch: &Prefetch,
    arena: &Arena,
    build: impl Fn() -> Result<T, E>,
) -> Result<T, E> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    twice_on(prefetch, arena, cores, build)
}

/// [`twice`] with `cores` threads.
fn twice_on<T, E>(
    prefetch: &Prefetch,
    arena: &Arena,
    cores: usize,
    build: impl Fn() -> Result<T, E>,
) -> Result<T, E> {
    if cores < 2 {
        return build();
    }
    *prefetch.0.borrow_mut() = State::Record(Vec::new());
    let first = build();
    let wanted = match std::mem::take(&mut *prefetch.0.borrow_mut()) {
        State::Record(w) => w,
        _ => Vec::new(),
    };
    first?;
    let mut uses: HashMap<Vec<Id>, usize> = HashMap::default();
    let mut distinct: Vec<Vec<Id>> = Vec::new();
    for w in wanted {
        let n = uses.entry(w.clone()).or_insert(0);
        if *n == 0 {
            distinct.push(w);
        }
        *n += 1;
    }
    let lines = build_all(arena, &distinct, cores);
    let ready = distinct
        .into_iter()
        .zip(lines)
        .map(|(w, line)| {
            let n = uses.get(&w).copied().unwrap_or(1);
            (w, (line, n))
        })
        .collect();
    *prefetch.0.borrow_mut() = State::Serve(ready);
    let out = build();
    *prefetch.0.borrow_mut() = State::Off;
    out
}

/// At most this many threads build programs (each holds a program being optimized, several
/// times its final size).
const MAX_THREADS: usize = 8;

/// The programs of `wanted`, in order, built by up to `cores` threads (largest first).
fn build_all(arena: &Arena, wanted: &[Vec<Id>], cores: usize) -> Vec<StraightLine> {
    let size: Vec<usize> = wanted.iter().map(|w| reach(arena, w)).collect();
    let mut order: Vec<usize> = (0..wanted.len()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(size[k]));
    let slots: Vec<Mutex<Option<StraightLine>>> = wanted.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..cores.min(wanted.len()).min(MAX_THREADS) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&w) = order.get(k) else { break };
                    let line = StraightLine::new(arena, &wanted[w]).without_index();
                    if let Ok(mut slot) = slots[w].lock() {
                        *slot = Some(line);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .zip(wanted)
        .map(|(slot, w)| {
            slot.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| StraightLine::new(arena, w))
        })
        .collect()
}

/// How many arena nodes `outputs` read (the size of their program before optimization).
pub(crate) fn reach(arena: &Arena, outputs: &[Id]) -> usize {
    let mut seen = vec![false; arena.len()];
    let mut stack: Vec<Id> = outputs.to_vec();
    let mut n = 0;
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.index()], true) {
            continue;
        }
        n += 1;
        stack.extend_from_slice(arena.node(id).children());
    }
    n
}

#[cfg(test)]
mod tests {
    use super::twice_on;
    use crate::emit::code::{Flavor, lower};
    use crate::expr::{Arena, Id, Var};
    use quote::quote;

    /// Two functions over shared subexpressions, one of them lowered twice.
    fn arena() -> (Arena, Vec<Id>, Vec<Id>) {
        let mut a = Arena::new();
        let (q0, q1, qd0) = (a.var(Var::Q(0)), a.var(Var::Q(1)), a.var(Var::Qd(0)));
        let (s0, c1) = (a.sin(q0), a.cos(q1));
        let p = a.mul(vec![s0, c1, qd0]);
        let half = a.float(0.5);
        let h = a.mul(vec![half, p]);
        let sum = a.add(vec![p, s0, c1]);
        let sq = a.mul(vec![sum, sum]);
        (a, vec![p, sum, sq], vec![h, sq, c1])
    }

    fn text(a: &Arena, f: &Flavor, outs: &[&[Id]]) -> String {
        let leaf = |v: Var| match v {
            Var::Q(i) => quote! { q[#i] },
            _ => quote! { qd[0] },
        };
        let mut all = String::new();
        for o in outs {
            let l = lower(a, o, &leaf, f);
            let (s, e) = (l.stmts, l.outputs);
            all += &quote! { #(#s)* [#(#e),*] }.to_string();
            all.push('\n');
        }
        all
    }

    #[test]
    fn prefetched_programs_lower_as_programs_built_on_demand() {
        let (a, f, g) = arena();
        let plain = Flavor::default();
        let want = text(&a, &plain, &[&f, &g, &f]);
        for cores in [1, 2, 3] {
            let flavor = Flavor::default();
            let got = twice_on(&flavor.prefetch, &a, cores, || {
                Ok::<_, ()>(text(&a, &flavor, &[&f, &g, &f]))
            });
            assert_eq!(got, Ok(want.clone()), "{cores} cores");
        }
        assert!(want.contains("sin_cos"), "{want}");
    }
}
