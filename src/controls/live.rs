//! The simulation thread's side of the live controls: between two steps it looks at the one
//! atomic flag of the [`ControlState`] and, when commands are pending, applies them to the
//! [`Simulation`] with the checks of the preset loader ([`parameter::plan`]), tells the presenter
//! ([`Console`]) and sends a [`ControlRecord`] per event, value change and snapshot to the logger.

use crossbeam_channel::Sender;
use std::sync::Arc;
use std::time::Duration;

use crate::presets::keys;
use crate::simulation::Simulation;
use crate::viewer::frame::{ControlChange, ControlRecord, ControlValues, Event, EventLevel};

use super::HELP;
use super::checkpoint::{self, CheckpointTarget};
use super::command::{Command, Step};
use super::console::Console;
use super::parameter::{self, DEFAULT_EDL_SURFACE_CHARGE_MC_PER_M2};
use super::state::ControlState;

/// Longest sleep of a paused run before it looks at the stop signal again.
pub const PAUSE_POLL: Duration = Duration::from_millis(50);

/// What the run loop must do after commands were applied.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Applied {
    /// Sigma changed: `Some(true)` when it went up (the loop then watches for contacts opening),
    /// `Some(false)` when it went down.
    pub sigma_raised: Option<bool>,
    /// The frame interval changed (the loop moves its next frame time).
    pub frame_interval_changed: bool,
    /// Quit was asked for.
    pub quit: bool,
}

/// The live controls as the simulation thread holds them.
pub struct LiveControls {
    state: Arc<ControlState>,
    console: Console,
    records: Option<Sender<ControlRecord>>,
    checkpoints: CheckpointTarget,
    remembered_sigma_mc_per_m2: f64,
    paused: bool,
}

impl LiveControls {
    /// Controls reading `state`, talking through `console`, recording to `records` (`None` when
    /// nothing is recorded) and writing checkpoints to `checkpoints`. `remembered_sigma_mc_per_m2`
    /// is what `e` switches on while sigma is 0 (else [`DEFAULT_EDL_SURFACE_CHARGE_MC_PER_M2`]).
    pub fn new(
        state: Arc<ControlState>,
        console: Console,
        records: Option<Sender<ControlRecord>>,
        checkpoints: CheckpointTarget,
        remembered_sigma_mc_per_m2: Option<f64>,
    ) -> Self {
        Self {
            state,
            console,
            records,
            checkpoints,
            remembered_sigma_mc_per_m2: remembered_sigma_mc_per_m2
                .filter(|s| *s > 0.0)
                .unwrap_or(DEFAULT_EDL_SURFACE_CHARGE_MC_PER_M2),
            paused: false,
        }
    }

    /// Whether commands wait: one atomic load, the only per-step cost of the controls.
    #[inline]
    pub fn is_pending(&self) -> bool {
        self.state.is_pending()
    }

    /// Whether stepping is paused.
    pub fn is_paused(&self) -> bool {
        self.paused
    }

    /// Sleeps while paused until a command arrives or [`PAUSE_POLL`] has passed.
    pub fn wait_while_paused(&self) {
        self.state.wait(PAUSE_POLL);
    }

    /// The values the controls act on, now.
    pub fn values(&self, sim: &Simulation, frame_interval_s: f64) -> ControlValues {
        let p = sim.params();
        ControlValues {
            surface_charge_c_per_m2: p.surface_charge_c_per_m2,
            debye_length_m: p.debye_length_m,
            field_on: p.field_on,
            paused: self.paused,
            frame_interval_s,
        }
    }

    /// Records the values in force (start, end, after a schedule entry).
    pub fn record_values(&self, sim: &Simulation, frame_interval_s: f64) {
        self.record(
            sim,
            ControlChange::Values(self.values(sim, frame_interval_s)),
        );
    }

    /// Applies the pending commands, in order, between two steps.
    pub fn apply_pending(&mut self, sim: &mut Simulation, frame_interval_s: &mut f64) -> Applied {
        let mut applied = Applied::default();
        for command in self.state.take() {
            self.apply(command, sim, frame_interval_s, &mut applied);
            if applied.quit {
                break;
            }
        }
        applied
    }

