//! Straight-line programs built ahead of the lowering that asks for them, on every core.
//!
//! Building and optimizing a function's [`StraightLine`] program is most of the emission's
//! time, and each one depends only on the (read-only) arena and the function's outputs. A module
//! is therefore assembled twice ([`twice`]): the first pass only records which output sets it
//! lowers ([`super::code::lower`] returns stand-ins); the second pass lowers while worker
//! threads build the programs in the order it asks for them, so that building and lowering
//! overlap (the syntax trees of the lowering cannot leave their thread, the programs can). When
//! the lowering asks for a program no worker has started, it builds that one itself; when a
//! worker is building it, it builds a later one meanwhile (it waits only when all are started).
//! Each program is what [`StraightLine::new`] gives, whatever
//! thread built it, so the output does not depend on the number of cores.

use super::straight_line::StraightLine;
use crate::expr::{Arena, Id};
use rustc_hash::FxHashMap as HashMap;
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// Where a module's lowering stands: not prefetching, recording its requests, or serving the
/// programs built for them (shared by the clones of a [`super::code::Flavor`]).
#[derive(Clone, Default)]
pub struct Prefetch(Rc<RefCell<State>>);

#[derive(Default)]
enum State {
    #[default]
    Off,
    Record(Vec<Vec<Id>>),
    /// Each recorded output set with its position in `Shared::wanted` and the number of
    /// lowerings still to ask for it.
    Serve(HashMap<Vec<Id>, (usize, usize)>, Arc<Shared>),
}

impl std::fmt::Debug for Prefetch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = match &*self.0.borrow() {
            State::Off => "off",
            State::Record(_) => "recording",
            State::Serve(..) => "serving",
        };
        f.debug_tuple("Prefetch").field(&state).finish()
    }
}

/// What a lowering does with its request.
pub(crate) enum Request {
    /// Only recorded (first pass): return a stand-in.
    Recorded,
    /// The program, built ahead (or just now).
    Ready(StraightLine),
    /// Not prefetched: build it now.
    Build,
}

/// Where the program of one recorded output set stands.
enum Slot {
    /// Nobody has started it.
    Pending,
    /// A thread is building it.
    Building,
    /// Built, waiting for the lowerings that ask for it.
    Done(StraightLine),
    /// Handed to its last lowering.
    Taken,
    /// Its builder panicked (the lowering builds it again and meets the same panic).
    Failed,
}

/// The programs of the second pass, shared by the lowering and the workers.
struct Shared {
    /// The recorded output sets, in the order of their first request.
    wanted: Vec<Vec<Id>>,
    slots: Mutex<Vec<Slot>>,
    /// Signalled whenever a program is stored.
    stored: Condvar,
    /// The next program a worker takes on.
    next: AtomicUsize,
}

impl Shared {
    fn slots(&self) -> MutexGuard<'_, Vec<Slot>> {
        self.slots
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Claims program `k` for building if nobody has started it.
    fn claim(&self, k: usize) -> bool {
        let mut slots = self.slots();
        if matches!(slots[k], Slot::Pending) {
            slots[k] = Slot::Building;
            return true;
        }
        false
    }

    /// Builds program `k`, claimed by this thread, and stores it (marked failed on a panic).
    fn build_claimed(&self, arena: &Arena, k: usize) -> StraightLine {
        struct OnPanic<'a>(&'a Shared, usize);
        impl Drop for OnPanic<'_> {
            fn drop(&mut self) {
                if std::thread::panicking() {
                    self.0.slots()[self.1] = Slot::Failed;
                    self.0.stored.notify_all();
                }
            }
        }
        let guard = OnPanic(self, k);
        let line = StraightLine::new(arena, &self.wanted[k]).without_index();
        std::mem::forget(guard);
        line
    }

    /// A worker: builds the programs nobody has started, in order, until none is left.
    fn work(&self, arena: &Arena) {
        loop {
            let k = self.next.fetch_add(1, Ordering::Relaxed);
            if k >= self.wanted.len() {
                return;
            }
            if self.claim(k) {
                let line = self.build_claimed(arena, k);
                self.slots()[k] = Slot::Done(line);
                self.stored.notify_all();
            }
        }
    }

    /// Program `k` for a lowering, `keep` if more lowerings will ask for it: built here if
    /// nobody has started it, waited for if a worker is building it (building later ones
    /// meanwhile).
    fn take(&self, arena: &Arena, k: usize, keep: bool) -> StraightLine {
        let mut slots = self.slots();
        loop {
            match std::mem::replace(&mut slots[k], Slot::Taken) {
                Slot::Done(line) => {
                    if keep {
                        slots[k] = Slot::Done(line.clone());
                    }
                    return line;
                }
                Slot::Pending => {
                    slots[k] = Slot::Building;
                    drop(slots);
                    let line = self.build_claimed(arena, k);
                    if keep {
                        self.slots()[k] = Slot::Done(line.clone());
                    }
                    return line;
                }
                Slot::Building => {
                    slots[k] = Slot::Building;
                    // rather than wait, build the next program nobody has started
                    let ahead = (k + 1..slots.len()).find(|&j| matches!(slots[j], Slot::Pending));
                    if let Some(j) = ahead {
                        slots[j] = Slot::Building;
                        drop(slots);
                        let line = self.build_claimed(arena, j);
                        slots = self.slots();
                        slots[j] = Slot::Done(line);
                        self.stored.notify_all();
                        continue;
                    }
                    slots = self
                        .stored
                        .wait(slots)
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                }
                Slot::Taken | Slot::Failed => {
                    drop(slots);
                    return StraightLine::new(arena, &self.wanted[k]);
                }
            }
        }
    }
}

