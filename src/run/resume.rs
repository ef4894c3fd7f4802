//! The run loop's part of a checkpoint ([`crate::checkpoint`]): what the loop carries between
//! passes that changes what a run writes later ([`LoopMark`]), and the wall-clock cadence of the
//! checkpoints ([`CheckpointPlan`]).
//!
//! A checkpoint is taken between two steps, after the pass's schedule entries, sample, frame
//! and observations. A resumed run enters the loop at that same pass: the entries already applied
//! are skipped, and the sample, frame and observation times it restores are past, so the pass
//! takes nothing twice, and the next step is the interrupted run's next step.

use super::clock::RunClock;
use crate::analysis::Metrics;
use crate::checkpoint::{self, Origin, StateError, StateReader, StateWriter};
use crate::output::metrics_csv::CsvMark;
use crate::simulation::Simulation;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What the loop carries between passes, as a checkpoint holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopMark {
    /// The next metric sample time, s.
    pub samples_next_s: f64,
    /// The next frame time and the frame interval in force (live controls change it), s.
    pub frames_next_s: f64,
    /// The frame interval, s.
    pub frames_interval_s: f64,
    /// The observations taken so far.
    pub observed: Vec<Metrics>,
    /// Schedule entries applied.
    pub schedule_applied: usize,
    /// The step of the last sample (for the steps-per-second figure).
    pub last_sample_step: u64,
    /// Contacts when sigma last went up, watched for the double layer opening them.
    pub contacts_at_change: Option<usize>,
    /// Whether the guard's near-limit warning was logged.
    pub guard_warned: bool,
    /// Wall time of the run before this point, s (the CSV's `wall_s` goes on from it).
    pub wall_s: f64,
    /// Where the metrics CSV stood, if one was written.
    pub csv: Option<CsvMark>,
}

fn save_metrics(w: &mut StateWriter, m: &Metrics) {
    for n in [m.n_contacts, m.n_chains, m.aligned_n_chains] {
        w.usize(n);
    }
    w.f64s(&[
        m.singlet_ratio,
        m.coordination_number,
        m.largest_fragment_ratio,
        m.min_surface_gap_m,
        m.mean_chain_size,
        m.aligned_singlet_ratio,
        m.aligned_coordination_number,
        m.aligned_largest_fragment_ratio,
    ]);
}

fn load_metrics(r: &mut StateReader<'_>) -> Result<Metrics, StateError> {
    let (n_contacts, n_chains, aligned_n_chains) = (r.usize()?, r.usize()?, r.usize()?);
    let reals = r.f64s()?;
    let [
        singlet_ratio,
        coordination_number,
        largest_fragment_ratio,
        min_surface_gap_m,
        mean_chain_size,
        aligned_singlet_ratio,
        aligned_coordination_number,
        aligned_largest_fragment_ratio,
    ] = reals[..]
    else {
        return Err(StateError::Corrupt("an observation's metrics".into()));
    };
    Ok(Metrics {
        n_contacts,
        singlet_ratio,
        coordination_number,
        largest_fragment_ratio,
        min_surface_gap_m,
        n_chains,
        mean_chain_size,
        aligned_singlet_ratio,
        aligned_coordination_number,
        aligned_largest_fragment_ratio,
        aligned_n_chains,
    })
}

impl LoopMark {
    /// Writes the mark.
    pub fn save(&self, w: &mut StateWriter) {
        w.section("run loop");
        w.f64(self.samples_next_s);
        w.f64(self.frames_next_s);
        w.f64(self.frames_interval_s);
        w.usize(self.observed.len());
        for m in &self.observed {
            save_metrics(w, m);
        }
        w.usize(self.schedule_applied);
        w.u64(self.last_sample_step);
        w.bool(self.contacts_at_change.is_some());
        w.usize(self.contacts_at_change.unwrap_or(0));
        w.bool(self.guard_warned);
        w.f64(self.wall_s);
        w.bool(self.csv.is_some());
        if let Some(c) = &self.csv {
            w.u64(c.rows);
            w.u64(c.bytes);
            w.bytes(&c.sha256);
        }
    }

