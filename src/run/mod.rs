//! The run loop: one loop drives every run of a simulation, whoever starts it (the main
//! command's simulation thread, the benchmarks, the tests): steps, the schedule, metric samples
//! (CSV rows), frames for the logger, observations, live controls, progress and the summary.
//!
//! One pass of the loop, between two steps:
//! 1. schedule entries due now are applied;
//! 2. when a sample, a frame or an observation is due, or the run is over, the analysis runs
//!    (only then, and only if something uses it) and feeds the CSV row, the frame and the
//!    observation ([`clock`] decides what is due, [`frames`] sends);
//! 3. live controls are applied (pause holds the loop here), and the stop signal is read;
//! 4. the next step is taken, an adaptive one ending on the next sample time, observation,
//!    schedule entry or the end ([`clock::RunClock::horizon_s`]).
//!
//! So the trajectory of a seed does not depend on what the run shows or saves (`--headless`,
//! `--save`, `--frame-every`, the live frame rate), and the work-precision benchmark, which runs
//! this loop with observations on sample times ([`crate::bench::ensemble::run_one`]), reproduces
//! it. Every wait of the loop (the pause, and each step) reads the stop signal.
//!
//! Invariants: the CSV gets every sample taken, flushed row by row, and a failed write ends the
//! run with [`RunEnd::WriteFailed`] keeping every complete row; with a step limit the run takes
//! exactly that many steps; a run that would take no step, or a cadence finer than the step, is
//! refused before anything is written ([`RunOptions::check`]).
//!
//! With [`RunOptions::checkpoints`] the loop writes a checkpoint of the whole run between two
//! steps when the wall-clock interval has passed, and once more when a signal or the quit key
//! stops it; with [`RunOptions::resume`] it continues from one ([`resume`], [`crate::checkpoint`]).

pub mod clock;
mod frames;
pub mod resume;
pub mod summary;

pub use clock::{CadenceError, SampleTimes, due_tolerance_s};
pub use resume::{CheckpointPlan, LoopMark};
pub use summary::RunSummary;

use crate::analysis::Metrics;
use crate::controls::LiveControls;
use crate::integrate::guard::BlowUp;
use crate::output::metrics_csv::MetricsCsv;
use crate::presets::ScheduleEntry;
use crate::simulation::Simulation;
use crate::viewer::channel::FrameSender;
use crate::viewer::frame::{EventLevel, MetricsSample};
use clock::RunClock;
use frames::FrameOut;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Called after each observation with its index (from 0) and the wall time of the run so far.
pub type ObservationCallback<'a> = Box<dyn FnMut(usize, Duration) + Send + 'a>;

/// How a run is driven. [`Default`]: no schedule, nothing written or shown, no stop signal
/// shared, to the duration of the parameters.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Changes applied when their time is reached.
    pub schedule: Vec<ScheduleEntry>,
    /// Where to write the metrics CSV.
    pub metrics_path: Option<PathBuf>,
    /// The channel to the logger thread, if anything is recorded.
    pub frames: Option<FrameSender>,
    /// Simulation time between frames, s; None: the parameters' `frame_interval_s`, else about
    /// 200 frames per run ([`clock::frame_interval_s`]).
    pub frame_interval_s: Option<f64>,
    /// What set `frame_interval_s`, named when it is refused (default `--frame-every`).
    pub frame_interval_source: Option<String>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Set to a signal number (1, 2, 15) by a signal handler to stop the run cleanly.
    pub stop_signal: Arc<AtomicUsize>,
    /// Live controls read between steps (they may also end the run with [`RunEnd::Quit`]).
    pub controls: Option<LiveControls>,
    /// End after exactly this many steps instead of at the duration.
    pub max_steps: Option<u64>,
    /// Times at which the metrics are taken into [`RunSummary::observed`], s, ascending; adaptive
    /// steps land on them (one within round-off of a sample time is taken there). One at or after
    /// the end is taken at the end.
    pub observe_at_s: Vec<f64>,
    /// Called after each observation.
    pub on_observation: Option<ObservationCallback<'a>>,
    /// Write checkpoints of the run.
    pub checkpoints: Option<CheckpointPlan>,
    /// Continue from a checkpoint's loop state (the simulation was restored from the same
    /// checkpoint); the metrics CSV, if any, is continued from its mark.
    pub resume: Option<LoopMark>,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunEnd {
    /// The requested duration (or step count) was simulated.
    Completed,
    /// Stopped by a signal (its number), or by Ctrl-C in the controls' raw terminal (2).
    Signal(usize),
    /// Stopped by the live controls' quit key (exit code 130, like SIGINT).
    Quit,
    /// Stopped by the stability guard.
    BlowUp(BlowUp),
    /// Stopped because an output could not be written.
    WriteFailed(WriteFailure),
}

