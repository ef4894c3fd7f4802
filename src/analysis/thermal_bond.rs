//! The thermal state of a loaded Hertz bond (`docs/model.md` §14), for dynamics that treat
//! contacts as hard spheres.
//!
//! A bond pulled together by a load `F` (N) has, along its line of centres, the energy
//!
//! * `U(h) = F h` for a gap `h > 0` (open: not a contact by the paper's definition),
//! * `U(delta) = -F delta + (2/5) k delta^(5/2)` for an overlap `delta > 0`, where
//!   `F_Hertz = k delta^(3/2)`, `k = (4/3) E* sqrt(R*)` (eq. 2).
//!
//! With the real 70 GPa modulus both lengths are picometres, so a bond opens and closes
//! thermally many times between two samples and its state at a sample is a draw from the Boltzmann
//! weight `exp(-U/kT)`. In the unit `delta_0 = (kT / ((2/5) k))^(2/5)` and with `a = F delta_0 / kT`
//! the weights are `Z_gap = 1/a` and `Z_overlap(a) = int_0^inf exp(a x - x^(5/2)) dx`, so the
//! probability that the bond is a contact is `Z_overlap / (Z_overlap + Z_gap)`, a function of `a`
//! alone. [`ThermalBond`] tabulates it (and the quantiles of the overlap) over `a` once, then
//! gives each bond its probability and a sampled signed separation in O(1). Without noise
//! (kT = 0) a bond sits at the Hertz overlap of its load.

use rand::Rng;
use rand_distr::StandardNormal;

/// Nodes of the `ln a` table.
const A_NODES: usize = 400;
/// Smallest and largest tabulated `a` (outside: the asymptotes).
const A_MIN: f64 = 1e-3;
const A_MAX: f64 = 1e4;
/// Quantile levels of the overlap per node, at `Phi(z)` for `z` evenly spaced in
/// `[-Z_RANGE, Z_RANGE]` (a draw maps a standard normal number through them, so both tails are
/// resolved).
const Q_LEVELS: usize = 97;
const Z_RANGE: f64 = 6.0;
/// Simpson intervals of one quadrature.
const QUAD_INTERVALS: usize = 800;

/// Boltzmann statistics of a loaded hard bond with a Hertz core.
#[derive(Clone, Debug, PartialEq)]
pub struct ThermalBond {
    /// Hertz prefactor k, N/m^(3/2).
    hertz_prefactor: f64,
    /// Length unit delta_0, m.
    delta0_m: f64,
    /// kT, J.
    thermal_energy_j: f64,
    /// Overlap probability at each node.
    overlap_probability: Vec<f64>,
    /// Logs of the overlap quantiles (units of delta_0) at each node, `Q_LEVELS` per node.
    overlap_quantiles: Vec<f64>,
}

impl ThermalBond {
    /// The statistics for Hertz prefactor `k` (`F = k delta^(3/2)`, N/m^(3/2)) and `kT` (J).
    pub fn new(hertz_prefactor: f64, thermal_energy_j: f64) -> Self {
        if thermal_energy_j <= 0.0 {
            return Self {
                hertz_prefactor,
                delta0_m: 0.0,
                thermal_energy_j: 0.0,
                overlap_probability: Vec::new(),
                overlap_quantiles: Vec::new(),
            };
        }
        let delta0_m = (thermal_energy_j / (0.4 * hertz_prefactor)).powf(0.4);
        let mut overlap_probability = Vec::with_capacity(A_NODES);
        let mut overlap_quantiles = Vec::with_capacity(A_NODES * Q_LEVELS);
        for node in 0..A_NODES {
            let a = a_of_node(node as f64);
            let (p, q) = overlap_statistics(a);
            overlap_probability.push(p);
            overlap_quantiles.extend(q.iter().map(|x| x.max(1e-300).ln()));
        }
        Self {
            hertz_prefactor,
            delta0_m,
            thermal_energy_j,
            overlap_probability,
            overlap_quantiles,
        }
    }

    /// The dimensionless load `a = F delta_0 / kT`.
    pub fn reduced_load(&self, load_n: f64) -> f64 {
        load_n * self.delta0_m / self.thermal_energy_j
    }

    /// The length unit delta_0, m.
    pub fn length_unit_m(&self) -> f64 {
        self.delta0_m
    }

    /// Probability that a bond under `load_n` (N, pulling the pair together) is overlapped.
    pub fn overlap_probability(&self, load_n: f64) -> f64 {
        if load_n <= 0.0 {
            return 0.0;
        }
        if self.thermal_energy_j <= 0.0 {
            return 1.0;
        }
        let a = self.reduced_load(load_n);
        match self.bracket(a) {
            Bracket::Below => {
                // Z_overlap -> Z(0) = Gamma(7/5), Z_gap = 1/a.
                let z0 = 0.887_263_817_503_075;
                z0 * a / (1.0 + z0 * a)
            }
            Bracket::Above => 1.0,
            Bracket::Between(k, w) => {
                (1.0 - w) * self.overlap_probability[k] + w * self.overlap_probability[k + 1]
            }
        }
    }

