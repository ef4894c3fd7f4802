//! The adaptive step: candidates, the load solves that set and take the step, and the Brownian
//! draws.

use super::inertia::InertiaScratch;
use super::settings::{AdaptiveSettings, PREDICTED_DRIFT_OVERSHOOT};
use crate::forces::brownian::NoiseSource;
use crate::integrate::contact_loads::{ContactPair, gauss_seidel};
use crate::integrate::load_groups::LoadGroups;
use crate::integrate::stiff_pairs::{StiffScratch, solve_stiff};
use crate::model::periodic_box::wrapped_minimum_image;
use crate::model::{IntegratorKind, NoiseIncrement, PeriodicBox};
use crate::neighbours::{NeighbourList, SubList, pair_key};
use crate::workers::Workers;
use glam::DVec3;

/// What the last step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptiveStats {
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

/// The hard-sphere Brownian stepper, with the loads it keeps between steps.
#[derive(Clone, Debug)]
pub struct AdaptiveStepper {
    pub(super) settings: AdaptiveSettings,
    pub(super) candidates: Vec<ContactPair>,
    /// Loads of the last step by pair key, in pair order.
    pub(super) warm_loads: Vec<(u64, f64)>,
    pub(super) velocity: Vec<DVec3>,
    pub(super) scratch: Vec<DVec3>,
    pub(super) noisy_force: Vec<DVec3>,
    /// The candidates' loads on entry to a step (the warm start a shortened step solves from).
    pub(super) entry_loads: Vec<f64>,
    /// This step's standard normal draws of the Brownian displacement (predicted steps); with
    /// Leimkuhler-Matthews noise, the mean of the carried and the new draws.
    pub(super) normals: Vec<DVec3>,
    /// Leimkuhler-Matthews noise: the draws of the next step, made in this one.
    pub(super) carried_normals: Vec<DVec3>,
    /// The step the last drift speed allows, s (predicted steps).
    pub(super) predicted_step_s: f64,
    /// The load solve, in independent pair groups on the simulation's threads.
    pub(super) loads: LoadGroups,
    /// Newton scratch of the implicit pair law.
    pub(super) stiff: StiffScratch,
    /// The listed pairs near contact, of which each step's candidates are those within reach.
    pub(super) near_contact: SubList,
    pub(super) last: AdaptiveStats,
    /// The largest overlap after the last step and a particle of its pair, from the
    /// projection's last sweep (None: measured by [`Self::largest_overlap`]).
    pub(super) overlap_after_step: Option<(f64, usize)>,
    /// Scratch of the inertial step (`super::inertia`; unused by the overdamped paths).
    pub(super) inertia: InertiaScratch,
}

/// A step whose Newton solve of the implicit pair law does not converge is halved and solved
/// again (the same normal draws, rescaled), at most this many times.
pub const MAX_STEP_HALVINGS: u32 = 8;

/// The skin of the listed pairs near contact ([`SubList`]), in contact distances. The candidates
/// of a step are those pairs within reach (a few hundredths of a diameter), found among the
/// pairs within reach plus this skin instead of among the whole Verlet list of the dipole near
/// field (several diameters): the same candidates in the same order, so bitwise the same steps,
/// from a much shorter list (`docs/speed-and-accuracy.md`).
const NEAR_CONTACT_SKIN_OF_CONTACT: f64 = 0.1;

impl AdaptiveStepper {
    /// A stepper with no loads yet, solving independent pair groups on `workers`.
    pub fn new(settings: AdaptiveSettings, workers: Workers) -> Self {
        // `auto` resolved once: with a stiff pair law this is the overdamped-implicit path.
        // The inertial step draws fresh normals (the exact Ornstein-Uhlenbeck pair).
        let integrator = if settings.inertia.is_some() {
            IntegratorKind::InertialHardSphere
        } else if settings.law.is_some() {
            IntegratorKind::OverdampedImplicit
        } else {
            IntegratorKind::HardSphere
        };
        let settings = AdaptiveSettings {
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
            last: AdaptiveStats {
                dt_s: settings.max_step_s,
                ..Default::default()
            },
            overlap_after_step: None,
            inertia: InertiaScratch::default(),
        }
    }

    /// The Brownian increment the steps draw (`auto` resolved).
    pub fn noise(&self) -> NoiseIncrement {
        self.settings.noise
    }

    /// What the last step did.
    pub fn last_step(&self) -> AdaptiveStats {
        self.last
    }

