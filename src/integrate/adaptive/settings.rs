//! The settings of the adaptive stepper, derived from the parameters, and what the simulation
//! around it must allow for: the neighbour-list cutoff that holds every candidate pair and the
//! largest displacement a step may legitimately make.
//!
//! The drift limit is `hard_sphere_max_drift_dp` particle diameters per step (times
//! `implicit_limit_scale` on the implicit path, [`Parameters::adaptive_max_drift_dp`]), the longest step
//! the one in force (the Brownian limit or `time_step_s`). A step can close a gap by the drift of
//! both particles with margin plus an 8-sigma Brownian step, so every pair within that of the
//! pair law's range (or of the bond reach) is a candidate, and the list holds them all. Units: SI.

use super::inertia::{FAITHFUL_RESTITUTION, InertiaSettings};
use super::ringing::RingingOrbit;
use crate::forces::ForceField;
use crate::forces::pair_law::PairLaw;
use crate::integrate::stiff_pairs::StiffSettings;
use crate::model::{NoiseIncrement, Parameters, Species};

/// A predicted step is kept while the drift its solve finds is at most this many times the drift
/// limit; beyond, it is shortened to the limit and solved again (once). So a step's drift can
/// pass the limit by this factor, and by more after a second solve whose drift moved again (the
/// stability guard allows for both, [`AdaptiveSetup::largest_step_m`]).
pub const PREDICTED_DRIFT_OVERSHOOT: f64 = 1.5;

/// Settings of the hard-sphere stepper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSettings {
    /// Contact distance 2R, m.
    pub contact_distance_m: f64,
    /// Stokes friction gamma, kg/s.
    pub friction_kg_per_s: f64,
    /// kT, J (0: no Brownian displacement).
    pub thermal_energy_j: f64,
    /// Largest constrained drift in one step, m.
    pub max_drift_m: f64,
    /// The analysis counts a pair within this gap of contact as a possible bond
    /// ([`AdaptiveStepper::bonds`]), m; at most `reach_m`.
    pub bond_reach_m: f64,
    /// Largest step, s (the Brownian limit and any user cap).
    pub max_step_s: f64,
    /// Pairs with a surface gap below this are contact candidates, m.
    pub reach_m: f64,
    /// The load solve stops when no load changes by more than this, N.
    pub load_tolerance_n: f64,
    /// Most Gauss-Seidel sweeps of one solve.
    pub max_sweeps: u32,
    /// Predict the step from the last step's drift and take it with one solve.
    pub predict_step: bool,
    /// The Brownian displacement: a fresh draw per step, or the mean of this step's and the
    /// next step's draws (Leimkuhler-Matthews); [`AdaptiveStepper::new`] resolves `Auto` from
    /// whether a stiff `law` is set ([`NoiseIncrement::for_integrator`]).
    pub noise: NoiseIncrement,
    /// The stiff pair forces, solved implicitly per pair instead of the hard contact
    /// (`overdamped-implicit`; [`super::stiff_pairs`]), and how. None: hard spheres.
    pub law: Option<(PairLaw, StiffSettings)>,
    /// The inertial step (`inertial-hard-sphere`, `inertial-implicit`; [`super::inertia`]).
    /// None: overdamped.
    pub inertia: Option<InertiaSettings>,
}

/// An adaptive stepper's settings with what the simulation must allow for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSetup {
    /// The stepper's settings.
    pub settings: AdaptiveSettings,
    /// The neighbour-list cutoff, m: the force field's and the analysis's, widened to every pair
    /// a step could close into the pair law's range.
    pub cutoff_m: f64,
    /// The largest displacement of a legitimate step, m: the drift limit with what a predicted
    /// step may pass it by (twice [`PREDICTED_DRIFT_OVERSHOOT`], for a second solve whose drift
    /// moved again) plus a 12-sigma Brownian displacement. The stability guard allows at least
    /// this (a move beyond half the skin only makes the neighbour list rebuild).
    pub largest_step_m: f64,
}

