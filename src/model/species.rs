//! One particle species (core + shell) and the constants of a pair, derived once from the
//! parameters so that no pair kernel recomputes them.
//!
//! * mass `m = rho_core V_core + rho_shell (V_p - V_core)`, kg
//! * moment `m_dip = M V_core` along +z (fixed, parallel to the field), A m^2
//! * total surface charge `q = 4 pi R^2 sigma`, C
//! * Stokes friction `gamma = 6 pi eta R` (eq. 3), kg/s
//! * Hertz: `E* = E / (2 (1 - nu^2))`, `R* = R / 2` for identical spheres (eq. 2)

use super::parameters::{EPSILON0, MU0, Parameters};
use std::f64::consts::PI;

/// Properties of one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Species {
    /// Particle radius R, m.
    pub radius_m: f64,
    /// Core radius R_c, m.
    pub core_radius_m: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Magnetic moment magnitude along +z, A m^2 (0 when the field is off).
    pub moment_a_m2: f64,
    /// Total surface charge, C.
    pub charge_c: f64,
    /// Stokes friction coefficient gamma = 6 pi eta R, kg/s.
    pub friction_kg_per_s: f64,
}

impl Species {
    /// Derives the species from the parameters.
    pub fn from_parameters(p: &Parameters) -> Self {
        let radius_m = 0.5 * p.particle_diameter_m;
        let core_radius_m = 0.5 * p.core_diameter_m;
        let v_particle = 4.0 / 3.0 * PI * radius_m.powi(3);
        let v_core = 4.0 / 3.0 * PI * core_radius_m.powi(3);
        let mass_kg =
            p.core_density_kg_per_m3 * v_core + p.shell_density_kg_per_m3 * (v_particle - v_core);
        let moment_a_m2 = if p.field_on {
            p.core_magnetisation_a_per_m * v_core
        } else {
            0.0
        };
        Self {
            radius_m,
            core_radius_m,
            mass_kg,
            moment_a_m2,
            charge_c: 4.0 * PI * radius_m * radius_m * p.surface_charge_c_per_m2,
            friction_kg_per_s: 6.0 * PI * p.viscosity_pa_s * radius_m,
        }
    }

    /// Momentum relaxation time tau_p = m / gamma, s.
    pub fn momentum_time_s(&self) -> f64 {
        self.mass_kg / self.friction_kg_per_s
    }

    /// The overdamped time of the last head-to-tail approach of two dipoles, from a centre
    /// distance of 2 d_p to contact, s (infinite without the dipole force): the relative
    /// coordinate obeys `dr/dt = -2 F / gamma` with `F = 6 P / r^4`, `P = mu0 m^2 / (4 pi)`,
    /// so `t = gamma ((2 d)^5 - d^5) / (60 P) = 31 gamma d^5 / (60 P)` (`docs/model.md` §11):
    /// 5.39 us (d_p/d_c)^6 for the paper's M and eta, 16.1 us for 06-C05.
    pub fn last_approach_time_s(&self, p: &Parameters) -> f64 {
        if !p.magnetic_on() || self.moment_a_m2 <= 0.0 {
            return f64::INFINITY;
        }
        let prefactor = MU0 * self.moment_a_m2.powi(2) / (4.0 * PI);
        let d = 2.0 * self.radius_m;
        31.0 * self.friction_kg_per_s * d.powi(5) / (60.0 * prefactor)
    }

    /// The Stokes number of the last approach, `tau_p / t_last` (`docs/model.md` §11: 0.0068 for
    /// 06-C05, 1.3 for 40-C40); 0 without the dipole force. Above about 0.1 collisions are
    /// ballistic.
    pub fn last_approach_stokes_number(&self, p: &Parameters) -> f64 {
        self.momentum_time_s() / self.last_approach_time_s(p)
    }
}

/// Constants of a pair of identical particles, precomputed for the pair kernels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairConstants {
    /// Centre distance at touching, 2R, m.
    pub contact_distance_m: f64,
    /// Hertz prefactor (4/3) E* sqrt(R*), N m^-3/2: F = prefactor * overlap^(3/2).
    pub hertz_prefactor: f64,
    /// Reduced modulus E*, Pa.
    pub reduced_modulus_pa: f64,
    /// Reduced radius R*, m.
    pub reduced_radius_m: f64,
    /// Dipole prefactor mu0 m^2 / (4 pi), J m^3 (energy U = prefactor (1 - 3 cos^2) / r^3).
    pub dipole_prefactor: f64,
    /// Inverse Debye length kappa, 1/m.
    pub kappa_per_m: f64,
    /// EDL prefactor q^2 / (4 pi eps0 eps_r (1 + kappa R)^2), J m (eq. 5).
    pub edl_prefactor: f64,
    /// Centre distance beyond which the EDL force is dropped, m.
    pub edl_cutoff_distance_m: f64,
}

