//! The worker threads of one simulation: fork-join inside a step.
//!
//! A step of the fast paths takes 100-300 us, so its parallel sections (the near-pair force
//! pass, the load solves of independent pair groups) last tens of microseconds and follow each
//! other with serial work in between. A rayon join costs about 50 us once its worker has gone to
//! sleep between two sections; micropool's workers spin for a while before they sleep and the
//! calling thread takes a share of the work, so a join costs about 5 us.
//!
//! The split of the work is fixed by the thread count, never by scheduling, so the same seed and
//! thread count give the same run. With one thread there is no pool and every section runs on the
//! calling thread.
//!
//! The workers run under Linux's `SCHED_IDLE` policy ([`give_way_to_other_threads`]), so the time
//! they spend waiting for the next section goes to the recording's threads and a live viewer
//! instead of being held by the spin.

use std::sync::Arc;

/// Spin iterations an idle worker makes before it sleeps (a few milliseconds: longer than the
/// serial stretch between two parallel sections of a step).
const IDLE_SPIN: usize = 1 << 16;

/// A simulation's worker threads (`threads - 1` of them: the calling thread is one of the
/// `threads`). Clones share the threads.
#[derive(Clone)]
pub struct Workers {
    threads: usize,
    pool: Option<Arc<micropool::ThreadPool>>,
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Workers({} threads)", self.threads)
    }
}

impl Workers {
    /// `threads` threads in all (at least one).
    pub fn new(threads: usize) -> Self {
        let threads = threads.max(1);
        let pool = (threads > 1).then(|| {
            Arc::new(
                micropool::ThreadPoolBuilder::default()
                    .num_threads(threads - 1)
                    .idle_spin_cycles(IDLE_SPIN)
                    .spawn_handler(|index, body| {
                        std::thread::Builder::new()
                            .name(format!("sim-worker-{index}"))
                            .spawn(move || {
                                give_way_to_other_threads();
                                body()
                            })
                            .expect("spawning a simulation worker thread")
                    })
                    .build(),
            )
        });
        Self { threads, pool }
    }

    /// The calling thread alone.
    pub fn serial() -> Self {
        Self::new(1)
    }

    /// The split of `threads` threads with no pool: every part runs on the calling thread, one
    /// after the other. Gives the same results as [`Self::new`] with as many threads (tests).
    pub fn sequential(threads: usize) -> Self {
        Self {
            threads: threads.max(1),
            pool: None,
        }
    }

    /// Threads in all, the calling one included.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `a` and `b`, on two threads when there is a pool (in turn otherwise).
    pub fn join<A, B>(&self, a: A, b: B)
    where
        A: FnOnce() + Send,
        B: FnOnce() + Send,
    {
        match &self.pool {
            Some(pool) => {
                pool.join(a, b);
                keep_spinning(pool);
            }
            None => {
                a();
                b();
            }
        }
    }

    /// Runs `work` on every item, the items split in halves between the calling thread and the
    /// pool (in order on the calling thread when there is no pool).
    pub fn for_each<T, F>(&self, items: &mut [T], work: &F)
    where
        T: Send,
        F: Fn(&mut T) + Sync,
    {
        match (&self.pool, items) {
            (_, []) => {}
            (_, [one]) => work(one),
            (None, items) => items.iter_mut().for_each(work),
            (Some(pool), items) => {
                split_between(pool, items, work);
                keep_spinning(pool);
            }
        }
    }
}

/// Runs `work` on every item, the items split in halves between the calling thread and `pool`.
fn split_between<T, F>(pool: &micropool::ThreadPool, items: &mut [T], work: &F)
where
    T: Send,
    F: Fn(&mut T) + Sync,
{
    match items {
        [] => {}
        [one] => work(one),
        _ => {
            let (a, b) = items.split_at_mut(items.len() / 2);
            pool.join(
                || split_between(pool, a, work),
                || split_between(pool, b, work),
            );
        }
    }
}

/// Puts the calling worker thread under Linux's `SCHED_IDLE` policy: it runs whenever a core has
/// nothing else to do and gives way at once to any other thread that wakes (elsewhere the
/// threads keep the default policy).
///
/// The worker spins between the parallel sections of a step, so under the default policy it
/// holds its core even while it waits. The recording's threads (the logger, Rerun's batcher and
/// file writer) and a live viewer's render threads would get only a time share of that core,
/// and a recorded run would be slower than a headless one. Under `SCHED_IDLE` they run
/// in the worker's waiting time, and the kernel places a waking thread on the worker's core as
/// if that core were idle. A section whose half the worker has taken and not finished is done
/// when the worker runs again, so the policy can delay a step but never changes what it
/// computes: the split of the work is fixed by the thread count alone.
///
/// A failure (a kernel without the policy) leaves the default policy, which is only slower
/// beside other busy threads; nothing is reported.
fn give_way_to_other_threads() {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: `sched_setscheduler` with pid 0 changes only the calling thread's policy, and
        // `param` is a valid `sched_param` for SCHED_IDLE (whose priority must be 0).
        let _ = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) };
    }
}

/// Hands the pool an empty background task after a join, so its workers spin again.
///
/// A micropool worker spins before it sleeps only if it found work since it last slept. When a
/// section is shorter than a worker's wake-up (about 50 us here), the calling thread has done
/// both halves before the woken worker looks, the worker finds nothing and goes straight back to
/// sleep, and from then on every join pays a wake-up and runs on one thread: a whole run can
/// fall into that state and take about a quarter longer. An empty task is work the worker
/// always finds, so it spins through the serial stretch to the next join.
fn keep_spinning(pool: &micropool::ThreadPool) {
    drop(pool.spawn_owned(|| ()));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_worked_once_whatever_the_thread_count() {
        for threads in [1, 2, 3] {
            let workers = Workers::new(threads);
            for len in [0, 1, 2, 5, 16] {
                let mut items: Vec<(usize, u32)> = (0..len).map(|k| (k, 0)).collect();
                workers.for_each(&mut items, &|item: &mut (usize, u32)| {
                    item.1 += 1 + item.0 as u32
                });
                let want: Vec<(usize, u32)> = (0..len).map(|k| (k, 1 + k as u32)).collect();
                assert_eq!(items, want, "{threads} threads, {len} items");
            }
        }
    }

    /// The pool's worker runs under `SCHED_IDLE` wherever a thread may take that policy.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_worker_gives_way_to_other_threads() {
        // SAFETY: `sched_getscheduler(0)` only reads the calling thread's policy.
        let policy = || unsafe { libc::sched_getscheduler(0) };
        let allowed = std::thread::spawn(move || {
            give_way_to_other_threads();
            policy()
        })
        .join()
        .unwrap()
            == libc::SCHED_IDLE;
        if !allowed {
            eprintln!("this kernel refuses SCHED_IDLE; nothing to check");
            return;
        }
        let workers = Workers::new(2);
        let pool = workers.pool.as_ref().expect("two threads have a pool");
        let task = pool.spawn_owned(move || {
            let name = std::thread::current().name().map(str::to_owned);
            (name, policy())
        });
        // Background tasks are only taken by the pool's own threads; joining at once could
        // run it here instead.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while !task.complete() && std::time::Instant::now() < deadline {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert!(task.complete(), "the worker never took the task");
        let (name, worker_policy) = task.join();
        assert_eq!(name.as_deref(), Some("sim-worker-0"));
        assert_eq!(worker_policy, libc::SCHED_IDLE);
        assert_ne!(
            policy(),
            libc::SCHED_IDLE,
            "the calling thread keeps its policy"
        );
    }
}
