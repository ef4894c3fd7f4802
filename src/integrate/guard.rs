//! The stability guard: stops a run whose numbers can no longer be trusted, and says where.
//!
//! Checked after every step: every position, velocity and force is finite; no Hertz overlap
//! exceeds a set fraction of the radius (the contact is then far outside the regime the step was
//! chosen for); no particle moved more than a set fraction of the neighbour skin in one step (the
//! Verlet list could then miss a pair). The first violation becomes a [`BlowUp`].

use crate::forces::ForceReport;
use crate::model::periodic_box::wrapped_minimum_image;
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
    /// The settings that make the step smaller, named in the messages (`time_step_s` for the
    /// inertial integrators, the drift and noise limits for the adaptive ones).
    pub step_controls: &'static str,
}

/// [`Guard::step_controls`] of a fixed-step integrator.
pub const FIXED_STEP_CONTROLS: &str = "a smaller time_step_s";
/// [`Guard::step_controls`] of an adaptive integrator.
pub const ADAPTIVE_STEP_CONTROLS: &str =
    "a smaller hard_sphere_max_drift_dp or hard_sphere_max_noise_dp";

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

/// What the guard looks at after a step.
#[derive(Clone, Copy, Debug)]
pub struct AfterStep<'a> {
    /// Step just completed.
    pub step: u64,
    /// Simulation time after it, s.
    pub time_s: f64,
    /// The state after the step.
    pub state: &'a Particles,
    /// Wrapped positions before the step, m.
    pub previous_m: &'a [DVec3],
    /// Forces at the new positions, N.
    pub force_n: &'a [DVec3],
    /// What the force pass saw.
    pub report: &'a ForceReport,
}

impl Guard {
    /// A warning when the largest Hertz overlap seen is above half the guard's limit: the run
    /// goes on, but the step is closer to the stability limit than the automatic one intends.
    pub fn overlap_warning(&self, report: &ForceReport) -> Option<String> {
        (report.max_overlap_m > 0.5 * self.max_overlap_m).then(|| {
            format!(
                "guard: Hertz overlap {:.4} R at particle {} is above half the limit {:.4} R \
                 ({} keeps contacts resolved)",
                report.max_overlap_m / self.radius_m,
                report.max_overlap_particle,
                self.max_overlap_m / self.radius_m,
                self.step_controls
            )
        })
    }

    /// Checks the state after a step.
    pub fn check(&self, after: &AfterStep<'_>, bx: &PeriodicBox) -> Result<(), BlowUp> {
        let AfterStep {
            step,
            time_s,
            state,
            previous_m,
            force_n,
            report,
        } = *after;
        let fail = |particle: usize, what: String| BlowUp {
            step,
            time_s,
            particle,
            what,
        };
        // One sum tells whether anything is non-finite (NaN and infinities propagate; the
        // magnitudes here cannot overflow); only then is the culprit looked for.
        let sum = finiteness_sum(&state.position_m)
            + finiteness_sum(&state.velocity_m_per_s)
            + finiteness_sum(force_n);
        if !sum.is_finite() {
            let per_particle = state
                .position_m
                .iter()
                .zip(&state.velocity_m_per_s)
                .zip(force_n);
            for (i, ((x, v), f)) in per_particle.enumerate() {
                let checks = [
                    ("position", *x, "m"),
                    ("velocity", *v, "m/s"),
                    ("force", *f, "N"),
                ];
                for (name, value, unit) in checks {
                    if !value.is_finite() {
                        return Err(fail(i, format!("{name} is not finite ({value} {unit})")));
                    }
                }
            }
        }
        if report.max_overlap_m > self.max_overlap_m {
            return Err(fail(
                report.max_overlap_particle,
                format!(
                    "Hertz overlap {:.3e} m = {:.4} R exceeds the guard {:.4} R \
                     (set guard_max_overlap_fraction_of_radius or {})",
                    report.max_overlap_m,
                    report.max_overlap_m / self.radius_m,
                    self.max_overlap_m / self.radius_m,
                    self.step_controls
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
                         (a fraction of the neighbour skin; {})",
                        d2.sqrt(),
                        self.max_step_m,
                        self.step_controls
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Independent running sums of the finiteness check: a single sum over the 1,500 vectors of a
/// 500-particle step is one chain of dependent additions; four chains overlap.
const LANES: usize = 4;

/// The sum of every component of `v`: finite exactly when every component is (the magnitudes of
/// positions, velocities and forces cannot overflow it).
fn finiteness_sum(v: &[DVec3]) -> f64 {
    let mut lanes = [DVec3::ZERO; LANES];
    let chunks = v.chunks_exact(LANES);
    let rest = chunks.remainder();
    for chunk in chunks {
        for (lane, x) in lanes.iter_mut().zip(chunk) {
            *lane += *x;
        }
    }
    let rest: DVec3 = rest.iter().copied().sum();
    (lanes.iter().copied().sum::<DVec3>() + rest).element_sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard() -> Guard {
        Guard {
            max_overlap_m: 0.05,
            max_step_m: 0.01,
            radius_m: 1.0,
            step_controls: FIXED_STEP_CONTROLS,
        }
    }

    #[test]
    fn overlap_warning_starts_at_half_the_limit() {
        let at = |overlap| ForceReport {
            max_overlap_m: overlap,
            max_overlap_particle: 7,
        };
        assert_eq!(guard().overlap_warning(&at(0.024)), None);
        let w = guard().overlap_warning(&at(0.03)).unwrap();
        assert!(
            w.contains("0.0300 R") && w.contains("particle 7") && w.contains("0.0500 R"),
            "{w}"
        );
    }

    #[test]
    fn the_finiteness_sum_catches_a_bad_component_in_every_lane_and_in_the_rest() {
        let v: Vec<DVec3> = (0..11)
            .map(|k| DVec3::new(k as f64, -2.0 * k as f64, 1e-6))
            .collect();
        assert!(finiteness_sum(&v).is_finite());
        for k in 0..v.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut w = v.clone();
                w[k].z = bad;
                assert!(
                    !finiteness_sum(&w).is_finite(),
                    "component z of {k} = {bad}"
                );
            }
        }
    }
}
