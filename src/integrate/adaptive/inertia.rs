//! The inertial adaptive step (`inertial-hard-sphere`, `inertial-implicit`): Langevin dynamics
//! with inertia, an adaptive step not held to the Hertz period, and the contact loads (or the
//! stiff pair law) solved as on the overdamped adaptive paths (`docs/model.md`, "12.
//! Integrators").
//!
//! **The free step.** A particle of mass `m` and friction `gamma` (`tau = m / gamma`) under a
//! force `F` held over the step `dt` (`h = dt / tau`, `c = exp(-h)`, `a = 1 - c`) moves exactly
//! as
//!
//! ```text
//! v1 = c v0 + a F / gamma + n_v
//! x1 = x0 + tau a v0 + tau (h - a) F / gamma + n_x
//! ```
//!
//! with the bivariate Ornstein-Uhlenbeck noise pair per component (`kT / m` = 1 below):
//! `Var n_v = a (2 - a)`, `Var n_x = tau^2 (2h - 3 + 4c - c^2)`, `Cov = tau a^2`, drawn from two
//! standard normals per component. For `dt >> tau` this is overdamped Brownian dynamics
//! (Euler-Maruyama) exactly; for `dt << tau` ballistic motion with drag.
//!
//! **The loads.** The displacement is affine in `F` with the scalar mobility
//! `mu_eff = tau (h - a) / (gamma dt)` per unit step, so the load solve of the overdamped path
//! applies unchanged with `mobility = mu_eff` and the free part `tau a v0 + n_x` folded in as the
//! equivalent force `gamma (tau a v0 + n_x) / (tau (h - a))`: the hard contacts ask
//! `u_b >= -g_b / dt` on the step's displacement, the implicit pairs `lambda_b = f(g_b + dt u_b)`
//! (`super::super::stiff_pairs`). The loads are held over the step as the forces are, so the
//! end velocity `v1 = c v0 + a (F + lambda) / gamma + n_v` belongs to the displacement the solve
//! found: a particle pressed into a contact by a steady force (a chain member, whose load
//! balances the pull) ends the step at rest there. (Loads taken as impulses at the start of the
//! step would leave such a particle a speed of about `(h / 2) F / gamma` into its contact on
//! every step, which would set the step through the drift limit; `docs/model.md` §12.)
//!
//! **Restitution.** Then every pair the loads hold gets its normal relative speed set by
//! Newton's law, one pass over the pairs (in a chain the next step's loads take what is left),
//! in either direction (the held load of a landing turns its approach into a separation of
//! about the same speed):
//! a pair that started the step approaching faster than the capture speed leaves at
//! `e |u0|` (`e` = [`FAITHFUL_RESTITUTION`]: the undamped Hertz collision lasts ~1e-7 s, far
//! below `tau`, and is elastic on the faithful path), any other held pair ends the step at rest
//! along its normal (a bond, whose thermal state the analysis draws). The capture speed is that
//! of a rebound, against twice the contact pull `F_ht`, within a tenth of the drift limit:
//! `u_c = sqrt(0.4 F_ht max_drift / m)` (0.073 m/s for 40-C40).
//!
//! **The step** is the overdamped path's: the longest is the Brownian limit
//! (`hard_sphere_max_noise_dp`), shortened so that no particle's deterministic displacement
//! (its inertial part `tau a v0` included, the noise `n_x` and the loads of landing pairs left
//! out) exceeds the drift limit `hard_sphere_max_drift_dp`; a step is predicted from the last
//! one's drift and solved again once at the limit when the drift passes it by half. Because the
//! free flight `tau a v0` stops growing with the step at `tau v0`, the step is also capped where
//! the fastest start velocity alone would reach the drift limit, `a <= max_drift / (tau v_max)`. The
//! velocity of a ballistic approach is thereby resolved to a hundredth of a diameter, and a step
//! longer than `tau` happens only where the drift is slow, where holding the force over the step
//! is accurate whatever `dt / tau`.
//!
//! **State.** The velocities are the particles' own (`Particles::velocity_m_per_s`); between
//! steps the stepper keeps, as on the overdamped paths, the warm-start loads and the predicted
//! step. Units: SI.

use super::AdaptiveStats;
use super::ringing::{RINGING_MIN_KT, RingingOrbit};
use super::stepper::{AdaptiveStepper, collect_candidates};
use crate::forces::brownian::NoiseSource;
use crate::model::PeriodicBox;
use crate::neighbours::{NeighbourList, pair_key};
use glam::DVec3;

