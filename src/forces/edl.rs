//! Electrical double layer (EDL) repulsion, Debye-Hueckel at constant surface charge, the paper's
//! eq. 5 (Warren 2000).
//!
//! For centre distance `r`, radii `a`, `b`, total charges `q_i = 4 pi R_i^2 sigma` and inverse
//! Debye length `kappa`:
//!
//! `F = q_i q_j / (4 pi eps0 eps_r r^2) exp(-kappa (r - a - b)) (1 + kappa r) / ((1 + kappa a)(1 + kappa b))`
//!
//! along the line of centres (repulsive for like charges). It is `-dU/dr` of
//! `U = q_i q_j exp(-kappa (r - a - b)) / (4 pi eps0 eps_r r (1 + kappa a)(1 + kappa b))`.
//! With `prefactor = q^2 / (4 pi eps0 eps_r (1 + kappa R)^2)` for identical particles:
//! `F = prefactor exp(-kappa h) (1 + kappa r) / r^2`, `h = r - 2R`. Units: C, m, N, J.
//! For `kappa a >> 1` it tends to the Derjaguin form `2 pi a sigma^2 / (eps kappa) exp(-kappa h)`.

/// EDL force magnitude at centre distance `r_m` (positive = repulsive), N.
#[inline(always)]
pub fn edl_force_n(prefactor: f64, kappa_per_m: f64, contact_distance_m: f64, r_m: f64) -> f64 {
    prefactor * (-kappa_per_m * (r_m - contact_distance_m)).exp() * (1.0 + kappa_per_m * r_m)
        / (r_m * r_m)
}

/// EDL energy at centre distance `r_m`, J.
pub fn edl_energy_j(prefactor: f64, kappa_per_m: f64, contact_distance_m: f64, r_m: f64) -> f64 {
    prefactor * (-kappa_per_m * (r_m - contact_distance_m)).exp() / r_m
}

/// The Derjaguin (thin double layer) limit `2 pi a sigma^2 / (eps0 eps_r kappa) exp(-kappa h)`
/// for identical spheres of radius `a`, N.
pub fn derjaguin_force_n(
    radius_m: f64,
    sigma_c_per_m2: f64,
    relative_permittivity: f64,
    kappa_per_m: f64,
    gap_m: f64,
) -> f64 {
    let eps = crate::model::parameters::EPSILON0 * relative_permittivity;
    2.0 * std::f64::consts::PI * radius_m * sigma_c_per_m2 * sigma_c_per_m2 / (eps * kappa_per_m)
        * (-kappa_per_m * gap_m).exp()
}

/// Surface potential from surface charge, the paper's eq. 10 inverted:
/// `psi = sigma R / (eps0 eps_r (1 + kappa R))`, V.
pub fn surface_potential_v(
    sigma_c_per_m2: f64,
    radius_m: f64,
    relative_permittivity: f64,
    kappa_per_m: f64,
) -> f64 {
    sigma_c_per_m2 * radius_m
        / (crate::model::parameters::EPSILON0
            * relative_permittivity
            * (1.0 + kappa_per_m * radius_m))
}
