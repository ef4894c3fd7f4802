//! The state of a ringing bond on the inertial path: a pair that landed, or still moves along
//! its line of centres, with an energy far above `kT`.
//!
//! **Physics.** Along its line of centres a bond pulled together by its load `F` (N) moves in
//! the well of signed separation `s` (gap > 0, minus the overlap `delta` < 0)
//!
//! ```text
//! U(s) = F s                                  s >= 0 (open: not a contact)
//! U(s) = -F delta + (2/5) k delta^(5/2)       s = -delta < 0, F_Hertz = k delta^(3/2)
//! ```
//!
//! with the reduced mass `mu = m / 2`. The 70 GPa contact is nearly elastic (a 40-C40 collision
//! lasts ~1e-7 s against a momentum time `tau` ~ 7e-6 s), so a pair with relative energy
//! `E = mu u^2 / 2 + U(s)` far above `kT` keeps bouncing in this well: on the faithful path
//! the bounce trains of a landing last about ten `tau`, and particles in the middle of a chain
//! rattle between their two neighbours with gaps of nanometres at 0.02-0.3 m/s. Its orbit spends
//! `t_open = 2 sqrt(2 mu E) / F` per period in flight on the open side (for `E > 0`) and
//! `t_overlap = 2 int dδ / sqrt(2 (E - U) / mu)` between the turning points of the Hertz side,
//! so at a time unrelated to its phase it is open with probability
//! `t_open / (t_open + t_overlap)`, at a gap (or overlap) drawn uniformly in time along the
//! orbit. The inertial path resolves such orbits only at its adaptive step (a few 1e-7 s, the
//! orbit's own period or longer), so the analysis draws the state of a ringing bond from its
//! orbit, as it draws a resting bond's from the Boltzmann weight (`docs/model.md` §14).
//!
//! **Decay.** Drag on both particles dissipates `2 KE / tau` of the relative motion; in flight
//! (a parabola in `U = F s`) the kinetic energy averages `E / 3`, so the orbit's energy decays
//! as `exp(-2 t / (3 tau))`. A landing the inertial step captures (a relative speed below its
//! capture speed, set to rest along the normal) keeps its landing energy in this decaying form
//! for the analysis, since the dynamics no longer carries it.
//!
//! Units: SI.

use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::neighbours::pair_key;
use glam::DVec3;
use rand::Rng;

/// Gauss-Chebyshev nodes of the overlap-time quadrature.
const QUAD_NODES: usize = 48;

/// A bond's orbit is drawn from instead of the Boltzmann weight above this many `kT`.
pub const RINGING_MIN_KT: f64 = 10.0;

/// The ringing orbit of a Hertz bond of one species pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingingOrbit {
    /// Hertz prefactor k (`F = k delta^(3/2)`), N/m^(3/2).
    pub hertz_prefactor: f64,
    /// Reduced mass of the pair, kg.
    pub reduced_mass_kg: f64,
}

/// The turning points of the Hertz side of an orbit and its time there.
#[derive(Clone, Copy, Debug)]
struct OverlapSide {
    /// Smallest overlap of the orbit, m (0 when it opens).
    lo_m: f64,
    /// Largest overlap, m.
    hi_m: f64,
}

impl RingingOrbit {
    /// The potential on the overlap side at overlap `delta` (m) under load `load_n`, J.
    fn overlap_energy_j(&self, load_n: f64, delta_m: f64) -> f64 {
        -load_n * delta_m + 0.4 * self.hertz_prefactor * delta_m * delta_m.sqrt() * delta_m
    }

    /// The overlap at the bottom of the well, `(F / k)^(2/3)`, m.
    pub fn balance_overlap_m(&self, load_n: f64) -> f64 {
        (load_n / self.hertz_prefactor).powf(2.0 / 3.0)
    }

    /// The energy at the bottom of the well, `-(3/5) F delta_F`, J.
    pub fn well_bottom_j(&self, load_n: f64) -> f64 {
        -0.6 * load_n * self.balance_overlap_m(load_n)
    }

