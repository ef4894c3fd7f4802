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

use super::magnetic::parallel_dipole_force_on_j;
use crate::model::PeriodicBox;
use crate::workers::Workers;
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

/// Adds the far part `(1 - S) F` of every pair to `force_n` (positions wrapped into the box),
/// split over the deterministic parts of `workers` ([`super::pair_sum`]).
pub fn add_far_forces(
    prefactor: f64,
    position_m: &[DVec3],
    bx: &PeriodicBox,
    switch: &Switch,
    workers: &Workers,
    force_n: &mut [DVec3],
    vector: bool,
) {
    let outer2 = switch.outer_m * switch.outer_m;
    let lanes = super::dipole_x4::DipoleLanes {
        prefactor,
        switch: *switch,
        box_length_m: bx.length_m,
    };
    let rows = |rows: std::ops::Range<usize>, buffer: &mut [DVec3]| {
        if !(vector && lanes.add_far_rows(position_m, rows.clone(), buffer)) {
            let kernel = |r: DVec3| far_force_on_j(prefactor, switch, outer2, r);
            super::pair_sum::accumulate_rows(position_m, bx, rows, &kernel, buffer);
        }
    };
    super::pair_sum::add_rows(position_m.len(), workers, rows, force_n);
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
