//! Overdamped Brownian dynamics with hard-sphere contacts and an adaptive step: the fast path
//! for scenes without a double layer (notes/physics.md §2.2 (iii) and §2.3.2-3).
//!
//! A particle moves with its Stokes mobility `1/gamma` under the position-dependent forces (the
//! dipoles; the Hertz force is replaced by the contact constraint) plus the contact forces
//! `lambda_b >= 0` of the pairs `b` that touch or could touch within the step:
//!
//! ```text
//! v_i = (F_i + sum_b lambda_b s_ib n_b) / gamma,     x_i += v_i dt + sqrt(2 kT dt / gamma) xi_i
//! ```
//!
//! The contact forces solve the complementarity problem of speculative contacts: for each pair
//! with surface gap `g_b` (centre distance minus `2R`) below the reach, the normal relative speed
//! `u_b = n_b . (v_j - v_i)` obeys `u_b >= -g_b / dt`, `lambda_b >= 0` and
//! `lambda_b (u_b + g_b/dt) = 0`: a pair never overlaps through the drift, and a pair pulled
//! together is held at contact by exactly the load that balances the pull. The problem is solved
//! exactly ([`super::contact_loads`]: chains and trees by elimination, loops through the Schur
//! complement of their loop-closing pairs), warm-started from the previous step's loads.
//!
//! Each step takes two solves. A deterministic one at the longest allowed step gives the speeds
//! that set the step; the largest speed counts only the loads of pairs already within the drift
//! limit of contact, so a pair that lands from further away is still limited by its free approach.
//! The step is then `min(longest, max_drift / v_max)`, never past the horizon the run loop sets
//! (the next sample or schedule time, or the end; [`crate::run`]). The second solve at that step
//! includes the Brownian displacement `sqrt(2 kT dt/gamma) xi` as the force
//! `gamma sqrt(2 kT dt/gamma) xi / dt`, so the step taken never overlaps two particles and opens a
//! bond only where the noise beats its load (a bond of 06-C05 is held by about 300 kT per
//! Brownian displacement). What overlap round-off leaves is
//! removed by moving the pair apart (Heyes & Melrose 1993). The longest step is set by the
//! Brownian displacement (`hard_sphere_max_noise_dp`, `integrate::timestep`).
//!
//! The normal draws `xi` are, on hard spheres by default (`hard_sphere_noise = "auto"`), the
//! mean `(xi_n + xi_{n+1}) / 2` of this step's and the next step's draws (Leimkuhler-Matthews),
//! which samples the stiff rolling and bending modes of bonded clusters with their Boltzmann
//! variance at any stable step; fresh each step (Euler-Maruyama, `"euler"`) that variance is
//! `1 / (1 - a/2)` times too large, `a = k dt / gamma`. With a stiff pair law the default is
//! Euler, closer than Leimkuhler-Matthews for implicit modes ([`crate::model::NoiseIncrement`]).
//!
//! A *bond*, for the analysis, is a pair within the drift limit of contact (or the reach
//! `hard_sphere_bond_reach_dp` sets; the dynamics never read it) that the forces press
//! together: [`HardSphere::bonds`] solves for its static load (every such pair at contact), and
//! its real Hertz state, picometres from contact, is drawn from the Boltzmann weight of that load
//! ([`crate::analysis::thermal_bond`]) when the paper's contact metrics are computed.
//!
//! With a stiff pair law (`overdamped-implicit`, [`HardSphereSettings::law`]) the same stepper
//! runs scenes with a double layer: the candidate pairs (every pair within the law's range plus
//! what the step could close) carry the Hertz and EDL forces at the end of the step, solved by
//! backward Euler ([`super::stiff_pairs`]) instead of the complementarity problem, and nothing
//! is projected. The step limits are the same; a pair counts as landing (and so limits the step
//! by its free approach) when the step closes its gap by more than the drift limit. Its
//! *well pairs* ([`HardSphere::well_pairs`]) get their thermal state from
//! [`crate::analysis::thermal_well`]. Units: SI.

use super::contact_loads::{ContactPair, gauss_seidel};
use super::load_groups::LoadGroups;
use super::stiff_pairs::{StiffScratch, StiffSettings, solve_stiff};
use crate::forces::brownian::NoiseSource;
use crate::forces::pair_law::PairLaw;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::model::{IntegratorKind, NoiseIncrement, PeriodicBox};
use crate::neighbours::{NeighbourList, SubList, pair_key};
use crate::workers::Workers;
use glam::DVec3;