impl AdaptiveSetup {
    /// Derives the setup of the integrator in use (`hard-sphere` or `overdamped-implicit`) from
    /// the parameters, the species and the force field, with `dt_s` the step in force (the
    /// longest step, s) and `field_cutoff_m` the cutoff the force field and the analysis need, m.
    pub fn derive(
        p: &Parameters,
        species: &Species,
        field: &ForceField,
        dt_s: f64,
        field_cutoff_m: f64,
    ) -> Self {
        let kind = p.integrator_in_use();
        let noise_m = if p.brownian_on() {
            (2.0 * p.thermal_energy_j() * dt_s / species.friction_kg_per_s).sqrt()
        } else {
            0.0
        };
        let max_drift_m = p.adaptive_max_drift_dp() * p.particle_diameter_m;
        let drift_m = 2.0 * PREDICTED_DRIFT_OVERSHOOT * max_drift_m;
        let largest_step_m = drift_m + 12.0 * 3f64.sqrt() * noise_m;
        let d = 2.0 * species.radius_m;
        let bond_reach_m = if p.hard_sphere_bond_reach_dp > 0.0 {
            p.hard_sphere_bond_reach_dp * p.particle_diameter_m
        } else {
            max_drift_m
        };
        let kt = if p.brownian_on() {
            p.thermal_energy_j()
        } else {
            0.0
        };
        let noise_std = (2.0 * kt * dt_s / species.friction_kg_per_s).sqrt();
        // What one step can close: the drift of both particles, with margin, and an 8-sigma
        // Brownian step (5.7 sigma of a pair's relative displacement).
        let closable_m = 3.0 * max_drift_m + 8.0 * noise_std;
        let law = kind
            .solves_stiff_pairs()
            .then(|| PairLaw::new(&field.pair, p.contact_force, field.edl));
        let pull = field.pair.head_to_tail_contact_force_n().max(1e-30);
        let mut cutoff = field_cutoff_m;
        if let Some(law) = &law {
            // Every pair that can enter the law's range within a step is a candidate.
            cutoff = cutoff.max(d + law.range_m() + closable_m);
        }
        let settings = AdaptiveSettings {
            contact_distance_m: d,
            friction_kg_per_s: species.friction_kg_per_s,
            thermal_energy_j: kt,
            max_drift_m,
            bond_reach_m,
            max_step_s: dt_s,
            // Every pair the step could close (into the law's range) and every pair the
            // analysis can count as a bond, within the list.
            reach_m: (law.map_or(0.0, |l| l.range_m()) + closable_m)
                .max(bond_reach_m)
                .min(cutoff - d),
            load_tolerance_n: 1e-6 * pull,
            // Gauss-Seidel only finishes what the active-set rounds left in a degenerate
            // rigid loop (exact loads need no sweep); the bound keeps such steps
            // cheap (what it leaves, the next step and the projection absorb).
            max_sweeps: 500,
            predict_step: p.hard_sphere_predict_step,
            noise: p.hard_sphere_noise,
            law: law.map(|law| {
                let stiff = StiffSettings {
                    tolerance_n: p.implicit_load_tolerance * pull,
                    weak_relaxation: p.implicit_weak_relaxation,
                };
                (law, stiff)
            }),
            inertia: kind.is_adaptive_inertial().then_some(InertiaSettings {
                mass_kg: species.mass_kg,
                restitution: FAITHFUL_RESTITUTION,
                capture_speed_m_per_s: (0.4 * pull * max_drift_m / species.mass_kg).sqrt(),
                orbit: RingingOrbit {
                    hertz_prefactor: field.pair.hertz_prefactor,
                    reduced_mass_kg: 0.5 * species.mass_kg,
                },
            }),
        };
        Self {
            settings,
            cutoff_m: cutoff,
            largest_step_m,
        }
    }
}
