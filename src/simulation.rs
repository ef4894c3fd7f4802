//! One simulation: the state, the derived constants, the stepper and the scratch buffers of a
//! step.
//!
//! A step is: stepper first half -> wrap into the box -> neighbour update -> force pass ->
//! stepper second half -> stability guard. The simulation holds one [`Stepper`], chosen from the
//! integrator in use: a fixed-step [`Integrator`] (`euler`, `langevin`, `overdamped`) runs both
//! halves; the [`AdaptiveStepper`] (`hard-sphere`, `overdamped-implicit`, and with inertia
//! `inertial-hard-sphere`, `inertial-implicit`, which also advance the velocities) takes its
//! whole step in the first half, ending no later than the horizon the run loop sets, and its analysis draws the
//! thermal states the step damps: the Hertz states of hard-sphere bonds, the gaps of implicit
//! pairs in their wells. The analysis runs only when asked for (on its cadence). Stage times are
//! accumulated in [`StageTimers`].
//!
//! Everything derived from the parameters (species, force field, time scales, stepper, guard,
//! neighbour list) is derived in one place ([`Derived::of`]) when the simulation is set up and
//! again after every change of parameters; the particle state is kept.

use crate::analysis::thermal_bond::ThermalBond;
use crate::analysis::thermal_well::ThermalWell;
use crate::analysis::{
    Analysis, AnalysisCriteria, BondSeparations, Unlisted, analyse, analyse_with_bonds,
};
use crate::forces::brownian::NoiseSource;
use crate::forces::{FarFieldCache, ForceField, ForceReport};
use crate::initial::{PlacementError, random_positions_dp};

/// Why a simulation could not be set up (bad input: the binary exits with code 2).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// No non-overlapping arrangement was found.
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// Nothing in the scene sets a time scale, so no step can be derived.
    #[error(
        "no automatic time step (it came out as {dt_s:e} s): with drag, contacts, the double layer, \
         magnetism and the Brownian force all off or zero nothing sets a time scale; set time_step_s"
    )]
    NoTimeScale {
        /// The step that came out.
        dt_s: f64,
    },
}
use crate::integrate::adaptive::{AdaptiveSetup, AdaptiveStats, AdaptiveStepper, Bond, WellPair};
use crate::integrate::guard::{self, AfterStep, BlowUp, Guard};
use crate::integrate::timestep::TimeScales;
use crate::integrate::{Integrator, IntegratorInputs};
use crate::model::{NoiseIncrement, Parameters, Particles, PeriodicBox, Species};
use crate::neighbours::{NeighbourList, pair_key};
use crate::workers::Workers;
use glam::DVec3;
use rand::{RngCore, SeedableRng};
use rand_xoshiro::{SplitMix64, Xoshiro256PlusPlus};
use std::time::{Duration, Instant};

mod saved_state;

/// The thermal states an adaptive step damps, drawn at each analysis.
#[derive(Clone, Debug, PartialEq)]
enum DampedStates {
    /// Hard-sphere bonds: their Hertz state under their static load.
    Hertz(ThermalBond),
    /// Implicit pairs in a well: their gap.
    Well(ThermalWell),
}

/// How the particles are advanced: one stepper, chosen from the integrator in use.
#[derive(Clone, Debug)]
enum Stepper {
    /// `euler`, `langevin`, `overdamped`: two halves around the force pass at a fixed step.
    Fixed(Integrator),
    /// `hard-sphere`, `overdamped-implicit`: one adaptive step before the force pass, and the
    /// thermal states it damps.
    Adaptive(Box<AdaptiveStepper>, DampedStates),
}

impl Stepper {
    /// The adaptive stepper (None for a fixed-step integrator).
    fn adaptive(&self) -> Option<&AdaptiveStepper> {
        match self {
            Self::Adaptive(stepper, _) => Some(stepper),
            Self::Fixed(_) => None,
        }
    }

    /// The step the parameters set, s: the fixed step, or an adaptive stepper's longest.
    fn step_in_force_s(&self) -> f64 {
        match self {
            Self::Fixed(integrator) => integrator.dt_s(),
            Self::Adaptive(stepper, _) => stepper.max_step_s(),
        }
    }
}

/// Everything a simulation derives from its parameters.
#[derive(Clone, Debug)]
struct Derived {
    species: Species,
    field: ForceField,
    criteria: AnalysisCriteria,
    scales: TimeScales,
    stepper: Stepper,
    guard: Guard,
    nlist: NeighbourList,
}