/// Settings of the hard-sphere stepper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HardSphereSettings {
    /// Contact distance 2R, m.
    pub contact_distance_m: f64,
    /// Stokes friction gamma, kg/s.
    pub friction_kg_per_s: f64,
    /// kT, J (0: no Brownian displacement).
    pub thermal_energy_j: f64,
    /// Largest constrained drift in one step, m.
    pub max_drift_m: f64,
    /// The analysis counts a pair within this gap of contact as a possible bond
    /// ([`HardSphere::bonds`]), m; at most `reach_m`.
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
    /// next step's draws (Leimkuhler-Matthews); [`HardSphere::new`] resolves `Auto` from
    /// whether a stiff `law` is set ([`NoiseIncrement::for_integrator`]).
    pub noise: NoiseIncrement,
    /// The stiff pair forces, solved implicitly per pair instead of the hard contact
    /// (`overdamped-implicit`; [`super::stiff_pairs`]), and how. None: hard spheres.
    pub law: Option<(PairLaw, StiffSettings)>,
}

/// A contact bond after a step: the pair and its load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bond {
    /// Smaller particle index.
    pub i: u32,
    /// Larger particle index.
    pub j: u32,
    /// The deterministic contact load holding the pair together, N.
    pub load_n: f64,
}

/// What the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HardSphereStats {
    /// The step taken, s.
    pub dt_s: f64,
    /// Steps taken so far.
    pub total_steps: u64,
    /// Gauss-Seidel sweeps so far (hard spheres) or Newton iterations (implicit pairs).
    pub total_sweeps: u64,
    /// Step halvings so far after a Newton solve of the implicit pair law that did not converge.
    pub total_halvings: u64,
    /// Steps so far taken with an unconverged Newton solve (after [`MAX_STEP_HALVINGS`]).
    pub total_unconverged: u64,
}

/// A pair in the well of the implicit pair law after a step: the pair and the balance gap of its
/// load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WellPair {
    /// Smaller particle index.
    pub i: u32,
    /// Larger particle index.
    pub j: u32,
    /// The gap at which the law's force equals the pair's end-of-step load, m (negative: an
    /// overlap). It differs from the geometric gap by the step's transverse displacement
    /// `s^2 / 2r` (the solve holds the gap along the start normal), 0.007 nm at the Brownian
    /// step limit of 06-C05, which the stiff radial mode relaxes within `gamma / k << dt`.
    pub gap_m: f64,
}

/// The hard-sphere Brownian stepper, with the loads it keeps between steps.
#[derive(Clone, Debug)]
pub struct HardSphere {
    settings: HardSphereSettings,
    candidates: Vec<ContactPair>,
    /// Loads of the last step by pair key, in pair order.
    warm_loads: Vec<(u64, f64)>,
    velocity: Vec<DVec3>,
    scratch: Vec<DVec3>,
    noisy_force: Vec<DVec3>,
    /// The candidates' loads on entry to a step (the warm start a shortened step solves from).
    entry_loads: Vec<f64>,
    /// This step's standard normal draws of the Brownian displacement (predicted steps); with
    /// Leimkuhler-Matthews noise, the mean of the carried and the new draws.
    normals: Vec<DVec3>,
    /// Leimkuhler-Matthews noise: the draws of the next step, made in this one.
    carried_normals: Vec<DVec3>,
    /// The step the last drift speed allows, s (predicted steps).
    predicted_step_s: f64,
    /// The load solve, in independent pair groups on the simulation's threads.
    loads: LoadGroups,
    /// Newton scratch of the implicit pair law.
    stiff: StiffScratch,
    /// The listed pairs near contact, of which each step's candidates are those within reach.
    near_contact: SubList,
    last: HardSphereStats,
    /// The largest overlap after the last step and a particle of its pair, from the
    /// projection's last sweep (None: measured by [`Self::largest_overlap`]).
    overlap_after_step: Option<(f64, usize)>,
}

/// Most sweeps of the overlap projection (what is left is closed by the next step's drift).
const PROJECTION_SWEEPS: u32 = 8;
/// A predicted step is kept while the drift its solve finds is at most this many times the drift
/// limit; beyond, it is shortened to the limit and solved again (once). So a step's drift can
/// pass the limit by this factor, and by more after a second solve whose drift moved again (the
/// stability guard allows for both, [`crate::simulation`]).
pub const PREDICTED_DRIFT_OVERSHOOT: f64 = 1.5;
/// A step whose Newton solve of the implicit pair law does not converge is halved and solved
/// again (the same normal draws, rescaled), at most this many times.
pub const MAX_STEP_HALVINGS: u32 = 8;
/// Overlaps below this (particle diameters) are left alone.
const PROJECTION_TOLERANCE_DP: f64 = 1e-7;

