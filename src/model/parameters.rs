//! Every number of a run, in SI units, with its default.
//!
//! Defaults are the paper's Table 1 and, for what the paper leaves out, the project's choices
//! (`docs/model.md` §9 lists each default with its source, §10 the paper's omissions and typos as
//! this project resolves them). The user-facing keys (preset files and `--set key=value`) are
//! listed in [`crate::presets::keys`], which carries each key's unit and allowed range; inside
//! the engine every value is SI.

use std::f64::consts::PI;

/// Vacuum permeability mu0, T m/A.
pub const MU0: f64 = 4.0e-7 * PI;
/// Vacuum permittivity epsilon0, F/m.
pub const EPSILON0: f64 = 8.8541878128e-12;
/// Boltzmann constant, J/K.
pub const BOLTZMANN: f64 = 1.380649e-23;
/// Apery's constant zeta(3): the bond tension of an infinite head-to-tail chain in units of the
/// pair force at contact.
pub const ZETA3: f64 = 1.202056903159594;

/// The time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum IntegratorKind {
    /// The paper's explicit scheme: symplectic (semi-implicit) Euler on m dv/dt = F, with Stokes
    /// drag and the eq. 4 Brownian force held constant over the step.
    Euler,
    /// Inertial Langevin dynamics by the BAOAB splitting (Leimkuhler & Matthews 2013): velocity
    /// Verlet halves around an exact Ornstein-Uhlenbeck step for drag and noise.
    Langevin,
    /// Overdamped Brownian dynamics, Euler-Maruyama: dx = F/gamma dt + sqrt(2 kT dt / gamma) xi.
    Overdamped,
    /// Overdamped Brownian dynamics with hard-sphere contacts (a load solve instead of the Hertz
    /// force) and an adaptive step; bonds get their Hertz state from the Boltzmann weight of
    /// their load. The fast path for scenes without a double layer (`integrate::adaptive`).
    HardSphere,
    /// Overdamped Brownian dynamics with the stiff pair forces (Hertz, double layer) implicit per
    /// pair (backward Euler, `integrate::stiff_pairs`) and the same adaptive step; pairs in a
    /// well get their thermal state from its Boltzmann weight. The fast path for scenes with a
    /// double layer.
    OverdampedImplicit,
    /// Inertial Langevin dynamics with hard-sphere contacts and an adaptive step not held to the
    /// Hertz period: drag and noise integrated exactly over a step with the force held, the
    /// contact loads solved and held over the step as the forces are, with Newton restitution on
    /// the pairs they hold (Moreau-Jean time stepping); bonds get their Hertz
    /// state from the Boltzmann weight of their load (`integrate::adaptive::inertia`). No double
    /// layer.
    InertialHardSphere,
    /// The same inertial step with the stiff pair forces (Hertz, double layer) implicit per pair,
    /// as `overdamped-implicit` solves them; the fast inertial path with a double layer.
    InertialImplicit,
    /// The scene's fastest validated integrator, chosen from the current parameters by
    /// [`Parameters::integrator_in_use`]: `hard-sphere` without and `overdamped-implicit` with
    /// the double layer where inertia is negligible (last-approach Stokes number below
    /// [`Parameters::INERTIAL_STOKES_NUMBER`]), `langevin` otherwise.
    Auto,
}

impl IntegratorKind {
    /// All integrators, in the order shown to users.
    pub const ALL: [IntegratorKind; 8] = [
        Self::Auto,
        Self::Euler,
        Self::Langevin,
        Self::Overdamped,
        Self::HardSphere,
        Self::OverdampedImplicit,
        Self::InertialHardSphere,
        Self::InertialImplicit,
    ];