/// An output that could not be written: the file and the operating system's error.
#[derive(Clone, Debug, PartialEq)]
pub struct WriteFailure {
    /// The file.
    pub path: PathBuf,
    /// What went wrong, e.g. "No space left on device (os error 28)".
    pub error: String,
}

impl std::fmt::Display for WriteFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "writing {}: {}", self.path.display(), self.error)
    }
}

/// Why a run did not start (nothing was written).
#[derive(Debug)]
pub enum RunError {
    /// A sample or frame interval finer than the step.
    Cadence(CadenceError),
    /// The duration is too short for a single step.
    NoStep {
        /// The duration, s.
        duration_s: f64,
        /// The time step, s.
        dt_s: f64,
    },
    /// The metrics CSV could not be created.
    CreateMetrics(WriteFailure),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Cadence(e) => e.fmt(f),
            Self::NoStep { duration_s, dt_s } => write!(
                f,
                "the duration (--duration, duration_s) {duration_s:e} s is shorter than half the \
                 time step (time_step_s) {dt_s:e} s: the run would take no step; expected a \
                 duration longer than {:e} s, or a shorter time step",
                0.5 * dt_s
            ),
            Self::CreateMetrics(e) => write!(f, "creating the metrics CSV: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl RunOptions<'_> {
    /// The frame interval used, s.
    pub fn frame_interval_s(&self, sim: &Simulation) -> f64 {
        clock::frame_interval_s(self.frame_interval_s, sim.params())
    }

    /// Checks that the run can start: it takes at least one step, and its cadences are not
    /// finer than the step ([`clock::check_cadences`]). The run itself checks again; call this
    /// before creating anything the run writes to.
    pub fn check(&self, sim: &Simulation) -> Result<(), RunError> {
        if self.max_steps.is_none() && due_tolerance_s(sim) >= sim.params().duration_s {
            return Err(RunError::NoStep {
                duration_s: sim.params().duration_s,
                dt_s: sim.dt_s(),
            });
        }
        let p = sim.params();
        let source = self.frame_interval_source.as_deref();
        let frames = match self.frame_interval_s {
            _ if self.frames.is_none() => None,
            Some(s) => Some((s, source.unwrap_or("--frame-every"))),
            None => (p.frame_interval_s > 0.0).then_some((p.frame_interval_s, "frame_interval_s")),
        };
        clock::check_cadences(sim, &self.schedule, frames).map_err(RunError::Cadence)
    }
}

/// Runs the simulation to its duration (or step count), a stop signal, the quit key, a failed
/// write or a blow-up.
pub fn run(sim: &mut Simulation, mut opts: RunOptions<'_>) -> Result<RunSummary, RunError> {
    opts.check(sim)?;
    let duration = sim.params().duration_s;
    let resume = opts.resume.take();
    let csv = match opts.metrics_path.as_deref() {
        Some(path) => {
            let opened = match resume.as_ref().and_then(|m| m.csv.as_ref()) {
                Some(mark) => MetricsCsv::resume(path, mark),
                None => MetricsCsv::create(path),
            };
            Some((
                opened.map_err(|e| {
                    RunError::CreateMetrics(WriteFailure {
                        path: path.to_owned(),
                        error: e.to_string(),
                    })
                })?,
                path.to_owned(),
            ))
        }
        None => None,
    };
    let mut clock = RunClock::new(
        opts.frame_interval_s(sim),
        std::mem::take(&mut opts.observe_at_s),
        opts.max_steps,
    );
    if let Some(mark) = &resume {
        mark.restore_clock(&mut clock);
    }
    let mut checkpointer = opts.checkpoints.take().map(resume::Checkpointer::new);
    let mut notes = Vec::new();
    if let Some(c) = &opts.controls {
        c.record_values(sim, clock.frames.interval_s());
    }
    let progress = progress_bar(opts.progress, duration);
    let start = Instant::now();
    let mut state = LoopState {
        csv,
        out: FrameOut::new(opts.frames.take()),
        last_metrics: None,
        observed: Vec::new(),
        last_sample_wall: start,
        last_sample_step: 0,
        contacts_at_change: None,
        guard_warned: false,
        start,
        wall_before_s: 0.0,
    };
    let first_step = sim.step_count();
    let mut schedule = std::mem::take(&mut opts.schedule).into_iter().peekable();
    let mut applied = 0;
    if let Some(mark) = resume {
        for _ in 0..mark.schedule_applied {
            schedule.next();
        }
        applied = mark.schedule_applied;
        state.observed = mark.observed;
        state.last_sample_step = mark.last_sample_step;
        state.contacts_at_change = mark.contacts_at_change;
        state.guard_warned = mark.guard_warned;
        state.wall_before_s = mark.wall_s;
    }
    // Without live controls the values a schedule changes ride on the frames (the live controls
    // send their own): at the start and after every schedule entry.
    let carry_values = opts.controls.is_none() && schedule.peek().is_some();
    if carry_values {
        state.out.record_values(sim, clock.frames.interval_s());
    }
    let end = loop {
        let t = sim.time_s();
        let tolerance = due_tolerance_s(sim);
        while let Some(entry) = schedule.next_if(|e| e.time_s <= t + tolerance) {
            applied += 1;
            state.apply_entry(sim, &entry, t);
            if let Some(c) = &opts.controls {
                c.record_values(sim, clock.frames.interval_s());
            }
            if carry_values {
                state.out.record_values(sim, clock.frames.interval_s());
            }
        }
        let finished = clock.is_finished(sim, tolerance);
        if let Err(failure) = state.observe(sim, &mut clock, &mut opts, finished) {
            break RunEnd::WriteFailed(failure);
        }
        progress.set_position((t / duration * 1000.0) as u64);
        if finished {
            break RunEnd::Completed;
        }
        let quit = opts
            .controls
            .as_mut()
            .is_some_and(|c| apply_controls(c, sim, &mut clock, &mut state, &opts.stop_signal));
        let signal = opts.stop_signal.load(Ordering::Relaxed);
        let stopping = quit || signal != 0;
        if let Some(ck) = checkpointer.as_mut()
            && (stopping || ck.is_due())
        {
            match ck.take(sim, &state.mark(&clock, applied)) {
                Ok(resume::Taken::Written) => {}
                Ok(resume::Taken::Postponed(note)) => {
                    if !note.is_empty() {
                        state.out.event(EventLevel::Warn, note.clone());
                        notes.push(note);
                    }
                }
                Err(failure) => break RunEnd::WriteFailed(failure),
            }
        }
        if quit {
            break RunEnd::Quit;
        }
        if signal != 0 {
            break RunEnd::Signal(signal);
        }
        sim.set_horizon_s(clock.horizon_s(duration, tolerance, schedule.peek()));
        if let Err(b) = sim.step() {
            state.out.send_blow_up(&b);
            break RunEnd::BlowUp(b);
        }
    };
    progress.finish_and_clear();
    if let Some(c) = &opts.controls {
        // The last point of the controls series, at the end of the run.
        c.record_values(sim, clock.frames.interval_s());
    }
    Ok(RunSummary {
        end,
        steps: sim.step_count(),
        sim_time_s: sim.time_s(),
        wall: start.elapsed(),
        timers: sim.timers,
        rows: state.csv.as_ref().map_or(0, |(c, _)| c.rows()),
        frames_sent: state.out.sent(),
        frames_dropped: state.out.dropped(),
        last_metrics: state.last_metrics,
        observed: state.observed,
        first_step,
        checkpoints_written: checkpointer.map_or(0, |c| c.written),
        notes,
    })
}

/// What the loop carries from one pass to the next.
struct LoopState {
    csv: Option<(MetricsCsv, PathBuf)>,
    out: FrameOut,
    last_metrics: Option<Metrics>,
    observed: Vec<Metrics>,
    last_sample_wall: Instant,
    last_sample_step: u64,
    /// Contacts when sigma last went up, watched for the double layer opening them.
    contacts_at_change: Option<usize>,
    /// The guard's near-limit warning is logged once per run.
    guard_warned: bool,
    start: Instant,
    /// Wall time before this loop started (a resumed run's), s.
    wall_before_s: f64,
}

impl LoopState {
    /// The loop's state for a checkpoint, with `applied` schedule entries applied.
    fn mark(&self, clock: &RunClock, applied: usize) -> LoopMark {
        LoopMark {
            samples_next_s: clock.samples.next_s(),
            frames_next_s: clock.frames.next_s(),
            frames_interval_s: clock.frames.interval_s(),
            observed: self.observed.clone(),
            schedule_applied: applied,
            last_sample_step: self.last_sample_step,
            contacts_at_change: self.contacts_at_change,
            guard_warned: self.guard_warned,
            wall_s: self.wall_before_s + self.start.elapsed().as_secs_f64(),
            csv: self.csv.as_ref().map(|(c, _)| c.mark()),
        }
    }

