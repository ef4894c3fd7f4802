//! What a run did ([`RunSummary`]) and the lines printed at its end ([`RunSummary::report`]):
//! how it ended, steps and simulated time, the configuration that ran, wall time per stage, rows
//! and frames.

use super::RunEnd;
use crate::analysis::Metrics;
use crate::model::IntegratorKind;
use crate::simulation::{Simulation, StageTimers};
use std::time::Duration;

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
    /// The metrics at each observation time ([`super::RunOptions::observe_at_s`]), in order.
    pub observed: Vec<Metrics>,
    /// The step the loop started at (0, or a checkpoint's step when resumed).
    pub first_step: u64,
    /// Checkpoints written.
    pub checkpoints_written: u64,
    /// Notices to print with the summary (a checkpoint postponed).
    pub notes: Vec<String>,
}

impl RunSummary {
    /// Steps per wall-clock second.
    pub fn steps_per_s(&self) -> f64 {
        (self.steps - self.first_step.min(self.steps)) as f64 / self.wall.as_secs_f64().max(1e-9)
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
            // The guard's message follows as the error line; the summary says where.
            RunEnd::BlowUp(b) => format!("stopped by the stability guard at step {}", b.step),
            RunEnd::WriteFailed(e) => format!("failed: {e}"),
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
            let pairs = if kind.solves_stiff_pairs() {
                "Hertz and double layer implicit per pair, well states sampled".to_string()
            } else if reach > 0.0 {
                format!("hard spheres, bond states sampled within {reach} d_p of contact")
            } else {
                "hard spheres, bond states sampled".to_string()
            };
            // The inertial step draws the exact Ornstein-Uhlenbeck pair, not an overdamped
            // increment.
            let (dynamics, noise) = if kind.is_adaptive_inertial() {
                (
                    "inertial, contact loads held over the step",
                    "Ornstein-Uhlenbeck",
                )
            } else {
                ("overdamped", noise.name())
            };
            format!(
                "fast path: {dynamics}, {pairs}, adaptive step (drift <= {} d_p, {noise} noise); \
                 dipole far field ({far_sum}) every {far} steps or {} d_p of drift",
                sim.params().adaptive_max_drift_dp(),
                sim.params().dipole_far_max_drift_dp
            )
        } else if far > 1 {
            format!("faithful: dipole far field ({far_sum}) every {far} steps")
        } else {
            format!("accurate: full dipole sum ({far_sum}) every step")
        };
        let stokes = sim.species().last_approach_stokes_number(sim.params());
        let chosen = if sim.params().integrator != IntegratorKind::Auto {
            "integrator as set".to_string()
        } else if kind == IntegratorKind::Langevin
            && stokes >= crate::model::Parameters::INERTIAL_STOKES_NUMBER
        {
            // Why auto keeps the faithful path where inertia matters.
            format!(
                "scene default (integrator = auto: last-approach Stokes number {stokes:.2} >= {}, \
                 inertia matters and the inertial fast path is not yet within the accuracy bar)",
                crate::model::Parameters::INERTIAL_STOKES_NUMBER
            )
        } else {
            "scene default (integrator = auto)".to_string()
        };
        let reference = if kind == IntegratorKind::Langevin && far <= 1 {
            "this is the reference"
        } else {
            "--accurate runs the reference (BAOAB, full dipole sum every step)"
        };
        let configuration = format!("{chosen}, {path}; {reference}");
        let step = if let Some(hs) = sim.hard_sphere_step() {
            let per_step = hs.total_sweeps as f64 / hs.total_steps.max(1) as f64;
            let what = if kind.solves_stiff_pairs() {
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
        let mut checkpoints = String::new();
        if self.first_step > 0 {
            checkpoints.push_str(&format!(
                "; resumed at step {} (wall time since)",
                self.first_step
            ));
        }
        if self.checkpoints_written > 0 {
            checkpoints.push_str(&format!(
                "; checkpoints written: {}",
                self.checkpoints_written
            ));
        }
        for note in &self.notes {
            checkpoints.push_str(&format!("\n{note}"));
        }
        format!(
            "{end}: {} steps, t = {:.4e} s, {step} ({}), {} neighbour builds\n\
             configuration: {configuration}\n\
             wall {:.2} s, {:.0} steps/s; stages: {}, {}, {}, {}\n\
             metrics rows: {}; frames: {} sent, {} dropped{checkpoints}",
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Parameters;

    fn summary_of(params: Parameters) -> String {
        let sim = Simulation::new(params, None).expect("set up");
        RunSummary {
            end: RunEnd::Completed,
            steps: 0,
            sim_time_s: 0.0,
            wall: Duration::from_secs(1),
            timers: StageTimers::default(),
            rows: 0,
            frames_sent: 0,
            frames_dropped: 0,
            last_metrics: None,
            observed: Vec::new(),
            first_step: 0,
            checkpoints_written: 0,
            notes: Vec::new(),
        }
        .report(&sim)
    }

    #[test]
    fn the_summary_says_why_auto_keeps_the_faithful_path_where_inertia_matters() {
        let inertial = Parameters {
            particle_diameter_m: 4e-6,
            core_diameter_m: 4e-6,
            n_particles: 20,
            ..Parameters::default()
        };
        let report = summary_of(inertial.clone());
        assert!(
            report.contains("last-approach Stokes number 1.29 >= 0.1")
                && report.contains("inertial fast path is not yet within the accuracy bar"),
            "{report}"
        );
        let fast = summary_of(Parameters {
            integrator: IntegratorKind::InertialHardSphere,
            ..inertial
        });
        assert!(
            fast.contains(
                "integrator as set, fast path: inertial, contact loads held over the step"
            ),
            "{fast}"
        );
        let overdamped = summary_of(Parameters {
            n_particles: 20,
            ..Parameters::default()
        });
        assert!(
            overdamped.contains("scene default (integrator = auto), fast path: overdamped"),
            "{overdamped}"
        );
    }
}
