//! One run of a preset with its two threads: the simulation thread advances the model and sends
//! frames through a bounded channel; the logger thread owns the Rerun stream. Used by the binary
//! and by the benchmarks, so both measure the same thing.
//!
//! With live controls ([`SessionOptions::controls`]) a third thread reads the keys; their
//! records reach the logger on a channel of their own that never drops. The terminal is put in
//! raw mode only after the logger has started and is restored as soon as the simulation thread
//! is done, whatever ended the run.

use crate::controls::{self, CheckpointTarget, ControlState, LiveControls, Source};
use crate::presets::{Preset, keys};
use crate::run::{self, RunError, RunOptions, RunSummary};
use crate::simulation::Simulation;
use crate::viewer::logger::LoggerOptions;
use crate::viewer::{self, LoggerReport, RunInfo, SinkPlan, ViewerError};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Frames that may wait in the channel before new ones are dropped.
pub const FRAME_CHANNEL_CAPACITY: usize = 64;

/// How a session runs. [`Default`]: no CSV, the preset's frame cadence, no progress bar, no
/// stop signal shared, no live controls, to the preset's duration.
#[derive(Default)]
pub struct SessionOptions {
    /// Metrics CSV path.
    pub metrics_path: Option<PathBuf>,
    /// Frame interval from the command line, s (else the preset's, else about 200 per run).
    pub frame_every_s: Option<f64>,
    /// Progress bar on a terminal.
    pub progress: bool,
    /// Set by the signal handler to the signal number.
    pub stop_signal: Arc<AtomicUsize>,
    /// Where the live-control keys come from, if the controls are on.
    pub controls: Option<Source>,
    /// End after exactly this many steps instead of at the duration (`--steps`).
    pub max_steps: Option<u64>,
    /// Checkpoints to write (`--checkpoint-every`).
    pub checkpoints: Option<run::CheckpointPlan>,
    /// The loop state of the checkpoint `sim` was restored from (`--resume`).
    pub resume: Option<run::LoopMark>,
    /// Write the recording here instead of the plan's `--save` path, and the CSV here instead of
    /// `metrics_path` (the new versions of existing files, which the caller renames over them:
    /// [`crate::output::replace`]). The paths named to the user stay the plan's.
    pub save_via: Option<PathBuf>,
    /// See `save_via`.
    pub metrics_via: Option<PathBuf>,
}

/// What a session did.
pub struct SessionOutcome {
    /// The simulation at the end.
    pub sim: Simulation,
    /// The run summary (or why the run did not start: the CSV could not be created).
    pub summary: Result<RunSummary, RunError>,
    /// The logger's report, when something was recorded.
    pub logger: Option<LoggerReport>,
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
        parameters_text: format!(
            "# preset {} ({})\n{}",
            preset.name,
            preset.source,
            keys::describe(sim.params())
        ),
        dt_s: sim.dt_s(),
    }
}

/// Why a session did not start (nothing was simulated).
#[derive(Debug)]
pub enum SessionError {
    /// The run would be refused ([`RunOptions::check`]); nothing was created.
    Run(RunError),
    /// The logger could not start.
    Viewer(ViewerError),
}

