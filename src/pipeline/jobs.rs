//! Independent runs side by side: `jobs` worker threads, each with its own one-thread rayon pool,
//! so that every run steps exactly as it would alone with `RAYON_NUM_THREADS=1` (rapier's
//! parallel solver does not promise the same trajectory for another thread count).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `f()` on a one-thread rayon pool of its own (on the global pool if none can be had).
pub fn on_one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

/// `f(0)`, ..., `f(n - 1)`, in that order. With `jobs` <= 1 they run one after another on the
/// calling thread (and rayon's global pool); otherwise on `min(jobs, n)` workers, each taking
/// the next index when it is free, each on a one-thread pool.
pub fn run_each<T: Send>(n: usize, jobs: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    if jobs <= 1 {
        return (0..n).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(n) {
            scope.spawn(|| {
                on_one_thread(|| loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= n {
                        break;
                    }
                    let value = f(k);
                    if let Ok(mut slots) = slots.lock() {
                        slots[k] = Some(value);
                    }
                })
            });
        }
    });
    slots
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|v| v.expect("every index ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_index_order_each_on_a_one_thread_pool() {
        let out = run_each(7, 3, |k| (k * k, rayon::current_num_threads()));
        assert_eq!(
            out.iter().map(|v| v.0).collect::<Vec<_>>(),
            vec![0, 1, 4, 9, 16, 25, 36]
        );
        assert!(out.iter().all(|v| v.1 == 1), "{out:?}");
        assert_eq!(run_each(1, 2, |_| rayon::current_num_threads()), vec![1]);
        assert_eq!(run_each(3, 1, |k| k + 1), vec![1, 2, 3]);
        assert_eq!(on_one_thread(rayon::current_num_threads), 1);
    }
}
