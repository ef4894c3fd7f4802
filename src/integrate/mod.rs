//! Time integration of eq. 1, the automatic time step and the stability guard.
//!
//! Every scheme is split in two halves around the force pass (HOOMD-blue's two-step shape):
//! [`Integrator::before_forces`] moves the particles using the forces of the current positions,
//! the caller then wraps positions, updates neighbours and recomputes forces, and
//! [`Integrator::after_forces`] finishes the step with the new forces.
//!
//! * `euler`: symplectic Euler, `v += dt/m (F + F_drag(v) + F_B)`, `x += dt v`, with the eq. 4
//!   Brownian force of variance `2 kT gamma / dt` held over the step. Stable for `dt < 2 tau_p`
//!   (drag) and `dt < 2/omega` (contact).
//! * `langevin`: BAOAB (Leimkuhler & Matthews 2013): half kick, half drift, the exact
//!   Ornstein-Uhlenbeck step `v = c1 v + sqrt((1 - c1^2) kT/m) xi` with `c1 = exp(-gamma dt/m)`,
//!   half drift, forces, half kick. Drag is integrated exactly (no `2 tau_p` limit).
//! * `overdamped`: Euler-Maruyama Brownian dynamics, `x += dt F/gamma + sqrt(2 kT dt/gamma) xi`.
//! * `hard-sphere` and `overdamped-implicit`: Euler-Maruyama with hard-sphere contact loads (or
//!   the stiff pair law solved implicitly) and an adaptive step, in [`adaptive`]: one step before
//!   the force pass, no second half.
//!
//! The simulation holds one of the two steppers ([`crate::simulation`]): a fixed-step
//! [`Integrator`] or an [`adaptive::AdaptiveStepper`].

pub mod adaptive;
pub mod contact_loads;
pub mod guard;
mod load_groups;
pub mod stiff_pairs;
pub mod timestep;

use crate::forces::brownian::{NoiseSource, force_std_n};
use crate::model::{IntegratorKind, Particles};
use glam::DVec3;

/// The fixed-step schemes: two halves around the force pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FixedScheme {
    Euler,
    Langevin,
    Overdamped,
}

/// Per-step coefficients of a fixed-step integrator, precomputed from the species and the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integrator {
    scheme: FixedScheme,
    dt_s: f64,
    inv_mass: f64,
    friction: f64,
    /// Euler: std of the eq. 4 force; Langevin: OU velocity noise std; overdamped: displacement std.
    noise_std: f64,
    /// Langevin: exp(-gamma dt / m).
    ou_decay: f64,
}

/// The physical inputs an integrator needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegratorInputs {
    /// Scheme.
    pub kind: IntegratorKind,
    /// Time step, s.
    pub dt_s: f64,
    /// Particle mass, kg.
    pub mass_kg: f64,
    /// Stokes friction gamma, kg/s (0 when drag is off).
    pub friction_kg_per_s: f64,
    /// kT, J (0 when the Brownian force is off).
    pub thermal_energy_j: f64,
}

impl Integrator {
    /// Precomputes the coefficients of `euler`, `langevin` or `overdamped`.
    ///
    /// # Panics
    /// For the adaptive kinds (their stepper is [`adaptive::AdaptiveStepper`]) and for `auto`,
    /// which is resolved before ([`crate::model::Parameters::integrator_in_use`]).
    pub fn new(inp: IntegratorInputs) -> Self {
        let IntegratorInputs {
            kind,
            dt_s,
            mass_kg,
            friction_kg_per_s: gamma,
            thermal_energy_j: kt,
        } = inp;
        let scheme = match kind {
            IntegratorKind::Euler => FixedScheme::Euler,
            IntegratorKind::Langevin => FixedScheme::Langevin,
            IntegratorKind::Overdamped => FixedScheme::Overdamped,
            IntegratorKind::HardSphere
            | IntegratorKind::OverdampedImplicit
            | IntegratorKind::InertialHardSphere
            | IntegratorKind::InertialImplicit
            | IntegratorKind::Auto => {
                panic!("`{}` has no fixed-step integrator", kind.name())
            }
        };
        let ou_decay = (-gamma * dt_s / mass_kg).exp();
        let noise_std = match scheme {
            FixedScheme::Euler if gamma > 0.0 && kt > 0.0 => force_std_n(kt, gamma, dt_s),
            FixedScheme::Langevin => ((1.0 - ou_decay * ou_decay) * kt / mass_kg).sqrt(),
            FixedScheme::Overdamped if gamma > 0.0 => (2.0 * kt * dt_s / gamma).sqrt(),
            _ => 0.0,
        };
        Self {
            scheme,
            dt_s,
            inv_mass: 1.0 / mass_kg,
            friction: gamma,
            noise_std,
            ou_decay,
        }
    }

    /// The time step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// First half of a step, using `force_n` at the current positions. Positions may leave the
    /// box; the caller wraps them.
    pub fn before_forces(&self, state: &mut Particles, force_n: &[DVec3], noise: &mut NoiseSource) {
        let dt = self.dt_s;
        let noisy = self.noise_std > 0.0;
        let x = &mut state.position_m;
        let v = &mut state.velocity_m_per_s;
        match self.scheme {
            FixedScheme::Euler => {
                for i in 0..x.len() {
                    let mut f = force_n[i] - self.friction * v[i];
                    if noisy {
                        f += self.noise_std * noise.standard_normal();
                    }
                    v[i] += dt * self.inv_mass * f;
                    x[i] += dt * v[i];
                }
            }
            FixedScheme::Langevin => {
                let half = 0.5 * dt;
                for i in 0..x.len() {
                    let mut vi = v[i] + half * self.inv_mass * force_n[i];
                    x[i] += half * vi;
                    vi *= self.ou_decay;
                    if noisy {
                        vi += self.noise_std * noise.standard_normal();
                    }
                    x[i] += half * vi;
                    v[i] = vi;
                }
            }
            FixedScheme::Overdamped => {
                let mobility_dt = dt / self.friction;
                for i in 0..x.len() {
                    let mut dx = mobility_dt * force_n[i];
                    if noisy {
                        dx += self.noise_std * noise.standard_normal();
                    }
                    x[i] += dx;
                    v[i] = dx / dt;
                }
            }
        }
    }

    /// Second half of a step, with `force_n` at the new positions.
    pub fn after_forces(&self, state: &mut Particles, force_n: &[DVec3]) {
        if self.scheme == FixedScheme::Langevin {
            let half = 0.5 * self.dt_s * self.inv_mass;
            for (v, f) in state.velocity_m_per_s.iter_mut().zip(force_n) {
                *v += half * *f;
            }
        }
    }
}