/// The skin of the listed pairs near contact ([`SubList`]), in contact distances. The candidates
/// of a step are those pairs within reach (0.05 d_p in 06-C05), found among the pairs within
/// reach plus this skin instead of among the whole Verlet list of the dipole near field (4.1
/// d_p): the same candidates in the same order, so bitwise the same steps. Over 2e-3 s from a
/// checkpoint of 06-C05's seed 4 at t = 1 s (one thread) that took 6.747e9 instructions against
/// 6.921e9 (skins of 0.05 and 0.2: 6.756e9 and 6.747e9), and its 1e-2 s on two threads 2.19,
/// 2.22, 2.24 s against 2.32, 2.36, 2.37 s (alternated; measured when the candidates were
/// collected on the worker while the calling thread drew the step's normals, before e473daa put
/// the two in turn on the calling thread, see [`HardSphere::advance`]).
const NEAR_CONTACT_SKIN_OF_CONTACT: f64 = 0.1;

impl HardSphere {
    /// A stepper with no loads yet, solving independent pair groups on `workers`.
    pub fn new(settings: HardSphereSettings, workers: Workers) -> Self {
        // `auto` resolved once: with a stiff pair law this is the overdamped-implicit path.
        let integrator = if settings.law.is_some() {
            IntegratorKind::OverdampedImplicit
        } else {
            IntegratorKind::HardSphere
        };
        let settings = HardSphereSettings {
            noise: settings.noise.for_integrator(integrator),
            ..settings
        };
        Self {
            settings,
            candidates: Vec::new(),
            warm_loads: Vec::new(),
            velocity: Vec::new(),
            scratch: Vec::new(),
            noisy_force: Vec::new(),
            entry_loads: Vec::new(),
            normals: Vec::new(),
            carried_normals: Vec::new(),
            predicted_step_s: f64::INFINITY,
            loads: LoadGroups::new(workers),
            stiff: StiffScratch::default(),
            near_contact: SubList::new(
                settings.contact_distance_m + settings.reach_m,
                NEAR_CONTACT_SKIN_OF_CONTACT * settings.contact_distance_m,
            ),
            last: HardSphereStats {
                dt_s: settings.max_step_s,
                ..Default::default()
            },
            overlap_after_step: None,
        }
    }

    /// The Brownian increment the steps draw (`auto` resolved).
    pub fn noise(&self) -> NoiseIncrement {
        self.settings.noise
    }

    /// What the last step did.
    pub fn last_step(&self) -> HardSphereStats {
        self.last
    }

    /// The bonds at the current positions: the candidate pairs within the bond reach of contact
    /// (by default the drift limit: closer than that, the discrete dynamics cannot tell them from
    /// touching; `hard_sphere_bond_reach_dp` sets it apart from the dynamics) that the forces
    /// `force_n` press together, with the static load that holds them (the load solve with every
    /// such pair at contact, `u_b >= 0`; it does not depend on the step). Call after a step,
    /// with the forces at the new positions.
    pub fn bonds(
        &mut self,
        position_m: &[DVec3],
        force_n: &[DVec3],
        bx: &PeriodicBox,
    ) -> Vec<Bond> {
        let s = self.settings;
        let half = 0.5 * bx.length_m;
        let mut closed: Vec<ContactPair> = self
            .candidates
            .iter()
            .filter_map(|c| {
                let r_vec = wrapped_minimum_image(
                    position_m[c.j as usize] - position_m[c.i as usize],
                    half,
                    bx.length_m,
                );
                let r = r_vec.length();
                (r - s.contact_distance_m < s.bond_reach_m).then_some(ContactPair {
                    normal: r_vec / r,
                    gap_m: 0.0,
                    ..*c
                })
            })
            .collect();
        let mobility = 1.0 / s.friction_kg_per_s;
        // A fresh solver state of its own: sampling never changes the dynamics (the kept loop
        // factorisations decide how a solve converges, to round-off), and the bonds at a sample
        // time are the same whether or not frames were analysed before it.
        solve(
            &mut closed,
            force_n,
            mobility,
            1.0,
            &s,
            &mut LoadGroups::new(Workers::serial()),
            &mut self.scratch,
        );
        closed
            .iter()
            .filter(|c| c.load_n > 0.0)
            .map(|c| Bond {
                i: c.i,
                j: c.j,
                load_n: c.load_n,
            })
            .collect()
    }

