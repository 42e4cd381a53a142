//! How many worker threads a run uses, and the scoped workers every parallel
//! part of penfit runs on. Each helper returns its results in task order, so
//! the numbers do not depend on the thread count; it only sets the speed. A
//! worker's panic is a bug and is raised again in the caller.

/// The most worker threads any part of penfit starts.
pub const MAX_THREADS: usize = 64;

/// The cores this machine offers (1 if it cannot tell).
pub fn available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A requested thread count within 1..=[`MAX_THREADS`].
pub fn clamp(n: usize) -> usize {
    n.clamp(1, MAX_THREADS)
}

/// `f(&mut items[0]), ...` computed by `threads` workers on contiguous groups
/// of items, the results in order. The calling thread takes the first group.
pub(crate) fn each_mut<T: Send, R: Send>(items: &mut [T], threads: usize, f: impl Fn(&mut T) -> R + Sync) -> Vec<R> {
    let per = items.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        let mut groups = items.chunks_mut(per);
        let first = groups.next();
        let handles: Vec<_> = groups
            .map(|group| {
                let f = &f;
                s.spawn(move || group.iter_mut().map(f).collect::<Vec<R>>())
            })
            .collect();
        let mut out: Vec<R> = first.map_or_else(Vec::new, |group| group.iter_mut().map(&f).collect());
        // A worker's panic is a bug: re-raise it rather than return fewer results.
        for h in handles {
            out.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
        out
    })
}

/// `f(0), ..., f(n - 1)` computed by `threads` workers on contiguous ranges, in order.
/// The calling thread takes the first range itself, so a call spawns one
/// thread fewer.
///
/// Each worker writes its range straight into the one output vector: no
/// per-worker vectors to copy in afterwards and no reallocation as they are
/// appended.
pub(crate) fn map<T: Send, F: Fn(usize) -> T + Sync>(n: usize, threads: usize, f: F) -> Vec<T> {
    let per = n.div_ceil(threads.max(1)).max(1);
    if per >= n {
        return (0..n).map(f).collect();
    }
    let mut out: Vec<T> = Vec::with_capacity(n);
    // One range per worker, through the same scoped workers as the update's
    // pieces; a worker's panic is re-raised there (what the workers wrote is
    // then leaked, not read).
    let mut chunks: Vec<_> = out.spare_capacity_mut()[..n].chunks_mut(per).enumerate().collect();
    each_mut(&mut chunks, threads, |(c, chunk)| fill(chunk, *c * per, &f));
    // SAFETY: the chunks cover 0..n, and every worker has returned, so each of
    // the first n slots was written exactly once by `fill`.
    unsafe { out.set_len(n) };
    out
}

/// Writes `f(lo + k)` into `chunk[k]` for every k.
fn fill<T>(chunk: &mut [std::mem::MaybeUninit<T>], lo: usize, f: &impl Fn(usize) -> T) {
    for (k, slot) in chunk.iter_mut().enumerate() {
        slot.write(f(lo + k));
    }
}

/// `f(0), ..., f(n - 1)` computed by up to `threads` workers that each take
/// the next task as they finish one, the results in task order: for tasks
/// whose costs differ. Each worker makes its own scratch with `scratch()`
/// and hands it to every task it runs; `done(k)` is called after each task
/// with the number finished so far.
pub(crate) fn pull<S, R: Send>(
    n: usize,
    threads: usize,
    scratch: impl Fn() -> S + Sync,
    f: impl Fn(usize, &mut S) -> R + Sync,
    done: impl Fn(usize) + Sync,
) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let slots: Vec<Mutex<Option<R>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let (next, finished) = (AtomicUsize::new(0), AtomicUsize::new(0));
    std::thread::scope(|s| {
        for _ in 0..clamp(threads).min(n) {
            s.spawn(|| {
                let mut mine = scratch();
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= n {
                        break;
                    }
                    let r = f(k, &mut mine);
                    *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    done(finished.fetch_add(1, Ordering::Relaxed) + 1);
                }
            });
        }
    });
    // The scope has joined every worker and raised any panic, so every task ran.
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every task ran")
        })
        .collect()
}

/// `(a(), b())`, `a` on a second thread.
pub(crate) fn join<A: Send, B>(a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B) -> (A, B) {
    std::thread::scope(|s| {
        let h = s.spawn(a);
        let rb = b();
        (h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)), rb)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_stay_within_one_and_the_maximum() {
        assert_eq!(clamp(0), 1);
        assert_eq!(clamp(3), 3);
        assert_eq!(clamp(1000), MAX_THREADS);
        assert!(available() >= 1);
    }

    #[test]
    fn every_helper_returns_its_results_in_task_order_for_any_thread_count() {
        let want: Vec<usize> = (0..37).map(|i| i * i).collect();
        for threads in [1, 2, 3, 8, 64] {
            assert_eq!(map(37, threads, |i| i * i), want, "map, {threads} threads");
            let mut items: Vec<usize> = (0..37).collect();
            assert_eq!(each_mut(&mut items, threads, |i| *i * *i), want, "each_mut, {threads}");
            let calls = std::sync::atomic::AtomicUsize::new(0);
            let got = pull(
                37,
                threads,
                || 0usize,
                |i, runs| {
                    *runs += 1;
                    i * i
                },
                |_| {
                    calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                },
            );
            assert_eq!(got, want, "pull, {threads}");
            assert_eq!(calls.into_inner(), 37);
        }
        assert!(map(0, 4, |i| i).is_empty());
        assert!(pull(0, 4, || (), |i, _| i, |_| {}).is_empty());
        assert_eq!(join(|| 1, || 2), (1, 2));
    }

    #[test]
    fn a_workers_panic_reaches_the_caller() {
        let r = std::panic::catch_unwind(|| map(8, 4, |i| if i == 7 { panic!("task 7") } else { i }));
        assert!(r.is_err());
        let r =
            std::panic::catch_unwind(|| pull(8, 4, || (), |i, _| if i == 5 { panic!("task 5") } else { i }, |_| {}));
        assert!(r.is_err());
    }
}