/// What the inertial step needs beyond the overdamped settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaSettings {
    /// Particle mass, kg.
    pub mass_kg: f64,
    /// Newton's restitution of a collision faster than `capture_speed_m_per_s`: the undamped
    /// Hertz collision of the faithful path (duration ~1e-7 s, far below tau) is elastic.
    pub restitution: f64,
    /// A pair that lands slower than this is captured (restitution 0), m/s: its rebound
    /// against twice the contact pull `F_ht`, `u^2 m / (4 F_ht)`, would stay within a tenth of
    /// the drift limit.
    pub capture_speed_m_per_s: f64,
    /// The ringing orbit of a bond, from which the analysis draws the state of a bond whose
    /// relative motion (or captured landing) carries far more than `kT` (`super::ringing`).
    pub orbit: RingingOrbit,
}

/// The restitution of the shipped inertial cases' collisions on the faithful path: 1.00-1.07 at
/// approach speeds of 0.8-1.0 m/s (40-C40, `tests/inertial.rs`).
pub const FAITHFUL_RESTITUTION: f64 = 1.0;

/// Scratch space of the inertial step, kept between steps to reuse its allocations, and the
/// record of captured landings still ringing with the stepper's clock (state: saved in
/// checkpoints, [`InertiaScratch::save_ringing`]).
#[derive(Clone, Debug, Default)]
pub(super) struct InertiaScratch {
    /// This step's standard normals of the velocity noise.
    xi_v: Vec<DVec3>,
    /// This step's standard normals of the position noise (independent of `xi_v`).
    xi_x: Vec<DVec3>,
    /// The equivalent force of the deterministic part of the step (dipoles and `tau a v0`), N.
    deterministic_force: Vec<DVec3>,
    /// The net load on each particle, N.
    load_force: Vec<DVec3>,
    /// The normal relative speed of each candidate at the start of the step, m/s.
    start_speed: Vec<f64>,
    /// The time the stepper has advanced, s.
    pub(super) elapsed_s: f64,
    /// Captured landings still ringing, by pair key: the relative kinetic energy at capture, J, and
    /// the time of capture, s (`super::ringing`, "Decay").
    pub(super) landings: std::collections::HashMap<u64, (f64, f64)>,
}

impl InertiaScratch {
    /// Writes the stepper's clock and the ringing landings, in the order of their pair keys so
    /// the bytes do not depend on the map's order.
    pub(super) fn save_ringing(&self, w: &mut crate::checkpoint::StateWriter) {
        w.section("ringing landings");
        w.f64(self.elapsed_s);
        let mut landings: Vec<(u64, (f64, f64))> =
            self.landings.iter().map(|(&k, &v)| (k, v)).collect();
        landings.sort_unstable_by_key(|&(k, _)| k);
        w.usize(landings.len());
        for (key, (energy_j, captured_s)) in landings {
            w.u64(key);
            w.f64(energy_j);
            w.f64(captured_s);
        }
    }

    /// Reads what [`Self::save_ringing`] wrote.
    pub(super) fn load_ringing(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        r.section("ringing landings")?;
        self.elapsed_s = r.f64()?;
        let n = r.usize()?;
        if n.saturating_mul(24) > r.remaining() {
            return Err(crate::checkpoint::StateError::Truncated(format!(
                "{n} ringing landings"
            )));
        }
        self.landings = (0..n)
            .map(|_| Ok((r.u64()?, (r.f64()?, r.f64()?))))
            .collect::<Result<_, crate::checkpoint::StateError>>()?;
        Ok(())
    }
}

/// The exact coefficients of one Langevin step of length `dt` with the force held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LangevinStep {
    /// `c = exp(-dt / tau)`.
    pub decay: f64,
    /// `a = 1 - c`.
    pub one_minus_decay: f64,
    /// `tau a`, s: the displacement per unit start velocity.
    pub inertial_s: f64,
    /// `tau (h - a)`, s: the displacement per unit `F / gamma`.
    pub drift_s: f64,
    /// Std of the velocity noise per component, m/s.
    pub velocity_std: f64,
    /// The position noise per component: its regression on the velocity draw, s (`Cov / Var
    /// n_v`), and the std of what is left, m.
    pub position_on_velocity_s: f64,
    /// Std of the position noise left after its regression on the velocity draw, m.
    pub position_residual_std: f64,
}

