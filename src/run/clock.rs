//! The run's clock: when a metric sample, a frame or an observation is due, where the next
//! adaptive step must end (its horizon), and when the run is over.
//!
//! Cadences are in simulation time. Metric samples fall at t = 0 and then every sample
//! interval, as running sums ([`SampleTimes`]): the times adaptive steps land on, so every caller
//! of the loop lands on the same floating-point times. Frames fall every frame interval
//! ([`FrameTimes`]) but never end a step: a frame is the first step end at or after its time,
//! so what a run shows leaves its trajectory alone.
//!
//! A run ends at its duration or, with a step limit, after exactly that many steps
//! ([`RunClock::is_finished`]).
//!
//! No catching up can spin: when a step passes more than [`MAX_CATCH_UP`] due times of a
//! cadence (a cadence far below the step), the next due time jumps past the step's end, so a
//! cadence finer than the step gives one sample or frame per step. [`check_cadences`] refuses
//! cadences finer than the run resolves ([`min_cadence_s`]) up front, with the allowed range,
//! before anything is written.

use crate::model::Parameters;
use crate::presets::ScheduleEntry;
use crate::simulation::Simulation;

/// Due times of one cadence a step may pass before the next is computed instead of counted.
pub const MAX_CATCH_UP: u32 = 64;

/// How close to a due time (a sample, frame, schedule entry or the end) the run counts as
/// there, s: fixed steps reach it within half a step, adaptive steps land on it (to round-off).
pub fn due_tolerance_s(sim: &Simulation) -> f64 {
    if sim.hard_sphere_step().is_some() {
        1e-9 * sim.dt_s()
    } else {
        0.5 * sim.dt_s()
    }
}

/// The default frame interval: about 200 frames over the run.
pub fn default_frame_interval_s(duration_s: f64) -> f64 {
    duration_s / 200.0
}

/// The frame interval used, s: `flag` (the command line's), else the parameters' own, else
/// about 200 frames per run.
pub fn frame_interval_s(flag: Option<f64>, p: &Parameters) -> f64 {
    flag.or((p.frame_interval_s > 0.0).then_some(p.frame_interval_s))
        .unwrap_or_else(|| default_frame_interval_s(p.duration_s))
}

/// Moves `next_s` past `until_s`, `interval_s` at a time as a running sum; after
/// [`MAX_CATCH_UP`] additions in one call it jumps to the first due time after `until_s`.
fn move_past(next_s: &mut f64, until_s: f64, interval_s: f64) {
    // An interval that is not a positive number cannot move the time: the next due time is the
    // first one after `until_s`.
    if interval_s.is_nan() || interval_s <= 0.0 {
        if next_s.is_nan() || *next_s <= until_s {
            *next_s = until_s.next_up();
        }
        return;
    }
    let mut added = 0;
    while *next_s <= until_s {
        *next_s += interval_s;
        added += 1;
        if added == MAX_CATCH_UP {
            let skipped = ((until_s - *next_s) / interval_s).floor() + 1.0;
            *next_s += skipped.max(1.0) * interval_s;
            // An interval below the resolution of the time (or not a number) cannot move it.
            if (*next_s).partial_cmp(&until_s) != Some(std::cmp::Ordering::Greater) {
                *next_s = until_s.next_up();
            }
            return;
        }
    }
}

/// The metric sample times of a run, s: 0, then every sample interval, as running sums (the
/// times adaptive steps land on).
///
/// The first sample is at t = 0 ([`Default`]); [`Self::pass`] takes the interval in force, which
/// a schedule entry may change.
#[derive(Clone, Copy, Debug, Default)]
pub struct SampleTimes {
    next_s: f64,
}

impl SampleTimes {
    /// The next sample time, or the end of a run of `duration_s` if sooner, s: where the next
    /// adaptive step ends at the latest.
    pub fn landing_s(&self, duration_s: f64) -> f64 {
        self.next_s.min(duration_s)
    }

    /// Whether a sample is due at `t_s`, within `tolerance_s` ([`due_tolerance_s`]).
    pub fn is_due(&self, t_s: f64, tolerance_s: f64) -> bool {
        t_s + tolerance_s >= self.next_s
    }

