//! Keeping rayon's workers awake through one frame.
//!
//! A rayon worker that finds no job spins for a few microseconds and then sleeps; waking it
//! when the next job arrives costs 25–75 µs on the 2-vCPU VMs this project is measured on
//! (ARCHITECTURE.md, "Thread idle time"). A frame is a chain of parallel steps with short
//! sequential joints between them (projection → triangles, binning → bands, visibility →
//! shading), so without help a worker sleeps at most joints and the next step starts on one
//! thread. [`keep_awake`] runs a closure with the pool's other workers held in a steal loop
//! instead ([`rayon::yield_now`], which runs any job it finds, and a spin hint between tries):
//! they pick up each step's jobs the moment they appear.
//!
//! The holding jobs end when the closure returns, when one finds itself on the thread that
//! runs the closure (it returns at once: that thread must go on with the frame), and after
//! [`IDLE_LIMIT`] without a job to run — so a caller with long sequential stretches gets
//! rayon's usual sleep back, and a holding job that a busy pool hands to a thread waiting on
//! other work never holds that thread for longer than the limit.
//!
//! Only timing changes: every step's result is the same for any thread count and any
//! schedule, so the image is the same bits with or without this.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a holding job waits without finding a job before it gives its thread back to
/// rayon. Measured on FlightHelmet at 1920×1080 (context switches per frame, 2 threads, `perf
/// stat` over 500 frames): 11.5–12.3 without holding jobs, 12.6 with a limit of 10 µs, 7.7
/// with 50 µs, 4.9 with 100 µs and with 500 µs, 4.2 with 2 ms: nearly all of the frame's
/// joints are shorter than 100 µs.
pub const IDLE_LIMIT: Duration = Duration::from_micros(200);

/// Runs `f` on the current rayon pool with its other workers kept awake until `f` returns
/// (see the module documentation); on a pool of one thread, just runs `f`.
pub fn keep_awake<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let helpers = rayon::current_num_threads().saturating_sub(1);
    if helpers == 0 {
        return f();
    }
    let done = AtomicBool::new(false);
    rayon::scope(|s| {
        let owner = rayon::current_thread_index();
        let done = &done;
        for _ in 0..helpers {
            s.spawn(move |_| hold(owner, done));
        }
        let result = f();
        done.store(true, Ordering::Release);
        result
    })
}

/// One holding job: steals and runs jobs until `done`, or [`IDLE_LIMIT`] without one; returns
/// at once on the `owner` thread.
fn hold(owner: Option<usize>, done: &AtomicBool) {
    if rayon::current_thread_index() == owner {
        return;
    }
    let mut idle_since = Instant::now();
    while !done.load(Ordering::Acquire) {
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => idle_since = Instant::now(),
            _ => {
                if idle_since.elapsed() > IDLE_LIMIT {
                    return;
                }
                std::hint::spin_loop();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    #[test]
    fn returns_the_closures_result_on_every_pool_size() {
        for threads in [1, 2, 3, 5] {
            let sum = pool(threads).install(|| {
                keep_awake(|| (0..10_000u64).into_par_iter().map(|i| i * i).sum::<u64>())
            });
            assert_eq!(sum, (0..10_000u64).map(|i| i * i).sum::<u64>(), "{threads}");
        }
    }

    /// Nested calls, and calls from many jobs of a busy pool at once, all finish (a holding job
    /// taken by a thread that waits on other work lets it go after the idle limit at most).
    #[test]
    fn nested_and_concurrent_calls_finish() {
        for threads in [2, 4] {
            let total: usize = pool(threads).install(|| {
                (0..64usize)
                    .into_par_iter()
                    .map(|i| {
                        keep_awake(|| {
                            keep_awake(|| {
                                (0..i * 100).into_par_iter().map(|j| j % 7).sum::<usize>()
                            })
                        })
                    })
                    .sum()
            });
            let expected: usize = (0..64usize)
                .map(|i| (0..i * 100).map(|j| j % 7).sum::<usize>())
                .sum();
            assert_eq!(total, expected, "{threads}");
        }
    }

    /// Without a pool (the caller is no rayon worker), the global pool runs it.
    #[test]
    fn runs_from_outside_a_pool() {
        let v = std::thread::spawn(|| keep_awake(|| (0..1000).into_par_iter().sum::<i32>()))
            .join()
            .unwrap();
        assert_eq!(v, (0..1000).sum::<i32>());
    }

    /// The holding jobs give their threads back once the closure has returned: a later job on
    /// every thread of the pool runs.
    #[test]
    fn holders_leave_when_the_closure_returns() {
        let p = pool(3);
        p.install(|| keep_awake(|| std::thread::sleep(Duration::from_millis(2))));
        let seen = std::sync::Mutex::new(std::collections::BTreeSet::new());
        p.broadcast(|ctx| {
            seen.lock().unwrap().insert(ctx.index());
        });
        assert_eq!(seen.into_inner().unwrap().len(), 3);
    }
}