    /// Bisection for the overlap in `[a, b]` where the overlap energy crosses `energy_j`.
    fn crossing_m(&self, load_n: f64, energy_j: f64, mut a: f64, mut b: f64) -> f64 {
        let above_at_a = self.overlap_energy_j(load_n, a) > energy_j;
        for _ in 0..80 {
            let m = 0.5 * (a + b);
            if (self.overlap_energy_j(load_n, m) > energy_j) == above_at_a {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    /// The turning points of the Hertz side at energy `energy_j` (None below the bottom).
    fn overlap_side(&self, load_n: f64, energy_j: f64) -> Option<OverlapSide> {
        let bottom = self.balance_overlap_m(load_n);
        if energy_j <= self.well_bottom_j(load_n) {
            return None;
        }
        let mut top = 2.0 * bottom.max(1e-30);
        while self.overlap_energy_j(load_n, top) <= energy_j {
            top *= 2.0;
        }
        let hi_m = self.crossing_m(load_n, energy_j, bottom, top);
        let lo_m = if energy_j >= 0.0 {
            0.0
        } else {
            self.crossing_m(load_n, energy_j, 0.0, bottom)
        };
        Some(OverlapSide { lo_m, hi_m })
    }

    /// `sqrt((delta - lo)(hi - delta)) / v(delta)` at the Gauss-Chebyshev node `k`, and the node.
    fn weighted_inverse_speed(
        &self,
        load_n: f64,
        energy_j: f64,
        side: OverlapSide,
        k: usize,
    ) -> (f64, f64) {
        let c = 0.5 * (side.lo_m + side.hi_m);
        let w = 0.5 * (side.hi_m - side.lo_m);
        let delta =
            c + w * ((2 * k + 1) as f64 * std::f64::consts::PI / (2 * QUAD_NODES) as f64).cos();
        let kinetic = (energy_j - self.overlap_energy_j(load_n, delta)).max(1e-300);
        let speed = (2.0 * kinetic / self.reduced_mass_kg).sqrt();
        (
            ((delta - side.lo_m) * (side.hi_m - delta)).max(0.0).sqrt() / speed,
            delta,
        )
    }

    /// Time per period on the overlap side, s.
    pub fn overlap_time_s(&self, load_n: f64, energy_j: f64) -> f64 {
        let Some(side) = self.overlap_side(load_n, energy_j) else {
            return 0.0;
        };
        let sum: f64 = (0..QUAD_NODES)
            .map(|k| self.weighted_inverse_speed(load_n, energy_j, side, k).0)
            .sum();
        2.0 * std::f64::consts::PI / QUAD_NODES as f64 * sum
    }

    /// Time per period in flight on the open side, `2 sqrt(2 mu E) / F`, s (0 for `E <= 0`).
    pub fn open_time_s(&self, load_n: f64, energy_j: f64) -> f64 {
        if energy_j <= 0.0 {
            return 0.0;
        }
        2.0 * (2.0 * self.reduced_mass_kg * energy_j).sqrt() / load_n
    }

    /// The probability that the orbit is open at a time unrelated to its phase.
    pub fn open_fraction(&self, load_n: f64, energy_j: f64) -> f64 {
        let open = self.open_time_s(load_n, energy_j);
        let total = open + self.overlap_time_s(load_n, energy_j);
        if total > 0.0 { open / total } else { 0.0 }
    }

    /// A signed separation (gap > 0, minus the overlap), m, drawn uniformly in time along the
    /// orbit of energy `energy_j` under load `load_n`; None below the well's bottom.
    pub fn sample_separation_m(
        &self,
        load_n: f64,
        energy_j: f64,
        rng: &mut impl Rng,
    ) -> Option<f64> {
        let side = self.overlap_side(load_n, energy_j)?;
        if rng.random::<f64>() < self.open_fraction(load_n, energy_j) {
            // A flight s(t) = u t - (F / 2 mu) t^2, the time uniform over it.
            let speed = (2.0 * energy_j / self.reduced_mass_kg).sqrt();
            let t = rng.random::<f64>() * self.open_time_s(load_n, energy_j);
            return Some((speed * t - 0.5 * load_n / self.reduced_mass_kg * t * t).max(0.0));
        }
        // Uniform in time on the Hertz side: the arcsine proposal between the turning points,
        // accepted with the ratio of the time density to it (bounded by its largest value at
        // the quadrature nodes, with margin).
        let bound = 1.1
            * (0..QUAD_NODES)
                .map(|k| self.weighted_inverse_speed(load_n, energy_j, side, k).0)
                .fold(0.0f64, f64::max);
        let c = 0.5 * (side.lo_m + side.hi_m);
        let w = 0.5 * (side.hi_m - side.lo_m);
        let mut delta = c;
        for _ in 0..200 {
            delta = c + w * (std::f64::consts::PI * rng.random::<f64>()).cos();
            let kinetic = (energy_j - self.overlap_energy_j(load_n, delta)).max(1e-300);
            let speed = (2.0 * kinetic / self.reduced_mass_kg).sqrt();
            let ratio = ((delta - side.lo_m) * (side.hi_m - delta)).max(0.0).sqrt() / speed;
            if rng.random::<f64>() * bound <= ratio {
                break;
            }
        }
        Some(-delta)
    }
}

impl super::AdaptiveStepper {
    /// The signed separation of `bond` (gap > 0, minus the overlap), m, drawn from its ringing
    /// orbit when its energy above the well's bottom exceeds [`RINGING_MIN_KT`] `kT`: the larger
    /// of its motion now, `mu u^2 / 2` (normal relative speed `u`, counted only above the capture
    /// speed), and a captured landing's decayed energy (its kinetic energy at capture plus the
    /// well's depth under the bond's load). The orbit is drawn at that energy above the bottom.
    /// None for a bond at rest (its Boltzmann draw holds) and on the overdamped paths. Call after
    /// a step, as [`Self::bonds`].
    pub fn ringing_separation_m(
        &self,
        bond: &super::Bond,
        position_m: &[DVec3],
        velocity_m_per_s: &[DVec3],
        bx: &PeriodicBox,
        rng: &mut impl Rng,
    ) -> Option<f64> {
        let s = &self.settings;
        let inertia = s.inertia?;
        let (i, j) = (bond.i as usize, bond.j as usize);
        let r_vec = wrapped_minimum_image(
            position_m[j] - position_m[i],
            0.5 * bx.length_m,
            bx.length_m,
        );
        let r = r_vec.length();
        let u = (r_vec / r).dot(velocity_m_per_s[j] - velocity_m_per_s[i]);
        // Energies above the well's bottom: a hard pair at rest within the bond reach stands for
        // a bond at rest (the step does not resolve its gap), and only a normal speed above the
        // capture speed is a bounce the step resolves (below it, what the load solve leaves).
        let motion = if u.abs() > inertia.capture_speed_m_per_s {
            0.5 * inertia.orbit.reduced_mass_kg * u * u
        } else {
            0.0
        };
        let decay_s = 1.5 * inertia.mass_kg / s.friction_kg_per_s;
        // A captured landing arrived at contact, above the bottom of its well by its kinetic
        // energy and the well's depth under the bond's load.
        let bottom = inertia.orbit.well_bottom_j(bond.load_n);
        let landing = self
            .inertia
            .landings
            .get(&pair_key(bond.i, bond.j))
            .filter(|(e, _)| *e > -bottom)
            .map_or(0.0, |(e, t0)| {
                (e - bottom) * (-(self.inertia.elapsed_s - t0) / decay_s).exp()
            });
        let excess = motion.max(landing);
        if excess <= RINGING_MIN_KT * s.thermal_energy_j {
            return None;
        }
        inertia
            .orbit
            .sample_separation_m(bond.load_n, bottom + excess, rng)
    }
}
