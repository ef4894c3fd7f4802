//! The real-space part of the Ewald dipole sum: the pair kernel of the screened Coulomb potential
//! `erfc(a r) / r`.
//!
//! For identical moments along +z, `U = -P d_zz (1/r)` with `P = mu0 m^2 / (4 pi)` (J m^3), so the
//! split `1/r = erfc(a r)/r + erf(a r)/r` splits the dipole pair into a short-ranged real-space
//! part `U_real = -P d_zz [erfc(a r)/r]` and a smooth part summed in reciprocal space. With
//! `g(r) = erfc(a r)/r`, `x = a r` and `q = 2 x exp(-x^2) / sqrt(pi)`, the radial functions
//!
//! `B = -g'/r = (erfc x + q) / r^3`,
//! `C = -B'/r = (3 erfc x + q (3 + 2 x^2)) / r^5`,
//! `D = -C'/r = (15 erfc x + q (15 + 10 x^2 + 4 x^4)) / r^7`
//!
//! give `d_i d_j g = -delta_ij B + x_i x_j C` and `d_i d_j d_k g = (delta_ij x_k + ...) C - x_i x_j x_k D`,
//! hence, for `r = x_j - x_i`,
//!
//! `U_real = P (B - z^2 C)`,  `F_j = -grad U_real = P [C (r + 2 z e_z) - D z^2 r]`.
//!
//! As `a -> 0`, `B = 1/r^3`, `C = 3/r^5`, `D = 15/r^7` and both reduce to
//! [`crate::forces::magnetic::parallel_dipole_force_on_j`] and its energy. Units: m, 1/m (`a`),
//! N, J.

use glam::DVec3;

/// `2 / sqrt(pi)`.
const TWO_OVER_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// The radial functions `B` (1/m^3), `C` (1/m^5), `D` (1/m^7) and
/// `E = -D'/r = (105 erfc x + q (105 + 70 x^2 + 28 x^4 + 8 x^6)) / r^9` (1/m^9, for the slopes of
/// the tabulated kernel) of `erfc(a r)/r` at `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenedRadial {
    /// `-g'/r`, 1/m^3.
    pub b: f64,
    /// `-B'/r`, 1/m^5.
    pub c: f64,
    /// `-C'/r`, 1/m^7.
    pub d: f64,
    /// `-D'/r`, 1/m^9.
    pub e: f64,
}

impl ScreenedRadial {
    /// The functions at distance `r` (m) for the splitting parameter `alpha` (1/m).
    #[inline(always)]
    pub fn at(alpha: f64, r: f64) -> Self {
        let x = alpha * r;
        let x2 = x * x;
        let erfc = libm::erfc(x);
        let q = TWO_OVER_SQRT_PI * x * (-x2).exp();
        let inv_r2 = 1.0 / (r * r);
        let b = (erfc + q) * inv_r2 / r;
        let c = (3.0 * erfc + q * (3.0 + 2.0 * x2)) * inv_r2 * inv_r2 / r;
        let inv_r6 = inv_r2 * inv_r2 * inv_r2;
        let d = (15.0 * erfc + q * (15.0 + x2 * (10.0 + 4.0 * x2))) * inv_r6 / r;
        let e =
            (105.0 * erfc + q * (105.0 + x2 * (70.0 + x2 * (28.0 + 8.0 * x2)))) * inv_r6 * inv_r2
                / r;
        Self { b, c, d, e }
    }
}

