//! Runs of one configuration on several seeds, sampled at fixed checkpoints.

use crate::analysis::Metrics;
use crate::integrate::guard::BlowUp;
use crate::model::Parameters;
use crate::run::{RunEnd, RunError, RunOptions, run};
use crate::simulation::Simulation;
use glam::DVec3;
use std::time::Duration;

/// One run: metrics at each checkpoint, and its cost.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Seed of the run.
    pub seed: u64,
    /// Metrics at each checkpoint time.
    pub metrics: Vec<Metrics>,
    /// Final positions (for the deterministic mode), m.
    pub final_positions_m: Vec<DVec3>,
    /// Wall time.
    pub wall: Duration,
    /// CPU time of the run's thread ([`super::cpu_clock`]; None for runs stored before it was
    /// recorded).
    pub cpu: Option<Duration>,
    /// `Some(b)`: the run stopped at the first checkpoint after it had spent `b` CPU seconds (a
    /// sweep's run budget), so `metrics` holds fewer checkpoints than asked for; None: it ran to
    /// its end.
    pub budget_s: Option<f64>,
    /// Steps taken.
    pub steps: u64,
    /// Mean step, s.
    pub mean_dt_s: f64,
}

/// Why a run of [`run_one`] gave no trajectory.
#[derive(Debug)]
pub enum RunOneError {
    /// The stability guard stopped it.
    BlowUp(BlowUp),
    /// The run loop refused it (a cadence finer than the step, or no step at all).
    Refused(RunError),
    /// A file the run writes (its checkpoint) could not be written, which ended it early.
    WriteFailed(crate::run::WriteFailure),
}

impl std::fmt::Display for RunOneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BlowUp(b) => b.fmt(f),
            Self::Refused(e) => e.fmt(f),
            Self::WriteFailed(w) => w.fmt(f),
        }
    }
}

/// Runs `params` with the given seed through the run loop ([`crate::run::run`]), observing the
/// metrics at `checkpoints_s` (ascending, the last one is the end of the run);
/// `at_checkpoint(k, wall)` is called after checkpoint `k` (from 0) with the wall time so far.
/// The loop's adaptive steps land on its sample times and on any checkpoint between them, so
/// with checkpoints on sample times the trajectory is the main command's for the same seed and
/// threads. The preset's schedule is not applied.
pub fn run_one(
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    seed: u64,
    checkpoints_s: &[f64],
    at_checkpoint: impl Fn(usize, Duration) + Send,
) -> Result<Trajectory, RunOneError> {
    let params = Parameters {
        seed,
        ..params.clone()
    };
    let mut sim =
        Simulation::new(params, initial_dp).expect("placement was checked when the preset loaded");
    let cpu_start = super::cpu_clock::thread_cpu_time();
    let options = RunOptions {
        observe_at_s: checkpoints_s.to_vec(),
        on_observation: Some(Box::new(at_checkpoint)),
        ..RunOptions::default()
    };
    let summary = run(&mut sim, options).map_err(RunOneError::Refused)?;
    if let RunEnd::BlowUp(b) = summary.end {
        return Err(RunOneError::BlowUp(b));
    }
    Ok(Trajectory {
        seed,
        metrics: summary.observed,
        final_positions_m: sim.state().position_m.clone(),
        wall: summary.wall,
        cpu: Some(super::cpu_clock::thread_cpu_time().saturating_sub(cpu_start)),
        budget_s: None,
        steps: sim.step_count(),
        mean_dt_s: sim.time_s() / sim.step_count().max(1) as f64,
    })
}