/// `sum_{k >= first} coefficient(k) h^k / k!` to round-off, for `h < 0.5`.
fn series(h: f64, first: i32, coefficient: impl Fn(i32) -> f64) -> f64 {
    let mut term = 1.0;
    for k in 1..first {
        term *= h / f64::from(k);
    }
    let mut sum = 0.0;
    for k in first..first + 40 {
        term *= h / f64::from(k);
        let add = coefficient(k) * term;
        sum += add;
        if add.abs() <= 1e-18 * sum.abs() {
            break;
        }
    }
    sum
}

impl LangevinStep {
    /// The step `dt_s` for momentum time `tau_s` and thermal speed squared `kt_per_m` = kT/m
    /// (m^2/s^2; 0: no noise).
    pub fn new(dt_s: f64, tau_s: f64, kt_per_m: f64) -> Self {
        let h = dt_s / tau_s;
        let a = -(-h).exp_m1();
        let c = 1.0 - a;
        let small = h < 0.25;
        // h - a = sum_{k>=2} (-h)^k / k!, and 2h - 3 + 4c - c^2 = sum_{k>=3} (4(-1)^k - (-2)^k)
        // h^k / k!: both cancel to round-off at small h when taken directly.
        let h_minus_a = if small {
            series(h, 2, |k| if k % 2 == 0 { 1.0 } else { -1.0 })
        } else {
            h - a
        };
        let bracket = if small {
            series(h, 3, |k| {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                sign * (4.0 - 2f64.powi(k))
            })
        } else {
            2.0 * h - 3.0 + 4.0 * c - c * c
        };
        let var_v = kt_per_m * a * (2.0 - a);
        let var_x = kt_per_m * tau_s * tau_s * bracket;
        let cov = kt_per_m * tau_s * a * a;
        let (position_on_velocity_s, residual) = if var_v > 0.0 {
            // Var n_x - Cov^2 / Var n_v = kT/m tau^2 (bracket - a^3 / (2 - a)).
            let on_v = cov / var_v;
            let left = kt_per_m * tau_s * tau_s * (bracket - a * a * a / (2.0 - a));
            (on_v, left.max(0.0))
        } else {
            (0.0, var_x.max(0.0))
        };
        Self {
            decay: c,
            one_minus_decay: a,
            inertial_s: tau_s * a,
            drift_s: tau_s * h_minus_a,
            velocity_std: var_v.sqrt(),
            position_on_velocity_s,
            position_residual_std: residual.sqrt(),
        }
    }

    /// The position noise of standard normals `xi_v` (shared with the velocity noise) and `xi_x`.
    fn position_noise(&self, xi_v: DVec3, xi_x: DVec3) -> DVec3 {
        self.position_on_velocity_s * self.velocity_std * xi_v + self.position_residual_std * xi_x
    }
}

impl AdaptiveStepper {
    /// True when this stepper carries velocities (`inertial-hard-sphere`, `inertial-implicit`):
    /// advance it with [`Self::advance_inertial`].
    pub fn is_inertial(&self) -> bool {
        self.settings.inertia.is_some()
    }