    /// The name used in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::Langevin => "langevin",
            Self::Overdamped => "overdamped",
            Self::HardSphere => "hard-sphere",
            Self::OverdampedImplicit => "overdamped-implicit",
            Self::InertialHardSphere => "inertial-hard-sphere",
            Self::InertialImplicit => "inertial-implicit",
            Self::Auto => "auto",
        }
    }

    /// Parses a user-facing name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// True for the fixed-step schemes that carry velocities (inertia), whose step resolves the
    /// contact period. `auto` is neither inertial nor adaptive: ask
    /// [`Parameters::integrator_in_use`] what it runs.
    pub fn is_inertial(self) -> bool {
        matches!(self, Self::Euler | Self::Langevin)
    }

    /// True for the adaptive steppers (`integrate::adaptive`), overdamped or inertial: they pick
    /// their own step, end it on the horizon, and take the contact (and, implicit, the EDL) out
    /// of the force pass.
    pub fn is_adaptive(self) -> bool {
        matches!(
            self,
            Self::HardSphere
                | Self::OverdampedImplicit
                | Self::InertialHardSphere
                | Self::InertialImplicit
        )
    }

    /// True for the adaptive steppers that carry velocities (`integrate::adaptive::inertia`).
    pub fn is_adaptive_inertial(self) -> bool {
        matches!(self, Self::InertialHardSphere | Self::InertialImplicit)
    }

    /// True for the adaptive steppers that solve the stiff pair law (Hertz and double layer)
    /// implicitly instead of hard-sphere contacts.
    pub fn solves_stiff_pairs(self) -> bool {
        matches!(self, Self::OverdampedImplicit | Self::InertialImplicit)
    }

    /// True for the hard-sphere steppers, which cannot resolve the double layer.
    pub fn refuses_double_layer(self) -> bool {
        matches!(self, Self::HardSphere | Self::InertialHardSphere)
    }
}

/// The Brownian displacement of an adaptive overdamped step (hard-sphere, overdamped-implicit).
///
/// For a harmonic mode of stiffness `k` and `a = k dt / gamma` (`kT / k` = 1 below): where the
/// mode's force is explicit (the hard-sphere step: the magnetic rolling and bending modes of
/// bonded clusters) Euler samples the variance `1 / (1 - a/2)` and Leimkuhler-Matthews exactly 1.
/// Where it is implicit (backward Euler, the overdamped-implicit step's Hertz and EDL pairs),
/// Euler samples `1 / (1 + a/2)` and Leimkuhler-Matthews `1 / (1 + a)`, further from 1: its
/// draw shared with the next step is damped by the implicit solve before it is added again.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NoiseIncrement {
    /// Euler-Maruyama: `sqrt(2 kT dt / gamma) xi_n`, a fresh draw per step. The stiff bending
    /// and rolling modes of bonded clusters are hot at long steps of the hard-sphere path.
    Euler,
    /// Leimkuhler-Matthews (the high-friction limit of BAOAB; Leimkuhler & Matthews 2013):
    /// `sqrt(2 kT dt / gamma) (xi_n + xi_{n+1}) / 2`, each draw shared by two steps. With an
    /// explicit drift it samples a harmonic mode's variance `kT / k` exactly at any stable step
    /// and configurational averages at second order; free diffusion keeps its mean-square
    /// displacement.
    LeimkuhlerMatthews,
    /// Leimkuhler-Matthews on the hard-sphere path (exact there), Euler on the
    /// overdamped-implicit path (the closer of the two there; [`NoiseIncrement::for_integrator`]).
    Auto,
}

impl NoiseIncrement {
    /// All choices, in the order shown to users.
    pub const ALL: [NoiseIncrement; 3] = [Self::Euler, Self::LeimkuhlerMatthews, Self::Auto];

    /// The name used in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::LeimkuhlerMatthews => "leimkuhler-matthews",
            Self::Auto => "auto",
        }
    }

    /// Parses a user-facing name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The increment `integrator` draws, `Auto` resolved (the inertial and plain overdamped
    /// integrators draw no such increment; for them `Auto` reads as Euler).
    pub fn for_integrator(self, integrator: IntegratorKind) -> NoiseIncrement {
        match self {
            Self::Auto if integrator == IntegratorKind::HardSphere => Self::LeimkuhlerMatthews,
            Self::Auto => Self::Euler,
            chosen => chosen,
        }
    }
}

