//! One run of a preset with its two threads: the simulation thread advances the model and sends
//! frames through a bounded channel; the logger thread owns the Rerun stream. Used by the binary
//! and by the benchmarks, so both measure the same thing.

use crate::presets::{Preset, keys};
use crate::run::{self, RunConfig, RunSummary};
use crate::simulation::Simulation;
use crate::viewer::{self, LoggerReport, RunInfo, SinkPlan, ViewerError};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Frames that may wait in the channel before new ones are dropped.
pub const FRAME_CHANNEL_CAPACITY: usize = 64;

/// How a session runs.
pub struct SessionOptions {
    /// Metrics CSV path.
    pub metrics_path: Option<PathBuf>,
    /// Frame interval from the command line, s (else the preset's, else about 200 per run).
    pub frame_every_s: Option<f64>,
    /// Progress bar on a terminal.
    pub progress: bool,
    /// Set by the signal handler to the signal number.
    pub stop_signal: Arc<AtomicUsize>,
}

/// What a session did.
pub struct SessionOutcome {
    /// The simulation at the end.
    pub sim: Simulation,
    /// The run summary (or the error writing the CSV).
    pub summary: std::io::Result<RunSummary>,
    /// The logger's report, when something was recorded.
    pub logger: Option<LoggerReport>,
}

/// The frame interval used: the flag, else the preset's, else about 200 frames per run.
pub fn frame_interval_s(flag: Option<f64>, sim: &Simulation) -> f64 {
    let p = sim.params();
    flag.or((p.frame_interval_s > 0.0).then_some(p.frame_interval_s))
        .unwrap_or_else(|| run::default_frame_interval_s(p.duration_s))
}

/// Static description of the run for the recording.
pub fn run_info(preset: &Preset, sim: &Simulation) -> RunInfo {
    RunInfo {
        label: preset.case.clone().unwrap_or_else(|| preset.name.clone()),
        n_particles: sim.state().len(),
        box_length_m: sim.periodic_box().length_m,
        particle_radius_m: sim.species().radius_m,
        core_radius_m: sim.species().core_radius_m,
        field_direction: [0.0, 0.0, 1.0],
        parameters_text: format!("# preset {} ({})\n{}", preset.name, preset.source, keys::describe(sim.params())),
        dt_s: sim.dt_s(),
    }
}

/// Runs `sim` (set up from `preset`) to its end, recording to `plan`. The logger is started
/// first; an error there is returned before any step is taken.
pub fn run_session(preset: &Preset, mut sim: Simulation, plan: &SinkPlan, opts: SessionOptions) -> Result<SessionOutcome, ViewerError> {
    let frame_interval_s = frame_interval_s(opts.frame_every_s, &sim);
    let (frames, logger) = if plan.is_headless() {
        (None, None)
    } else {
        let (tx, rx) = viewer::channel::frame_channel(FRAME_CHANNEL_CAPACITY);
        let handle = viewer::logger::spawn_logger_with_drops(plan.clone(), run_info(preset, &sim), rx, tx.dropped_counter())?;
        (Some(tx), Some(handle))
    };
    let config = RunConfig {
        schedule: preset.schedule.clone(),
        metrics_path: opts.metrics_path,
        frames,
        frame_interval_s,
        progress: opts.progress,
        stop_signal: opts.stop_signal,
    };
    let sim_thread = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || {
            let summary = run::run(&mut sim, config);
            (sim, summary)
        })
        .expect("spawn the simulation thread");
    let (sim, summary) = sim_thread.join().expect("simulation thread panicked");
    // The sender was dropped with the config: the logger drains, flushes and finalises the file.
    let logger = logger.map(|h| {
        h.join().unwrap_or_else(|_| LoggerReport {
            frames_received: 0,
            frames_logged: 0,
            errors: vec!["the logger thread panicked".into()],
        })
    });
    Ok(SessionOutcome { sim, summary, logger })
}
