//! Runs a sweep's runs: each is loaded from the run store when a finished copy with its
//! fingerprint is there, else run now, `jobs` at a time on one thread each, and stored atomically
//! as it ends, so a killed sweep loses only the runs in progress and a re-run skips what finished.
//! A run in progress writes a checkpoint beside its stored result
//! ([`crate::checkpoint::resumable`]), so a re-run resumes it from there.
//!
//! The progress line counts runs done, running and left, and estimates the time left from the
//! measured cost of the runs finished so far, per preset (a run costs what its case costs: the
//! inertial and double-layer cases are slower by orders of magnitude), falling back to the mean
//! over all presets, then to [`super::cost`]'s estimate for a preset not yet measured.

use super::cost::CostModel;
use super::plan::Run;
use crate::bench::ensemble::Trajectory;
use crate::bench::run_store::{RunStore, Stored};
use crate::checkpoint::resumable::run_resumable;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use parking_lot::Mutex;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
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

/// The runs of a sweep, each loaded or just run (None for runs left to other shards).
pub struct Outcome {
    /// By run index.
    pub runs: Vec<Option<Trajectory>>,
    /// How many were loaded from the store.
    pub reused: usize,
    /// How many were run now.
    pub ran: usize,
}

/// Loads or runs `all` (only those `mine` says for running), `jobs` at a time.
pub fn run_all(
    all: &[Run],
    mine: impl Fn(&Run) -> bool,
    store: &RunStore,
    jobs: usize,
    progress: bool,
    cost: &CostModel,
) -> Result<Outcome, QueueError> {
    let (mut runs, to_run) = load_stored(all, &mine, store);
    let reused = runs.iter().flatten().count();
    let measured = Mutex::new(cost.clone());
    for (run, t) in all.iter().zip(&runs) {
        if let Some(t) = t {
            measured.lock().record(run, t.wall);
        }
    }
    let bar = progress_bar(to_run.len(), progress);
    let running = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let left_s = Mutex::new(
        to_run
            .iter()
            .map(|r| measured.lock().estimate_s(r))
            .collect::<Vec<f64>>(),
    );
    let update = |bar: &ProgressBar| {
        let left: f64 = left_s.lock().iter().sum();
        bar.set_message(format!(
            "{} done, {} running, {} left; about {} left",
            done.load(Ordering::Relaxed),
            running.load(Ordering::Relaxed),
            to_run.len() - done.load(Ordering::Relaxed) - running.load(Ordering::Relaxed),
            human_duration(left / jobs.max(1) as f64)
        ));
    };
    update(&bar);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| QueueError::Output(format!("starting {jobs} workers: {e}")))?;
    let finished: Vec<(usize, Trajectory)> = pool.install(|| {
        to_run
            .par_iter()
            .enumerate()
            .map(|(slot, run)| {
                running.fetch_add(1, Ordering::Relaxed);
                update(&bar);
                // A checkpoint beside the stored run: a sweep killed mid-run resumes it.
                let ckpt = store.path(&run.name, run.seed).with_extension("ckpt");
                let (t, resumed_at) = run_resumable(
                    &run.params,
                    run.initial_dp.as_deref(),
                    run.seed,
                    &run.checkpoints_s,
                    &run.fingerprint,
                    &ckpt,
                )
                .map_err(|b| QueueError::BlowUp(format!("{} seed {}: {b}", run.name, run.seed)))?;
                if let Some(step) = resumed_at {
                    bar.suspend(|| {
                        eprintln!("{} seed {}: resumed at step {step}", run.name, run.seed)
                    });
                }
                store
                    .save(&run.name, &run.fingerprint, &run.checkpoints_s, &t)
                    .inspect(|_| {
                        let _ = std::fs::remove_file(&ckpt);
                    })
                    .map_err(|e| {
                        QueueError::Output(format!(
                            "storing {} seed {} in {}: {e}",
                            run.name,
                            run.seed,
                            store.dir().display()
                        ))
                    })?;
                measured.lock().record(run, t.wall);
                {
                    let model = measured.lock();
                    let mut left = left_s.lock();
                    left[slot] = 0.0;
                    for (k, r) in to_run.iter().enumerate() {
                        if left[k] > 0.0 {
                            left[k] = model.estimate_s(r);
                        }
                    }
                }
                running.fetch_sub(1, Ordering::Relaxed);
                done.fetch_add(1, Ordering::Relaxed);
                bar.inc(1);
                update(&bar);
                Ok((run.index, t))
            })
            .collect::<Result<Vec<_>, QueueError>>()
    })?;
    bar.finish_and_clear();
    let ran = finished.len();
    for (k, t) in finished {
        runs[k] = Some(t);
    }
    Ok(Outcome { runs, reused, ran })
}

/// The runs the store holds under their fingerprints, and those of `mine` still to run.
fn load_stored<'a>(
    all: &'a [Run],
    mine: &impl Fn(&Run) -> bool,
    store: &RunStore,
) -> (Vec<Option<Trajectory>>, Vec<&'a Run>) {
    let mut runs: Vec<Option<Trajectory>> = vec![None; all.len()];
    let mut to_run = Vec::new();
    for run in all {
        match store.load(&run.name, run.seed, &run.fingerprint) {
            Stored::Reusable(t) => runs[run.index] = Some(t),
            Stored::Missing if mine(run) => to_run.push(run),
            Stored::Stale(why) if mine(run) => {
                eprintln!("rerunning {} seed {}: {why}", run.name, run.seed);
                to_run.push(run);
            }
            Stored::Missing | Stored::Stale(_) => {}
        }
    }
    (runs, to_run)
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
    fn durations_read_in_the_unit_a_person_uses() {
        assert_eq!(human_duration(42.4), "42 s");
        assert_eq!(human_duration(720.0), "12 min");
        assert_eq!(human_duration(12_600.0), "3.5 h");
        assert_eq!(human_duration(f64::INFINITY), "unknown");
    }
}
