//! Multiple time stepping for the dipole sum (r-RESPA style, notes §2.3 item 5).
//!
//! The pair force is split smoothly, `F = S(r) F + (1 - S(r)) F`, with the switch
//! `S = 1` for `r < r_in`, `S = 0` for `r > r_out` and `S = 1 - x^2 (3 - 2x)`,
//! `x = (r - r_in)/(r_out - r_in)` in between (C1-continuous). The near part `S F` is summed
//! every step over the Verlet list (whose cut-off then reaches `r_out`); the far part
//! `(1 - S) F` over all pairs (minimum image) every `n` steps and held in between. Because the
//! switch is smooth, a pair that crosses the switching shell between far updates changes the
//! force continuously. The far field varies on 1e-4-1e-3 s while the step is below 1e-7 s, so
//! holding it costs little accuracy; [`crate::forces::ForceField`] measures nothing itself, the
//! tests and the work-precision benchmark do.

use super::magnetic::{parallel_dipole_force_on_j, wrapped_minimum_image};
use crate::model::PeriodicBox;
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

/// Adds the far part `(1 - S) F` of every pair to `force_n` (positions wrapped into the box).
pub fn add_far_forces(prefactor: f64, position_m: &[DVec3], bx: &PeriodicBox, switch: &Switch, force_n: &mut [DVec3]) {
    let n = position_m.len();
    let half = 0.5 * bx.length_m;
    let l = bx.length_m;
    let outer2 = switch.outer_m * switch.outer_m;
    for i in 0..n {
        let xi = position_m[i];
        let mut fi = DVec3::ZERO;
        for j in (i + 1)..n {
            let r = wrapped_minimum_image(position_m[j] - xi, half, l);
            let r2 = r.length_squared();
            let mut f = parallel_dipole_force_on_j(prefactor, r);
            if r2 < outer2 {
                f *= 1.0 - switch.near_weight(r2.sqrt());
            }
            fi -= f;
            force_n[j] += f;
        }
        force_n[i] += fi;
    }
}
