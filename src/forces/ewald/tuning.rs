//! The Ewald parameters: splitting parameter, real-space cut-off, mesh and spline order, chosen
//! from the box, N and the particle diameter for a target accuracy at the least estimated cost.
//!
//! Accuracy. Errors are rms force errors in units of `F_ref = P sqrt(48 pi rho / (5 d^5))`, the
//! rms dipole force of a random hard-sphere fluid of diameter `d` at number density `rho`
//! (`<|F|^2> = rho int_d^inf 4 pi r^2 12 P^2 / r^8 dr`; 0.47 P/d^4 at the paper's volume fraction,
//! measured 0.55). Chained states have larger forces, so their relative error is smaller.
//!
//! - Real space: the neglected pairs beyond `r_c` each contribute at most the leading tail
//!   `P (8/sqrt(pi)) a^5 r cos^2(theta) exp(-a^2 r^2)` of the screened kernel; summed at random,
//!   `dF_real = P 8 a^4 sqrt(rho r_c^3 / 5) exp(-a^2 r_c^2)` (within 25 % of the measured error for
//!   `a r_c > 2.4`; a factor 1.4 is added).
//! - Reciprocal space: by dimensional analysis the SPME error of N random dipoles is
//!   `dF_rec = P sqrt(rho) a^(5/2) E_n(a h)`, `h = L/K`, with `E_n` tabulated from the measured
//!   errors of SPME against a converged plain Ewald sum (random states, N = 500 and 4000,
//!   a = 0.2 and 0.3 / d_p, maxima taken), interpolated log-linearly.
//!
//! Both parts get `TARGET_RELATIVE_ERROR / sqrt(2)`. Cost: a model of one update in ns, measured
//! on the development machine (single thread, N = 50,000): `15 n_pairs N` for the real-space
//! loop (`n_pairs = (2 pi / 3) rho r_c^3` pairs per particle, the list's skin included),
//! `12 n^2 N` for spreading and gathering the splines of order n, `10.5 K^3` for the transforms
//! and the influence function. Only the cost depends on it, never the accuracy.

use std::f64::consts::PI;

/// The rms force error aimed at, relative to `F_ref`.
pub const TARGET_RELATIVE_ERROR: f64 = 8e-5;

/// The `a h` at which the reciprocal error is tabulated.
const ALPHA_H: [f64; 7] = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];

/// `E_n(a h)` for the spline orders 4, 6 and 8.
const RECIPROCAL_ERROR: [(usize, [f64; 7]); 3] = [
    (4, [1.9e-3, 9.7e-3, 2.6e-2, 6.4e-2, 0.15, 0.25, 0.40]),
    (6, [2.6e-5, 3.6e-4, 2.3e-3, 1.3e-2, 4.9e-2, 0.12, 0.26]),
    (8, [5.2e-7, 2.3e-5, 3.6e-4, 4.0e-3, 2.7e-2, 7.8e-2, 0.20]),
];

/// Safety factor on the real-space estimate.
const REAL_SPACE_MARGIN: f64 = 1.4;

/// The parameters of one SPME sum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EwaldParameters {
    /// Splitting parameter a, 1/m.
    pub alpha_per_m: f64,
    /// Real-space cut-off r_c, m.
    pub real_cutoff_m: f64,
    /// Mesh points per side K.
    pub mesh_points_per_side: usize,
    /// B-spline order n (4, 6 or 8).
    pub spline_order: usize,
}

impl EwaldParameters {
    /// The cheapest parameters meeting [`TARGET_RELATIVE_ERROR`] for `n` particles of diameter
    /// `diameter_m` in a cube of edge `box_length_m`, with a cut-off of at least `min_cutoff_m`
    /// (the near/far switch) and below half the box.
    pub fn choose(box_length_m: f64, n: usize, diameter_m: f64, min_cutoff_m: f64) -> Self {
        let rho = n.max(1) as f64 / box_length_m.powi(3);
        let part_target = TARGET_RELATIVE_ERROR / 2f64.sqrt()
            * (48.0 * PI * rho / (5.0 * diameter_m.powi(5))).sqrt();
        let largest_cutoff = 0.4999 * box_length_m;
        let step = 0.25 * diameter_m;
        let mut best: Option<(f64, Self)> = None;
        let mut cutoff = min_cutoff_m;
        while cutoff <= largest_cutoff.max(min_cutoff_m) {
            let alpha = alpha_for_real_error(part_target, rho, cutoff);
            for (order, table) in RECIPROCAL_ERROR {
                let allowed = part_target / (rho.sqrt() * alpha.powf(2.5));
                let Some(alpha_h) = largest_alpha_h(&table, allowed) else {
                    continue;
                };
                let k = even_five_smooth_at_least((box_length_m * alpha / alpha_h).ceil() as usize)
                    .max(even_five_smooth_at_least(2 * order));
                let candidate = Self {
                    alpha_per_m: alpha,
                    real_cutoff_m: cutoff,
                    mesh_points_per_side: k,
                    spline_order: order,
                };
                let cost = candidate.estimated_cost_ns(n, rho);
                if best.is_none_or(|(c, _)| cost < c) {
                    best = Some((cost, candidate));
                }
            }
            cutoff += step;
        }
        best.expect("some cut-off meets the target").1
    }

