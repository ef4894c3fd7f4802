//! The CPU time of the calling thread (`CLOCK_THREAD_CPUTIME_ID`): what a run on one thread
//! costs, whatever else the machine runs. Wall time grows when the cores are shared (several
//! runs, or other users, on fewer cores); the thread's CPU time does not, so run budgets and the
//! cost model count it.

use std::time::Duration;

/// The CPU time the calling thread has used since it started (zero where the clock cannot be
/// read).
pub fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the call only writes it.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(
        ts.tv_sec.max(0) as u64,
        ts.tv_nsec.clamp(0, 999_999_999) as u32,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn spin_until(done: impl Fn() -> bool) {
        let mut x = 1.0_f64;
        while !done() {
            for _ in 0..10_000 {
                x = std::hint::black_box(x * 1.000_000_1 + 1e-9);
            }
        }
    }

    #[test]
    fn the_thread_clock_counts_this_threads_work_and_not_its_sleep_or_other_threads() {
        // While this thread sleeps another one works: neither counts here.
        let t0 = thread_cpu_time();
        std::thread::scope(|s| {
            s.spawn(|| {
                let start = thread_cpu_time();
                let wall = Instant::now();
                spin_until(|| {
                    thread_cpu_time() - start > Duration::from_millis(100)
                        || wall.elapsed() > Duration::from_secs(20)
                });
            });
            std::thread::sleep(Duration::from_millis(200));
        });
        let idle = thread_cpu_time() - t0;
        assert!(idle < Duration::from_millis(50), "{idle:?}");
        // Work counts (however loaded the machine: the loop waits for the clock, not the wall).
        let t1 = thread_cpu_time();
        let wall = Instant::now();
        spin_until(|| {
            thread_cpu_time() - t1 > Duration::from_millis(50)
                || wall.elapsed() > Duration::from_secs(30)
        });
        assert!(thread_cpu_time() - t1 > Duration::from_millis(50));
    }
}