impl Prefetch {
    /// Records, serves or declines the program for `outputs`.
    pub(crate) fn request(&self, arena: &Arena, outputs: &[Id]) -> Request {
        let mut state = self.0.borrow_mut();
        match &mut *state {
            State::Off => Request::Build,
            State::Record(wanted) => {
                wanted.push(outputs.to_vec());
                Request::Recorded
            }
            State::Serve(index, shared) => {
                let Some((k, left)) = index.get_mut(outputs) else {
                    return Request::Build;
                };
                *left = left.saturating_sub(1);
                let (k, keep, shared) = (*k, *left > 0, Arc::clone(shared));
                drop(state);
                Request::Ready(shared.take(arena, k, keep))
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

/// At most this many threads build programs (each holds a program being optimized, several
/// times its final size).
const MAX_THREADS: usize = 8;

/// [`twice`] with `cores` threads: the lowering's and `cores - 1` workers.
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
    let recorded = match std::mem::take(&mut *prefetch.0.borrow_mut()) {
        State::Record(w) => w,
        _ => Vec::new(),
    };
    first?;
    let mut index: HashMap<Vec<Id>, (usize, usize)> = HashMap::default();
    let mut wanted: Vec<Vec<Id>> = Vec::new();
    for w in recorded {
        let k = wanted.len();
        let (_, uses) = index.entry(w.clone()).or_insert((k, 0));
        if *uses == 0 {
            wanted.push(w);
        }
        *uses += 1;
    }
    let slots = Mutex::new(wanted.iter().map(|_| Slot::Pending).collect());
    let shared = Arc::new(Shared {
        wanted,
        slots,
        stored: Condvar::new(),
        next: AtomicUsize::new(0),
    });
    let workers = (cores - 1).min(MAX_THREADS - 1).min(shared.wanted.len());
    let out = std::thread::scope(|s| {
        for _ in 0..workers {
            let shared = Arc::clone(&shared);
            s.spawn(move || shared.work(arena));
        }
        *prefetch.0.borrow_mut() = State::Serve(index, Arc::clone(&shared));
        let out = build();
        // nothing left to start (after an error, say): the workers finish what they hold
        shared.next.store(shared.wanted.len(), Ordering::Relaxed);
        out
    });
    *prefetch.0.borrow_mut() = State::Off;
    out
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
    use super::{Shared, Slot, twice_on};
    use crate::emit::code::{Flavor, lower};
    use crate::emit::straight_line::StraightLine;
    use crate::expr::{Arena, Id, Var};
    use quote::quote;
    use std::sync::atomic::AtomicUsize;
    use std::sync::{Condvar, Mutex};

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

    #[test]
    fn a_lowering_that_waits_builds_the_later_programs_meanwhile() {
        let (a, f, g) = arena();
        let wanted = vec![f.clone(), g.clone(), vec![f[0]]];
        let shared = Shared {
            wanted: wanted.clone(),
            // program 0 is a worker's, not stored yet; no worker takes on the others
            slots: Mutex::new(vec![Slot::Building, Slot::Pending, Slot::Pending]),
            stored: Condvar::new(),
            next: AtomicUsize::new(3),
        };
        let fresh = |k: usize| format!("{:?}", StraightLine::new(&a, &wanted[k]).without_index());
        let done = |slots: &[Slot]| slots[1..].iter().all(|s| matches!(s, Slot::Done(_)));
        let (first, later_done) = std::thread::scope(|s| {
            // the "worker" stores program 0 once the lowering has built both later ones (or
            // after 20 s, and the test fails)
            s.spawn(|| {
                let start = std::time::Instant::now();
                while !done(&shared.slots()) && start.elapsed().as_secs() < 20 {
                    std::thread::yield_now();
                }
                let line = StraightLine::new(&a, &wanted[0]).without_index();
                shared.slots()[0] = Slot::Done(line);
                shared.stored.notify_all();
            });
            let first = shared.take(&a, 0, false);
            (first, done(&shared.slots()))
        });
        assert!(later_done, "the lowering waited without building ahead");
        assert_eq!(format!("{first:?}"), fresh(0));
        assert!(matches!(shared.slots()[0], Slot::Taken));
        // the programs built ahead are served as built, kept while more lowerings want them
        assert_eq!(format!("{:?}", shared.take(&a, 1, true)), fresh(1));
        assert!(matches!(shared.slots()[1], Slot::Done(_)));
        assert_eq!(format!("{:?}", shared.take(&a, 1, false)), fresh(1));
        assert_eq!(format!("{:?}", shared.take(&a, 2, false)), fresh(2));
        assert!(matches!(shared.slots()[2], Slot::Taken));
    }
}
