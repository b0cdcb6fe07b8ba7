//! Working memory of the SNS kernel, carved out of three caller-provided arenas (`f64`, `usize`,
//! joint status), so that the same code runs on heap vectors (dynamic path, one set per thread
//! reused from solve to solve) and on fixed arrays (allocation-free path).

use super::error::SnsError;
use super::solution::JointStatus;

/// Arena lengths `(big f64, small f64, usize, status)` needed for `m` task rows and `n` joints:
/// matrices come from the big arena, vectors from the small one.
pub(crate) const fn arena_lengths(m: usize, n: usize) -> (usize, usize, usize, usize) {
    let l = n + 1 + m;
    let big = 3 * m * n + 2 * m * m + m;
    let small = 7 * m + 8 * n + 3 * l;
    (big, small, 3 * m + n, 2 * n + l)
}

/// Heap-backed arenas for the dynamic path.
#[derive(Debug, Default, Clone)]
pub(crate) struct HeapArenas {
    big: Vec<f64>,
    small: Vec<f64>,
    i: Vec<usize>,
    s: Vec<JointStatus>,
}

impl HeapArenas {
    pub(crate) fn new(m: usize, n: usize) -> Self {
        let (big, small, i, s) = arena_lengths(m, n);
        Self {
            big: vec![0.0; big],
            small: vec![0.0; small],
            i: vec![0; i],
            s: vec![JointStatus::Free; s],
        }
    }

    /// Grows the arenas (never shrinks them) to fit `m` rows and `n` joints.
    pub(crate) fn fit(&mut self, m: usize, n: usize) {
        let (big, small, i, s) = arena_lengths(m, n);
        if self.big.len() < big {
            self.big.resize(big, 0.0);
        }
        if self.small.len() < small {
            self.small.resize(small, 0.0);
        }
        if self.i.len() < i {
            self.i.resize(i, 0);
        }
        if self.s.len() < s {
            self.s.resize(s, JointStatus::Free);
        }
    }

    pub(crate) fn arenas(&mut self) -> Arenas<'_> {
        Arenas {
            big: &mut self.big,
            small: &mut self.small,
            i: &mut self.i,
            s: &mut self.s,
        }
    }
}

/// Arenas lent to the kernel for one solve.
pub(crate) struct Arenas<'a> {
    pub(crate) big: &'a mut [f64],
    pub(crate) small: &'a mut [f64],
    pub(crate) i: &'a mut [usize],
    pub(crate) s: &'a mut [JointStatus],
}

fn take<'a, T>(buf: &mut &'a mut [T], len: usize) -> Result<&'a mut [T], SnsError> {
    if buf.len() < len {
        return Err(SnsError::WorkspaceTooSmall);
    }
    let (head, tail) = core::mem::take(buf).split_at_mut(len);
    *buf = tail;
    Ok(head)
}

/// The problem as the algorithms see it: a copy of `J` (possibly row-compressed), task and drift,
/// plus the buffers used for the compression.
pub(crate) struct ProblemBufs<'a> {
    /// `m × n` column-major Jacobian (first `rows·n` entries used after compression).
    pub(crate) c: &'a mut [f64],
    pub(crate) cx: &'a mut [f64],
    pub(crate) cd: &'a mut [f64],
    pub(crate) g: &'a mut [f64],
    pub(crate) gtau: &'a mut [f64],
    pub(crate) gperm: &'a mut [usize],
    pub(crate) qcol: &'a mut [f64],
}

/// Buffers of the SNS iterations (factorization of the free part, vectors, joint states).
pub(crate) struct WorkBufs<'a> {
    /// `Some(rank)` while `qr`, `tau` and `perm` already hold the factorization that the next
    /// `factor_free` call would compute (the all-free one left by the kernel's rank check, or basic
    /// SNS's last one handed to the minimum-norm stage); consumed by that call.
    pub(crate) cached_factorization: Option<usize>,
    pub(crate) qr: &'a mut [f64],
    pub(crate) tau: &'a mut [f64],
    pub(crate) perm: &'a mut [usize],
    pub(crate) free: &'a mut [usize],
    pub(crate) a: &'a mut [f64],
    pub(crate) b: &'a mut [f64],
    pub(crate) un: &'a mut [f64],
    pub(crate) best_u: &'a mut [f64],
    pub(crate) step: &'a mut [f64],
    pub(crate) tmp: &'a mut [f64],
    pub(crate) y1: &'a mut [f64],
    pub(crate) y2: &'a mut [f64],
    pub(crate) state: &'a mut [JointStatus],
    pub(crate) best_state: &'a mut [JointStatus],
}

/// Buffers of the maximum-scale simplex (`L = n + 1 + m` variables).
pub(crate) struct LpBufs<'a> {
    pub(crate) tab: &'a mut [f64],
    pub(crate) beta: &'a mut [f64],
    pub(crate) vlo: &'a mut [f64],
    pub(crate) vhi: &'a mut [f64],
    pub(crate) val: &'a mut [f64],
    pub(crate) colscale: &'a mut [f64],
    pub(crate) basis: &'a mut [usize],
    pub(crate) vstat: &'a mut [JointStatus],
}

/// All buffers of one solve.
pub(crate) struct Scratch<'a> {
    pub(crate) prob: ProblemBufs<'a>,
    pub(crate) work: WorkBufs<'a>,
    pub(crate) lp: LpBufs<'a>,
}

impl<'a> Scratch<'a> {
    /// Carves the buffers for `m` rows and `n` joints out of the arenas.
    pub(crate) fn carve(arenas: Arenas<'a>, m: usize, n: usize) -> Result<Self, SnsError> {
        let Arenas {
            big: mut f,
            small: mut v,
            mut i,
            mut s,
        } = arenas;
        let l = n + 1 + m;
        let prob = ProblemBufs {
            c: take(&mut f, m * n)?,
            cx: take(&mut v, m)?,
            cd: take(&mut v, m)?,
            g: take(&mut f, m * m)?,
            gtau: take(&mut v, m)?,
            gperm: take(&mut i, m)?,
            qcol: take(&mut v, n)?,
        };
        let work = WorkBufs {
            cached_factorization: None,
            qr: take(&mut f, n * m)?,
            tau: take(&mut v, m)?,
            perm: take(&mut i, m)?,
            free: take(&mut i, n)?,
            a: take(&mut v, n)?,
            b: take(&mut v, n)?,
            un: take(&mut v, n)?,
            best_u: take(&mut v, n)?,
            step: take(&mut v, n)?,
            tmp: take(&mut v, n)?,
            y1: take(&mut v, m)?,
            y2: take(&mut v, m)?,
            state: take(&mut s, n)?,
            best_state: take(&mut s, n)?,
        };
        let lp = LpBufs {
            tab: take(&mut f, m * l)?,
            beta: take(&mut v, m)?,
            vlo: take(&mut v, l)?,
            vhi: take(&mut v, l)?,
            val: take(&mut v, l)?,
            colscale: take(&mut v, n)?,
            basis: take(&mut i, m)?,
            vstat: take(&mut s, l)?,
        };
        Ok(Self { prob, work, lp })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn arena_lengths_cover_the_carved_buffers() {
        for m in 1..8 {
            for n in m..12 {
                let mut heap = HeapArenas::new(m, n);
                assert!(Scratch::carve(heap.arenas(), m, n).is_ok(), "m={m} n={n}");
            }
        }
    }
}
