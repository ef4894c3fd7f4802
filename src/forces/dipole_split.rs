//! Multiple time stepping for the dipole sum (r-RESPA style, `docs/model.md` §7).
//!
//! The pair force is split smoothly, `F = S(r) F + (1 - S(r)) F`, with the C1 switch `S` of
//! [`super::dipole_switch`] (1 inside `r_in`, 0 outside `r_out`). The near part `S F` is summed
//! every step over the Verlet list (whose cut-off then reaches `r_out`); the far part
//! `(1 - S) F` over all pairs (minimum image) every `n` steps and held in between. Because the
//! switch is smooth, a pair that crosses the switching shell between far updates changes the
//! force continuously. The far field varies on 1e-4-1e-3 s while the step is below 1e-7 s, so
//! holding it costs little accuracy; [`crate::forces::ForceField`] measures nothing itself, the
//! tests and the work-precision benchmark do.

use super::dipole_switch::{Switch, far_force_on_j};
use crate::model::PeriodicBox;
use crate::workers::Workers;
use glam::DVec3;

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