    /// Reads a mark written by [`Self::save`].
    pub fn load(r: &mut StateReader<'_>) -> Result<Self, StateError> {
        r.section("run loop")?;
        let samples_next_s = r.f64()?;
        let frames_next_s = r.f64()?;
        let frames_interval_s = r.f64()?;
        let n = r.usize()?;
        if n > r.remaining() {
            return Err(StateError::Truncated(format!("{n} observations")));
        }
        let observed = (0..n).map(|_| load_metrics(r)).collect::<Result<_, _>>()?;
        let schedule_applied = r.usize()?;
        let last_sample_step = r.u64()?;
        let some = r.bool()?;
        let contacts = r.usize()?;
        let guard_warned = r.bool()?;
        let wall_s = r.f64()?;
        let csv = if r.bool()? {
            let rows = r.u64()?;
            let bytes = r.u64()?;
            let sha256 = r
                .bytes()?
                .try_into()
                .map_err(|_| StateError::Corrupt("the CSV's digest".into()))?;
            Some(CsvMark {
                rows,
                bytes,
                sha256,
            })
        } else {
            None
        };
        Ok(Self {
            samples_next_s,
            frames_next_s,
            frames_interval_s,
            observed,
            schedule_applied,
            last_sample_step,
            contacts_at_change: some.then_some(contacts),
            guard_warned,
            wall_s,
            csv,
        })
    }

    /// Sets `clock` to the mark.
    pub(super) fn restore_clock(&self, clock: &mut RunClock) {
        clock.samples.resume_at(self.samples_next_s);
        clock
            .frames
            .resume_at(self.frames_next_s, self.frames_interval_s);
        clock.set_observed(self.observed.len());
    }
}

/// Where and how often a run writes checkpoints.
#[derive(Clone, Debug)]
pub struct CheckpointPlan {
    /// The checkpoint file (replaced atomically at each checkpoint).
    pub path: PathBuf,
    /// Wall time between checkpoints.
    pub every: Duration,
    /// Where the run came from, written into every checkpoint.
    pub origin: Origin,
}

/// The plan while the run goes: when the next checkpoint is due, and whether the "cannot
/// checkpoint now" notice was given.
pub(super) struct Checkpointer {
    plan: CheckpointPlan,
    last: Instant,
    warned: bool,
    /// Checkpoints written.
    pub(super) written: u64,
}

/// What became of a checkpoint that was due.
pub(super) enum Taken {
    /// Written.
    Written,
    /// The state cannot be saved now (the reason); tried again at the next pass.
    Postponed(String),
}

impl Checkpointer {
    pub(super) fn new(plan: CheckpointPlan) -> Self {
        Self {
            plan,
            last: Instant::now(),
            warned: false,
            written: 0,
        }
    }

    /// Whether a checkpoint is due by the wall clock.
    pub(super) fn is_due(&self) -> bool {
        self.last.elapsed() >= self.plan.every
    }

    /// Writes the checkpoint of `sim` with the loop's `mark`; Err: the file could not be written
    /// (the previous checkpoint is intact).
    pub(super) fn take(
        &mut self,
        sim: &Simulation,
        mark: &LoopMark,
    ) -> Result<Taken, super::WriteFailure> {
        if let Some(why) = sim.checkpoint_blocker() {
            return Ok(self.postponed(why));
        }
        let bytes = match checkpoint::encode(&self.plan.origin, mark, sim) {
            Ok(b) => b,
            Err(e) => return Ok(self.postponed(e.to_string())),
        };
        checkpoint::write_atomically(&self.plan.path, &bytes).map_err(|e| super::WriteFailure {
            path: self.plan.path.clone(),
            error: e.to_string(),
        })?;
        self.last = Instant::now();
        self.written += 1;
        Ok(Taken::Written)
    }

    fn postponed(&mut self, why: String) -> Taken {
        let first = !self.warned;
        self.warned = true;
        if first {
            Taken::Postponed(format!(
                "checkpoint {} postponed: {why}; tried again at each step",
                self.plan.path.display()
            ))
        } else {
            Taken::Postponed(String::new())
        }
    }
}