/// How the far part of the split dipole sum is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DipoleFarSum {
    /// All pairs with the minimum image, O(N^2) (`forces::dipole_split`).
    MinimumImage,
    /// Smooth particle-mesh Ewald, fully periodic, O(N log N) (`forces::ewald`).
    Ewald,
    /// Ewald from [`DipoleFarSum::AUTO_EWALD_FROM_N`] particles on, the minimum image below.
    Auto,
}

impl DipoleFarSum {
    /// All choices, in the order shown to users.
    pub const ALL: [DipoleFarSum; 3] = [Self::MinimumImage, Self::Ewald, Self::Auto];

    /// The particle count from which [`DipoleFarSum::Auto`] takes the Ewald sum.
    pub const AUTO_EWALD_FROM_N: usize = 2000;

    /// The name used in presets and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::MinimumImage => "minimum-image",
            Self::Ewald => "ewald",
            Self::Auto => "auto",
        }
    }

    /// Parses a user-facing name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// True when a run of `n_particles` sums the far field by Ewald.
    pub fn uses_ewald(self, n_particles: usize) -> bool {
        match self {
            Self::MinimumImage => false,
            Self::Ewald => true,
            Self::Auto => n_particles >= Self::AUTO_EWALD_FROM_N,
        }
    }
}

