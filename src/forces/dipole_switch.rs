//! The smooth near/far switch of the multiple-time-step dipole sum ([`super::dipole_split`]) and
//! the far part of a pair force under it.
//!
//! `S(r) = 1` for `r < r_in`, `S(r) = 0` for `r > r_out` and `S = 1 - x^2 (3 - 2x)`,
//! `x = (r - r_in)/(r_out - r_in)` in between: C1-continuous, so a pair that crosses the shell
//! between far updates changes its force continuously. The near part of a pair force `F` is
//! `S F`, the far part `(1 - S) F`, and the two add up to `F` for every `r`. Units: m.
//!
//! Both the scalar passes ([`super::dipole_split`], [`super::ewald`]) and the four-lane passes
//! ([`super::dipole_x4`]) use these definitions, so they live below both.

use super::magnetic::parallel_dipole_force_on_j;
use glam::DVec3;

/// The smooth near/far switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    /// Inner radius, m: pure near below.
    pub inner_m: f64,
    /// Outer radius, m: pure far above.
    pub outer_m: f64,
}

impl Switch {
    /// S(r): 1 inside, 0 outside, smoothstep between.
    #[inline(always)]
    pub fn near_weight(&self, r: f64) -> f64 {
        if r <= self.inner_m {
            1.0
        } else if r >= self.outer_m {
            0.0
        } else {
            let x = (r - self.inner_m) / (self.outer_m - self.inner_m);
            1.0 - x * x * (3.0 - 2.0 * x)
        }
    }
}

/// The far part `(1 - S) F` of the force on j of a pair at `r = x_j - x_i` (`outer2` the
/// switch's outer radius squared).
#[inline(always)]
pub fn far_force_on_j(prefactor: f64, switch: &Switch, outer2: f64, r: DVec3) -> DVec3 {
    let r2 = r.length_squared();
    let f = parallel_dipole_force_on_j(prefactor, r);
    if r2 < outer2 {
        f * (1.0 - switch.near_weight(r2.sqrt()))
    } else {
        f
    }
}