    /// The longest step, s (the step in force).
    pub fn max_step_s(&self) -> f64 {
        self.settings.max_step_s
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
    ) -> AdaptiveStats {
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
            // The candidates and the normal draws are independent, but a fork-join costs more
            // than running them in turn on the calling thread.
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
    ) -> AdaptiveStats {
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
            let by_drift = self.predict_next_step(v_max, dt, halvings);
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
    pub(super) fn keep_warm_loads(&mut self) {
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
    pub(super) fn take_step(
        &mut self,
        position_m: &mut [DVec3],
        bx: &PeriodicBox,
        dt: f64,
        sweeps: u32,
        halvings: u32,
    ) -> AdaptiveStats {
        for (x, v) in position_m.iter_mut().zip(&self.velocity) {
            *x += *v * dt;
        }
        self.overlap_after_step = if self.settings.law.is_none() {
            self.project(position_m, bx)
        } else {
            None
        };
        let unconverged = halvings > MAX_STEP_HALVINGS;
        self.last = AdaptiveStats {
            dt_s: dt,
            total_steps: self.last.total_steps + 1,
            total_sweeps: self.last.total_sweeps + u64::from(sweeps),
            total_halvings: self.last.total_halvings + u64::from(halvings.min(MAX_STEP_HALVINGS)),
            total_unconverged: self.last.total_unconverged + u64::from(unconverged),
        };
        self.last
    }

    /// The step the drift limit allows at the largest speed `v_max` of the step `dt` just solved
    /// (infinite at rest), kept as the next step's prediction; after `halvings` of an
    /// unconverged solve the step grows back by doubling, not to the drift limit at which the
    /// Newton solve failed.
    pub(super) fn predict_next_step(&mut self, v_max: f64, dt: f64, halvings: u32) -> f64 {
        let by_drift = if v_max > 0.0 {
            self.settings.max_drift_m / v_max
        } else {
            f64::INFINITY
        };
        self.predicted_step_s = if halvings > 0 {
            by_drift.min(2.0 * dt)
        } else {
            by_drift
        };
        by_drift
    }

    /// [`Self::solve_with_noise`] at `dt`, halved while the Newton solve does not converge
    /// ([`Self::solve_halving`]).
    fn solve_shortening(&mut self, force_n: &[DVec3], mobility: f64, dt: f64) -> (u32, f64, u32) {
        self.solve_halving(dt, |stepper, dt| {
            stepper.solve_with_noise(force_n, mobility, dt)
        })
    }

    /// `solve(self, dt)` at `dt`, halved while the Newton solve of the implicit pair law does
    /// not converge (from the step's entry loads each time, the same normal draws rescaled), at
    /// most [`MAX_STEP_HALVINGS`] times. `solve` returns its sweeps or iterations and whether it
    /// converged. Returns the sweeps or iterations, the step solved and the halvings
    /// (`MAX_STEP_HALVINGS + 1`: the last solve did not converge).
    pub(super) fn solve_halving(
        &mut self,
        dt: f64,
        mut solve: impl FnMut(&mut Self, f64) -> (u32, bool),
    ) -> (u32, f64, u32) {
        let implicit = self.settings.law.is_some();
        if implicit {
            self.entry_loads.clear();
            self.entry_loads
                .extend(self.candidates.iter().map(|c| c.load_n));
        }
        let mut dt = dt;
        let mut sweeps = 0;
        for halvings in 0..=MAX_STEP_HALVINGS {
            let (more, converged) = solve(self, dt);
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
    pub(super) fn largest_unheld_speed(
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
    pub(super) fn solve_loads(&mut self, force_n: &[DVec3], mobility: f64, dt: f64) -> (u32, bool) {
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
}

/// The candidate pairs of a step: the listed pairs within `reach_m` of contact, with their gaps,
/// normals and the last step's loads (`warm_loads`, by pair key) as warm starts.
pub(super) fn collect_candidates(
    candidates: &mut Vec<ContactPair>,
    warm_loads: &[(u64, f64)],
    settings: &AdaptiveSettings,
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
pub(super) fn solve(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    s: &AdaptiveSettings,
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

// Checkpoints: what one adaptive step leaves for the next (the warm loads, the carried
// Leimkuhler-Matthews draws, the predicted step, the counters, the pairs near contact, the
// overlap the guard reads, the deal between threads, the load solvers' kept structures and
// factorisations); the rest is scratch of one step.
impl AdaptiveStepper {
    /// Whether a load solve holds a kept factorisation, which the next step's bits depend on
    /// (saved in checkpoints with the rest of the solvers' state).
    pub fn holds_kept_factorisation(&self) -> bool {
        self.loads.keeps_factorisations() || self.stiff.keeps_factorisations()
    }

    /// How many captured landings the inertial path records as still ringing (0 on the other
    /// paths): their energies set the sampled bond states (`super::ringing`), so a checkpoint
    /// carries them.
    pub fn ringing_landings(&self) -> usize {
        self.inertia.landings.len()
    }
}

impl crate::checkpoint::SavedState for AdaptiveStepper {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.section("adaptive");
        w.usize(self.warm_loads.len());
        for &(key, load) in &self.warm_loads {
            w.u64(key);
            w.f64(load);
        }
        w.vec3s(&self.carried_normals);
        w.f64(self.predicted_step_s);
        let s = self.last;
        w.f64(s.dt_s);
        w.u64s(&[
            s.total_steps,
            s.total_sweeps,
            s.total_halvings,
            s.total_unconverged,
        ]);
        self.near_contact.save_state(w)?;
        w.bool(self.overlap_after_step.is_some());
        let (overlap_m, particle) = self.overlap_after_step.unwrap_or((0.0, 0));
        w.f64(overlap_m);
        w.usize(particle);
        self.loads.save_state(w)?;
        self.stiff.save_state(w)?;
        self.inertia.save_ringing(w);
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        r.section("adaptive")?;
        let n = r.usize()?;
        if n.saturating_mul(16) > r.remaining() {
            return Err(crate::checkpoint::StateError::Truncated(format!(
                "{n} warm loads"
            )));
        }
        self.warm_loads = (0..n)
            .map(|_| Ok((r.u64()?, r.f64()?)))
            .collect::<Result<_, crate::checkpoint::StateError>>()?;
        self.carried_normals = r.vec3s()?;
        self.predicted_step_s = r.f64()?;
        let dt_s = r.f64()?;
        let totals = r.u64s()?;
        let [total_steps, total_sweeps, total_halvings, total_unconverged] = totals[..] else {
            return Err(crate::checkpoint::StateError::Corrupt(
                "the adaptive counters".into(),
            ));
        };
        self.last = AdaptiveStats {
            dt_s,
            total_steps,
            total_sweeps,
            total_halvings,
            total_unconverged,
        };
        self.near_contact.load_state(r)?;
        let some = r.bool()?;
        let overlap = (r.f64()?, r.usize()?);
        self.overlap_after_step = some.then_some(overlap);
        self.loads.load_state(r)?;
        self.stiff.load_state(r)?;
        self.inertia.load_ringing(r)
    }
}