impl std::fmt::Display for SessionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Run(e) => e.fmt(f),
            Self::Viewer(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SessionError {}

/// Runs `sim` (set up from `preset`) to its end, recording to `plan`. The run is checked and
/// the logger started first; an error there is returned before anything is simulated (and, for
/// a refused run, before the recording is created).
///
/// With live controls the progress bar is not drawn (their lines would garble it).
/// Checkpoints go next to the recording, else the metrics CSV, else the working directory. If
/// the controls cannot start (raw mode refused), a line says so and the run goes on without.
pub fn run_session(
    preset: &Preset,
    mut sim: Simulation,
    plan: &SinkPlan,
    opts: SessionOptions,
) -> Result<SessionOutcome, SessionError> {
    let controls = opts.controls;
    let recorded = !plan.is_headless();
    let mut config = RunOptions {
        schedule: preset.schedule.clone(),
        metrics_path: opts.metrics_via.or(opts.metrics_path.clone()),
        frame_interval_s: opts.frame_every_s,
        progress: opts.progress,
        stop_signal: opts.stop_signal,
        max_steps: opts.max_steps,
        checkpoints: opts.checkpoints,
        resume: opts.resume,
        ..RunOptions::default()
    };
    if recorded {
        // A stand-in for the channel, so that the frame cadence is checked too.
        config.frames = Some(viewer::channel::frame_channel(0).0);
    }
    config.check(&sim).map_err(SessionError::Run)?;
    let (records_tx, records_rx) = match (&controls, recorded) {
        (Some(_), true) => {
            let (tx, rx) = crossbeam_channel::unbounded();
            (Some(tx), Some(rx))
        }
        _ => (None, None),
    };
    let (frames, logger) = if !recorded {
        (None, None)
    } else {
        let (tx, rx) = viewer::channel::frame_channel(FRAME_CHANNEL_CAPACITY);
        let info = run_info(preset, &sim);
        let mut written = plan.clone();
        if let Some(via) = &opts.save_via {
            written.save = Some(via.clone());
        }
        let mut logger = LoggerOptions::new(written, info, rx).with_drops(tx.dropped_counter());
        if let Some(records) = records_rx {
            logger = logger.with_controls(records);
        }
        let handle = viewer::logger::spawn_logger(logger).map_err(SessionError::Viewer)?;
        (Some(tx), Some(handle))
    };
    let mut input = None;
    let mut live = None;
    if let Some(source) = controls {
        let state = Arc::new(ControlState::new());
        match controls::input::start(source, Arc::clone(&state), Arc::clone(&config.stop_signal)) {
            Ok(handle) => {
                let console = handle.console();
                console.line(controls::HELP);
                let checkpoints = CheckpointTarget::next_to(
                    plan.save.as_deref(),
                    opts.metrics_path.as_deref(),
                    preset,
                );
                live = Some(LiveControls::new(
                    state,
                    console,
                    records_tx,
                    checkpoints,
                    remembered_sigma_mc_per_m2(preset),
                ));
                input = Some(handle);
            }
            Err(e) => {
                eprintln!("coreshell-view: the live controls are off: cannot use the terminal: {e}")
            }
        }
    }
    config.frames = frames;
    config.progress &= live.is_none();
    config.controls = live;
    let sim_thread = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || {
            let summary = run::run(&mut sim, config);
            (sim, summary)
        })
        .expect("spawn the simulation thread");
    let joined = sim_thread.join();
    // The terminal is restored before anything else is printed (a panic hook did it already if
    // the simulation thread panicked).
    drop(input);
    let (sim, summary) = joined.expect("simulation thread panicked");
    // The sender was dropped with the config: the logger drains, flushes and finalises the file.
    let logger = logger.map(|h| {
        h.join().unwrap_or_else(|_| LoggerReport {
            frames_received: 0,
            frames_logged: 0,
            errors: vec!["the logger thread panicked".into()],
            incomplete_recording: plan
                .save
                .as_ref()
                .map(|_| "the logger thread panicked".to_string()),
        })
    });
    Ok(SessionOutcome {
        sim,
        summary,
        logger,
    })
}

/// The sigma (mC/m^2) that `e` switches on while sigma is 0: the preset's own, else the first
/// non-zero one in its schedule.
fn remembered_sigma_mc_per_m2(preset: &Preset) -> Option<f64> {
    let key = keys::find(controls::parameter::SURFACE_CHARGE_KEY)?;
    let scheduled = preset
        .schedule
        .iter()
        .flat_map(|e| &e.changes)
        .filter(|(k, _)| k.name == key.name)
        .map(|(_, v)| v);
    std::iter::once((key.get)(&preset.params))
        .chain(scheduled.cloned())
        .find_map(|v| match v {
            keys::Value::Real(x) if x > 0.0 => Some(x),
            _ => None,
        })
}
