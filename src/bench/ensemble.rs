//! Runs of one configuration on several seeds, sampled at fixed checkpoints.

use crate::analysis::Metrics;
use crate::integrate::guard::BlowUp;
use crate::model::Parameters;
use crate::simulation::Simulation;
use glam::DVec3;
use std::time::{Duration, Instant};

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
    /// Steps taken.
    pub steps: u64,
    /// Mean step, s.
    pub mean_dt_s: f64,
}

/// Runs `params` with the given seed, sampling at `checkpoints_s` (ascending, the last one is
/// the end of the run); `at_checkpoint(k, wall)` is called after checkpoint `k` (from 0) with
/// the wall time so far.
pub fn run_one(
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    seed: u64,
    checkpoints_s: &[f64],
    at_checkpoint: impl Fn(usize, Duration),
) -> Result<Trajectory, BlowUp> {
    let params = Parameters {
        seed,
        ..params.clone()
    };
    let mut sim =
        Simulation::new(params, initial_dp).expect("placement was checked when the preset loaded");
    let start = Instant::now();
    let mut metrics = Vec::with_capacity(checkpoints_s.len());
    for (k, &t) in checkpoints_s.iter().enumerate() {
        // Adaptive steps end on the checkpoint.
        sim.set_horizon_s(t);
        while sim.time_s() + 0.5 * sim.dt_s() < t {
            sim.step()?;
        }
        metrics.push(sim.analyse().metrics);
        at_checkpoint(k, start.elapsed());
    }
    Ok(Trajectory {
        seed,
        metrics,
        final_positions_m: sim.state().position_m.clone(),
        wall: start.elapsed(),
        steps: sim.step_count(),
        mean_dt_s: sim.time_s() / sim.step_count().max(1) as f64,
    })
}