impl Derived {
    /// Derives from `p`, with the simulation's `workers`. `step_in_force_s` is the step of a
    /// running simulation (None before its first step): a change that removes every time scale
    /// keeps it.
    fn of(p: &Parameters, workers: &Workers, step_in_force_s: Option<f64>) -> Self {
        let kind = p.integrator_in_use();
        let species = Species::from_parameters(p);
        let field = ForceField::new(p, &species);
        let criteria = criteria_of(p, &species);
        let scales = TimeScales::of(p, &species, &field);
        let automatic = scales.default_dt_s(p, &field, &species);
        let dt_s = if p.time_step_s > 0.0 {
            p.time_step_s
        } else {
            match step_in_force_s {
                Some(in_force) if !automatic.is_finite() => in_force,
                _ => automatic,
            }
        };
        let skin_m = p.neighbour_skin_dp * p.particle_diameter_m;
        let mut max_step_m = p.guard_max_step_fraction_of_skin * skin_m;
        let field_cutoff_m = field.short_range_m().max(criteria.required_cutoff_m());
        let (stepper, cutoff_m) = if kind.is_adaptive() {
            let setup = AdaptiveSetup::derive(p, &species, &field, dt_s, field_cutoff_m);
            max_step_m = max_step_m.max(setup.largest_step_m);
            let kt = setup.settings.thermal_energy_j;
            let states = match setup.settings.law {
                Some((law, _)) => DampedStates::Well(ThermalWell::new(law, kt)),
                None => DampedStates::Hertz(ThermalBond::new(field.pair.hertz_prefactor, kt)),
            };
            let stepper = AdaptiveStepper::new(setup.settings, workers.clone());
            (Stepper::Adaptive(Box::new(stepper), states), setup.cutoff_m)
        } else {
            let integrator = Integrator::new(IntegratorInputs {
                kind,
                dt_s,
                mass_kg: species.mass_kg,
                friction_kg_per_s: if p.drag_force {
                    species.friction_kg_per_s
                } else {
                    0.0
                },
                thermal_energy_j: if p.brownian_on() && p.drag_force {
                    p.thermal_energy_j()
                } else {
                    0.0
                },
            });
            (Stepper::Fixed(integrator), field_cutoff_m)
        };
        let guard = Guard {
            max_overlap_m: p.guard_max_overlap_fraction_of_radius * species.radius_m,
            max_step_m,
            radius_m: species.radius_m,
            step_controls: if kind.is_adaptive() {
                guard::ADAPTIVE_STEP_CONTROLS
            } else {
                guard::FIXED_STEP_CONTROLS
            },
        };
        let nlist = NeighbourList::new(cutoff_m, skin_m).with_workers(workers.clone());
        Self {
            species,
            field,
            criteria,
            scales,
            stepper,
            guard,
            nlist,
        }
    }
}

/// Wall time spent in each stage of the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimers {
    /// Neighbour-list checks and rebuilds.
    pub neighbours: Duration,
    /// Force pass.
    pub forces: Duration,
    /// Integrator halves, wrapping and the guard.
    pub integrate: Duration,
    /// Analysis.
    pub analysis: Duration,
}

/// A running simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    params: Parameters,
    species: Species,
    field: ForceField,
    bx: PeriodicBox,
    criteria: AnalysisCriteria,
    scales: TimeScales,
    /// How the particles are advanced.
    stepper: Stepper,
    guard: Guard,
    state: Particles,
    nlist: NeighbourList,
    force_n: Vec<DVec3>,
    far_field: FarFieldCache,
    previous_m: Vec<DVec3>,
    noise: NoiseSource,
    report: ForceReport,
    /// The threads of the step's parallel sections (`threads`).
    workers: Workers,
    /// Seed of the draws of the damped thermal states: each analysis draws from a stream of its
    /// own, seeded by this and the step ([`analysis_stream`]), so sampling never alters the run
    /// and an analysis never depends on how many came before it (frames, checkpoints).
    bond_seed: u64,
    /// Steps of an adaptive integrator end no later than this time, s.
    horizon_s: f64,
    step: u64,
    time_s: f64,
    /// Stage timers since the start.
    pub timers: StageTimers,
}