    /// Applies a due schedule entry at `t_s` and logs it.
    fn apply_entry(&mut self, sim: &mut Simulation, entry: &ScheduleEntry, t_s: f64) {
        let sigma_before = sim.params().surface_charge_c_per_m2;
        let dt_before = sim.dt_s();
        sim.change_parameters(|p| entry.apply(p));
        let mut text = format!("t = {t_s:.4e} s: schedule sets {}", entry.describe());
        if sim.dt_s() != dt_before {
            text.push_str(&format!(
                "; time step {dt_before:.3e} -> {:.3e} s",
                sim.dt_s()
            ));
        }
        self.out.event(EventLevel::Info, text);
        self.contacts_at_change = (sim.params().surface_charge_c_per_m2 > sigma_before)
            .then(|| self.last_metrics.map_or(0, |m| m.n_contacts));
    }

    /// Takes what is due now: the sample (CSV row, events, metrics for the next frame), the
    /// frame, the observations. The analysis runs only if one of them uses it.
    fn observe(
        &mut self,
        sim: &mut Simulation,
        clock: &mut RunClock,
        opts: &mut RunOptions<'_>,
        finished: bool,
    ) -> Result<(), WriteFailure> {
        let t = sim.time_s();
        let tolerance = due_tolerance_s(sim);
        let sample_due = clock.samples.is_due(t, tolerance) || finished;
        let frame_due = self.out.is_on() && (clock.frames.is_due(t, tolerance) || finished);
        let observation_due = clock.observation_due(t, tolerance, finished);
        let sample_used = self.csv.is_some() || self.out.is_on() || finished;
        if !(frame_due || observation_due || (sample_due && sample_used)) {
            if sample_due {
                clock
                    .samples
                    .pass(t, tolerance, sim.params().sample_interval());
            }
            return Ok(());
        }
        let analysis = sim.analyse();
        let m = analysis.metrics;
        if sample_due {
            let written = self.sample(sim, &m);
            clock
                .samples
                .pass(t, tolerance, sim.params().sample_interval());
            written?;
        }
        while clock.observation_due(t, tolerance, finished) {
            self.observed.push(m);
            let k = clock.take_observation();
            if let Some(callback) = opts.on_observation.as_mut() {
                callback(k, self.start.elapsed());
            }
        }
        if frame_due {
            self.out.send(
                sim,
                t,
                analysis.cluster_of,
                analysis.aligned_cluster_of,
                finished,
            );
            clock.frames.pass(t, tolerance);
        }
        Ok(())
    }