    fn apply(
        &mut self,
        command: Command,
        sim: &mut Simulation,
        frame_interval_s: &mut f64,
        applied: &mut Applied,
    ) {
        let here = format!("t = {:.4e} s (step {})", sim.time_s(), sim.step_count());
        if let Some(planned) =
            parameter::plan(&command, sim.params(), self.remembered_sigma_mc_per_m2)
        {
            match planned {
                Ok(change) => {
                    let sigma_before = sim.params().surface_charge_c_per_m2;
                    let dt_before = sim.dt_s();
                    sim.change_parameters(|p| change.apply(p));
                    let sigma_after = sim.params().surface_charge_c_per_m2;
                    if sigma_after != sigma_before {
                        applied.sigma_raised = Some(sigma_after > sigma_before);
                    }
                    if sigma_after == 0.0 && sigma_before > 0.0 {
                        // EDL off: `e` brings this sigma back.
                        self.remembered_sigma_mc_per_m2 = sigma_before * 1e3;
                    }
                    let mut text = change.describe();
                    if sim.dt_s() != dt_before {
                        text.push_str(&format!(
                            "; time step {dt_before:.3e} -> {:.3e} s",
                            sim.dt_s()
                        ));
                    }
                    self.accepted(sim, *frame_interval_s, &here, &text);
                }
                Err(reason) => self.refused(sim, &here, &reason),
            }
            return;
        }
        match command {
            Command::TogglePause => {
                self.paused = !self.paused;
                let what = if self.paused { "paused" } else { "resumed" };
                self.accepted(
                    sim,
                    *frame_interval_s,
                    &here,
                    &format!("{what} at step {}", sim.step_count()),
                );
            }
            Command::FrameCadence(step) => {
                match self.frame_interval(step, *frame_interval_s, sim.dt_s()) {
                    Ok(next) => {
                        let before = std::mem::replace(frame_interval_s, next);
                        applied.frame_interval_changed = true;
                        self.accepted(
                            sim,
                            next,
                            &here,
                            &format!(
                                "a frame every {next:e} s of simulated time (was {before:e} s)"
                            ),
                        );
                    }
                    Err(reason) => self.refused(sim, &here, &reason),
                }
            }
            Command::Snapshot => self.snapshot(sim, &here),
            Command::NextColouring => {
                self.console
                    .line("chain colouring: next of contact / aligned / both (see the Legend)");
                self.record(sim, ControlChange::NextColouring);
            }
            Command::Help => {
                self.console.line(HELP);
                self.console.line(&self.status(sim, *frame_interval_s));
            }
            Command::Quit => {
                applied.quit = true;
                self.console.line(&format!(
                    "quit at step {}: finishing the recording and the CSV",
                    sim.step_count()
                ));
                self.event(sim, EventLevel::Info, format!("{here}: live control: quit"));
            }
            _ => unreachable!("parameter commands are planned above"),
        }
    }

    /// The next frame interval, checked by the `frame_interval_s` key and never below one step.
    fn frame_interval(&self, step: Step, now_s: f64, dt_s: f64) -> Result<f64, String> {
        if self.records.is_none() {
            return Err(
                "nothing is recorded (headless): there are no frames to speed up or slow down"
                    .into(),
            );
        }
        let next = match step {
            Step::Up => now_s / 2.0,
            Step::Down => now_s * 2.0,
        };
        if next < dt_s {
            return Err(format!(
                "a frame is already sent every step or two (a frame every {now_s:e} s, time step {dt_s:e} s)"
            ));
        }
        let key = keys::find("frame_interval_s").expect("the key exists");
        let value = keys::Value::Real(next);
        key.kind.check(&value).map(|_| next).ok_or_else(|| {
            format!(
                "key '{}' = {value}: expected {}",
                key.name,
                key.kind.allowed(key.unit)
            )
        })
    }

    fn snapshot(&self, sim: &Simulation, here: &str) {
        match checkpoint::write(&self.checkpoints, sim) {
            Ok(path) => {
                self.console.line(&format!(
                    "snapshot at step {}: checkpoint {}",
                    sim.step_count(),
                    path.display()
                ));
                self.event(
                    sim,
                    EventLevel::Info,
                    format!("{here}: snapshot; checkpoint written to {}", path.display()),
                );
            }
            Err(e) => {
                let path = self.checkpoints.path_for(sim.step_count());
                self.console
                    .line(&format!("snapshot: cannot write {}: {e}", path.display()));
                self.event(
                    sim,
                    EventLevel::Warn,
                    format!("{here}: snapshot: cannot write {}: {e}", path.display()),
                );
            }
        }
        let positions_m = sim
            .state()
            .position_m
            .iter()
            .map(|p| p.as_vec3().to_array())
            .collect();
        self.record(sim, ControlChange::Snapshot { positions_m });
    }

    fn accepted(&self, sim: &Simulation, frame_interval_s: f64, here: &str, text: &str) {
        self.console.line(text);
        self.event(
            sim,
            EventLevel::Info,
            format!("{here}: live control: {text}"),
        );
        self.record_values(sim, frame_interval_s);
    }

    fn refused(&self, sim: &Simulation, here: &str, reason: &str) {
        self.console
            .line(&format!("refused: {reason} (the run goes on)"));
        self.event(
            sim,
            EventLevel::Warn,
            format!("{here}: live control refused: {reason}"),
        );
    }

    fn event(&self, sim: &Simulation, level: EventLevel, text: String) {
        self.record(sim, ControlChange::Event(Event { level, text }));
    }

    fn record(&self, sim: &Simulation, change: ControlChange) {
        if let Some(tx) = &self.records {
            // Unbounded: a presenter's change is never dropped. A gone logger is not an error.
            let _ = tx.send(ControlRecord {
                step: sim.step_count(),
                time_s: sim.time_s(),
                change,
            });
        }
    }

    /// One line with the current values.
    pub fn status(&self, sim: &Simulation, frame_interval_s: f64) -> String {
        let p = sim.params();
        format!(
            "now: step {}, t = {:.4e} s, {}; sigma = {} mC/m^2, Debye length = {} nm, field {}; a frame every {:e} s",
            sim.step_count(),
            sim.time_s(),
            if self.paused { "paused" } else { "running" },
            crate::presets::round_values::tidy(p.surface_charge_c_per_m2 * 1e3),
            crate::presets::round_values::tidy(p.debye_length_m * 1e9),
            if p.field_on { "on" } else { "off" },
            frame_interval_s
        )
    }
}
