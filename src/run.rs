//! The simulation thread's loop: steps, schedule, metric samples (CSV rows), frames for the logger,
//! progress and the run summary.
//!
//! Cadences are in simulation time: a metric sample every `sample_interval_s` (and at t = 0;
//! 100 per run when it is 0), a frame every `frame_interval_s`. The analysis is computed only when
//! one of them is due. Frames go through a bounded channel with `try_send`: a slow viewer loses
//! frames (counted), never rows.
//!
//! An adaptive step ends on the next sample time ([`SampleTimes`]), schedule entry or the end of
//! the run, never on a frame time: a frame is the first step end at or after its time. So the
//! trajectory of a seed does not depend on what the run shows or saves (`--headless`, `--save`,
//! `--frame-every`, the live frame rate), and the work-precision benchmark, which lands on the
//! same sample times ([`crate::bench::ensemble::run_one`]), reproduces it.
//!
//! With live controls ([`run_with_controls`]) the loop reads one atomic flag per step; pending
//! commands are applied between two steps (parameters, frame cadence, pause, snapshot, quit).
//! While paused it takes no step and sleeps on the controls, still answering commands and the
//! stop signal.

use crate::analysis::{Analysis, Metrics};
use crate::controls::LiveControls;
use crate::integrate::guard::BlowUp;
use crate::model::IntegratorKind;
use crate::output::metrics_csv::MetricsCsv;
use crate::presets::ScheduleEntry;
use crate::simulation::{Simulation, StageTimers};
use crate::viewer::channel::{FrameSender, SendOutcome};
use crate::viewer::frame::{
    ControlChange, ControlRecord, ControlValues, Event, EventLevel, Frame, MetricsSample,
};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How a run is driven.
pub struct RunConfig {
    /// Changes applied when their time is reached.
    pub schedule: Vec<ScheduleEntry>,
    /// Where to write the metrics CSV.
    pub metrics_path: Option<PathBuf>,
    /// The channel to the logger thread, if anything is recorded.
    pub frames: Option<FrameSender>,
    /// Simulation time between frames, s.
    pub frame_interval_s: f64,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Set to a signal number (2, 15) by the signal handler to stop the run cleanly.
    pub stop_signal: Arc<AtomicUsize>,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunEnd {
    /// The requested duration was simulated.
    Completed,
    /// Stopped by a signal (its number), or by Ctrl-C in the controls' raw terminal (2).
    Signal(usize),
    /// Stopped by the live controls' quit key (exit code 130, like SIGINT).
    Quit,
    /// Stopped by the stability guard.
    BlowUp(BlowUp),
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// How it ended.
    pub end: RunEnd,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall time of the loop.
    pub wall: Duration,
    /// Stage times.
    pub timers: StageTimers,
    /// CSV rows written.
    pub rows: u64,
    /// Frames handed to the channel.
    pub frames_sent: u64,
    /// Frames dropped because the channel was full.
    pub frames_dropped: u64,
    /// The last metrics sample.
    pub last_metrics: Option<Metrics>,
}

impl RunSummary {
    /// Steps per wall-clock second.
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.wall.as_secs_f64().max(1e-9)
    }