    /// Moves past every sample time due at `t_s`, `interval_s` apart.
    pub fn pass(&mut self, t_s: f64, tolerance_s: f64, interval_s: f64) {
        move_past(&mut self.next_s, t_s + tolerance_s, interval_s);
    }

    /// The next sample time, s.
    pub fn next_s(&self) -> f64 {
        self.next_s
    }

    /// Continues from a checkpoint's next sample time.
    pub fn resume_at(&mut self, next_s: f64) {
        self.next_s = next_s;
    }
}

/// The frame times of a run, s: 0, then every frame interval (which the live controls may
/// change).
#[derive(Clone, Copy, Debug)]
pub struct FrameTimes {
    next_s: f64,
    interval_s: f64,
}

impl FrameTimes {
    /// Frames from t = 0, `interval_s` apart.
    pub fn new(interval_s: f64) -> Self {
        Self {
            next_s: 0.0,
            interval_s,
        }
    }

    /// The frame interval in force, s.
    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// The frame interval the live controls change; read and written in place.
    pub fn interval_mut(&mut self) -> &mut f64 {
        &mut self.interval_s
    }

    /// After a change of the interval at `now_s`: the next frame comes no later than one new
    /// interval from now.
    pub fn retime(&mut self, now_s: f64) {
        self.next_s = self.next_s.min(now_s + self.interval_s);
    }

    /// Whether a frame is due at `t_s`, within `tolerance_s`.
    pub fn is_due(&self, t_s: f64, tolerance_s: f64) -> bool {
        t_s + tolerance_s >= self.next_s
    }

    /// Moves past every frame time due at `t_s`.
    pub fn pass(&mut self, t_s: f64, tolerance_s: f64) {
        move_past(&mut self.next_s, t_s + tolerance_s, self.interval_s);
    }

    /// The next frame time, s.
    pub fn next_s(&self) -> f64 {
        self.next_s
    }

    /// Continues from a checkpoint's next frame time and interval.
    pub fn resume_at(&mut self, next_s: f64, interval_s: f64) {
        self.next_s = next_s;
        self.interval_s = interval_s;
    }
}

/// The due times of one run: samples, frames, observations and its end.
pub(super) struct RunClock {
    /// Metric sample times.
    pub(super) samples: SampleTimes,
    /// Frame times.
    pub(super) frames: FrameTimes,
    /// Observation times, ascending, and how many were taken.
    observe_at_s: Vec<f64>,
    observed: usize,
    /// Steps after which the run ends, if it ends on a count.
    max_steps: Option<u64>,
}

impl RunClock {
    pub(super) fn new(
        frame_interval_s: f64,
        observe_at_s: Vec<f64>,
        max_steps: Option<u64>,
    ) -> Self {
        Self {
            samples: SampleTimes::default(),
            frames: FrameTimes::new(frame_interval_s),
            observe_at_s,
            observed: 0,
            max_steps,
        }
    }

    /// Whether the run is over: `max_steps` steps taken, else the duration reached.
    pub(super) fn is_finished(&self, sim: &Simulation, tolerance_s: f64) -> bool {
        match self.max_steps {
            Some(n) => sim.step_count() >= n,
            None => sim.time_s() + tolerance_s >= sim.params().duration_s,
        }
    }

    /// Whether the next observation is due at `t_s` (every one left is, at the end).
    pub(super) fn observation_due(&self, t_s: f64, tolerance_s: f64, finished: bool) -> bool {
        self.observe_at_s
            .get(self.observed)
            .is_some_and(|&o| finished || t_s + tolerance_s >= o)
    }

    /// Continues after `n` observations (a checkpoint's).
    pub(super) fn set_observed(&mut self, n: usize) {
        self.observed = n;
    }

    /// Marks the next observation taken; returns its index.
    pub(super) fn take_observation(&mut self) -> usize {
        self.observed += 1;
        self.observed - 1
    }