    /// One metric sample: the CSV row, the events it shows, the metrics for the next frame.
    fn sample(&mut self, sim: &Simulation, m: &Metrics) -> Result<(), WriteFailure> {
        let t = sim.time_s();
        let now = Instant::now();
        let steps_per_s = (sim.step_count() - self.last_sample_step) as f64
            / (now - self.last_sample_wall).as_secs_f64().max(1e-9);
        self.last_sample_wall = now;
        self.last_sample_step = sim.step_count();
        if let Some((w, path)) = self.csv.as_mut() {
            let wall_s = self.wall_before_s + self.start.elapsed().as_secs_f64();
            if let Err(e) = w.write_row(t, sim.step_count(), sim.dt_s(), m, sim.params(), wall_s) {
                let failure = WriteFailure {
                    path: path.clone(),
                    error: e.to_string(),
                };
                self.last_metrics = Some(*m);
                return Err(failure);
            }
        }
        if let Some(before) = self.contacts_at_change
            && before > 0
            && 2 * m.n_contacts <= before
        {
            self.out.event(
                EventLevel::Info,
                format!(
                    "t = {t:.4e} s: the EDL opened contacts: {before} -> {} (sigma = {} mC/m^2)",
                    m.n_contacts,
                    sim.params().surface_charge_c_per_m2 * 1e3
                ),
            );
            self.contacts_at_change = (m.n_contacts > 0).then_some(m.n_contacts);
        }
        if !self.guard_warned
            && let Some(text) = sim.guard_warning()
        {
            self.out
                .event(EventLevel::Warn, format!("t = {t:.4e} s: {text}"));
            self.guard_warned = true;
        }
        self.out.set_metrics(MetricsSample {
            metrics: *m,
            dt_s: sim.dt_s(),
            steps_per_s,
        });
        self.last_metrics = Some(*m);
        Ok(())
    }
}

/// Applies pending live commands; while paused, waits here (reading the stop signal). Returns
/// whether quit was asked for.
fn apply_controls(
    c: &mut LiveControls,
    sim: &mut Simulation,
    clock: &mut RunClock,
    state: &mut LoopState,
    stop_signal: &AtomicUsize,
) -> bool {
    // One atomic load per step; the loop stays here while paused.
    loop {
        let mut quit = false;
        if c.is_pending() {
            let applied = c.apply_pending(sim, clock.frames.interval_mut());
            if let Some(raised) = applied.sigma_raised {
                state.contacts_at_change =
                    raised.then(|| state.last_metrics.map_or(0, |m| m.n_contacts));
            }
            if applied.frame_interval_changed {
                clock.frames.retime(sim.time_s());
            }
            quit = applied.quit;
        }
        if quit {
            return true;
        }
        if !c.is_paused() || stop_signal.load(Ordering::Relaxed) != 0 {
            return false;
        }
        c.wait_while_paused();
    }
}

fn progress_bar(show: bool, duration_s: f64) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {percent:>3}% of {msg} simulated, eta {eta}",
        )
        .expect("valid template"),
    );
    bar.set_message(format!("{duration_s:.3e} s"));
    bar
}
