//! Runs a sweep's runs: each is loaded from the run store when a copy with its fingerprint is
//! there (or, with `--reuse-other-builds`, a copy with its inputs fingerprint that another build
//! made), else run now, `jobs` at a time on one thread each, and stored atomically as it ends, so
//! a killed sweep loses only the runs in progress and a re-run skips what finished. A run in
//! progress writes a checkpoint beside its stored result ([`crate::checkpoint::resumable`]), so a
//! re-run resumes it from there.
//!
//! Order: the runs to do are worked through seed-major ([`super::plan::seed_major`]): every
//! point's first seed before any point's second, each worker taking the next run of that list
//! when it is free. A shard keeps its runs (`j % N`); only the order it works through them is
//! seed-major.
//!
//! Run budget (`--run-budget SECONDS`): a run stops at the first sample time after its thread
//! has spent that much CPU time, and is stored as a *partial* run (the samples so far, its CPU and
//! wall time, the budget) under the full run's fingerprint, its checkpoint kept beside it. A later
//! sweep without a budget, or with one larger than the CPU time the partial run spent, resumes it
//! from the checkpoint; with the same or a smaller budget it reuses the partial run as it is.
//!
//! The progress line counts runs done, running and left, and estimates the time left from the
//! measured CPU cost of the runs finished so far, per kind of run (a run costs what its case
//! costs: the inertial and double-layer cases are slower by orders of magnitude), falling back to
//! the mean over all kinds, then to [`super::cost`]'s estimate for a kind not yet measured.

use super::cost::CostModel;
use super::plan::{Run, seed_major};
use crate::bench::ensemble::{RunOneError, Trajectory};
use crate::bench::run_store::{RunStore, Stored};
use crate::checkpoint::resumable::{RunBudget, run_resumable};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use parking_lot::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// Why a sweep's runs could not all be had.
#[derive(Debug, thiserror::Error)]
pub enum QueueError {
    /// A run blew up; the others finished and are stored.
    #[error("{0}")]
    BlowUp(String),
    /// A run could not be stored.
    #[error("{0}")]
    Output(String),
}

/// How the queue runs.
#[derive(Clone, Debug, Default)]
pub struct QueueOptions {
    /// Runs at a time.
    pub jobs: usize,
    /// Draw the progress bar.
    pub progress: bool,
    /// CPU seconds after which a run stops at its next sample time (None: every run to its end).
    pub run_budget_s: Option<f64>,
    /// Reuse stored runs another build made when their inputs fingerprint matches.
    pub reuse_other_builds: bool,
}

/// The runs of a sweep, each loaded or just run (None for runs left to other shards).
pub struct Outcome {
    /// By run index.
    pub runs: Vec<Option<Trajectory>>,
    /// How many were loaded from the store and not run again.
    pub reused: usize,
    /// How many were run now (resumed partial runs included).
    pub ran: usize,
    /// How many of those continued a stored partial run.
    pub continued: usize,
    /// How many of all the runs are partial (stopped by a budget).
    pub partial: usize,
}

/// One run to do, and the CPU time a stored partial run of it had spent.
struct Job<'a> {
    run: &'a Run,
    spent_cpu_s: Option<f64>,
}

