//! Runs of one configuration on several seeds, sampled at fixed checkpoints.

use crate::analysis::Metrics;
use crate::integrate::guard::BlowUp;
use crate::model::Parameters;
use crate::run::{SampleTimes, due_tolerance_s};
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
/// the wall time so far. The adaptive steps land where the run loop's do (its sample times,
/// [`SampleTimes`], and the end) and on any checkpoint between them, so with checkpoints on
/// sample times the trajectory is the main command's for the same seed and threads.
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
    // Adaptive steps land on the run loop's sample times, as the main command's do, so a seed
    // here is the main command's run of that seed; a checkpoint off those times is landed on too.
    let mut samples = SampleTimes::default();
    for (k, &t) in checkpoints_s.iter().enumerate() {
        loop {
            let now = sim.time_s();
            let tolerance = due_tolerance_s(&sim);
            samples.pass(now, tolerance, sim.params().sample_interval());
            if now + tolerance >= t {
                break;
            }
            // A checkpoint that falls on the next sample time (to round-off) is taken there.
            let next_sample = samples.landing_s(sim.params().duration_s);
            sim.set_horizon_s(if t < next_sample - tolerance {
                t
            } else {
                next_sample
            });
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