    /// Advances positions and velocities by one inertial adaptive step no longer than
    /// `horizon_s` (> 0) and returns it; otherwise as [`Self::advance`].
    ///
    /// # Panics
    /// When the stepper has no inertia settings ([`Self::is_inertial`]).
    #[allow(clippy::too_many_arguments)]
    pub fn advance_inertial(
        &mut self,
        position_m: &mut [DVec3],
        velocity_m_per_s: &mut [DVec3],
        force_n: &[DVec3],
        bx: &PeriodicBox,
        neighbours: &NeighbourList,
        noise: &mut NoiseSource,
        horizon_s: f64,
    ) -> AdaptiveStats {
        let s = self.settings;
        let inertia = s.inertia.expect("an inertial stepper");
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
        let n = force_n.len();
        let noisy = s.thermal_energy_j > 0.0;
        let scratch = &mut self.inertia;
        scratch.xi_v.clear();
        scratch.xi_x.clear();
        if noisy {
            for _ in 0..n {
                scratch.xi_v.push(noise.standard_normal());
                scratch.xi_x.push(noise.standard_normal());
            }
        }
        let tau = inertia.mass_kg / s.friction_kg_per_s;
        let kt_per_m = s.thermal_energy_j / inertia.mass_kg;
        // The free flight `tau a v0` grows with the step only up to `tau v0`, so the drift speed a
        // long step's solve finds (its displacement over dt) does not bound it: the step is
        // capped where the fastest start velocity alone would move its particle by the drift
        // limit, `a = max_drift / (tau v_max)` (no cap when `tau v_max` is within the limit).
        let v0_max = velocity_m_per_s
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0f64, f64::max)
            .sqrt();
        let reach = s.max_drift_m / (tau * v0_max);
        let by_flight = if reach < 1.0 {
            -tau * (-reach).ln_1p()
        } else {
            f64::INFINITY
        };
        let dt0 = dt0.min(by_flight);
        let mut dt = dt0.min(self.predicted_step_s);
        let mut sweeps = 0;
        let mut halvings = 0;
        let mut step = LangevinStep::new(dt, tau, kt_per_m);
        for attempt in 0..2 {
            let (more, shortened, took) =
                self.solve_inertial_shortening(force_n, velocity_m_per_s, dt, tau, kt_per_m);
            sweeps += more;
            halvings += took;
            dt = shortened;
            step = LangevinStep::new(dt, tau, kt_per_m);
            let mobility = step.drift_s / (s.friction_kg_per_s * dt);
            let deterministic = std::mem::take(&mut self.inertia.deterministic_force);
            let v_max = self.largest_unheld_speed(&deterministic, mobility, dt, true);
            self.inertia.deterministic_force = deterministic;
            let by_drift = self.predict_next_step(v_max, dt, halvings);
            if attempt == 1 || dt <= super::PREDICTED_DRIFT_OVERSHOOT * by_drift {
                break;
            }
            dt = dt0.min(by_drift);
        }
        self.keep_warm_loads();
        self.inertia.elapsed_s += dt;
        self.finish_velocities(velocity_m_per_s, force_n, &step);
        self.take_step(position_m, bx, dt, sweeps, halvings)
    }

    /// The end velocities `c v0 + a (F + lambda) / gamma + n_v` of the step just solved, the
    /// loads held over the step as the forces are, then each held pair's normal relative speed
    /// set by the restitution law.
    fn finish_velocities(
        &mut self,
        velocity_m_per_s: &mut [DVec3],
        force_n: &[DVec3],
        step: &LangevinStep,
    ) {
        let s = self.settings;
        let inertia = s.inertia.expect("an inertial stepper");
        let scratch = &mut self.inertia;
        scratch.start_speed.clear();
        scratch.start_speed.extend(self.candidates.iter().map(|c| {
            c.normal
                .dot(velocity_m_per_s[c.j as usize] - velocity_m_per_s[c.i as usize])
        }));
        scratch.load_force.clear();
        scratch.load_force.resize(force_n.len(), DVec3::ZERO);
        for c in &self.candidates {
            let f = c.normal * c.load_n;
            scratch.load_force[c.j as usize] += f;
            scratch.load_force[c.i as usize] -= f;
        }
        let per_force = step.one_minus_decay / s.friction_kg_per_s;
        for (k, v) in velocity_m_per_s.iter_mut().enumerate() {
            let mut v1 = step.decay * *v + per_force * (force_n[k] + scratch.load_force[k]);
            if let Some(xi) = scratch.xi_v.get(k) {
                v1 += step.velocity_std * *xi;
            }
            *v = v1;
        }
        // A pair the loads hold ends the step at rest along its normal (one pass over the pairs:
        // in a chain the next step's loads take what is left); a pair that arrived faster than
        // the capture speed leaves at its restitution times the arrival speed. The held load
        // turns a landing's approach into a separation of about the same speed, so the law
        // sets the normal speed both ways.
        // A captured landing keeps its energy for the analysis, decaying (`super::ringing`).
        let now = scratch.elapsed_s;
        let ringing_j = RINGING_MIN_KT * s.thermal_energy_j;
        let decay_s = 1.5 * inertia.mass_kg / s.friction_kg_per_s;
        scratch
            .landings
            .retain(|_, (e, t0)| *e * (-(now - *t0) / decay_s).exp() > ringing_j);
        for (c, &u0) in self.candidates.iter().zip(&scratch.start_speed) {
            if c.load_n <= 0.0 {
                continue;
            }
            let (i, j) = (c.i as usize, c.j as usize);
            let u1 = c.normal.dot(velocity_m_per_s[j] - velocity_m_per_s[i]);
            let target = if -u0 > inertia.capture_speed_m_per_s {
                -inertia.restitution * u0
            } else {
                let energy = 0.5 * inertia.orbit.reduced_mass_kg * u0 * u0;
                // A landing: the pair started the step apart (a held bond's gap is 0).
                if c.gap_m > 0.0 && u0 < 0.0 && energy > ringing_j {
                    let kept = scratch
                        .landings
                        .entry(pair_key(c.i, c.j))
                        .or_insert((0.0, now));
                    if energy > kept.0 * (-(now - kept.1) / decay_s).exp() {
                        *kept = (energy, now);
                    }
                }
                0.0
            };
            let dv = c.normal * (0.5 * (target - u1));
            velocity_m_per_s[j] += dv;
            velocity_m_per_s[i] -= dv;
        }
    }

    /// The loads of the inertial step `dt` (see [`Self::solve_halving`] for the halvings of
    /// an unconverged implicit solve): the forces with the free motion folded in as the
    /// equivalent force `gamma (tau a v0 + n_x) / (tau (h - a))` at mobility
    /// `tau (h - a) / (gamma dt)`. Leaves the deterministic equivalent force (without `n_x`) in
    /// the scratch. Returns the sweeps or iterations, the step solved and the halvings.
    fn solve_inertial_shortening(
        &mut self,
        force_n: &[DVec3],
        velocity_m_per_s: &[DVec3],
        dt: f64,
        tau: f64,
        kt_per_m: f64,
    ) -> (u32, f64, u32) {
        let gamma = self.settings.friction_kg_per_s;
        self.solve_halving(dt, |stepper, dt| {
            let step = LangevinStep::new(dt, tau, kt_per_m);
            let per_displacement = gamma / step.drift_s;
            let mobility = step.drift_s / (gamma * dt);
            let scratch = &mut stepper.inertia;
            scratch.deterministic_force.clear();
            scratch.deterministic_force.extend(
                force_n
                    .iter()
                    .zip(velocity_m_per_s)
                    .map(|(f, v)| *f + *v * (step.inertial_s * per_displacement)),
            );
            stepper.noisy_force.clear();
            if scratch.xi_v.is_empty() {
                stepper
                    .noisy_force
                    .extend_from_slice(&scratch.deterministic_force);
            } else {
                stepper.noisy_force.extend(
                    scratch
                        .deterministic_force
                        .iter()
                        .zip(scratch.xi_v.iter().zip(&scratch.xi_x))
                        .map(|(f, (xv, xx))| *f + step.position_noise(*xv, *xx) * per_displacement),
                );
            }
            let forces = std::mem::take(&mut stepper.noisy_force);
            let converged = stepper.solve_loads(&forces, mobility, dt);
            stepper.noisy_force = forces;
            converged
        })
    }
}