/// Loads or runs `all` (only those `mine` says for running), `options.jobs` at a time.
pub fn run_all(
    all: &[Run],
    seeds: &[u64],
    mine: impl Fn(&Run) -> bool,
    store: &RunStore,
    options: &QueueOptions,
    cost: &CostModel,
) -> Result<Outcome, QueueError> {
    let jobs = options.jobs.max(1);
    let (mut runs, to_run) = load_stored(all, seeds, &mine, store, options);
    let continued = to_run.iter().filter(|j| j.spent_cpu_s.is_some()).count();
    let reused = runs.iter().flatten().count() - continued;
    let measured = Mutex::new(cost.clone());
    for (run, t) in all.iter().zip(&runs) {
        if let Some(t) = t {
            measured.lock().record(run, t);
        }
    }
    let bar = progress_bar(to_run.len(), options.progress);
    let running = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    // A continued partial run has its spent CPU time behind it.
    // (NaN, not known yet, stays NaN.)
    let estimate = |model: &CostModel, j: &Job| {
        let e = model.estimate_s(j.run);
        if e.is_nan() {
            e
        } else {
            (e - j.spent_cpu_s.unwrap_or(0.0)).max(0.0)
        }
    };
    let left_s = Mutex::new(
        to_run
            .iter()
            .map(|j| estimate(&measured.lock(), j))
            .collect::<Vec<f64>>(),
    );
    let update = |bar: &ProgressBar| {
        let left: f64 = left_s.lock().iter().sum();
        bar.set_message(format!(
            "{} done, {} running, {} left; about {} of CPU left per worker",
            done.load(Ordering::Relaxed),
            running.load(Ordering::Relaxed),
            to_run.len() - done.load(Ordering::Relaxed) - running.load(Ordering::Relaxed),
            human_duration(left / jobs as f64)
        ));
    };
    update(&bar);
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let finished: Mutex<Vec<(usize, Trajectory)>> = Mutex::new(Vec::new());
    let first_error: Mutex<Option<QueueError>> = Mutex::new(None);
    let one = |slot: usize| -> Result<(), QueueError> {
        let Job { run, spent_cpu_s } = &to_run[slot];
        running.fetch_add(1, Ordering::Relaxed);
        update(&bar);
        // A checkpoint beside the stored run: a sweep killed mid-run, or a run stopped by its
        // budget, resumes from it.
        let ckpt = store.path(&run.name, run.seed).with_extension("ckpt");
        let budget = RunBudget {
            cpu_s: options.run_budget_s,
            spent_cpu_s: *spent_cpu_s,
        };
        let (t, resumed_at) = run_resumable(
            &run.params,
            run.initial_dp.as_deref(),
            run.seed,
            &run.checkpoints_s,
            &run.key.fingerprint,
            &ckpt,
            budget,
        )
        .map_err(|e| {
            let what = format!("{} seed {}: {e}", run.name, run.seed);
            match e {
                RunOneError::WriteFailed(_) => QueueError::Output(what),
                _ => QueueError::BlowUp(what),
            }
        })?;
        if let Some(step) = resumed_at {
            bar.suspend(|| eprintln!("{} seed {}: resumed at step {step}", run.name, run.seed));
        }
        if let Some(b) = t.budget_s {
            bar.suspend(|| {
                eprintln!(
                    "{} seed {}: stopped by its run budget ({b} s of CPU) at t = {:e} s of {:e} s; \
                     stored as a partial run",
                    run.name,
                    run.seed,
                    run.reached_s(&t),
                    run.params.duration_s
                )
            });
        }
        store
            .save_keyed(&run.name, &run.key, &run.checkpoints_s, &t)
            .inspect(|_| {
                if t.budget_s.is_none() {
                    let _ = std::fs::remove_file(&ckpt);
                }
            })
            .map_err(|e| {
                QueueError::Output(format!(
                    "storing {} seed {} in {}: {e}",
                    run.name,
                    run.seed,
                    store.dir().display()
                ))
            })?;
        measured.lock().record(run, &t);
        {
            let model = measured.lock();
            let mut left = left_s.lock();
            left[slot] = 0.0;
            for (k, j) in to_run.iter().enumerate() {
                if left[k] > 0.0 {
                    left[k] = estimate(&model, j);
                }
            }
        }
        running.fetch_sub(1, Ordering::Relaxed);
        done.fetch_add(1, Ordering::Relaxed);
        bar.inc(1);
        update(&bar);
        finished.lock().push((run.index, t));
        Ok(())
    };
    // Each worker takes the next run of the seed-major list when it is free; after a failure no
    // new run starts, and the runs in progress finish and are stored.
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(to_run.len()) {
            scope.spawn(|| {
                loop {
                    if failed.load(Ordering::Relaxed) {
                        break;
                    }
                    let slot = next.fetch_add(1, Ordering::Relaxed);
                    if slot >= to_run.len() {
                        break;
                    }
                    if let Err(e) = one(slot) {
                        failed.store(true, Ordering::Relaxed);
                        first_error.lock().get_or_insert(e);
                        break;
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = first_error.into_inner() {
        return Err(e);
    }
    let finished = finished.into_inner();
    let ran = finished.len();
    for (k, t) in finished {
        runs[k] = Some(t);
    }
    let partial = runs
        .iter()
        .flatten()
        .filter(|t| t.budget_s.is_some())
        .count();
    Ok(Outcome {
        runs,
        reused,
        ran,
        continued,
        partial,
    })
}

/// The runs the store holds under their fingerprints, and those of `mine` still to run (a stored
/// partial run that the budget lets go further among them, with the CPU time it spent), in
/// seed-major order.
fn load_stored<'a>(
    all: &'a [Run],
    seeds: &[u64],
    mine: &impl Fn(&Run) -> bool,
    store: &RunStore,
    options: &QueueOptions,
) -> (Vec<Option<Trajectory>>, Vec<Job<'a>>) {
    let mut runs: Vec<Option<Trajectory>> = vec![None; all.len()];
    let mut to_run = Vec::new();
    for run in all {
        match store.load_reusing(&run.name, run.seed, &run.key, options.reuse_other_builds) {
            Stored::Reusable(t) => {
                if mine(run) && goes_further(&t, options.run_budget_s) {
                    to_run.push((run, t.cpu.map(|c| c.as_secs_f64())));
                }
                runs[run.index] = Some(t);
            }
            Stored::Missing if mine(run) => to_run.push((run, None)),
            Stored::Stale(why) if mine(run) => {
                eprintln!("rerunning {} seed {}: {why}", run.name, run.seed);
                to_run.push((run, None));
            }
            Stored::Missing | Stored::Stale(_) => {}
        }
    }
    let spent: std::collections::HashMap<usize, Option<f64>> =
        to_run.iter().map(|(r, s)| (r.index, *s)).collect();
    let jobs = seed_major(to_run.iter().map(|(r, _)| *r), seeds)
        .into_iter()
        .map(|run| Job {
            run,
            spent_cpu_s: spent[&run.index],
        })
        .collect();
    (runs, jobs)
}

/// Whether a stored run is a partial one that `budget_s` lets go further: no budget, or one
/// larger than the CPU time it spent.
pub fn goes_further(t: &Trajectory, budget_s: Option<f64>) -> bool {
    t.budget_s.is_some() && budget_s.is_none_or(|b| t.cpu.is_none_or(|c| b > c.as_secs_f64()))
}

fn progress_bar(len: usize, shown: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(len as u64),
        if shown {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs: {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.enable_steady_tick(Duration::from_millis(500));
    bar
}

/// A duration as a person reads it: `40 s`, `12 min`, `3.5 h`.
pub fn human_duration(s: f64) -> String {
    if !s.is_finite() {
        "unknown".into()
    } else if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_run_goes_further_only_under_a_larger_budget_or_none() {
        let t = |budget_s: Option<f64>| Trajectory {
            seed: 1,
            metrics: Vec::new(),
            final_positions_m: Vec::new(),
            wall: Duration::from_secs(9),
            cpu: Some(Duration::from_secs(5)),
            budget_s,
            steps: 0,
            mean_dt_s: 0.0,
        };
        assert!(goes_further(&t(Some(4.0)), None));
        assert!(goes_further(&t(Some(4.0)), Some(6.0)));
        assert!(!goes_further(&t(Some(4.0)), Some(4.0)));
        assert!(!goes_further(&t(Some(4.0)), Some(2.0)));
        // It spent 5 s for a budget of 4 s: a budget of 5 s gains nothing.
        assert!(!goes_further(&t(Some(4.0)), Some(5.0)));
        // A finished run never runs again.
        assert!(!goes_further(&t(None), None));
    }

    #[test]
    fn durations_read_in_the_unit_a_person_uses() {
        assert_eq!(human_duration(42.4), "42 s");
        assert_eq!(human_duration(720.0), "12 min");
        assert_eq!(human_duration(12_600.0), "3.5 h");
        assert_eq!(human_duration(f64::INFINITY), "unknown");
    }
}
