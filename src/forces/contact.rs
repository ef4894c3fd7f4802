//! Hertz elastic contact, the paper's eq. 2.
//!
//! For an overlap `delta = R_i + R_j - r > 0` the normal force is
//! `F = (4/3) E* sqrt(R*) delta^(3/2)`, with `1/R* = 1/R_i + 1/R_j` and
//! `1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j` (the same law as LAMMPS `hertz/material`). Its
//! potential is `U = (8/15) E* sqrt(R*) delta^(5/2)`. The contact is undamped, as in the paper.
//! Units: m, Pa, N, J.

/// Hertz force magnitude for an overlap `overlap_m > 0`; `prefactor = (4/3) E* sqrt(R*)`. N.
#[inline(always)]
pub fn hertz_force_n(prefactor: f64, overlap_m: f64) -> f64 {
    prefactor * overlap_m * overlap_m.sqrt()
}

/// Hertz elastic energy for an overlap `overlap_m > 0`, J.
pub fn hertz_energy_j(prefactor: f64, overlap_m: f64) -> f64 {
    0.4 * prefactor * overlap_m * overlap_m * overlap_m.sqrt()
}

/// Normal contact stiffness dF/d(delta) = 2 E* sqrt(R* delta), N/m.
pub fn hertz_stiffness_n_per_m(
    reduced_modulus_pa: f64,
    reduced_radius_m: f64,
    overlap_m: f64,
) -> f64 {
    2.0 * reduced_modulus_pa * (reduced_radius_m * overlap_m).sqrt()
}

/// Overlap at which the Hertz force equals `force_n`, m.
pub fn hertz_overlap_for_force_m(prefactor: f64, force_n: f64) -> f64 {
    (force_n / prefactor).powf(2.0 / 3.0)
}
