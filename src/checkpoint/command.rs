//! The main command's checkpoint flags: `--checkpoint-every`, `--checkpoint` and `--resume`,
//! turned into the run's [`CheckpointPlan`] and, when resuming, the restored simulation and the
//! loop's [`LoopMark`]. Everything is checked before anything is written.
//!
//! Resuming takes the interrupted run's command line with `--resume FILE` added. Refused (exit
//! code 2): a checkpoint that does not match the run (see [`super::Origin::check`]); a metrics
//! CSV that does not begin with the rows the checkpoint counted. Without `--force`, the output
//! checks ([`crate::output::preflight`]) refuse `--save` to a file that exists (the recording of
//! the run before the checkpoint is kept; the resumed part is recorded to a new file) and a
//! checkpoint file that exists and is not the one resumed from.

use super::{Checkpoint, Origin, default_path};
use crate::cli::Cli;
use crate::output::metrics_csv::MetricsCsv;
use crate::presets::{InputError, Preset};
use crate::run::{CheckpointPlan, LoopMark};
use crate::simulation::Simulation;
use std::path::PathBuf;
use std::time::Duration;

/// What the run does with checkpoints.
#[derive(Debug, Default)]
pub struct Prepared {
    /// Checkpoints to write.
    pub plan: Option<CheckpointPlan>,
    /// The loop state to continue from.
    pub resume: Option<LoopMark>,
    /// A line for the banner: what was resumed.
    pub notice: Option<String>,
}

/// The checkpoint file of the command line: `--checkpoint`, else the file resumed from, else
/// [`default_path`].
pub fn checkpoint_path(cli: &Cli) -> PathBuf {
    cli.checkpoint
        .clone()
        .or_else(|| cli.resume.clone())
        .unwrap_or_else(|| default_path(cli.metrics.as_deref(), cli.viewer.save.as_deref()))
}

/// Reads the checkpoint to resume (if any), checks it against the run `sim` of `preset` is set up
/// for (with `max_steps` from `--steps`), restores `sim` from it, and plans the checkpoints.
pub fn prepare(cli: &Cli, preset: &Preset, sim: &mut Simulation) -> Result<Prepared, InputError> {
    let origin = Origin::new(&preset.name, sim.params(), cli.steps);
    let path = checkpoint_path(cli);
    let mut prepared = Prepared::default();
    if let Some(file) = &cli.resume {
        let shown = file.display().to_string();
        let refuse = |m: String| InputError::new(format!("--resume {shown}"), m);
        let ck = Checkpoint::read(file).map_err(|e| refuse(e.reason))?;
        ck.origin.check(&origin).map_err(refuse)?;
        if let Some(csv) = &cli.metrics {
            let Some(mark) = &ck.mark.csv else {
                return Err(refuse(format!(
                    "the interrupted run wrote no metrics CSV, so --metrics {} cannot continue \
                     one: leave --metrics out",
                    csv.display()
                )));
            };
            MetricsCsv::check_resumable(csv, mark).map_err(|why| {
                InputError::new(
                    format!("--metrics {}", csv.display()),
                    format!("cannot continue this CSV from the checkpoint: {why}"),
                )
            })?;
        }
        ck.restore(sim).map_err(|e| refuse(e.reason))?;
        prepared.notice = Some(format!(
            "resuming {shown}: step {}, t = {:.4e} s",
            ck.step, ck.time_s
        ));
        prepared.resume = Some(ck.mark);
    }
    if let Some(every_s) = cli.checkpoint_every {
        if let Some(why) = sim.checkpoint_unsupported() {
            return Err(InputError::new("--checkpoint-every", why));
        }
        if let Some(why) = sim.checkpoint_blocker() {
            // Said now; the run still tries at each checkpoint (the state may allow it later).
            eprintln!("warning: --checkpoint-every: {why}");
        }
        prepared.plan = Some(CheckpointPlan {
            path,
            every: Duration::from_secs_f64(every_s),
            origin,
        });
    }
    Ok(prepared)
}
