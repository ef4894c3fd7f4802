//! Stokes drag in a stationary fluid, the paper's eq. 3 with the sign the paper omits:
//! `F = -6 pi eta R v = -gamma v`. Units: Pa s, m, m/s, N.

use glam::DVec3;

/// Stokes friction coefficient gamma = 6 pi eta R, kg/s.
pub fn stokes_friction_kg_per_s(viscosity_pa_s: f64, radius_m: f64) -> f64 {
    6.0 * std::f64::consts::PI * viscosity_pa_s * radius_m
}

/// Drag force on a particle moving at `velocity_m_per_s`, N.
#[inline(always)]
pub fn drag_force_n(friction_kg_per_s: f64, velocity_m_per_s: DVec3) -> DVec3 {
    -friction_kg_per_s * velocity_m_per_s
}

/// Terminal velocity under a constant force, m/s.
pub fn terminal_velocity_m_per_s(friction_kg_per_s: f64, force_n: DVec3) -> DVec3 {
    force_n / friction_kg_per_s
}
