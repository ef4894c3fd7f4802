//! The automatic time step, derived from the case's time scales (`docs/model.md`, "11. Time
//! scales and the step").
//!
//! * Contact: the Hertz contact is linearised at a reference overlap `delta_ref` (the overlap that
//!   balances the bond of an infinite chain, `zeta(3) F_ht`, or, without magnetism, the peak
//!   overlap of a head-on collision at three thermal speeds). Its stiffness
//!   `k_n = 2 E* sqrt(R* delta_ref)` gives the period `T_osc = 2 pi sqrt(m_red / k_n)`,
//!   `m_red = m/2`. With the EDL on, the EDL stiffness at contact `kappa F_EDL(0)` is included and
//!   the larger stiffness is used.
//! * Inertial schemes: `dt = min(f_c T_osc, f_m tau_p)`, `tau_p = m / gamma`
//!   (defaults f_c = 1/20, f_m = 0.1).
//! * Overdamped: `dt = f_od gamma / k` (the Euler stability limit of the relative coordinate is
//!   `gamma / k`; default f_od = 0.1), never more than the step that drifts a particle 1 % of
//!   its diameter under the head-to-tail contact force, and never more than the step whose
//!   Brownian displacement per component is a tenth of the stability guard's per-step limit.
//! * Hard-sphere: the largest step is the one whose rms Brownian displacement per component is
//!   `hard_sphere_max_noise_dp` (times `implicit_limit_scale` on the implicit path; or
//!   `hard_sphere_max_step_s`, or the sample interval); the stepper
//!   shortens each step to its drift limit. The guard's per-step limit is widened to 12 such
//!   displacements plus the drift limit, so it never trips on a Gaussian tail.

use crate::forces::{ForceField, contact, edl};
use crate::model::{Parameters, Species, parameters::ZETA3};

/// The time scales of a case, s (and the stiffness behind them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeScales {
    /// Reference Hertz overlap, m.
    pub reference_overlap_m: f64,
    /// Stiffest short-range interaction, N/m (0 when no short-range force acts).
    pub stiffness_n_per_m: f64,
    /// Oscillation period of a pair in that stiffness, s (infinite without one).
    pub contact_period_s: f64,
    /// Momentum relaxation time m/gamma, s.
    pub momentum_time_s: f64,
    /// Overdamped Euler stability limit gamma/k, s.
    pub overdamped_limit_s: f64,
}

impl TimeScales {
    /// The time scales of a parameter set.
    pub fn of(p: &Parameters, s: &Species, field: &ForceField) -> Self {
        let c = &field.pair;
        let magnetic_bond_n = if field.magnetic {
            ZETA3 * c.head_to_tail_contact_force_n()
        } else {
            0.0
        };
        // Head-on collision at a relative speed of three thermal speeds:
        // delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), m* = m/2.
        let kt = p.thermal_energy_j();
        let v_rel2 = 2.0 * 9.0 * kt / s.mass_kg;
        let collision_overlap = (15.0 * 0.5 * s.mass_kg * v_rel2
            / (16.0 * c.reduced_modulus_pa * c.reduced_radius_m.sqrt()))
        .powf(0.4);
        let reference_overlap_m =
            contact::hertz_overlap_for_force_m(c.hertz_prefactor, magnetic_bond_n)
                .max(collision_overlap);
        let mut k = 0.0f64;
        if field.contact {
            k = k.max(contact::hertz_stiffness_n_per_m(
                c.reduced_modulus_pa,
                c.reduced_radius_m,
                reference_overlap_m,
            ));
        }
        if field.edl {
            let f0 = edl::edl_force_n(
                c.edl_prefactor,
                c.kappa_per_m,
                c.contact_distance_m,
                c.contact_distance_m,
            );
            k = k.max(c.kappa_per_m * f0);
        }
        let gamma = s.friction_kg_per_s;
        Self {
            reference_overlap_m,
            stiffness_n_per_m: k,
            contact_period_s: if k > 0.0 {
                2.0 * std::f64::consts::PI * (0.5 * s.mass_kg / k).sqrt()
            } else {
                f64::INFINITY
            },
            momentum_time_s: s.momentum_time_s(),
            overdamped_limit_s: if k > 0.0 { gamma / k } else { f64::INFINITY },
        }
    }

    /// The automatic step for the parameters' integrator, s.
    pub fn default_dt_s(&self, p: &Parameters, field: &ForceField, s: &Species) -> f64 {
        let kind = p.integrator_in_use();
        if kind.is_adaptive() {
            return hard_sphere_longest_step_s(p, s);
        }
        if kind.is_inertial() {
            let by_contact = p.dt_fraction_of_contact_period * self.contact_period_s;
            let by_drag = if p.drag_force {
                p.dt_fraction_of_momentum_time * self.momentum_time_s
            } else {
                f64::INFINITY
            };
            by_contact.min(by_drag)
        } else {
            let by_stiffness = p.dt_fraction_of_overdamped_limit * self.overdamped_limit_s;
            let pull = field.pair.head_to_tail_contact_force_n();
            let by_drift = if field.magnetic {
                0.01 * p.particle_diameter_m * s.friction_kg_per_s / pull
            } else {
                f64::INFINITY
            };
            // The Brownian displacement per component, sqrt(2 D dt), stays at a tenth of the
            // guard's per-step limit, so the guard never trips on a Gaussian tail (a 10-sigma
            // event has probability 1e-23).
            let d = p.thermal_energy_j() / s.friction_kg_per_s;
            let max_step_m =
                p.guard_max_step_fraction_of_skin * p.neighbour_skin_dp * p.particle_diameter_m;
            let by_noise = if p.brownian_on() {
                (0.1 * max_step_m).powi(2) / (2.0 * d)
            } else {
                f64::INFINITY
            };
            let by_drift = by_drift.min(by_noise);
            by_stiffness.min(by_drift)
        }
    }
}

/// The longest adaptive hard-sphere step: no contact stiffness and no drift bound (the stepper
/// limits the drift itself), only the Brownian displacement, the user's cap and the sample
/// interval.
fn hard_sphere_longest_step_s(p: &Parameters, s: &Species) -> f64 {
    let cap = if p.hard_sphere_max_step_s > 0.0 {
        p.hard_sphere_max_step_s
    } else {
        f64::INFINITY
    };
    let by_noise = if p.brownian_on() {
        let d = p.thermal_energy_j() / s.friction_kg_per_s;
        (p.adaptive_max_noise_dp() * p.particle_diameter_m).powi(2) / (2.0 * d)
    } else {
        f64::INFINITY
    };
    by_noise.min(cap).min(p.sample_interval())
}
