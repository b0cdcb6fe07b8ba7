//! Independent computations of the generator run side by side on threads. Each is deterministic
//! and the results come back in their order, so the output does not depend on the threads.

/// `(f(), g())`, `g` on a thread of its own; a panic in either is raised here.
pub(crate) fn both<A: Send, B: Send>(
    f: impl FnOnce() -> A,
    g: impl FnOnce() -> B + Send,
) -> (A, B) {
    std::thread::scope(|s| {
        let g = s.spawn(g);
        let a = f();
        let b = g
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (a, b)
    })
}

/// `items.map(f)`, each item but the first on a thread of its own, in the items' order.
pub(crate) fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let Some((first, rest)) = items.split_first() else {
        return Vec::new();
    };
    let f = &f;
    std::thread::scope(|s| {
        let rest: Vec<_> = rest.iter().map(|t| s.spawn(move || f(t))).collect();
        let mut out = vec![f(first)];
        for h in rest {
            out.push(
                h.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            );
        }
        out
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_come_back_in_order() {
        let squares = super::map(&[1u64, 2, 3, 4, 5], |&k| k * k);
        assert_eq!(squares, vec![1, 4, 9, 16, 25]);
        assert_eq!(super::both(|| 2 + 2, || "four"), (4, "four"));
        assert!(super::map(&[] as &[u8], |&k| k).is_empty());
    }
}
