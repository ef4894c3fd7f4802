//! A sweep's run with checkpoints ([`run_resumable`]): the run of
//! [`crate::bench::ensemble::run_one`], writing a checkpoint beside its stored result every
//! [`sweep_checkpoint_every`] of wall time; a sweep started again after a kill resumes a run from
//! its checkpoint instead of from t = 0, and gets the trajectory the uninterrupted run gets.
//!
//! The checkpoint is bound to the run's fingerprint (program, parameters, seed, observation
//! times): one left by another build or another plan is not resumed but replaced, with a line
//! saying why.
//!
//! A run budget ([`RunBudget`]) stops the run at the first observation after its thread has spent
//! the budget's CPU time (over all its parts, a resumed run counting what it spent before): the
//! loop's stop signal is raised from the observation callback, so the loop writes its checkpoint
//! right after that observation and ends before the next step. The trajectory then holds the
//! observations so far and [`Trajectory::budget_s`]; a later call with a larger budget resumes from
//! that checkpoint and continues the same trajectory, bit for bit.

use super::{Checkpoint, Origin};
use crate::bench::cpu_clock::thread_cpu_time;
use crate::bench::ensemble::{RunOneError, Trajectory};
use crate::model::Parameters;
use crate::run::{CheckpointPlan, RunEnd, RunOptions, run};
use crate::simulation::Simulation;
use glam::DVec3;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// What a sweep's run may spend, and what an earlier part of it spent.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunBudget {
    /// CPU seconds of the run's thread, over all its parts, after which it stops at its next
    /// observation; None: no limit.
    pub cpu_s: Option<f64>,
    /// CPU seconds the run had spent when it was stopped and checkpointed, counted when it
    /// resumes from that checkpoint; None: the checkpoint's wall time is counted instead (an
    /// upper bound, for a run killed mid-way whose CPU time was not stored).
    pub spent_cpu_s: Option<f64>,
}

/// The stop-signal value the budget raises (the signals use 1, 2 and 15).
const BUDGET_SPENT: usize = usize::MAX;

/// Wall time between a sweep run's checkpoints: 60 s, or `CORESHELL_SWEEP_CHECKPOINT_S` seconds
/// (the tests' short interval).
pub fn sweep_checkpoint_every() -> Duration {
    super::interval_from_env("CORESHELL_SWEEP_CHECKPOINT_S", Duration::from_secs(60))
}

/// Runs `params` on `seed`, observed at `observe_at_s`, checkpointing to `path` under the
/// identity `fingerprint`, resuming from `path` when it holds this run's checkpoint, and stopping
/// early when `budget` is spent. Returns the trajectory and the step resumed at (None: from the
/// start). The checkpoint is left in place; the caller removes it once a finished result is
/// stored, and keeps it beside a run stopped by its budget.
pub fn run_resumable(
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    seed: u64,
    observe_at_s: &[f64],
    fingerprint: &str,
    path: &Path,
    budget: RunBudget,
) -> Result<(Trajectory, Option<u64>), RunOneError> {
    let params = Parameters {
        seed,
        ..params.clone()
    };
    let fresh =
        || Simulation::new(params.clone(), initial_dp).expect("placement was checked when loaded");
    let mut sim = fresh();
    let origin = Origin::new(fingerprint, &params, None);
    let mut resume = None;
    let mut resumed_at = None;
    if path.exists() {
        let restored = Checkpoint::read(path)
            .map_err(|e| e.to_string())
            .and_then(|ck| {
                ck.origin.check(&origin)?;
                ck.restore(&mut sim).map_err(|e| e.to_string())?;
                Ok(ck)
            });
        match restored {
            Ok(ck) => {
                resumed_at = Some(ck.step);
                resume = Some(ck.mark);
            }
            Err(why) => {
                eprintln!("starting over, not resuming {}: {why}", path.display());
                sim = fresh();
            }
        }
    }
    let wall_before = resume.as_ref().map_or(0.0, |m| m.wall_s);
    let cpu_before = resume
        .as_ref()
        .map_or(0.0, |m| budget.spent_cpu_s.unwrap_or(m.wall_s));
    let checkpoints = sim
        .checkpoint_unsupported()
        .is_none()
        .then(|| CheckpointPlan {
            path: path.to_path_buf(),
            every: sweep_checkpoint_every(),
            origin,
        });
    let stop = Arc::new(AtomicUsize::new(0));
    let cpu_start = thread_cpu_time();
    let last = observe_at_s.len().saturating_sub(1);
    let on_observation = budget.cpu_s.map(|limit_s| {
        let stop = stop.clone();
        Box::new(move |k: usize, _: Duration| {
            let spent = cpu_before + (thread_cpu_time() - cpu_start).as_secs_f64();
            if k < last && spent >= limit_s {
                stop.store(BUDGET_SPENT, Ordering::Relaxed);
            }
        }) as crate::run::ObservationCallback<'_>
    });
    let options = RunOptions {
        observe_at_s: observe_at_s.to_vec(),
        on_observation,
        stop_signal: stop,
        checkpoints,
        resume,
        ..RunOptions::default()
    };
    let summary = run(&mut sim, options).map_err(RunOneError::Refused)?;
    let cpu = Duration::from_secs_f64(cpu_before) + thread_cpu_time().saturating_sub(cpu_start);
    let budget_s = match summary.end {
        RunEnd::BlowUp(b) => return Err(RunOneError::BlowUp(b)),
        // Not a short run to store as finished: the sweep reports it and a re-run resumes.
        RunEnd::WriteFailed(w) => return Err(RunOneError::WriteFailed(w)),
        RunEnd::Signal(BUDGET_SPENT) => budget.cpu_s,
        _ => None,
    };
    let trajectory = Trajectory {
        seed,
        metrics: summary.observed,
        final_positions_m: sim.state().position_m.clone(),
        wall: summary.wall + Duration::from_secs_f64(wall_before),
        cpu: Some(cpu),
        budget_s,
        steps: sim.step_count(),
        mean_dt_s: sim.time_s() / sim.step_count().max(1) as f64,
    };
    Ok((trajectory, resumed_at))
}