/// All parameters of a run (SI units).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Parameters {
    // --- particles (Table 1, Table 2) ---
    /// Particle (core + shell) diameter d_p, m. Default 0.6 um (case 06-C05).
    pub particle_diameter_m: f64,
    /// Magnetic core diameter d_c, m. Default 0.5 um.
    pub core_diameter_m: f64,
    /// Core density (iron), kg/m^3. Default 7860.
    pub core_density_kg_per_m3: f64,
    /// Shell density (silica), kg/m^3. Default 2200.
    pub shell_density_kg_per_m3: f64,
    /// Core magnetisation M, A/m. Default 0.228 T / mu0 = 1.8144e5 (one tenth of iron's
    /// saturation; `docs/model.md` §10 explains why not the rounded 1.8e5 of Table 1).
    pub core_magnetisation_a_per_m: f64,
    /// Young's modulus of the shell (used for every contact, also RST = 0), Pa. Default 70 GPa.
    pub shell_youngs_modulus_pa: f64,
    /// Poisson's ratio of the shell. Default 0.17 (fused silica).
    pub shell_poisson_ratio: f64,

    // --- fluid and double layer ---
    /// Fluid viscosity eta, Pa s. Default 1e-3 (water).
    pub viscosity_pa_s: f64,
    /// Temperature T, K. Default 298.15.
    pub temperature_k: f64,
    /// Relative permittivity of the fluid. Default 80.
    pub relative_permittivity: f64,
    /// Debye length 1/kappa, m. Default 3 nm (10 mM 1:1 salt).
    pub debye_length_m: f64,
    /// Surface charge density sigma, C/m^2 (0 switches the EDL force off). Default 0.
    pub surface_charge_c_per_m2: f64,

    // --- system ---
    /// Number of particles N. Default 500.
    pub n_particles: usize,
    /// Solid volume fraction phi. Default 0.0039.
    pub volume_fraction: f64,
    /// Applied field on (moments m = M V_core along +z) or off (moments zero). Default on.
    pub field_on: bool,

    // --- which forces (a force that is off costs nothing) ---
    /// Magnetic dipole-dipole force (eq. 6). Default on.
    pub magnetic_force: bool,
    /// Hertz contact force (eq. 2). Default on.
    pub contact_force: bool,
    /// Stokes drag (eq. 3). Default on.
    pub drag_force: bool,
    /// Brownian force (eq. 4). Default on.
    pub brownian_force: bool,
    /// Range of the EDL force in Debye lengths of surface gap; beyond it the force is dropped
    /// (at 12 Debye lengths it is 6e-6 of its contact value). Default 12.
    pub edl_cutoff_debye_lengths: f64,
    /// Dipole sum: 0 means all pairs with the minimum image (default); a positive value is a
    /// spherical cut-off in particle diameters (a diagnostic: short cut-offs corrupt the weak
    /// far-field forces on singlets, `docs/model.md` §7).
    pub dipole_cutoff_dp: f64,
    /// Multiple time stepping of the dipole far field: the far part is recomputed every this many
    /// steps and held in between; the near part (smoothly switched off between
    /// `dipole_near_inner_dp` and `dipole_near_outer_dp`) every step. 1 = no splitting. Default
    /// 100: the held far field then differs from the full minimum-image sum by about 4e-5 of the
    /// rms force (tests/fast_paths.rs).
    pub dipole_far_every_steps: u32,
    /// Multiple time stepping with the adaptive hard-sphere step: the far field is also
    /// recomputed once some particle has moved this far since the last update, in particle
    /// diameters (that step moves up to 0.01 d_p; fixed steps, about 1e-4 d_p, are not checked).
    /// Default 0.1: from a random 06-C05 start, where diffusing singlets make this check decide,
    /// the held far field then stays within 7.9e-4 of the rms force of the full sum at every step
    /// (tests/fast_paths.rs).
    pub dipole_far_max_drift_dp: f64,
    /// Inner radius of the near/far switch, d_p. Default 3.
    pub dipole_near_inner_dp: f64,
    /// Outer radius of the near/far switch, d_p. Default 4.
    pub dipole_near_outer_dp: f64,
    /// How the dipole far field is summed: "minimum-image" (all pairs, nearest image, O(N^2);
    /// 2.8e-4 rms off the periodic forces for a random 06-C05 state), "ewald" (smooth
    /// particle-mesh Ewald of the fully periodic system, O(N log N), 6e-5 rms off a converged
    /// Ewald sum, tests/dipole_ewald.rs; it splits the sum even with `dipole_far_every_steps` = 1)
    /// or "auto": Ewald from 2000 particles on. Default "auto": runs below 2000 particles (the
    /// paper's N = 500) take the minimum image, larger ones the Ewald sum, whose cost per
    /// particle-step grows as log N instead of N (`docs/speed-and-accuracy.md`, "The far field at
    /// large N").
    pub dipole_far_sum: DipoleFarSum,

    // --- integration ---
    /// The integrator. Default `auto`: the scene's fast path where it is validated (hard
    /// spheres without the double layer, the implicit pair law with it), BAOAB where inertia
    /// matters or a fixed step is asked for ([`Parameters::integrator_in_use`]).
    pub integrator: IntegratorKind,
    /// Time step, s; 0 derives it from the case (see `integrate::timestep`). Default 0.
    pub time_step_s: f64,
    /// Fraction of the Hertz contact period used by the automatic inertial step. Default 1/20.
    pub dt_fraction_of_contact_period: f64,
    /// Fraction of the momentum relaxation time m/gamma used by the automatic inertial step.
    /// Default 0.1.
    pub dt_fraction_of_momentum_time: f64,
    /// Fraction of the overdamped stability limit gamma/k used by the automatic overdamped step.
    /// Default 0.1.
    pub dt_fraction_of_overdamped_limit: f64,
    /// Adaptive integrators (hard-sphere, overdamped-implicit): largest drift of a particle in
    /// one adaptive step, in particle diameters. Default 0.01.
    pub hard_sphere_max_drift_dp: f64,
    /// Hard-sphere stepper: the analysis counts a pair within this gap of contact, in particle
    /// diameters, as a possible bond (its Hertz state is then drawn from its load); 0: the drift
    /// limit `hard_sphere_max_drift_dp`, the gap below which the discrete dynamics cannot tell a
    /// pair from touching. The dynamics never read it: two runs that differ only here have the
    /// same trajectory and differ only in their contact metrics, as long as it is within the
    /// step's candidate reach (three drift limits plus an 8-sigma Brownian step, about 0.05 d_p
    /// in 06-C05); beyond that the candidates widen to it, which can change the loads' round-off.
    /// Default 0.
    pub hard_sphere_bond_reach_dp: f64,
    /// Adaptive integrators: the Brownian displacement of a step ([`NoiseIncrement`]). Default
    /// auto: Leimkuhler-Matthews on the hard-sphere path, Euler on the implicit one.
    pub hard_sphere_noise: NoiseIncrement,
    /// Adaptive integrators: rms Brownian displacement per component in the longest step, in
    /// particle diameters (it sets that step, `(x d_p)^2 / 2D`: 1.55e-6 s for 06-C05). Default
    /// 0.0025: a longer step takes fewer steps but more time, as more bonds open and close in
    /// each; once chains have formed the drift limit binds instead (the relaxation of their
    /// bending modes).
    pub hard_sphere_max_noise_dp: f64,
    /// Adaptive integrators: predict each step from the last step's drift speed and take it with
    /// one load solve (two when the prediction is off by half), instead of a deterministic solve
    /// for the step and a second with the noise. Default true (against two solves per step:
    /// `docs/speed-and-accuracy.md`, "The hard-sphere path").
    pub hard_sphere_predict_step: bool,
    /// Adaptive integrators: largest step, s; 0 uses the Brownian limit above. Default 0.
    pub hard_sphere_max_step_s: f64,
    /// Overdamped-implicit integrator: the Newton iterations of a step stop once every pair's
    /// load is within this fraction of F_ht of the force at its end gap, scaled to the weakest
    /// implicit pair's gap error (a pair with relaxation `2 k dt / gamma` = a may be off by
    /// `(1 + a) / (1 + implicit_weak_relaxation)` times this). Default 1e-4: a gap error of at
    /// most 2.5e-11 m per step at the mean step of 06-C05-sigma15, 1.5 % of its rms Brownian
    /// displacement.
    pub implicit_load_tolerance: f64,
    /// Overdamped-implicit integrator: a pair whose relaxation per step `2 k dt / gamma` stays
    /// below this (at both ends of the step) is explicit (its force joins the dipoles) instead of
    /// a member of the implicit solve. Default 0.5.
    pub implicit_weak_relaxation: f64,
    /// Overdamped-implicit integrator: its adaptive step limits are this many times the
    /// hard-sphere path's (`hard_sphere_max_drift_dp` and `hard_sphere_max_noise_dp`, so its
    /// longest step is this factor squared times as long). The stiff pairs are L-stable under
    /// backward Euler at any step; what the limits bound is the error of the explicit forces and
    /// of the free approach. Default 2 (against 1 over 1 s: `docs/speed-and-accuracy.md`).
    pub implicit_limit_scale: f64,

    // --- run ---
    /// Simulated time, s. Default 1e-5.
    pub duration_s: f64,
    /// Interval between metric samples (CSV rows), s; 0 samples 100 times per run (so a long run
    /// is not slowed by analysis nobody asked for: 1 s of 06-C05 sampled every 1e-5 s would
    /// spend a quarter of the fast path's wall time on it). Default 0; read it through
    /// [`Parameters::sample_interval`].
    pub sample_interval_s: f64,
    /// Seed of the initial arrangement and the Brownian noise. Default 1.
    pub seed: u64,
    /// Interval between viewer frames, s; 0 picks about 200 frames per run. Default 0.
    pub frame_interval_s: f64,
    /// Threads for the all-pairs dipole sums, the pass over the Verlet list and the hard-sphere
    /// load solve ([`crate::workers`]); 0 uses every core. The work is split into this many fixed
    /// parts, so the same seed and thread count give the same run. Default 0.
    pub threads: usize,

    // --- neighbours ---
    /// Verlet-list skin, in particle diameters. Default 0.1.
    pub neighbour_skin_dp: f64,

    // --- stability guard ---
    /// Largest allowed Hertz overlap as a fraction of the particle radius. Default 0.05.
    pub guard_max_overlap_fraction_of_radius: f64,
    /// Largest allowed displacement in one step as a fraction of the skin. Default 0.25.
    pub guard_max_step_fraction_of_skin: f64,

    // --- analysis ---
    /// Aligned (non-touching) chains: largest surface gap of a bond, in particle diameters.
    /// Default 0.05 (30 nm for 06-C05, beyond the double-layer gaps of 2-19 nm, `docs/model.md`
    /// §6).
    pub aligned_gap_max_dp: f64,
    /// Aligned chains: largest angle between a bond and the field, degrees. Default 30.
    pub aligned_angle_max_deg: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            particle_diameter_m: 0.6e-6,
            core_diameter_m: 0.5e-6,
            core_density_kg_per_m3: 7860.0,
            shell_density_kg_per_m3: 2200.0,
            core_magnetisation_a_per_m: 0.228 / MU0,
            shell_youngs_modulus_pa: 70e9,
            shell_poisson_ratio: 0.17,
            viscosity_pa_s: 1e-3,
            temperature_k: 298.15,
            relative_permittivity: 80.0,
            debye_length_m: 3e-9,
            surface_charge_c_per_m2: 0.0,
            n_particles: 500,
            volume_fraction: 0.0039,
            field_on: true,
            magnetic_force: true,
            contact_force: true,
            drag_force: true,
            brownian_force: true,
            edl_cutoff_debye_lengths: 12.0,
            dipole_cutoff_dp: 0.0,
            dipole_far_every_steps: 100,
            dipole_far_max_drift_dp: 0.1,
            dipole_near_inner_dp: 3.0,
            dipole_near_outer_dp: 4.0,
            dipole_far_sum: DipoleFarSum::Auto,
            integrator: IntegratorKind::Auto,
            time_step_s: 0.0,
            dt_fraction_of_contact_period: 0.05,
            dt_fraction_of_momentum_time: 0.1,
            dt_fraction_of_overdamped_limit: 0.1,
            hard_sphere_max_drift_dp: 0.01,
            hard_sphere_bond_reach_dp: 0.0,
            hard_sphere_noise: NoiseIncrement::Auto,
            hard_sphere_max_noise_dp: 0.0025,
            hard_sphere_predict_step: true,
            hard_sphere_max_step_s: 0.0,
            implicit_load_tolerance: 1e-4,
            implicit_weak_relaxation: 0.5,
            implicit_limit_scale: 2.0,
            duration_s: 1e-5,
            sample_interval_s: 0.0,
            seed: 1,
            frame_interval_s: 0.0,
            threads: 0,
            neighbour_skin_dp: 0.1,
            guard_max_overlap_fraction_of_radius: 0.05,
            guard_max_step_fraction_of_skin: 0.25,
            aligned_gap_max_dp: 0.05,
            aligned_angle_max_deg: 30.0,
        }
    }
}