    /// The pairs of the implicit law whose thermal motion the last step damped: loaded pairs
    /// with `2 k dt / gamma >= 1` at the balance gap of their load, i.e. whose relative variance
    /// the backward Euler step cut by a third or more. Empty for hard spheres. Call after a step.
    pub fn well_pairs(&self, position_m: &[DVec3], bx: &PeriodicBox) -> Vec<WellPair> {
        let Some((law, _)) = &self.settings.law else {
            return Vec::new();
        };
        let half = 0.5 * bx.length_m;
        let stiff_enough = 0.5 * self.settings.friction_kg_per_s / self.last.dt_s;
        self.candidates
            .iter()
            .filter(|c| c.load_n > 0.0)
            .filter_map(|c| {
                let r_vec = wrapped_minimum_image(
                    position_m[c.j as usize] - position_m[c.i as usize],
                    half,
                    bx.length_m,
                );
                // The geometric gap is the guess of the balance gap's inversion.
                let geometric = r_vec.length() - self.settings.contact_distance_m;
                let gap_m = law.gap_for_load_near_m(c.load_n, geometric);
                (law.stiffness_n_per_m(gap_m) >= stiff_enough).then_some(WellPair {
                    i: c.i,
                    j: c.j,
                    gap_m,
                })
            })
            .collect()
    }

    /// Advances the positions by one adaptive step no longer than `horizon_s` (> 0) and returns
    /// the step. `force_n` holds the position-dependent forces (no Hertz), `neighbours` a
    /// Verlet list valid at `position_m` (it must hold every pair within `2R + reach`). Positions
    /// may leave the box.
    pub fn advance(
        &mut self,
        position_m: &mut [DVec3],
        force_n: &[DVec3],
        bx: &PeriodicBox,
        neighbours: &NeighbourList,
        noise: &mut NoiseSource,
        horizon_s: f64,
    ) -> HardSphereStats {
        let s = self.settings;
        let mobility = 1.0 / s.friction_kg_per_s;
        let dt0 = s.max_step_s.min(horizon_s);
        let pairs = self.near_contact.pairs(neighbours, position_m, bx);
        collect_candidates(
            &mut self.candidates,
            &self.warm_loads,
            &s,
            position_m,
            bx,
            pairs,
        );
        if s.predict_step {
            // The candidates and the normal draws are independent, but on two threads they took
            // as long as in turn (a fork-join costs about 2 us here, and the worker's draws had
            // then to cross to the calling thread): in turn the step was 1-3 % shorter.
            self.draw_normals(force_n.len(), noise);
            return self.advance_predicted(position_m, force_n, bx, dt0);
        }
        // A deterministic solve at the longest step gives the speeds that set the step; the
        // step is then taken with a solve at that step that includes the Brownian displacement.
        let (mut sweeps, _) = self.solve_loads(force_n, mobility, dt0);
        let v_max = self.largest_unheld_speed(force_n, mobility, dt0, false);
        let dt = if v_max > 0.0 {
            dt0.min(s.max_drift_m / v_max)
        } else {
            dt0
        };
        // The deterministic loads warm-start the next step.
        self.keep_warm_loads();
        if s.thermal_energy_j > 0.0 || dt < dt0 {
            self.draw_normals(force_n.len(), noise);
            let (more, shortened, halvings) = self.solve_shortening(force_n, mobility, dt);
            sweeps += more;
            return self.take_step(position_m, bx, shortened, sweeps, halvings);
        }
        self.take_step(position_m, bx, dt, sweeps, 0)
    }

    /// The step predicted from the last step's drift, taken with one solve that includes the
    /// Brownian displacement (this step's normal draws are made); when the drift that solve finds
    /// passes the limit by half (a bond let go, a new arrival), the step is shortened to the limit
    /// and solved once more with the same normal draws, rescaled.
    fn advance_predicted(
        &mut self,
        position_m: &mut [DVec3],
        force_n: &[DVec3],
        bx: &PeriodicBox,
        dt0: f64,
    ) -> HardSphereStats {
        let s = self.settings;
        let mobility = 1.0 / s.friction_kg_per_s;
        let mut dt = dt0.min(self.predicted_step_s);
        let mut sweeps = 0;
        let mut halvings = 0;
        for attempt in 0..2 {
            let (more, shortened, took) = self.solve_shortening(force_n, mobility, dt);
            sweeps += more;
            halvings += took;
            dt = shortened;
            let v_max = self.largest_unheld_speed(force_n, mobility, dt, s.thermal_energy_j > 0.0);
            let by_drift = if v_max > 0.0 {
                s.max_drift_m / v_max
            } else {
                f64::INFINITY
            };
            // After a shortened step the step grows back by doubling, not to the drift limit
            // at which the Newton solve failed.
            self.predicted_step_s = if halvings > 0 {
                by_drift.min(2.0 * dt)
            } else {
                by_drift
            };
            if attempt == 1 || dt <= PREDICTED_DRIFT_OVERSHOOT * by_drift {
                break;
            }
            dt = dt0.min(by_drift);
        }
        self.keep_warm_loads();
        self.take_step(position_m, bx, dt, sweeps, halvings)
    }