    /// The human-readable summary printed at the end of a run.
    pub fn report(&self, sim: &Simulation) -> String {
        let t = &self.timers;
        let total = self.wall.as_secs_f64().max(1e-9);
        let stage = |name: &str, d: Duration| {
            format!(
                "{name} {:.2} s ({:.0} %)",
                d.as_secs_f64(),
                100.0 * d.as_secs_f64() / total
            )
        };
        let end = match &self.end {
            RunEnd::Completed => "completed".to_string(),
            RunEnd::Signal(s) => format!("stopped by signal {s}"),
            RunEnd::Quit => "stopped by the quit key".to_string(),
            RunEnd::BlowUp(b) => format!("stopped: {b}"),
        };
        let far = sim.params().dipole_far_every_steps;
        let far_sum = if sim
            .params()
            .dipole_far_sum
            .uses_ewald(sim.params().n_particles)
        {
            "particle-mesh Ewald"
        } else {
            "minimum image"
        };
        let kind = sim.params().integrator_in_use();
        let path = if let Some(noise) = sim.hard_sphere_noise() {
            let reach = sim.params().hard_sphere_bond_reach_dp;
            let pairs = if kind == IntegratorKind::OverdampedImplicit {
                "Hertz and double layer implicit per pair, well states sampled".to_string()
            } else if reach > 0.0 {
                format!("hard spheres, bond states sampled within {reach} d_p of contact")
            } else {
                "hard spheres, bond states sampled".to_string()
            };
            format!(
                "fast path: overdamped, {pairs}, adaptive step (drift <= {} d_p, {} noise); \
                 dipole far field ({far_sum}) every {far} steps or {} d_p of drift",
                sim.params().hard_sphere_max_drift_dp,
                noise.name(),
                sim.params().dipole_far_max_drift_dp
            )
        } else if far > 1 {
            format!("faithful: dipole far field ({far_sum}) every {far} steps")
        } else {
            format!("accurate: full dipole sum ({far_sum}) every step")
        };
        let chosen = if sim.params().integrator == IntegratorKind::Auto {
            "scene default (integrator = auto)"
        } else {
            "integrator as set"
        };
        let reference = if kind == IntegratorKind::Langevin && far <= 1 {
            "this is the reference"
        } else {
            "--accurate runs the reference (BAOAB, full dipole sum every step)"
        };
        let configuration = format!("{chosen}, {path}; {reference}");
        let step = if let Some(hs) = sim.hard_sphere_step() {
            let per_step = hs.total_sweeps as f64 / hs.total_steps.max(1) as f64;
            let what = if kind == IntegratorKind::OverdampedImplicit {
                "Newton iterations"
            } else {
                "load sweeps"
            };
            // Steps the Newton solve of the implicit pair law made shorter, and any it could
            // not make converge.
            let shortened = if hs.total_halvings > 0 || hs.total_unconverged > 0 {
                format!(
                    ", {} step halvings after an unconverged Newton solve, {} steps left unconverged",
                    hs.total_halvings, hs.total_unconverged
                )
            } else {
                String::new()
            };
            format!(
                "adaptive dt, mean {:.3e} s, {per_step:.1} {what} per step{shortened}",
                self.sim_time_s / self.steps.max(1) as f64,
            )
        } else {
            format!("dt = {:.3e} s", sim.dt_s())
        };
        format!(
            "{end}: {} steps, t = {:.4e} s, {step} ({}), {} neighbour builds\n\
             configuration: {configuration}\n\
             wall {:.2} s, {:.0} steps/s; stages: {}, {}, {}, {}\n\
             metrics rows: {}; frames: {} sent, {} dropped",
            self.steps,
            self.sim_time_s,
            kind.name(),
            sim.neighbours().builds(),
            total,
            self.steps_per_s(),
            stage("neighbours", t.neighbours),
            stage("forces", t.forces),
            stage("integrate", t.integrate),
            stage("analysis", t.analysis),
            self.rows,
            self.frames_sent,
            self.frames_dropped,
        )
    }
}

/// How close to a due time (a sample, frame, schedule entry or the end) the run counts as
/// there, s: fixed steps reach it within half a step, adaptive steps land on it (to round-off).
pub fn due_tolerance_s(sim: &Simulation) -> f64 {
    if sim.hard_sphere_step().is_some() {
        1e-9 * sim.dt_s()
    } else {
        0.5 * sim.dt_s()
    }
}

/// The metric sample times of a run, s: 0, then every sample interval, as running sums (the
/// times adaptive steps land on; shared by the run loop and the benchmark so both land on the
/// same floating-point times).
///
/// The first sample is at t = 0 ([`Default`]); [`Self::pass`] takes the interval in force, which
/// a schedule entry may change.
#[derive(Clone, Copy, Debug, Default)]
pub struct SampleTimes {
    next_s: f64,
}

impl SampleTimes {
    /// The next sample time, or the end of a run of `duration_s` if sooner, s: where the next
    /// adaptive step ends at the latest (the run loop also ends steps on schedule entries).
    pub fn landing_s(&self, duration_s: f64) -> f64 {
        self.next_s.min(duration_s)
    }

    /// Whether a sample is due at `t_s`, within `tolerance_s` ([`due_tolerance_s`]).
    pub fn is_due(&self, t_s: f64, tolerance_s: f64) -> bool {
        t_s + tolerance_s >= self.next_s
    }

    /// Moves past every sample time due at `t_s`, `interval_s` apart.
    pub fn pass(&mut self, t_s: f64, tolerance_s: f64, interval_s: f64) {
        while self.next_s <= t_s + tolerance_s {
            self.next_s += interval_s;
        }
    }
}

/// The default frame interval: about 200 frames over the run.
pub fn default_frame_interval_s(duration_s: f64) -> f64 {
    duration_s / 200.0
}

/// Runs the simulation to its duration, a stop signal or a blow-up.
pub fn run(sim: &mut Simulation, cfg: RunConfig) -> std::io::Result<RunSummary> {
    run_with_controls(sim, cfg, None)
}