impl Parameters {
    /// Samples per run when `sample_interval_s` is 0.
    pub const DEFAULT_SAMPLES_PER_RUN: f64 = 100.0;

    /// The interval between metric samples, s: `sample_interval_s`, or a hundredth of the run
    /// when that is 0, never longer than the run.
    pub fn sample_interval(&self) -> f64 {
        let interval = if self.sample_interval_s > 0.0 {
            self.sample_interval_s
        } else {
            self.duration_s / Self::DEFAULT_SAMPLES_PER_RUN
        };
        interval.min(self.duration_s)
    }

    /// Relative shell thickness RST = (d_p - d_c) / d_p (eq. 7).
    pub fn relative_shell_thickness(&self) -> f64 {
        (self.particle_diameter_m - self.core_diameter_m) / self.particle_diameter_m
    }

    /// Thermal energy kT, J.
    pub fn thermal_energy_j(&self) -> f64 {
        BOLTZMANN * self.temperature_k
    }

    /// True when the EDL force acts (sigma > 0).
    pub fn edl_on(&self) -> bool {
        self.surface_charge_c_per_m2 > 0.0
    }

    /// True when the dipole force acts (switched on, field on, non-zero core).
    pub fn magnetic_on(&self) -> bool {
        self.magnetic_force
            && self.field_on
            && self.core_diameter_m > 0.0
            && self.core_magnetisation_a_per_m > 0.0
    }

