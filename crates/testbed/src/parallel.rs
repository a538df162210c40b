//! Parallel runs whose outcome does not depend on the schedule: results in job order and, when
//! jobs fail, the error of the *first* failing job in job order — the one a sequential loop would
//! report — whatever the thread count.
//!
//! rayon's `collect::<Result<Vec<_>, _>>()` stops at whichever error a thread meets first, so with
//! several failing jobs the reported one could change from run to run. Here a job is skipped only
//! when a job *before* it has already failed, so every job before the lowest failing index has run
//! (and succeeded) and that index's error is returned.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

/// `f(i)` for every job `i` in `0..jobs`, in parallel. `Ok` holds the results in job order;
/// `Err` is the error of the lowest-indexed failing job.
pub fn map_in_order<T, E, F>(jobs: usize, f: F) -> Result<Vec<T>, E>
where
    T: Send,
    E: Send,
    F: Fn(usize) -> Result<T, E> + Sync,
{
    // Invariant: `first_failed` only decreases, and is the index of a job that failed (or
    // `usize::MAX`). A job after it may be skipped; a job before it never is.
    let first_failed = AtomicUsize::new(usize::MAX);
    let results: Vec<Option<Result<T, E>>> = (0..jobs)
        .into_par_iter()
        .map(|i| {
            if i > first_failed.load(Ordering::Relaxed) {
                return None;
            }
            let r = f(i);
            if r.is_err() {
                first_failed.fetch_min(i, Ordering::Relaxed);
            }
            Some(r)
        })
        .collect();
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Some(Ok(t)) => out.push(t),
            Some(Err(e)) => return Err(e),
            // Skipped: a job before it failed, and is met first in this loop.
            None => unreachable!("a job is skipped only after an earlier job failed"),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    #[test]
    fn results_come_in_job_order() {
        for threads in [1, 2, 5] {
            let out: Result<Vec<usize>, ()> =
                pool(threads).install(|| map_in_order(10_000, |j| Ok(j * 3)));
            assert_eq!(out.unwrap(), (0..10_000).map(|j| j * 3).collect::<Vec<_>>());
        }
    }

    #[test]
    fn the_error_is_the_first_failing_job_in_job_order_whatever_the_schedule() {
        // Failing jobs spread over the range, the late ones cheap and the first one slow, so that
        // a thread meeting a later failure first is the likely schedule.
        let failing = |j: usize| j == 1_234 || j % 500 == 499 && j > 1_234 || j == 3_999;
        for threads in [1, 2, 3, 7] {
            for _ in 0..20 {
                let got = pool(threads).install(|| {
                    map_in_order(4_000, |j| {
                        if j == 1_234 {
                            std::thread::sleep(std::time::Duration::from_millis(2));
                        }
                        if failing(j) {
                            Err(j)
                        } else {
                            Ok(j)
                        }
                    })
                });
                assert_eq!(got, Err(1_234), "{threads} threads");
            }
        }
    }

    #[test]
    fn no_jobs_give_no_results() {
        assert_eq!(map_in_order(0, |_| Ok::<_, ()>(1)), Ok(Vec::<i32>::new()));
    }
}