impl Simulation {
    /// Sets up a run: random arrangement from the seed, or `initial_dp` (centres in units of d_p).
    pub fn new(params: Parameters, initial_dp: Option<&[DVec3]>) -> Result<Self, SetupError> {
        let bx = PeriodicBox::for_volume_fraction(
            params.n_particles,
            params.particle_diameter_m,
            params.volume_fraction,
        );
        let box_dp = bx.length_m / params.particle_diameter_m;
        let positions_dp = match initial_dp {
            Some(p) => p.to_vec(),
            None => random_positions_dp(params.n_particles, box_dp, params.seed)?,
        };
        let position_m = positions_dp
            .iter()
            .map(|p| bx.wrap(*p * params.particle_diameter_m).0)
            .collect();
        let state = Particles::at_rest(position_m);
        let n = state.len();
        let bond_seed = params.seed ^ 0xB04D_5EED;
        let workers = Workers::new(params.resolved_threads());
        let Derived {
            species,
            field,
            criteria,
            scales,
            stepper,
            guard,
            nlist,
        } = Derived::of(&params, &workers, None);
        let mut sim = Self {
            scales,
            criteria,
            stepper,
            guard,
            nlist,
            noise: NoiseSource::new(params.seed, 1),
            params,
            species,
            field,
            bx,
            state,
            force_n: vec![DVec3::ZERO; n],
            far_field: FarFieldCache::default(),
            previous_m: vec![DVec3::ZERO; n],
            report: ForceReport::default(),
            workers,
            bond_seed,
            horizon_s: f64::INFINITY,
            step: 0,
            time_s: 0.0,
            timers: StageTimers::default(),
        };
        sim.refresh();
        let dt = sim.dt_s();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SetupError::NoTimeScale { dt_s: dt });
        }
        Ok(sim)
    }

    /// Recomputes everything derived from the parameters (after a change), keeps the state.
    fn derive_from_parameters(&mut self) {
        let in_force = (self.step > 0).then(|| self.stepper.step_in_force_s());
        self.derive_with_step_in_force(in_force);
    }

    /// [`Self::derive_from_parameters`] with the step in force given (a resumed run's).
    fn derive_with_step_in_force(&mut self, in_force: Option<f64>) {
        let threads = self.params.resolved_threads();
        if self.workers.threads() != threads {
            self.workers = Workers::new(threads);
        }
        let derived = Derived::of(&self.params, &self.workers, in_force);
        self.species = derived.species;
        self.field = derived.field;
        self.criteria = derived.criteria;
        self.scales = derived.scales;
        self.stepper = derived.stepper;
        self.guard = derived.guard;
        self.nlist = derived.nlist;
        self.refresh();
    }

    /// Changes parameters between steps (schedules, live controls) and re-derives the constants,
    /// the time step (when automatic) and the neighbour list. The particle state is kept.
    pub fn change_parameters(&mut self, change: impl FnOnce(&mut Parameters)) {
        change(&mut self.params);
        self.derive_from_parameters();
    }

    /// Steps of the adaptive (hard-sphere) integrator end no later than `time_s` (a sample, a
    /// frame, a schedule entry or the end of the run); other integrators ignore it.
    pub fn set_horizon_s(&mut self, time_s: f64) {
        self.horizon_s = time_s;
    }

    /// What the last hard-sphere step did (None for other integrators).
    pub fn hard_sphere_step(&self) -> Option<AdaptiveStats> {
        self.stepper.adaptive().map(|h| h.last_step())
    }

    /// The Brownian increment the adaptive overdamped stepper draws, `auto` resolved (None for
    /// the other integrators).
    pub fn hard_sphere_noise(&self) -> Option<NoiseIncrement> {
        self.stepper.adaptive().map(|h| h.noise())
    }

    /// The largest overlap `2R - r` of the last step's candidate pairs at the current positions
    /// and a particle of that pair, m, as the stability guard sees it ((0, 0): none overlaps;
    /// None for integrators without a contact solve).
    pub fn contact_overlap(&self) -> Option<(f64, usize)> {
        self.stepper
            .adaptive()
            .map(|hs| hs.largest_overlap(&self.state.position_m, &self.bx))
    }

    /// The hard-sphere bonds at the current positions with their static loads (empty for other
    /// integrators).
    pub fn hard_sphere_bonds(&mut self) -> Vec<Bond> {
        match &mut self.stepper {
            Stepper::Adaptive(hs, DampedStates::Hertz(_)) => {
                hs.bonds(&self.state.position_m, &self.force_n, &self.bx)
            }
            Stepper::Adaptive(_, DampedStates::Well(_)) | Stepper::Fixed(_) => Vec::new(),
        }
    }

    /// The implicit pairs in a well at the current positions (empty for other integrators).
    pub fn well_pairs(&self) -> Vec<WellPair> {
        match &self.stepper {
            Stepper::Adaptive(hs, DampedStates::Well(_)) => {
                hs.well_pairs(&self.state.position_m, &self.bx)
            }
            Stepper::Adaptive(_, DampedStates::Hertz(_)) | Stepper::Fixed(_) => Vec::new(),
        }
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<(), BlowUp> {
        let t0 = Instant::now();
        self.previous_m.copy_from_slice(&self.state.position_m);
        let dt_s = match &mut self.stepper {
            Stepper::Fixed(integrator) => {
                integrator.before_forces(&mut self.state, &self.force_n, &mut self.noise);
                integrator.dt_s()
            }
            Stepper::Adaptive(hs, _) => {
                let left = self.horizon_s - self.time_s;
                let horizon = if left > 0.0 { left } else { f64::INFINITY };
                let stats = if hs.is_inertial() {
                    hs.advance_inertial(
                        &mut self.state.position_m,
                        &mut self.state.velocity_m_per_s,
                        &self.force_n,
                        &self.bx,
                        &self.nlist,
                        &mut self.noise,
                        horizon,
                    )
                } else {
                    hs.advance(
                        &mut self.state.position_m,
                        &self.force_n,
                        &self.bx,
                        &self.nlist,
                        &mut self.noise,
                        horizon,
                    )
                };
                stats.dt_s
            }
        };
        for (x, img) in self.state.position_m.iter_mut().zip(&mut self.state.image) {
            let (w, shift) = self.bx.wrap(*x);
            *x = w;
            for k in 0..3 {
                img[k] += shift[k];
            }
        }
        let t1 = Instant::now();
        self.nlist.update(&self.state.position_m, &self.bx);
        let t2 = Instant::now();
        self.compute_forces();
        let t3 = Instant::now();
        // Timed with the integration stage.
        match &self.stepper {
            Stepper::Fixed(integrator) => integrator.after_forces(&mut self.state, &self.force_n),
            Stepper::Adaptive(hs, _) => {
                // The adaptive stepper holds contacts in its solve: the guard checks the
                // overlaps that solve left.
                let (overlap_m, particle) = hs.largest_overlap(&self.state.position_m, &self.bx);
                if overlap_m > self.report.max_overlap_m {
                    self.report.max_overlap_m = overlap_m;
                    self.report.max_overlap_particle = particle;
                }
            }
        }
        self.step += 1;
        // Landing exactly on the horizon keeps samples on their times.
        self.time_s = if (self.horizon_s - self.time_s - dt_s).abs() <= 1e-9 * dt_s {
            self.horizon_s
        } else {
            self.time_s + dt_s
        };
        let after = AfterStep {
            step: self.step,
            time_s: self.time_s,
            state: &self.state,
            previous_m: &self.previous_m,
            force_n: &self.force_n,
            report: &self.report,
        };
        let checked = self.guard.check(&after, &self.bx);
        let t4 = Instant::now();
        self.timers.integrate += (t1 - t0) + (t4 - t3);
        self.timers.neighbours += t2 - t1;
        self.timers.forces += t3 - t2;
        checked
    }

    /// A warning when the last force pass came within half of the guard's overlap limit.
    pub fn guard_warning(&self) -> Option<String> {
        self.guard.overlap_warning(&self.report)
    }

    /// The paper's metrics and the chain labels of the current configuration (timed).
    pub fn analyse(&mut self) -> Analysis {
        let t0 = Instant::now();
        let a = match &mut self.stepper {
            Stepper::Fixed(_) => analyse(
                &self.state.position_m,
                &self.bx,
                &self.nlist,
                &self.criteria,
            ),
            Stepper::Adaptive(hs, states) => {
                // The damped thermal states, drawn: hard-sphere bonds' Hertz separations, or
                // implicit pairs' gaps in their wells.
                let rng = &mut analysis_stream(self.bond_seed, self.step);
                let (separations, unlisted): (BondSeparations, _) = match states {
                    DampedStates::Hertz(bond) => (
                        hs.bonds(&self.state.position_m, &self.force_n, &self.bx)
                            .into_iter()
                            .map(|b| {
                                // A ringing bond (inertial path) from its orbit, a resting one
                                // from the Boltzmann weight.
                                let s = hs
                                    .ringing_separation_m(
                                        &b,
                                        &self.state.position_m,
                                        &self.state.velocity_m_per_s,
                                        &self.bx,
                                        rng,
                                    )
                                    .unwrap_or_else(|| bond.sample_separation_m(b.load_n, rng));
                                (pair_key(b.i, b.j), s)
                            })
                            .collect(),
                        Unlisted::TouchingAtMost,
                    ),
                    DampedStates::Well(well) => (
                        hs.well_pairs(&self.state.position_m, &self.bx)
                            .into_iter()
                            .map(|w| (pair_key(w.i, w.j), well.sample_gap_m(w.gap_m, rng)))
                            .collect(),
                        Unlisted::Geometric,
                    ),
                };
                analyse_with_bonds(
                    &self.state.position_m,
                    &self.bx,
                    &self.nlist,
                    &self.criteria,
                    &separations,
                    unlisted,
                )
            }
        };
        self.timers.analysis += t0.elapsed();
        a
    }

    /// Parameters in force.
    pub fn params(&self) -> &Parameters {
        &self.params
    }
    /// The species.
    pub fn species(&self) -> &Species {
        &self.species
    }
    /// The force field.
    pub fn field(&self) -> &ForceField {
        &self.field
    }
    /// The periodic box.
    pub fn periodic_box(&self) -> &PeriodicBox {
        &self.bx
    }
    /// The time scales of the case.
    pub fn time_scales(&self) -> &TimeScales {
        &self.scales
    }
    /// The particle state.
    pub fn state(&self) -> &Particles {
        &self.state
    }
    /// Forces at the current positions, N.
    pub fn forces_n(&self) -> &[DVec3] {
        &self.force_n
    }
    /// Mutable particle state (tests and set-up; call before stepping).
    pub fn state_mut(&mut self) -> &mut Particles {
        &mut self.state
    }
    /// Recomputes forces and neighbours after the state was edited through [`Self::state_mut`].
    pub fn refresh(&mut self) {
        if let Stepper::Adaptive(hs, _) = &mut self.stepper {
            hs.forget_step_overlap();
        }
        self.nlist.rebuild(&self.state.position_m, &self.bx);
        self.far_field.invalidate();
        self.compute_forces();
    }
    /// The force pass at the current positions (the far field is reused while it is fresh).
    fn compute_forces(&mut self) {
        self.report = self.field.compute_on(
            &self.state.position_m,
            &self.bx,
            &self.nlist,
            &mut self.far_field,
            &mut self.force_n,
            &self.workers,
        );
    }
    /// The neighbour list.
    pub fn neighbours(&self) -> &NeighbourList {
        &self.nlist
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Simulation time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    /// Current time step, s.
    pub fn dt_s(&self) -> f64 {
        match &self.stepper {
            Stepper::Adaptive(hs, _) if self.step > 0 => hs.last_step().dt_s,
            stepper => stepper.step_in_force_s(),
        }
    }
    /// Analysis criteria.
    pub fn criteria(&self) -> &AnalysisCriteria {
        &self.criteria
    }
}

/// The stream of the analysis at `step`: its state interleaves two SplitMix64 streams, one
/// seeded by the run's seed and one by the step, so every (seed, step) has a stream of its own
/// (SplitMix64's first output is a bijection of its seed) that no other analysis consumes.
fn analysis_stream(seed: u64, step: u64) -> Xoshiro256PlusPlus {
    let mut of_seed = SplitMix64::seed_from_u64(seed);
    let mut of_step = SplitMix64::seed_from_u64(step);
    let mut state = [0u8; 32];
    for (k, word) in state.chunks_exact_mut(8).enumerate() {
        let next = if k % 2 == 0 {
            of_seed.next_u64()
        } else {
            of_step.next_u64()
        };
        word.copy_from_slice(&next.to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(state)
}

fn criteria_of(p: &Parameters, s: &Species) -> AnalysisCriteria {
    AnalysisCriteria {
        radius_m: s.radius_m,
        aligned_gap_max_m: p.aligned_gap_max_dp * p.particle_diameter_m,
        aligned_cos_min: p.aligned_angle_max_deg.to_radians().cos(),
    }
}