    /// Draws this step's standard normals of the Brownian displacement into `normals` (none
    /// without noise): fresh ones (Euler), or the mean of the carried draws and this step's,
    /// which are carried to the next step (Leimkuhler-Matthews; the first step draws its own
    /// first half).
    fn draw_normals(&mut self, n: usize, noise: &mut NoiseSource) {
        self.normals.clear();
        if self.settings.thermal_energy_j <= 0.0 {
            return;
        }
        match self.settings.noise {
            NoiseIncrement::LeimkuhlerMatthews => {
                if self.carried_normals.len() != n {
                    self.carried_normals.clear();
                    self.carried_normals
                        .extend((0..n).map(|_| noise.standard_normal()));
                }
                self.normals
                    .extend(self.carried_normals.iter_mut().map(|xi| {
                        let next = noise.standard_normal();
                        let mean = 0.5 * (*xi + next);
                        *xi = next;
                        mean
                    }));
            }
            // Euler (`auto` was resolved in `new`).
            NoiseIncrement::Euler | NoiseIncrement::Auto => {
                self.normals.extend((0..n).map(|_| noise.standard_normal()))
            }
        }
    }

    /// Keeps this step's loads to warm-start the next (candidates are in pair order).
    ///
    /// Only held pairs (load > 0) are kept, without a branch: every candidate is written and the
    /// length advances by the test (whether a pair is held changes from pair to pair, so a
    /// filter's branch is hard to predict).
    fn keep_warm_loads(&mut self) {
        self.warm_loads.resize(self.candidates.len(), (0, 0.0));
        let mut kept = 0;
        for c in &self.candidates {
            self.warm_loads[kept] = (pair_key(c.i, c.j), c.load_n);
            kept += usize::from(c.load_n > 0.0);
        }
        self.warm_loads.truncate(kept);
    }

    /// Moves the particles with the constrained velocities of the last solve and removes what
    /// overlap round-off left.
    fn take_step(
        &mut self,
        position_m: &mut [DVec3],
        bx: &PeriodicBox,
        dt: f64,
        sweeps: u32,
        halvings: u32,
    ) -> HardSphereStats {
        for (x, v) in position_m.iter_mut().zip(&self.velocity) {
            *x += *v * dt;
        }
        self.overlap_after_step = if self.settings.law.is_none() {
            self.project(position_m, bx)
        } else {
            None
        };
        let unconverged = halvings > MAX_STEP_HALVINGS;
        self.last = HardSphereStats {
            dt_s: dt,
            total_steps: self.last.total_steps + 1,
            total_sweeps: self.last.total_sweeps + u64::from(sweeps),
            total_halvings: self.last.total_halvings + u64::from(halvings.min(MAX_STEP_HALVINGS)),
            total_unconverged: self.last.total_unconverged + u64::from(unconverged),
        };
        self.last
    }

    /// [`Self::solve_with_noise`] at `dt`, halved while the Newton solve of the implicit pair
    /// law does not converge (from the step's entry loads each time, the same normal draws
    /// rescaled), at most [`MAX_STEP_HALVINGS`] times. Returns the sweeps or iterations, the step
    /// solved and the halvings (`MAX_STEP_HALVINGS + 1`: the last solve did not converge).
    fn solve_shortening(&mut self, force_n: &[DVec3], mobility: f64, dt: f64) -> (u32, f64, u32) {
        let implicit = self.settings.law.is_some();
        if implicit {
            self.entry_loads.clear();
            self.entry_loads
                .extend(self.candidates.iter().map(|c| c.load_n));
        }
        let mut dt = dt;
        let mut sweeps = 0;
        for halvings in 0..=MAX_STEP_HALVINGS {
            let (more, converged) = self.solve_with_noise(force_n, mobility, dt);
            sweeps += more;
            if converged {
                return (sweeps, dt, halvings);
            }
            if halvings == MAX_STEP_HALVINGS {
                break;
            }
            dt *= 0.5;
            for (c, &load) in self.candidates.iter_mut().zip(&self.entry_loads) {
                c.load_n = load;
            }
        }
        (sweeps, dt, MAX_STEP_HALVINGS + 1)
    }