    /// The thread count in force: `threads`, or the number of cores when it is 0.
    pub fn resolved_threads(&self) -> usize {
        if self.threads > 0 {
            self.threads
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }

    /// True when the Brownian force acts.
    pub fn brownian_on(&self) -> bool {
        self.brownian_force && self.temperature_k > 0.0
    }

    /// The last-approach Stokes number from which `integrator = auto` keeps inertia (BAOAB):
    /// 0.1. The fast paths are overdamped; `docs/model.md` §11 tabulates St: 0.0068 for 06-C05
    /// and below 0.09 for every shipped case but the large cores with thin shells (20-C20,
    /// 40-C40, 41-C40, 48-C40, 60-C40: 0.13-1.3), whose collisions are ballistic.
    pub const INERTIAL_STOKES_NUMBER: f64 = 0.1;

    /// The factor of the adaptive step limits: `implicit_limit_scale` on the implicit path, 1 on
    /// the hard-sphere path.
    pub fn adaptive_limit_scale(&self) -> f64 {
        if self.integrator_in_use() == IntegratorKind::OverdampedImplicit {
            self.implicit_limit_scale
        } else {
            1.0
        }
    }

    /// The largest drift in one adaptive step, particle diameters: `hard_sphere_max_drift_dp`,
    /// times `implicit_limit_scale` on the implicit path.
    pub fn adaptive_max_drift_dp(&self) -> f64 {
        self.hard_sphere_max_drift_dp * self.adaptive_limit_scale()
    }

    /// The rms Brownian displacement per component in the longest adaptive step, particle
    /// diameters: `hard_sphere_max_noise_dp`, times `implicit_limit_scale` on the implicit path.
    pub fn adaptive_max_noise_dp(&self) -> f64 {
        self.hard_sphere_max_noise_dp * self.adaptive_limit_scale()
    }

    /// The integrator this parameter set runs: `integrator`, or for `auto` the scene's fastest
    /// validated choice at these parameters:
    ///
    /// * `langevin` (BAOAB, the faithful path) when inertia matters (the last-approach Stokes
    ///   number of [`crate::model::Species::last_approach_stokes_number`] is at least
    ///   [`Self::INERTIAL_STOKES_NUMBER`]), when a fixed step is asked for (`time_step_s` > 0),
    ///   or when a force the fast paths need is off (drag: their mobility; contact: they
    ///   impose it);
    /// * otherwise `overdamped-implicit` while the double layer is on and `hard-sphere` while
    ///   it is off, so a schedule entry or a live control that switches it changes the stepper
    ///   (both integrate the same overdamped dynamics).
    pub fn integrator_in_use(&self) -> IntegratorKind {
        if self.integrator != IntegratorKind::Auto {
            return self.integrator;
        }
        let species = crate::model::Species::from_parameters(self);
        let inertial = species.last_approach_stokes_number(self) >= Self::INERTIAL_STOKES_NUMBER;
        if inertial || self.time_step_s > 0.0 || !self.drag_force || !self.contact_force {
            IntegratorKind::Langevin
        } else if self.edl_on() {
            IntegratorKind::OverdampedImplicit
        } else {
            IntegratorKind::HardSphere
        }
    }
}