    /// Where the next adaptive step ends at the latest, s: the next sample time or the end,
    /// an observation before them (one within `tolerance_s` of the sample time is taken there),
    /// and the next schedule entry.
    pub(super) fn horizon_s(
        &self,
        duration_s: f64,
        tolerance_s: f64,
        next_entry: Option<&ScheduleEntry>,
    ) -> f64 {
        let mut horizon = self.samples.landing_s(duration_s);
        if let Some(&o) = self.observe_at_s.get(self.observed)
            && o < horizon - tolerance_s
        {
            horizon = o;
        }
        if let Some(entry) = next_entry {
            horizon = horizon.min(entry.time_s);
        }
        horizon
    }
}

/// A cadence the run cannot resolve: the option or key that set it, its value and the allowed
/// range.
#[derive(Clone, Debug, PartialEq)]
pub struct CadenceError {
    /// The flag or key, e.g. `--frame-every` or `sample_interval_s`.
    pub source: String,
    /// The value given, s.
    pub value_s: f64,
    /// The smallest value allowed, s.
    pub min_s: f64,
    /// What that smallest value is.
    pub reason: &'static str,
}

impl std::fmt::Display for CadenceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {:e} s is finer than the run can resolve: expected {:e} s to 1e6 s ({})",
            self.source, self.value_s, self.min_s, self.reason
        )
    }
}

/// Smallest cadence of an adaptive run, as a fraction of its duration.
pub const ADAPTIVE_MIN_CADENCE_OF_DURATION: f64 = 1e-9;

/// The smallest cadence a run of `sim` resolves, s, and what it is: on the fixed-step paths the
/// time step (a sample or a frame is taken at most once per step); on the adaptive paths, whose
/// steps shorten to land on every sample time, [`ADAPTIVE_MIN_CADENCE_OF_DURATION`] of the
/// duration.
pub fn min_cadence_s(sim: &Simulation) -> (f64, &'static str) {
    if sim.hard_sphere_step().is_some() {
        (
            ADAPTIVE_MIN_CADENCE_OF_DURATION * sim.params().duration_s,
            "a billionth of the duration: the adaptive steps land on every sample time",
        )
    } else {
        (
            sim.dt_s(),
            "the time step: a sample or a frame is taken at most once per step",
        )
    }
}

/// Checks the sample interval (the parameters' and any a schedule entry sets) and, when frames
/// are recorded, the frame interval `frame_interval_s` with the flag or key that set it,
/// against [`min_cadence_s`].
pub fn check_cadences(
    sim: &Simulation,
    schedule: &[ScheduleEntry],
    frame_interval_s: Option<(f64, &str)>,
) -> Result<(), CadenceError> {
    let (min_s, reason) = min_cadence_s(sim);
    let check = |source: &str, value_s: f64| {
        // Not a number is refused too.
        if value_s >= min_s {
            Ok(())
        } else {
            Err(CadenceError {
                source: source.to_string(),
                value_s,
                min_s,
                reason,
            })
        }
    };
    if let Some((value_s, source)) = frame_interval_s {
        check(source, value_s)?;
    }
    let mut p = sim.params().clone();
    if p.sample_interval_s > 0.0 {
        check("sample_interval_s", p.sample_interval())?;
    }
    for entry in schedule {
        entry.apply(&mut p);
        if p.sample_interval_s > 0.0 {
            let source = format!("sample_interval_s (schedule at t = {:e} s)", entry.time_s);
            check(&source, p.sample_interval())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running sum is kept while a step passes few due times, so adaptive steps land on the
    /// same floating-point times as before.
    #[test]
    fn few_due_times_are_passed_as_a_running_sum() {
        let mut next = 0.0;
        move_past(&mut next, 0.35, 0.1);
        assert_eq!(next, 0.1 + 0.1 + 0.1 + 0.1);
    }

    #[test]
    fn a_cadence_far_below_the_step_passes_in_constant_time() {
        for interval in [1e-300, 1e-30, 1e-12, 0.0, f64::NAN] {
            let mut next = 0.0;
            let start = std::time::Instant::now();
            move_past(&mut next, 1e-6, interval);
            assert!(next > 1e-6, "{interval:e}: {next:e}");
            move_past(&mut next, 2e-6, interval);
            assert!(next > 2e-6, "{interval:e}: {next:e}");
            assert!(start.elapsed().as_secs_f64() < 0.1);
        }
    }
}