    /// Solves the loads at step `dt` with the Brownian displacement `sqrt(2 kT dt/gamma) xi` (the
    /// stored normal draws) entering as the force `gamma sqrt(2 kT dt/gamma) xi / dt`; returns
    /// what [`Self::solve_loads`] does.
    fn solve_with_noise(&mut self, force_n: &[DVec3], mobility: f64, dt: f64) -> (u32, bool) {
        if self.settings.thermal_energy_j <= 0.0 {
            return self.solve_loads(force_n, mobility, dt);
        }
        let noise_std = (2.0 * self.settings.thermal_energy_j * dt * mobility).sqrt();
        let force_scale = noise_std / (dt * mobility);
        self.noisy_force.clear();
        self.noisy_force.extend(
            force_n
                .iter()
                .zip(&self.normals)
                .map(|(f, xi)| *f + force_scale * *xi),
        );
        let forces = std::mem::take(&mut self.noisy_force);
        let round = self.solve_loads(&forces, mobility, dt);
        self.noisy_force = forces;
        round
    }

    /// The largest drift speed: the constrained velocities (without their Brownian part
    /// `mu (F_noisy - F)` when `without_noise`) with only the loads of closed pairs applied, so a
    /// pair that the solve lands at contact (or in its EDL well) from further away is still
    /// limited by its free approach and arrivals are resolved to the drift limit. A hard pair is
    /// closed when its gap is within the drift limit; an implicit pair when the step `dt` closes
    /// its gap by less than the drift limit.
    fn largest_unheld_speed(
        &mut self,
        force_n: &[DVec3],
        mobility: f64,
        dt: f64,
        without_noise: bool,
    ) -> f64 {
        let max_drift = self.settings.max_drift_m;
        let implicit = self.settings.law.is_some();
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.velocity);
        if without_noise {
            for ((v, noisy), f) in self.scratch.iter_mut().zip(&self.noisy_force).zip(force_n) {
                *v -= (*noisy - *f) * mobility;
            }
        }
        for c in &self.candidates {
            let landing = if implicit {
                let u = c
                    .normal
                    .dot(self.velocity[c.j as usize] - self.velocity[c.i as usize]);
                -u * dt > max_drift
            } else {
                c.gap_m > max_drift
            };
            if c.load_n > 0.0 && landing {
                let dv = c.normal * (c.load_n * mobility);
                self.scratch[c.j as usize] -= dv;
                self.scratch[c.i as usize] += dv;
            }
        }
        self.scratch
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0f64, f64::max)
            .sqrt()
    }

    /// The loads at step `dt`; returns the sweeps (hard spheres) or Newton iterations, and
    /// whether the Newton solve converged (always true for hard spheres, whose Gauss-Seidel
    /// sweeps finish what the exact solves leave).
    fn solve_loads(&mut self, force_n: &[DVec3], mobility: f64, dt: f64) -> (u32, bool) {
        if let Some((law, stiff)) = &self.settings.law {
            let result = solve_stiff(
                &mut self.candidates,
                force_n,
                mobility,
                dt,
                law,
                stiff,
                &mut self.stiff,
                &mut self.velocity,
            );
            return (
                result.iterations,
                result.load_mismatch_n <= stiff.tolerance_n,
            );
        }
        let sweeps = solve(
            &mut self.candidates,
            force_n,
            mobility,
            dt,
            &self.settings,
            &mut self.loads,
            &mut self.velocity,
        );
        (sweeps, true)
    }

    /// The largest overlap `2R - r` among this step's candidate pairs at `position_m` (after
    /// the step), and a particle of that pair; (0, 0) when none overlaps. The stability guard
    /// checks it: the contact force of these integrators is in the solve, not in the force pass.
    ///
    /// After a projection that ended on a sweep moving nothing, that sweep's distances are the
    /// answer ([`Self::project`]); they were measured before the periodic wrap, which moves a
    /// particle by a box length and so a distance by no more than round-off. Otherwise (the
    /// implicit pair laws, or a projection that used all its sweeps) the pairs are measured here.
    pub fn largest_overlap(&self, position_m: &[DVec3], bx: &PeriodicBox) -> (f64, usize) {
        self.overlap_after_step
            .unwrap_or_else(|| self.measured_overlap(position_m, bx))
    }

    /// Forgets the overlap the last step's projection found: the positions were edited since,
    /// so [`Self::largest_overlap`] measures them.
    pub fn forget_step_overlap(&mut self) {
        self.overlap_after_step = None;
    }

    /// [`Self::largest_overlap`] measured at `position_m`, pair by pair.
    fn measured_overlap(&self, position_m: &[DVec3], bx: &PeriodicBox) -> (f64, usize) {
        let d = self.settings.contact_distance_m;
        let half = 0.5 * bx.length_m;
        let mut closest = Closest::new(d);
        for c in &self.candidates {
            let (i, j) = (c.i as usize, c.j as usize);
            let r2 = wrapped_minimum_image(position_m[j] - position_m[i], half, bx.length_m)
                .length_squared();
            closest.offer(r2, i);
        }
        closest.overlap()
    }

    /// Removes what overlap the solve left (round-off; loads that ran out of rounds) by moving
    /// each overlapping pair apart along its line of centres (equal mobilities: half each), a
    /// few Gauss-Seidel sweeps (Heyes & Melrose 1993). Returns the largest overlap at the final
    /// positions and a particle of its pair ([`Self::largest_overlap`]), from the sweep that
    /// moved nothing; None when the last sweep still moved a pair. Taking it from that sweep
    /// saves the guard's own pass over the candidates (about 3 us of a 250 us bundle-phase step
    /// of 06-C05, by its share of `perf` samples).
    fn project(&self, position_m: &mut [DVec3], bx: &PeriodicBox) -> Option<(f64, usize)> {
        let d = self.settings.contact_distance_m;
        let half = 0.5 * bx.length_m;
        let tolerance = PROJECTION_TOLERANCE_DP * d;
        for _ in 0..PROJECTION_SWEEPS {
            let mut moved = false;
            let mut closest = Closest::new(d);
            for c in &self.candidates {
                let (i, j) = (c.i as usize, c.j as usize);
                let r_vec = wrapped_minimum_image(position_m[j] - position_m[i], half, bx.length_m);
                let r2 = r_vec.length_squared();
                closest.offer(r2, i);
                let r = r2.sqrt();
                let overlap = d - r;
                if overlap > tolerance {
                    let push = r_vec * (0.5 * overlap / r);
                    position_m[j] += push;
                    position_m[i] -= push;
                    moved = true;
                }
            }
            if !moved {
                return Some(closest.overlap());
            }
        }
        None
    }
}