impl PairConstants {
    /// Derives the pair constants.
    pub fn new(p: &Parameters, s: &Species) -> Self {
        let reduced_modulus_pa =
            p.shell_youngs_modulus_pa / (2.0 * (1.0 - p.shell_poisson_ratio.powi(2)));
        let reduced_radius_m = 0.5 * s.radius_m;
        let kappa_per_m = 1.0 / p.debye_length_m;
        let one_plus_ka = 1.0 + kappa_per_m * s.radius_m;
        Self {
            contact_distance_m: 2.0 * s.radius_m,
            hertz_prefactor: 4.0 / 3.0 * reduced_modulus_pa * reduced_radius_m.sqrt(),
            reduced_modulus_pa,
            reduced_radius_m,
            dipole_prefactor: MU0 * s.moment_a_m2 * s.moment_a_m2 / (4.0 * PI),
            kappa_per_m,
            edl_prefactor: s.charge_c * s.charge_c
                / (4.0 * PI * EPSILON0 * p.relative_permittivity * one_plus_ka * one_plus_ka),
            edl_cutoff_distance_m: 2.0 * s.radius_m + p.edl_cutoff_debye_lengths * p.debye_length_m,
        }
    }

    /// Head-to-tail pair force at contact, F_ht = 6 mu0 m^2 / (4 pi d^4), N.
    pub fn head_to_tail_contact_force_n(&self) -> f64 {
        6.0 * self.dipole_prefactor / self.contact_distance_m.powi(4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_match_the_paper() {
        // The paper quotes 9.5e-14 A m^2 (1 um core) and 1.2e-14 (0.5 um core).
        let mut p = Parameters::default();
        let s = Species::from_parameters(&p);
        assert!(
            (s.moment_a_m2 - 1.1875e-14).abs() < 1e-17,
            "{}",
            s.moment_a_m2
        );
        p.core_diameter_m = 1e-6;
        p.particle_diameter_m = 1e-6;
        let s = Species::from_parameters(&p);
        assert!((s.moment_a_m2 - 9.5e-14).abs() < 1e-16, "{}", s.moment_a_m2);
    }

    #[test]
    fn mass_and_momentum_time_match_the_model_reference() {
        // `docs/model.md` §2: 06-C05 m = 6.19e-16 kg, tau_p = 1.10e-7 s.
        let p = Parameters::default();
        let s = Species::from_parameters(&p);
        assert!((s.mass_kg / 6.2e-16 - 1.0).abs() < 0.01, "{}", s.mass_kg);
        assert!((s.momentum_time_s() / 1.10e-7 - 1.0).abs() < 0.01);
    }

    #[test]
    fn last_approach_stokes_numbers_match_the_time_scale_table() {
        // t_last = 5.39 us (d_p/d_c)^6 for the paper's M and eta, and St for the cases of the
        // time-scale table (`docs/model.md` §11) to its two significant digits, so 5 %; the
        // one-digit entries (06-C05 as 0.007, 120-C40's 0.005) to half a unit of that digit.
        let p = Parameters::default();
        let s = Species::from_parameters(&p);
        let t_06 = 5.39e-6 * (0.6f64 / 0.5).powi(6);
        assert!((s.last_approach_time_s(&p) / t_06 - 1.0).abs() < 0.005);
        for (dp_um, dc_um, st, tolerance) in [
            (0.5, 0.5, 0.020, 0.05),
            (0.6, 0.5, 0.007, 0.05),
            (4.0, 4.0, 1.3, 0.05),
            (4.1, 4.0, 1.1, 0.05),
            (4.8, 4.0, 0.44, 0.05),
            (12.0, 4.0, 0.005, 0.05),
        ] {
            let q = Parameters {
                particle_diameter_m: dp_um * 1e-6,
                core_diameter_m: dc_um * 1e-6,
                ..Parameters::default()
            };
            let got = Species::from_parameters(&q).last_approach_stokes_number(&q);
            // One-digit table entries are rounded: allow half a unit of their last digit.
            let allowed = if st < 0.01 { 0.0005 / st } else { tolerance };
            assert!(
                (got / st - 1.0).abs() <= allowed,
                "{dp_um}-{dc_um}: St {got} against {st}"
            );
        }
        // Without the dipole force nothing drives the approach: St = 0.
        let off = Parameters {
            field_on: false,
            ..Parameters::default()
        };
        assert_eq!(
            Species::from_parameters(&off).last_approach_stokes_number(&off),
            0.0
        );
    }
}
