//! A sweep's run with checkpoints ([`run_resumable`]): the run of
//! [`crate::bench::ensemble::run_one`], writing a checkpoint beside its stored result every
//! [`sweep_checkpoint_every`] of wall time; a sweep started again after a kill resumes a run from
//! its checkpoint instead of from t = 0, and gets the trajectory the uninterrupted run gets.
//!
//! The checkpoint is bound to the run's fingerprint (program, parameters, seed, observation
//! times): one left by another build or another plan is not resumed but replaced, with a line
//! saying why.

use super::{Checkpoint, Origin};
use crate::bench::ensemble::{RunOneError, Trajectory};
use crate::model::Parameters;
use crate::run::{CheckpointPlan, RunEnd, RunOptions, run};
use crate::simulation::Simulation;
use glam::DVec3;
use std::path::Path;
use std::time::Duration;

/// Wall time between a sweep run's checkpoints: 60 s, or `CORESHELL_SWEEP_CHECKPOINT_S` seconds
/// (the tests' short interval).
pub fn sweep_checkpoint_every() -> Duration {
    super::interval_from_env("CORESHELL_SWEEP_CHECKPOINT_S", Duration::from_secs(60))
}

/// Runs `params` on `seed`, observed at `observe_at_s`, checkpointing to `path` under the
/// identity `fingerprint`, resuming from `path` when it holds this run's checkpoint. Returns the
/// trajectory and the step resumed at (None: from the start). The checkpoint is left in place;
/// the caller removes it once the result is stored.
pub fn run_resumable(
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    seed: u64,
    observe_at_s: &[f64],
    fingerprint: &str,
    path: &Path,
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
    let checkpoints = sim
        .checkpoint_unsupported()
        .is_none()
        .then(|| CheckpointPlan {
            path: path.to_path_buf(),
            every: sweep_checkpoint_every(),
            origin,
        });
    let options = RunOptions {
        observe_at_s: observe_at_s.to_vec(),
        checkpoints,
        resume,
        ..RunOptions::default()
    };
    let summary = run(&mut sim, options).map_err(RunOneError::Refused)?;
    if let RunEnd::BlowUp(b) = summary.end {
        return Err(RunOneError::BlowUp(b));
    }
    let trajectory = Trajectory {
        seed,
        metrics: summary.observed,
        final_positions_m: sim.state().position_m.clone(),
        wall: summary.wall + Duration::from_secs_f64(wall_before),
        steps: sim.step_count(),
        mean_dt_s: sim.time_s() / sim.step_count().max(1) as f64,
    };
    Ok((trajectory, resumed_at))
}
