//! Magnetic dipole-dipole force, the paper's eq. 6.
//!
//! For dipoles `m_i`, `m_j` and the separation `r = x_j - x_i` (from i to j), the force on j is
//!
//! `F_j = 3 mu0 / (4 pi r^5) [ (m_i.r) m_j + (m_j.r) m_i + (m_i.m_j) r - 5 (m_i.r)(m_j.r) r / r^2 ]`
//!
//! and `F_i = -F_j`; the energy is `U = mu0 / (4 pi r^3) [ m_i.m_j - 3 (m_i.r^)(m_j.r^) ]`. Units:
//! A m^2 for moments, m for distances, N for forces, J for energies.
//!
//! In the paper's model every moment is the same, `m = M V_core`, fixed along the field (+z).
//! Then with `P = mu0 m^2 / (4 pi)`:
//!
//! `F_j = 3 P / r^5 [ 2 z e_z + (1 - 5 z^2 / r^2) r ]`,  `U = P (1 - 3 z^2 / r^2) / r^3`.
//!
//! The production sum runs over all pairs with the minimum image (the default), or within a
//! spherical cut-off (a diagnostic: cut-offs corrupt the weak far-field forces on singlets,
//! `docs/model.md` §7). [`replica_sum_forces`] sums over periodic images explicitly; it is the
//! reference that checks the minimum-image sum (`tests/neighbours_analysis.rs`).

use crate::model::PeriodicBox;
use crate::workers::Workers;
use glam::DVec3;

/// Force on dipole j from dipole i, general orientations (eq. 6), N. `r = x_j - x_i`.
pub fn dipole_force_on_j(m_i: DVec3, m_j: DVec3, r: DVec3) -> DVec3 {
    let r2 = r.length_squared();
    let r5 = r2 * r2 * r2.sqrt();
    let mi_r = m_i.dot(r);
    let mj_r = m_j.dot(r);
    let pre = 3.0 * crate::model::parameters::MU0 / (4.0 * std::f64::consts::PI * r5);
    pre * (mi_r * m_j + mj_r * m_i + m_i.dot(m_j) * r - 5.0 * mi_r * mj_r / r2 * r)
}

/// Energy of two dipoles, general orientations, J.
pub fn dipole_energy(m_i: DVec3, m_j: DVec3, r: DVec3) -> f64 {
    let d = r.length();
    let u = r / d;
    crate::model::parameters::MU0 / (4.0 * std::f64::consts::PI * d.powi(3))
        * (m_i.dot(m_j) - 3.0 * m_i.dot(u) * m_j.dot(u))
}

/// Force on j for identical moments along +z; `prefactor = mu0 m^2 / (4 pi)`, `r = x_j - x_i`.
#[inline(always)]
pub fn parallel_dipole_force_on_j(prefactor: f64, r: DVec3) -> DVec3 {
    let r2 = r.length_squared();
    let inv_r2 = 1.0 / r2;
    let inv_r5 = inv_r2 * inv_r2 * inv_r2.sqrt();
    let z = r.z;
    let radial = 1.0 - 5.0 * z * z * inv_r2;
    let s = 3.0 * prefactor * inv_r5;
    DVec3::new(
        s * radial * r.x,
        s * radial * r.y,
        s * (radial * z + 2.0 * z),
    )
}

/// Energy of two identical moments along +z, J.
#[inline(always)]
pub fn parallel_dipole_energy(prefactor: f64, r: DVec3) -> f64 {
    let r2 = r.length_squared();
    prefactor * (1.0 - 3.0 * r.z * r.z / r2) / (r2 * r2.sqrt())
}

/// Adds the dipole forces of all pairs (minimum image; optional spherical cut-off `cutoff_m`)
/// to `force_n`, split over the deterministic parts of `workers` ([`super::pair_sum`]).
/// Positions must be wrapped into the box.
pub fn add_all_pair_forces(
    prefactor: f64,
    position_m: &[DVec3],
    bx: &PeriodicBox,
    cutoff_m: Option<f64>,
    workers: &Workers,
    force_n: &mut [DVec3],
) {
    match cutoff_m {
        None => super::pair_sum::add_pair_forces(
            position_m,
            bx,
            workers,
            |r| parallel_dipole_force_on_j(prefactor, r),
            force_n,
        ),
        Some(c) => {
            let cut2 = c * c;
            let kernel = |r: DVec3| {
                if r.length_squared() < cut2 {
                    parallel_dipole_force_on_j(prefactor, r)
                } else {
                    DVec3::ZERO
                }
            };
            super::pair_sum::add_pair_forces(position_m, bx, workers, kernel, force_n)
        }
    }
}

/// Total dipolar energy over all pairs with the minimum image, J.
pub fn all_pair_energy(prefactor: f64, position_m: &[DVec3], bx: &PeriodicBox) -> f64 {
    let mut u = 0.0;
    for i in 0..position_m.len() {
        for j in (i + 1)..position_m.len() {
            u += parallel_dipole_energy(prefactor, bx.minimum_image(position_m[j] - position_m[i]));
        }
    }
    u
}

/// Reference forces from an explicit sum over the periodic images within `n_shells` box lengths
/// on each axis (a cube of (2 n + 1)^3 images), parallel moments along +z. O(N^2 n^3): tests only.
/// The sum of 1/r^4 forces converges absolutely, so the result tends to the periodic force.
pub fn replica_sum_forces(
    prefactor: f64,
    position_m: &[DVec3],
    bx: &PeriodicBox,
    n_shells: i32,
) -> Vec<DVec3> {
    let n = position_m.len();
    let l = bx.length_m;
    let mut force = vec![DVec3::ZERO; n];
    for (j, f) in force.iter_mut().enumerate() {
        for i in 0..n {
            let base = bx.minimum_image(position_m[j] - position_m[i]);
            for a in -n_shells..=n_shells {
                for b in -n_shells..=n_shells {
                    for c in -n_shells..=n_shells {
                        if i == j && a == 0 && b == 0 && c == 0 {
                            continue;
                        }
                        let r = base + DVec3::new(a as f64, b as f64, c as f64) * l;
                        *f += parallel_dipole_force_on_j(prefactor, r);
                    }
                }
            }
        }
    }
    force
}