/// The closest of the pairs offered, closer than contact: the first of equals.
struct Closest {
    contact_m: f64,
    distance2: f64,
    particle: Option<usize>,
}

impl Closest {
    fn new(contact_m: f64) -> Self {
        Self {
            contact_m,
            distance2: contact_m * contact_m,
            particle: None,
        }
    }

    /// A pair at squared distance `r2`, m^2, with particle `i`.
    #[inline]
    fn offer(&mut self, r2: f64, i: usize) {
        if r2 < self.distance2 {
            self.distance2 = r2;
            self.particle = Some(i);
        }
    }

    /// The overlap `2R - r` of the closest pair and its particle; (0, 0) when none overlaps.
    fn overlap(&self) -> (f64, usize) {
        self.particle
            .map_or((0.0, 0), |i| (self.contact_m - self.distance2.sqrt(), i))
    }
}

/// The candidate pairs of a step: the listed pairs within `reach_m` of contact, with their gaps,
/// normals and the last step's loads (`warm_loads`, by pair key) as warm starts.
fn collect_candidates(
    candidates: &mut Vec<ContactPair>,
    warm_loads: &[(u64, f64)],
    settings: &HardSphereSettings,
    position_m: &[DVec3],
    bx: &PeriodicBox,
    pairs: &[[u32; 2]],
) {
    let d = settings.contact_distance_m;
    let reach = d + settings.reach_m;
    let reach2 = reach * reach;
    let half = 0.5 * bx.length_m;
    // Both the list and the warm loads are sorted by pair: a merge finds each warm load.
    let mut warm = warm_loads.iter().peekable();
    candidates.clear();
    for &[i, j] in pairs {
        let r_vec = wrapped_minimum_image(
            position_m[j as usize] - position_m[i as usize],
            half,
            bx.length_m,
        );
        let r2 = r_vec.length_squared();
        if r2 >= reach2 {
            continue;
        }
        let r = r2.sqrt();
        let key = pair_key(i, j);
        while warm.next_if(|(k, _)| *k < key).is_some() {}
        let load_n = warm.next_if(|(k, _)| *k == key).map_or(0.0, |(_, l)| *l);
        candidates.push(ContactPair {
            i,
            j,
            normal: r_vec / r,
            gap_m: r - d,
            load_n,
            compliance: 0.0,
        });
    }
}