#[cfg(test)]
mod tests {
    use super::LangevinStep;

    /// The closed forms, where they do not cancel (h >= 0.25), against the series below.
    #[test]
    fn the_series_continue_the_closed_forms() {
        let at = |h: f64| LangevinStep::new(h, 1.0, 1.0);
        for h in [0.2499, 0.25] {
            let s = at(h);
            let a = s.one_minus_decay;
            let direct_drift = h - a;
            let direct_bracket = 2.0 * h - 3.0 + 4.0 * (1.0 - a) - (1.0 - a) * (1.0 - a);
            assert!((s.drift_s / direct_drift - 1.0).abs() < 1e-12, "h {h}");
            let var_x = s.position_residual_std.powi(2)
                + (s.position_on_velocity_s * s.velocity_std).powi(2);
            assert!((var_x / direct_bracket - 1.0).abs() < 1e-10, "h {h}");
        }
    }

    /// Small steps: ballistic (`x = v0 dt + F dt^2 / 2m`, position variance `2/3 kT/m dt^3/tau`);
    /// long steps: overdamped (`x = F dt / gamma`, variance `2 D dt`).
    #[test]
    fn the_step_has_its_ballistic_and_overdamped_limits() {
        let tau = 1.0;
        let s = LangevinStep::new(1e-6, tau, 1.0);
        assert!((s.inertial_s / 1e-6 - 1.0).abs() < 1e-6);
        assert!((s.drift_s / 5e-13 - 1.0).abs() < 1e-6);
        let var_x =
            s.position_residual_std.powi(2) + (s.position_on_velocity_s * s.velocity_std).powi(2);
        assert!((var_x / (2.0 / 3.0 * 1e-18) - 1.0).abs() < 1e-5, "{var_x}");
        let long = LangevinStep::new(1e3, tau, 1.0);
        assert!((long.drift_s / 999.0 - 1.0).abs() < 1e-12);
        let var_x = long.position_residual_std.powi(2)
            + (long.position_on_velocity_s * long.velocity_std).powi(2);
        assert!((var_x / (2.0 * 1e3 - 3.0) - 1.0).abs() < 1e-12);
        assert!(long.decay < 1e-300);
    }
}