/// [`run`], steered between steps by live controls when `controls` is given (it may also end
/// with [`RunEnd::Quit`]).
pub fn run_with_controls(
    sim: &mut Simulation,
    cfg: RunConfig,
    mut controls: Option<LiveControls>,
) -> std::io::Result<RunSummary> {
    let duration = sim.params().duration_s;
    let mut frame_interval_s = cfg.frame_interval_s;
    if let Some(c) = &controls {
        c.record_values(sim, frame_interval_s);
    }
    let mut csv = cfg
        .metrics_path
        .as_deref()
        .map(MetricsCsv::create)
        .transpose()?;
    let progress = progress_bar(cfg.progress, duration);
    let start = Instant::now();
    let has_schedule = !cfg.schedule.is_empty();
    let mut schedule = cfg.schedule.into_iter().peekable();
    let mut samples = SampleTimes::default();
    let mut next_frame = 0.0;
    let mut events: Vec<Event> = Vec::new();
    // Without live controls the values a schedule changes ride on the frames (the live
    // controls send their own): at the start and after every schedule entry.
    let carry_values = controls.is_none() && cfg.frames.is_some() && has_schedule;
    let mut control_values: Vec<ControlRecord> = Vec::new();
    if carry_values {
        control_values.push(values_record(sim, frame_interval_s));
    }
    let mut pending_metrics: Option<MetricsSample> = None;
    let mut last_metrics: Option<Metrics> = None;
    let mut frames_sent = 0u64;
    let mut last_sample_wall = start;
    let mut last_sample_step = 0u64;
    let mut contacts_at_change: Option<usize> = None;
    // The guard's near-limit warning is logged once per run.
    let mut guard_warned = false;
    let end;
    loop {
        let t = sim.time_s();
        let half_dt = due_tolerance_s(sim);
        while let Some(entry) = schedule.next_if(|e| e.time_s <= t + half_dt) {
            let sigma_before = sim.params().surface_charge_c_per_m2;
            let dt_before = sim.dt_s();
            sim.change_parameters(|p| entry.apply(p));
            let mut text = format!("t = {t:.4e} s: schedule sets {}", entry.describe());
            if sim.dt_s() != dt_before {
                text.push_str(&format!(
                    "; time step {dt_before:.3e} -> {:.3e} s",
                    sim.dt_s()
                ));
            }
            events.push(Event {
                level: EventLevel::Info,
                text,
            });
            contacts_at_change = (sim.params().surface_charge_c_per_m2 > sigma_before)
                .then(|| last_metrics.map_or(0, |m| m.n_contacts));
            if let Some(c) = &controls {
                c.record_values(sim, frame_interval_s);
            }
            if carry_values {
                control_values.push(values_record(sim, frame_interval_s));
            }
        }
        let sample_due = samples.is_due(t, half_dt);
        let frame_due = cfg.frames.is_some() && t + half_dt >= next_frame;
        let finished = t + half_dt >= duration;
        if sample_due || frame_due || finished {
            let analysis: Analysis = sim.analyse();
            let m = analysis.metrics;
            if sample_due || finished {
                let now = Instant::now();
                let steps_per_s = (sim.step_count() - last_sample_step) as f64
                    / (now - last_sample_wall).as_secs_f64().max(1e-9);
                last_sample_wall = now;
                last_sample_step = sim.step_count();
                if let Some(w) = csv.as_mut() {
                    w.write_row(
                        t,
                        sim.step_count(),
                        sim.dt_s(),
                        &m,
                        sim.params(),
                        start.elapsed().as_secs_f64(),
                    )?;
                }
                if let Some(before) = contacts_at_change
                    && before > 0
                    && 2 * m.n_contacts <= before
                {
                    events.push(Event {
                        level: EventLevel::Info,
                        text: format!(
                            "t = {t:.4e} s: the EDL opened contacts: {before} -> {} (sigma = {} mC/m^2)",
                            m.n_contacts,
                            sim.params().surface_charge_c_per_m2 * 1e3
                        ),
                    });
                    contacts_at_change = (m.n_contacts > 0).then_some(m.n_contacts);
                }
                if !guard_warned && let Some(text) = sim.guard_warning() {
                    events.push(Event {
                        level: EventLevel::Warn,
                        text: format!("t = {t:.4e} s: {text}"),
                    });
                    guard_warned = true;
                }
                pending_metrics = Some(metrics_sample(&m, sim.dt_s(), steps_per_s));
                last_metrics = Some(m);
                samples.pass(t, half_dt, sim.params().sample_interval());
                progress.set_position((t / duration * 1000.0) as u64);
            }
            if let Some(tx) = cfg.frames.as_ref().filter(|_| frame_due || finished) {
                let frame = Frame {
                    step: sim.step_count(),
                    time_s: t,
                    positions_m: sim
                        .state()
                        .position_m
                        .iter()
                        .map(|p| p.as_vec3().to_array())
                        .collect(),
                    cluster_of: analysis.cluster_of,
                    aligned_cluster_of: analysis.aligned_cluster_of,
                    metrics: pending_metrics.take(),
                    events: std::mem::take(&mut events),
                    control_values: std::mem::take(&mut control_values),
                };
                // A dropped frame loses its positions only: its events and metrics ride on the
                // next frame, so the event log and the plots stay complete.
                // The last frame waits for room instead.
                if finished {
                    tx.send_final(frame);
                } else {
                    let (carried_events, carried_metrics, carried_values) = (
                        frame.events.clone(),
                        frame.metrics.clone(),
                        frame.control_values.clone(),
                    );
                    if tx.try_send(frame) == SendOutcome::Dropped {
                        events = carried_events;
                        pending_metrics = carried_metrics;
                        control_values = carried_values;
                    }
                }
                frames_sent += 1;
                while next_frame <= t + half_dt {
                    next_frame += frame_interval_s;
                }
            }
        }
        if finished {
            end = RunEnd::Completed;
            break;
        }
        if let Some(c) = controls.as_mut() {
            // One atomic load per step; the loop stays here while paused.
            let mut quit = false;
            loop {
                if c.is_pending() {
                    let applied = c.apply_pending(sim, &mut frame_interval_s);
                    if let Some(raised) = applied.sigma_raised {
                        contacts_at_change =
                            raised.then(|| last_metrics.map_or(0, |m| m.n_contacts));
                    }
                    if applied.frame_interval_changed {
                        next_frame = next_frame.min(sim.time_s() + frame_interval_s);
                    }
                    quit = applied.quit;
                }
                if quit || !c.is_paused() || cfg.stop_signal.load(Ordering::Relaxed) != 0 {
                    break;
                }
                c.wait_while_paused();
            }
            if quit {
                end = RunEnd::Quit;
                break;
            }
        }
        let signal = cfg.stop_signal.load(Ordering::Relaxed);
        if signal != 0 {
            end = RunEnd::Signal(signal);
            break;
        }
        // An adaptive step ends on the next sample, schedule entry or the end (not on a frame:
        // what the run shows leaves its trajectory alone).
        let mut horizon = samples.landing_s(duration);
        if let Some(entry) = schedule.peek() {
            horizon = horizon.min(entry.time_s);
        }
        sim.set_horizon_s(horizon);
        if let Err(b) = sim.step() {
            if let Some(tx) = cfg.frames.as_ref() {
                // An events-only frame: the state may hold non-finite values by now.
                events.push(Event {
                    level: EventLevel::Warn,
                    text: b.to_string(),
                });
                tx.send_final(Frame {
                    step: b.step,
                    time_s: b.time_s,
                    positions_m: Vec::new(),
                    cluster_of: Vec::new(),
                    aligned_cluster_of: Vec::new(),
                    metrics: pending_metrics.take(),
                    events: std::mem::take(&mut events),
                    control_values: std::mem::take(&mut control_values),
                });
            }
            end = RunEnd::BlowUp(b);
            break;
        }
    }
    progress.finish_and_clear();
    if let Some(c) = &controls {
        // The last point of the controls series, at the end of the run.
        c.record_values(sim, frame_interval_s);
    }
    Ok(RunSummary {
        end,
        steps: sim.step_count(),
        sim_time_s: sim.time_s(),
        wall: start.elapsed(),
        timers: sim.timers,
        rows: csv.as_ref().map_or(0, |c| c.rows()),
        frames_sent,
        frames_dropped: cfg.frames.as_ref().map_or(0, |f| f.dropped()),
        last_metrics,
    })
}

/// The values in force now, as a record for the `controls/*` series of a run without live
/// controls (never paused).
fn values_record(sim: &Simulation, frame_interval_s: f64) -> ControlRecord {
    let p = sim.params();
    ControlRecord {
        step: sim.step_count(),
        time_s: sim.time_s(),
        change: ControlChange::Values(ControlValues {
            surface_charge_c_per_m2: p.surface_charge_c_per_m2,
            debye_length_m: p.debye_length_m,
            field_on: p.field_on,
            paused: false,
            frame_interval_s,
        }),
    }
}

fn metrics_sample(m: &Metrics, dt_s: f64, steps_per_s: f64) -> MetricsSample {
    MetricsSample {
        metrics: *m,
        dt_s,
        steps_per_s,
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