/// Exact loads on the tree components, then Gauss-Seidel for what the active-set rounds left
/// when they ran out. Returns the Gauss-Seidel sweeps.
fn solve(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    s: &HardSphereSettings,
    loads: &mut LoadGroups,
    velocity: &mut Vec<DVec3>,
) -> u32 {
    let speed_tolerance = s.load_tolerance_n * mobility;
    if loads.solve_exact(pairs, force_n, mobility, dt, speed_tolerance, velocity) {
        // Exact loads: a confirming sweep would change none by more than the tolerance.
        return 0;
    }
    gauss_seidel(
        pairs,
        force_n,
        mobility,
        dt,
        s.load_tolerance_n,
        s.max_sweeps,
        velocity,
    )
    .0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stepper with the given candidates (gaps and loads unused here), hard spheres of unit
    /// contact distance.
    fn stepper(pairs: &[[u32; 2]]) -> HardSphere {
        let settings = HardSphereSettings {
            contact_distance_m: 1.0,
            friction_kg_per_s: 1.0,
            thermal_energy_j: 0.0,
            max_drift_m: 0.01,
            bond_reach_m: 0.01,
            max_step_s: 1.0,
            reach_m: 0.05,
            load_tolerance_n: 1e-9,
            max_sweeps: 10,
            predict_step: true,
            noise: NoiseIncrement::Euler,
            law: None,
        };
        let mut hs = HardSphere::new(settings, Workers::serial());
        hs.candidates = pairs
            .iter()
            .map(|&[i, j]| ContactPair {
                i,
                j,
                normal: DVec3::Z,
                gap_m: 0.0,
                load_n: 0.0,
                compliance: 0.0,
            })
            .collect();
        hs
    }

    #[test]
    fn the_projections_last_sweep_gives_the_overlap_a_pass_over_the_pairs_measures() {
        let bx = PeriodicBox { length_m: 10.0 };
        let below_tolerance = 0.5 * PROJECTION_TOLERANCE_DP;
        // Pair 0-1 across the periodic boundary in z overlaps by `deep` (the sweeps push it
        // apart), pair 2-3 by `shallow` (below what the projection removes, or a gap when
        // negative); 4 is alone.
        let chain = |deep: f64, shallow: f64| {
            vec![
                DVec3::new(1.0, 1.0, 9.5),
                DVec3::new(1.0, 1.0, 0.5 - deep),
                DVec3::new(5.0, 5.0, 5.0),
                DVec3::new(5.0, 5.0, 6.0 - shallow),
                DVec3::new(1.0, 5.0, 5.0),
            ]
        };
        let pairs = [[0, 1], [1, 4], [2, 3]];
        for (deep, shallow) in [
            (1e-3, below_tolerance),
            (0.0, below_tolerance),
            (0.0, -0.01),
        ] {
            let hs = stepper(&pairs);
            let mut position = chain(deep, shallow);
            let projected = hs
                .project(&mut position, &bx)
                .expect("a sweep moved nothing");
            let measured = hs.measured_overlap(&position, &bx);
            assert_eq!(projected, measured, "deep {deep}, shallow {shallow}");
            if shallow > 0.0 {
                assert_eq!(
                    projected.1, 2,
                    "deep {deep}: the shallow pair is the closest"
                );
                assert!(
                    projected.0 > 0.0,
                    "deep {deep}: an overlap is left, {projected:?}"
                );
            } else {
                assert_eq!(projected, (0.0, 0));
            }
        }
    }

    #[test]
    fn a_projection_that_runs_out_of_sweeps_leaves_the_overlap_to_be_measured() {
        let bx = PeriodicBox { length_m: 10.0 };
        // A line of 40 spheres 0.2 contact distances apart in a box of 10: each sweep pushes the
        // overlaps along the line, which has no room to clear them, so the sweeps run out.
        let mut position: Vec<DVec3> = (0..40)
            .map(|k| DVec3::new(0.0, 0.0, 0.2 * k as f64))
            .collect();
        let pairs: Vec<[u32; 2]> = (0..39).map(|k| [k, k + 1]).collect();
        let mut hs = stepper(&pairs);
        assert_eq!(hs.project(&mut position, &bx), None);
        hs.overlap_after_step = None;
        let measured = hs.measured_overlap(&position, &bx);
        assert!(measured.0 > 0.0);
        assert_eq!(hs.largest_overlap(&position, &bx), measured);
    }
}