/// `B_n` of the smooth kernel `erf(a r)/r` (1/m^(2n+1)): `B_0 = erf(a r)/r`,
/// `B_n = -(1/r) dB_{n-1}/dr`, so `B_1, B_2, B_3` are the bare `1/r^3, 3/r^5, 15/r^7` minus the
/// `B, C, D` of [`ScreenedRadial`]. Below `x = a r = 1.5` from the series
/// `B_n = (2a/sqrt(pi)) (2a^2)^n sum_j (-x^2)^j / (j! (2n + 2j + 1))` (no cancellation), above
/// as the bare function minus the screened one, `(2n - 1)!! / r^(2n+1) - B_n^erfc`, with the
/// recursion `B_n^erfc = [(2n - 1) B_{n-1}^erfc + (2a^2)^n exp(-x^2) / (a sqrt(pi))] / r^2`.
pub fn smooth_radial(n: u32, alpha: f64, r: f64) -> f64 {
    let x2 = (alpha * r).powi(2);
    if x2 < 2.25 {
        let mut term = 1.0;
        let mut sum = 0.0;
        for j in 0..40 {
            let contribution = term / (2 * n + 2 * j + 1) as f64;
            sum += contribution;
            if contribution.abs() < 1e-17 * sum.abs() {
                break;
            }
            term *= -x2 / (j + 1) as f64;
        }
        TWO_OVER_SQRT_PI * alpha * (2.0 * alpha * alpha).powi(n as i32) * sum
    } else {
        let gauss = (-x2).exp() / (alpha * std::f64::consts::PI.sqrt());
        let mut screened = libm::erfc(alpha * r) / r;
        let mut bare = 1.0 / r;
        for m in 1..=n {
            let odd = (2 * m - 1) as f64;
            screened = (odd * screened + (2.0 * alpha * alpha).powi(m as i32) * gauss) / (r * r);
            bare *= odd / (r * r);
        }
        bare - screened
    }
}

/// Real-space force on j for identical moments along +z, N: `P [C (r + 2 z e_z) - D z^2 r]`
/// with `prefactor = P` and `r = x_j - x_i`.
#[inline(always)]
pub fn screened_parallel_dipole_force_on_j(prefactor: f64, alpha: f64, r: DVec3) -> DVec3 {
    let s = ScreenedRadial::at(alpha, r.length());
    let z = r.z;
    let radial = s.c - s.d * z * z;
    prefactor * DVec3::new(radial * r.x, radial * r.y, radial * z + 2.0 * s.c * z)
}

/// Real-space energy of the pair, J: `P (B - z^2 C)`.
pub fn screened_parallel_dipole_energy(prefactor: f64, alpha: f64, r: DVec3) -> f64 {
    let s = ScreenedRadial::at(alpha, r.length());
    prefactor * (s.b - r.z * r.z * s.c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::magnetic::{parallel_dipole_energy, parallel_dipole_force_on_j};

    #[test]
    fn smooth_part_is_the_bare_minus_the_screened_kernel() {
        let alpha = 0.7;
        for r in [0.05, 0.9, 2.0, 2.2, 4.0] {
            let s = ScreenedRadial::at(alpha, r);
            let pairs = [
                (1, 1.0 / r.powi(3) - s.b),
                (2, 3.0 / r.powi(5) - s.c),
                (3, 15.0 / r.powi(7) - s.d),
                (4, 105.0 / r.powi(9) - s.e),
            ];
            // E loses too many digits to the difference near r = 0 to serve as a reference.
            for (n, expected) in pairs.into_iter().filter(|(n, _)| r > 0.1 || *n < 4) {
                let scale = (2 * n - 1) as f64 * alpha.powi(2 * n as i32 + 1);
                let got = smooth_radial(n, alpha, r);
                // Away from r -> 0, where the difference loses digits and the series does not.
                let tol = if r < 0.1 { 1e-4 } else { 1e-11 };
                assert!(
                    (got - expected).abs() < tol * scale,
                    "n {n} r {r}: {got} {expected}"
                );
            }
        }
        // Continuity where the evaluation switches from the series to the difference.
        let edge = 1.5 / alpha;
        for n in 1..=4 {
            let (below, above) = (
                smooth_radial(n, alpha, edge * (1.0 - 1e-12)),
                smooth_radial(n, alpha, edge * (1.0 + 1e-12)),
            );
            assert!((below - above).abs() < 1e-10 * below.abs(), "n {n}");
        }
    }

    #[test]
    fn unscreened_limit_is_the_bare_dipole_pair() {
        let r = DVec3::new(0.3, -0.5, 1.1);
        let f = screened_parallel_dipole_force_on_j(2.0, 1e-9, r);
        let bare = parallel_dipole_force_on_j(2.0, r);
        assert!((f - bare).length() < 1e-12 * bare.length());
        let u = screened_parallel_dipole_energy(2.0, 1e-9, r);
        assert!((u - parallel_dipole_energy(2.0, r)).abs() < 1e-12 * u.abs());
    }
}
