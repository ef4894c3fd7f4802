//! The stability guard: stops a run whose numbers can no longer be trusted, and says where.
//!
//! Checked after every step: every position, velocity and force is finite; no Hertz overlap
//! exceeds a set fraction of the radius (the contact is then far outside the regime the step was
//! chosen for); no particle moved more than a set fraction of the neighbour skin in one step (the
//! Verlet list could then miss a pair). The first violation becomes a [`BlowUp`].

use crate::forces::ForceReport;
use crate::forces::magnetic::wrapped_minimum_image;
use crate::model::{Particles, PeriodicBox};
use glam::DVec3;
use std::fmt;

/// Limits of the guard.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guard {
    /// Largest allowed overlap, m.
    pub max_overlap_m: f64,
    /// Largest allowed displacement in one step, m.
    pub max_step_m: f64,
    /// Particle radius, m (to report overlaps as fractions).
    pub radius_m: f64,
}

/// Where and how a run blew up.
#[derive(Clone, Debug, PartialEq)]
pub struct BlowUp {
    /// Step at which the check failed.
    pub step: u64,
    /// Simulation time, s.
    pub time_s: f64,
    /// The particle concerned.
    pub particle: usize,
    /// What went wrong, with the value and the limit.
    pub what: String,
}

impl fmt::Display for BlowUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "numerical blow-up at step {} (t = {:.6e} s), particle {}: {}",
            self.step, self.time_s, self.particle, self.what
        )
    }
}

impl Guard {
    /// Checks the state after a step. `previous_m` are the wrapped positions before the step.
    pub fn check(
        &self,
        step: u64,
        time_s: f64,
        state: &Particles,
        previous_m: &[DVec3],
        force_n: &[DVec3],
        report: &ForceReport,
        bx: &PeriodicBox,
    ) -> Result<(), BlowUp> {
        let fail = |particle: usize, what: String| BlowUp {
            step,
            time_s,
            particle,
            what,
        };
        for i in 0..state.len() {
            let checks = [
                ("position", state.position_m[i], "m"),
                ("velocity", state.velocity_m_per_s[i], "m/s"),
                ("force", force_n[i], "N"),
            ];
            for (name, value, unit) in checks {
                if !value.is_finite() {
                    return Err(fail(i, format!("{name} is not finite ({value} {unit})")));
                }
            }
        }
        if report.max_overlap_m > self.max_overlap_m {
            return Err(fail(
                report.max_overlap_particle,
                format!(
                    "Hertz overlap {:.3e} m = {:.4} R exceeds the guard {:.4} R \
                     (set guard_max_overlap_fraction_of_radius or a smaller time_step_s)",
                    report.max_overlap_m,
                    report.max_overlap_m / self.radius_m,
                    self.max_overlap_m / self.radius_m
                ),
            ));
        }
        let half = 0.5 * bx.length_m;
        let limit2 = self.max_step_m * self.max_step_m;
        for (i, (x, x0)) in state.position_m.iter().zip(previous_m).enumerate() {
            let d2 = wrapped_minimum_image(*x - *x0, half, bx.length_m).length_squared();
            if d2 > limit2 {
                return Err(fail(
                    i,
                    format!(
                        "displacement {:.3e} m in one step exceeds the guard {:.3e} m \
                         (a fraction of the neighbour skin; reduce time_step_s)",
                        d2.sqrt(),
                        self.max_step_m
                    ),
                ));
            }
        }
        Ok(())
    }
}