    /// The estimated rms force error relative to `F_ref` (module docs) for `n` particles of
    /// diameter `diameter_m` in a cube of edge `box_length_m`.
    pub fn estimated_relative_error(&self, box_length_m: f64, n: usize, diameter_m: f64) -> f64 {
        let rho = n as f64 / box_length_m.powi(3);
        let f_ref = (48.0 * PI * rho / (5.0 * diameter_m.powi(5))).sqrt();
        let a = self.alpha_per_m;
        let real = real_space_error(a, rho, self.real_cutoff_m);
        let table = RECIPROCAL_ERROR
            .iter()
            .find(|(order, _)| *order == self.spline_order)
            .expect("a tabulated order")
            .1;
        let alpha_h = a * box_length_m / self.mesh_points_per_side as f64;
        let reciprocal = rho.sqrt() * a.powf(2.5) * interpolate_log(&table, alpha_h);
        (real * real + reciprocal * reciprocal).sqrt() / f_ref
    }

    fn estimated_cost_ns(&self, n: usize, rho: f64) -> f64 {
        let pairs = 2.0 * PI / 3.0 * rho * self.real_cutoff_m.powi(3);
        let order2 = (self.spline_order * self.spline_order) as f64;
        let points = self.mesh_points_per_side.pow(3) as f64;
        n as f64 * (15.0 * pairs + 12.0 * order2) + 10.5 * points
    }
}

/// The real-space error estimate per unit prefactor (module docs).
fn real_space_error(alpha: f64, rho: f64, cutoff: f64) -> f64 {
    let x = alpha * cutoff;
    REAL_SPACE_MARGIN * 8.0 * alpha.powi(4) * (rho * cutoff.powi(3) / 5.0).sqrt() * (-x * x).exp()
}

/// The smallest `a` with `a r_c > sqrt(2)` (where the estimate falls with `a`) meeting `target`.
fn alpha_for_real_error(target: f64, rho: f64, cutoff: f64) -> f64 {
    let (mut low, mut high) = (2f64.sqrt() / cutoff, 10.0 / cutoff);
    for _ in 0..100 {
        let mid = 0.5 * (low + high);
        if real_space_error(mid, rho, cutoff) > target {
            low = mid;
        } else {
            high = mid;
        }
    }
    high
}

/// The largest tabulated-range `a h` whose error is at most `allowed`, if any.
fn largest_alpha_h(table: &[f64; 7], allowed: f64) -> Option<f64> {
    if table[0] > allowed {
        return None;
    }
    let (mut low, mut high) = (ALPHA_H[0], ALPHA_H[6]);
    if interpolate_log(table, high) <= allowed {
        return Some(high);
    }
    for _ in 0..60 {
        let mid = 0.5 * (low + high);
        if interpolate_log(table, mid) <= allowed {
            low = mid;
        } else {
            high = mid;
        }
    }
    Some(low)
}

/// Log-linear interpolation of the table at `alpha_h` (clamped to its range).
fn interpolate_log(table: &[f64; 7], alpha_h: f64) -> f64 {
    let u = ((alpha_h - ALPHA_H[0]) / 0.1).clamp(0.0, 5.999_999);
    let i = u as usize;
    let t = u - i as f64;
    (table[i].ln() * (1.0 - t) + table[i + 1].ln() * t).exp()
}

/// The smallest even `2^a 3^b 5^c` at or above `k`: the real transform needs an even mesh, and
/// the FFT handles these sizes fastest.
fn even_five_smooth_at_least(k: usize) -> usize {
    (k.max(2)..)
        .find(|&m| {
            if m % 2 == 1 {
                return false;
            }
            let mut r = m;
            for p in [2, 3, 5] {
                while r % p == 0 {
                    r /= p;
                }
            }
            r == 1
        })
        .expect("five-smooth numbers are unbounded")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_meet_the_target_within_the_box() {
        let d = 0.6e-6;
        for n in [500usize, 5_000, 50_000] {
            let l = (PI * n as f64 / (6.0 * 0.0039)).cbrt() * d;
            let p = EwaldParameters::choose(l, n, d, 4.0 * d);
            assert!(
                p.real_cutoff_m >= 4.0 * d && p.real_cutoff_m < 0.5 * l,
                "{p:?}"
            );
            assert!(p.estimated_relative_error(l, n, d) <= 1.0001 * TARGET_RELATIVE_ERROR);
            assert_eq!(
                even_five_smooth_at_least(p.mesh_points_per_side),
                p.mesh_points_per_side
            );
        }
        assert_eq!(even_five_smooth_at_least(73), 80);
        assert_eq!(even_five_smooth_at_least(75), 80);
        assert_eq!(even_five_smooth_at_least(7), 8);
    }
}