    /// A signed separation drawn from the Boltzmann weight of a bond under `load_n`: the gap `h > 0`
    /// or minus the overlap, m.
    pub fn sample_separation_m(&self, load_n: f64, rng: &mut impl Rng) -> f64 {
        if self.thermal_energy_j <= 0.0 && load_n > 0.0 {
            return -(load_n / self.hertz_prefactor).powf(2.0 / 3.0);
        }
        let a = self.reduced_load(load_n).max(f64::MIN_POSITIVE);
        let u: f64 = rng.random();
        if u >= self.overlap_probability(load_n) {
            // Exponential gap of mean kT/F.
            let v: f64 = rng.random();
            return -(1.0 - v).ln() / a * self.delta0_m;
        }
        let z: f64 = rng.sample(StandardNormal);
        let ln_x = match self.bracket(a) {
            Bracket::Below => self.ln_quantile(0, z),
            Bracket::Above => self.ln_quantile(A_NODES - 1, z),
            Bracket::Between(k, w) => {
                (1.0 - w) * self.ln_quantile(k, z) + w * self.ln_quantile(k + 1, z)
            }
        };
        -ln_x.exp() * self.delta0_m
    }

    /// The log of the overlap (units of delta_0) at normal score `z` of node `node`, interpolated
    /// linearly in `z` (smooth in both tails, where the overlap itself is not).
    fn ln_quantile(&self, node: usize, z: f64) -> f64 {
        let q = &self.overlap_quantiles[node * Q_LEVELS..(node + 1) * Q_LEVELS];
        let s = ((z + Z_RANGE) / (2.0 * Z_RANGE)).clamp(0.0, 1.0) * (Q_LEVELS - 1) as f64;
        let k = (s.floor() as usize).min(Q_LEVELS - 2);
        let w = s - k as f64;
        (1.0 - w) * q[k] + w * q[k + 1]
    }

    fn bracket(&self, a: f64) -> Bracket {
        if a < A_MIN {
            return Bracket::Below;
        }
        if a >= A_MAX {
            return Bracket::Above;
        }
        let s = (a / A_MIN).ln() / (A_MAX / A_MIN).ln() * (A_NODES - 1) as f64;
        let k = (s.floor() as usize).min(A_NODES - 2);
        Bracket::Between(k, s - k as f64)
    }
}

enum Bracket {
    Below,
    Above,
    Between(usize, f64),
}

fn a_of_node(s: f64) -> f64 {
    A_MIN * (A_MAX / A_MIN).powf(s / (A_NODES - 1) as f64)
}

/// The overlap probability at reduced load `a` and the overlap quantiles (units of delta_0) at
/// the levels `Phi(z_k)`, by Simpson quadrature of `exp(a x - x^(5/2))`.
pub fn overlap_statistics(a: f64) -> (f64, [f64; Q_LEVELS]) {
    let exponent = |x: f64| a * x - x.powf(2.5);
    let x_peak = (a / 2.5).powf(2.0 / 3.0);
    let top = exponent(x_peak);
    // Beyond x_max the integrand is below e^-50 of its peak.
    let mut x_max = x_peak.max(1.0);
    while exponent(x_max) > top - 50.0 {
        x_max *= 1.25;
    }
    let h = x_max / QUAD_INTERVALS as f64;
    let f = |k: usize| (exponent(k as f64 * h) - top).exp();
    // Cumulative integral on the grid (Simpson per double interval, trapezoid inside).
    let mut cumulative = vec![0.0; QUAD_INTERVALS + 1];
    let mut k = 0;
    while k < QUAD_INTERVALS {
        let (f0, f1, f2) = (f(k), f(k + 1), f(k + 2));
        let simpson = h / 3.0 * (f0 + 4.0 * f1 + f2);
        let first_half = h / 12.0 * (5.0 * f0 + 8.0 * f1 - f2);
        cumulative[k + 1] = cumulative[k] + first_half;
        cumulative[k + 2] = cumulative[k] + simpson;
        k += 2;
    }
    let z_overlap = cumulative[QUAD_INTERVALS];
    // Z_gap = 1/a, in the same scaling exp(-top).
    let z_gap = (-top).exp() / a;
    let p = z_overlap / (z_overlap + z_gap);
    let mut q = [0.0; Q_LEVELS];
    let mut k = 0;
    for (level, out) in q.iter_mut().enumerate() {
        let z = -Z_RANGE + 2.0 * Z_RANGE * level as f64 / (Q_LEVELS - 1) as f64;
        let target = standard_normal_cdf(z) * z_overlap;
        while k < QUAD_INTERVALS && cumulative[k + 1] < target {
            k += 1;
        }
        let k1 = (k + 1).min(QUAD_INTERVALS);
        let span = cumulative[k1] - cumulative[k];
        let w = if span > 0.0 {
            ((target - cumulative[k]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        *out = (k as f64 + w) * h;
    }
    (p, q)
}

/// The standard normal distribution function Phi(z).
pub(crate) fn standard_normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}
