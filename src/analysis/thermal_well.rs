//! The thermal state of a pair held in the well of a smooth stiff pair law (double layer plus
//! Hertz, [`PairLaw`]), for dynamics that damp that motion (the implicit overdamped step).
//!
//! A pair pressed together by a load `L` (N) has, along its line of centres, the energy
//! `U(g) + L g` ([`PairLaw::energy_j`]); its minimum is the gap `g*` with `f(g*) = L`. With the
//! EDL of 06-C05 at 15 mC/m^2 the well is about `kappa F_ht` = 0.2 N/m stiff, so the gap relaxes
//! in a few 1e-8 s and its state at a sample is a draw from `p(g) ~ exp(-E(g))`,
//! `E = (U(g) + L g) / kT`; its spread is `sigma = sqrt(kT / k(g*))`, 0.14 nm there
//! (`docs/model.md` §6), and the distribution is
//! skewed (a steep wall on the close side, an exponential tail on the open side). Near the
//! onset charge (10 mC/m^2 for 06-C05) `g*` sits at the Hertz wall and the spread drops tenfold
//! within a percent of load, so no table in the load is accurate there.
//!
//! The draw is exact instead: `U` is convex (the EDL energy, the Hertz energy and the linear
//! continuation past the overlap cap all are), so `E` is convex and any tangent of `E` lies below
//! it. The tangents at `g* - sigma` and `g* + sigma` and the flat one at `g*` bound `E` from
//! below, so `exp(-max(tangents))` is an envelope of three exponential pieces; a draw from it is
//! accepted with probability `exp(-(E - max(tangents)))` (rejection sampling; 84 % of draws are
//! accepted for a Gaussian well). Each try costs two evaluations of the law. Units: m, N, J.

use crate::forces::pair_law::PairLaw;
use rand::Rng;

/// Boltzmann statistics of a loaded pair in a smooth well.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThermalWell {
    law: PairLaw,
    thermal_energy_j: f64,
}

impl ThermalWell {
    /// The statistics of `law` at `kT` (J).
    pub fn new(law: PairLaw, thermal_energy_j: f64) -> Self {
        Self {
            law,
            thermal_energy_j,
        }
    }

    /// A gap drawn from the Boltzmann weight of a pair whose balance gap (where its load equals
    /// the law's force, `g*`) is `gap_m`, m. A pair without load (or without noise) stays at
    /// its gap.
    pub fn sample_gap_m(&self, gap_m: f64, rng: &mut impl Rng) -> f64 {
        let law = &self.law;
        let kt = self.thermal_energy_j;
        let load = law.force_n(gap_m);
        let stiffness = law.stiffness_n_per_m(gap_m);
        if kt <= 0.0 || load <= 0.0 || stiffness <= 0.0 {
            return gap_m;
        }
        let mode = gap_m;
        let reference = law.energy_j(mode) + load * mode;
        // E(g) - E(g*) and its slope E'(g) = (L - f(g)) / kT.
        let energy = |g: f64| (law.energy_j(g) + load * g - reference) / kt;
        let slope = |g: f64| (load - law.force_n(g)) / kt;
        let sigma = (kt / stiffness).sqrt();
        let (a, b) = (mode - sigma, mode + sigma);
        let (slope_a, slope_b) = (slope(a), slope(b));
        // The tangents meet the flat one at x_l and x_r.
        let x_l = a - energy(a) / slope_a;
        let x_r = b - energy(b) / slope_b;
        let left = 1.0 / -slope_a;
        let middle = x_r - x_l;
        let right = 1.0 / slope_b;
        let total = left + middle + right;
        loop {
            let pick = rng.random::<f64>() * total;
            let (x, envelope) = if pick < left {
                let x = x_l - exponential(rng) * left;
                (x, energy(a) + slope_a * (x - a))
            } else if pick < left + middle {
                (x_l + rng.random::<f64>() * middle, 0.0)
            } else {
                let x = x_r + exponential(rng) * right;
                (x, energy(b) + slope_b * (x - b))
            };
            if rng.random::<f64>() < (envelope - energy(x)).exp() {
                return x;
            }
        }
    }
}

/// A draw of the unit exponential distribution.
fn exponential(rng: &mut impl Rng) -> f64 {
    -(1.0 - rng.random::<f64>()).ln()
}
