//! Physics validation of the integrators: the statistical-mechanics checks B1-B4 (free
//! diffusion, equipartition, a harmonic trap, drift under a constant force) and the
//! convergence-order checks E1-E5 (two-body approaches, a Hertz collision, Euler-Maruyama's
//! strong and weak orders).
//!
//! Every expected value is computed here from the physical constants (not from the engine's
//! derived species), and every statistical tolerance is 4 sigma of its estimator; the sigma of
//! each estimator is stated next to it. Slopes are least-squares fits of log(error) against
//! log(dt) over 4-5 step sizes, with a tolerance of +-0.15.
//!
//! Where the engine's `Simulation` cannot express the set-up (an external harmonic or constant
//! force), the tests drive `coreshell_view::integrate::Integrator` directly, with the engine's own
//! coefficients and its own `NoiseSource`. E4 and E5 need the Wiener increments the engine drew:
//! a clone of the `NoiseSource`, taken just before a step, replays exactly the normals the step
//! draws (one `standard_normal()` per particle, in particle order), so the exact
//! Ornstein-Uhlenbeck solution is driven by the same increments as the scheme.
//!
//! Run with `cargo test --release --test statistics -- --nocapture` to see the measured values.

mod common;

use common::REL_SD_SQUARED_DISPLACEMENT;
use coreshell_view::forces::brownian::NoiseSource;
use coreshell_view::integrate::{Integrator, IntegratorInputs};
use coreshell_view::model::{IntegratorKind, Parameters, Particles};
use coreshell_view::simulation::Simulation;
use glam::DVec3;
use std::f64::consts::PI;
use std::time::Instant;

// ---------------------------------------------------------------------------------------------
// Physical constants of a case, computed independently of the engine
// ---------------------------------------------------------------------------------------------

/// The derived constants of a parameter set, from the definitions of `docs/model.md` §2.
#[derive(Clone, Copy, Debug)]
struct Phys {
    /// kT, J.
    kt: f64,
    /// Stokes friction gamma = 3 pi eta d_p, kg/s.
    gamma: f64,
    /// Particle mass, kg.
    mass: f64,
    /// Momentum relaxation time tau_p = m / gamma, s.
    tau: f64,
    /// Diffusion coefficient D = kT / gamma, m^2/s.
    diff: f64,
    /// Particle diameter, m.
    d: f64,
    /// Dipole moment m = M V_core, A m^2.
    moment: f64,
}

fn phys(p: &Parameters) -> Phys {
    let kt = 1.380649e-23 * p.temperature_k;
    let gamma = 3.0 * PI * p.viscosity_pa_s * p.particle_diameter_m;
    let v_core = PI / 6.0 * p.core_diameter_m.powi(3);
    let v_p = PI / 6.0 * p.particle_diameter_m.powi(3);
    let mass = p.core_density_kg_per_m3 * v_core + p.shell_density_kg_per_m3 * (v_p - v_core);
    Phys {
        kt,
        gamma,
        mass,
        tau: mass / gamma,
        diff: kt / gamma,
        d: p.particle_diameter_m,
        moment: p.core_magnetisation_a_per_m * v_core,
    }
}

/// Case 05-C05 (d_p = d_c = 0.5 um, RST 0), otherwise the defaults.
fn case_05_c05() -> Parameters {
    Parameters {
        particle_diameter_m: 0.5e-6,
        core_diameter_m: 0.5e-6,
        ..Parameters::default()
    }
}

/// Case 40-C40 (d_p = d_c = 4 um, RST 0): the most inertial case (St = 1.3, `docs/model.md`
/// §11).
fn case_40_c40() -> Parameters {
    Parameters {
        particle_diameter_m: 4e-6,
        core_diameter_m: 4e-6,
        ..Parameters::default()
    }
}

/// 05-C05, N = 500 at phi = 0.0039, Brownian motion and drag only (no dipoles, no contacts).
fn free_brownian(kind: IntegratorKind, dt_s: f64, seed: u64) -> Parameters {
    Parameters {
        magnetic_force: false,
        contact_force: false,
        drag_force: true,
        brownian_force: true,
        n_particles: 500,
        integrator: kind,
        time_step_s: dt_s,
        seed,
        ..case_05_c05()
    }
}

/// Two particles in a box so large (phi = 1e-6, L = 101.5 d_p) that periodic images play no role.
fn two_body(base: Parameters, kind: IntegratorKind, dt_s: f64) -> Parameters {
    Parameters {
        n_particles: 2,
        volume_fraction: 1e-6,
        brownian_force: false,
        integrator: kind,
        time_step_s: dt_s,
        ..base
    }
}

/// Positions (units of d_p) of a pair on a line along z through the box centre, `r0_dp` apart.
fn pair_along_z(p: &Parameters, r0_dp: f64) -> [DVec3; 2] {
    let c = 0.5 * (PI * p.n_particles as f64 / (6.0 * p.volume_fraction)).cbrt();
    [
        DVec3::new(c, c, c - 0.5 * r0_dp),
        DVec3::new(c, c, c + 0.5 * r0_dp),
    ]
}

/// Engine integrator for one species with the given switches.
fn integrator(kind: IntegratorKind, dt_s: f64, ph: &Phys, noise: bool) -> Integrator {
    Integrator::new(IntegratorInputs {
        kind,
        dt_s,
        mass_kg: ph.mass,
        friction_kg_per_s: ph.gamma,
        thermal_energy_j: if noise { ph.kt } else { 0.0 },
    })
}

/// Least-squares slope of log(err) against log(dt).
fn log_log_slope(dt: &[f64], err: &[f64]) -> f64 {
    assert_eq!(dt.len(), err.len());
    let x: Vec<f64> = dt.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Mean and standard error of the mean of independent samples.
fn mean_and_sem(samples: &[f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn unwrapped(sim: &Simulation) -> Vec<DVec3> {
    let l = sim.periodic_box().length_m;
    let st = sim.state();
    (0..st.len()).map(|i| st.unwrapped_m(i, l)).collect()
}

#[test]
fn constants_of_05_c05_match_the_hand_computed_values() {
    // Computed by hand from `docs/model.md` §2: m = 5.1e-16 kg, tau_p = 1.09e-7 s,
    // D = 8.735e-13 m^2/s, kT/m = 8.0e-6.
    let ph = phys(&case_05_c05());
    assert!(
        (ph.mass / 5.144e-16 - 1.0).abs() < 1e-3,
        "m = {:e}",
        ph.mass
    );
    assert!(
        (ph.tau / 1.0916e-7 - 1.0).abs() < 1e-3,
        "tau_p = {:e}",
        ph.tau
    );
    assert!(
        (ph.diff / 8.735e-13 - 1.0).abs() < 1e-3,
        "D = {:e}",
        ph.diff
    );
    assert!(
        (ph.kt / ph.mass / 8.0e-6 - 1.0).abs() < 0.01,
        "kT/m = {:e}",
        ph.kt / ph.mass
    );
}

// ---------------------------------------------------------------------------------------------
// B1: free diffusion
// ---------------------------------------------------------------------------------------------

/// B1, overdamped: MSD(t) / 6Dt = 1. Euler-Maruyama is exact for free diffusion at any dt, so
/// there is no discretisation bias. N = 500 particles, W = 100 non-overlapping windows of
/// t = 1000 dt = 1e-4 s (about 900 tau_p); window displacements are independent (independent
/// increments). Estimator: relative sigma = 0.8165 / sqrt(N W) = 0.00365, tolerance 4 sigma =
/// 1.46 %. The one-step MSD / 6 D dt uses N x 1e5 samples: sigma = 0.8165 / sqrt(5e7) = 1.15e-4.
#[test]
fn b1_overdamped_free_diffusion_msd_is_6_d_t() {
    let started = Instant::now();
    let dt = 1e-7;
    let p = free_brownian(IntegratorKind::Overdamped, dt, 11);
    let ph = phys(&p);
    let mut sim = Simulation::new(p.clone(), None).expect("placement");
    assert_eq!(sim.dt_s(), dt);
    let n = sim.state().len();
    let (windows, steps) = (100usize, 1000usize);
    let mut window_sum = 0.0;
    let mut step_sum = 0.0;
    let mut start = unwrapped(&sim);
    let mut last = start.clone();
    for _ in 0..windows {
        let t0 = sim.time_s();
        for _ in 0..steps {
            sim.step().expect("no blow-up");
            let now = unwrapped(&sim);
            step_sum += now
                .iter()
                .zip(&last)
                .map(|(a, b)| (*a - *b).length_squared())
                .sum::<f64>();
            last = now;
        }
        let t = sim.time_s() - t0;
        assert!((t / (steps as f64 * dt) - 1.0).abs() < 1e-9);
        window_sum += last
            .iter()
            .zip(&start)
            .map(|(a, b)| (*a - *b).length_squared())
            .sum::<f64>()
            / (6.0 * ph.diff * t);
        start = last.clone();
    }
    let ratio = window_sum / (n * windows) as f64;
    let sigma = REL_SD_SQUARED_DISPLACEMENT / ((n * windows) as f64).sqrt();
    let step_ratio = step_sum / (n * windows * steps) as f64 / (6.0 * ph.diff * dt);
    let step_sigma = REL_SD_SQUARED_DISPLACEMENT / ((n * windows * steps) as f64).sqrt();
    eprintln!(
        "B1 overdamped: MSD/6Dt = {ratio:.5} (4 sigma {:.5}); one-step MSD/6D dt = {step_ratio:.6} \
         (4 sigma {:.6}); {:.1?}",
        4.0 * sigma,
        4.0 * step_sigma,
        started.elapsed()
    );
    assert!((ratio - 1.0).abs() < 4.0 * sigma, "MSD/6Dt = {ratio}");
    assert!(
        (step_ratio - 1.0).abs() < 4.0 * step_sigma,
        "one-step MSD/6D dt = {step_ratio}"
    );
}

/// B1, inertial Langevin (BAOAB, dt = 0.05 tau_p): MSD(t) = 6D [t - tau_p (1 - e^{-t/tau_p})]
/// at t = tau_p/4, tau_p, 4 tau_p, after 10 tau_p of thermalisation from rest. W = 200 windows,
/// each 4 tau_p long and followed by a 5 tau_p gap (velocity memory e^-5; the induced correlation
/// between windows is below 1e-3). Estimator: relative sigma = 0.8165 / sqrt(500 x 200) = 0.00258
/// at every lag, tolerance 4 sigma = 1.03 %. The BAOAB
/// discretisation bias at dt = 0.05 tau_p is -0.14 %, -0.015 %, +0.014 % at the three lags
/// (computed from the exact discrete velocity autocorrelation), well inside.
#[test]
fn b1_langevin_free_diffusion_msd_follows_the_inertial_formula() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let dt = 0.05 * ph.tau;
    let p = free_brownian(IntegratorKind::Langevin, dt, 12);
    let mut sim = Simulation::new(p, None).expect("placement");
    let n = sim.state().len();
    for _ in 0..200 {
        sim.step().expect("no blow-up");
    }
    let lags = [5usize, 20, 80];
    let (windows, gap) = (200usize, 100usize);
    let mut sums = [0.0f64; 3];
    for _ in 0..windows {
        let start = unwrapped(&sim);
        for s in 1..=80usize {
            sim.step().expect("no blow-up");
            if let Some(k) = lags.iter().position(|&l| l == s) {
                let now = unwrapped(&sim);
                sums[k] += now
                    .iter()
                    .zip(&start)
                    .map(|(a, b)| (*a - *b).length_squared())
                    .sum::<f64>();
            }
        }
        for _ in 0..gap {
            sim.step().expect("no blow-up");
        }
    }
    let sigma = REL_SD_SQUARED_DISPLACEMENT / ((n * windows) as f64).sqrt();
    for (k, &lag) in lags.iter().enumerate() {
        let t = lag as f64 * dt;
        let expected = 6.0 * ph.diff * (t - ph.tau * (1.0 - (-t / ph.tau).exp()));
        let ratio = sums[k] / (n * windows) as f64 / expected;
        eprintln!(
            "B1 langevin: t = {:.2} tau_p: MSD / 6D[t - tau(1 - e^(-t/tau))] = {ratio:.5} \
             (4 sigma {:.5})",
            t / ph.tau,
            4.0 * sigma
        );
        assert!(
            (ratio - 1.0).abs() < 4.0 * sigma,
            "lag {lag}: ratio {ratio}"
        );
    }
    eprintln!("B1 langevin: {:.1?}", started.elapsed());
}

/// B1 with the engine's automatic step (time_step_s = 0), overdamped, contact and magnetism off:
/// the natural way to run the free-diffusion check. The run must not trip the stability guard,
/// and MSD / 6Dt = 1 over 20 windows of 100 steps (relative sigma = 0.0365 / sqrt(20),
/// tolerance 4 sigma = 3.3 %). A guard trip here means the automatic step and the guard disagree:
/// the free-diffusion step of `integrate::timestep` makes the rms 3-D displacement per step 1 %
/// of d_p, while the guard stops a run at 2.5 % of d_p (0.25 x the 0.1 d_p skin), i.e. 4.33
/// sigma per component: P(trip per particle-step) = 3.1e-4, about 14 % per step for N = 500.
#[test]
fn b1_overdamped_free_diffusion_runs_at_the_automatic_time_step() {
    let started = Instant::now();
    let p = free_brownian(IntegratorKind::Overdamped, 0.0, 13);
    let ph = phys(&p);
    let mut sim = Simulation::new(p, None).expect("placement");
    let dt = sim.dt_s();
    let guard_m = 0.25 * 0.1 * ph.d;
    let rms_step_m = (6.0 * ph.diff * dt).sqrt();
    eprintln!(
        "B1 automatic step: dt = {dt:.3e} s, rms 3-D step {:.4} d_p, guard {:.4} d_p",
        rms_step_m / ph.d,
        guard_m / ph.d
    );
    let n = sim.state().len();
    let (windows, steps) = (20usize, 100usize);
    let mut sum = 0.0;
    let mut start = unwrapped(&sim);
    for w in 0..windows {
        let t0 = sim.time_s();
        for s in 0..steps {
            if let Err(e) = sim.step() {
                panic!(
                    "automatic step dt = {dt:.3e} s (rms 3-D step {:.4} d_p vs guard {:.4} d_p) \
                     tripped the guard after {} steps: {e}",
                    rms_step_m / ph.d,
                    guard_m / ph.d,
                    w * steps + s
                );
            }
        }
        let now = unwrapped(&sim);
        let t = sim.time_s() - t0;
        sum += now
            .iter()
            .zip(&start)
            .map(|(a, b)| (*a - *b).length_squared())
            .sum::<f64>()
            / (6.0 * ph.diff * t);
        start = now;
    }
    let ratio = sum / (n * windows) as f64;
    let sigma = REL_SD_SQUARED_DISPLACEMENT / ((n * windows) as f64).sqrt();
    eprintln!(
        "B1 automatic step: MSD/6Dt = {ratio:.4} (4 sigma {:.4}); {:.1?}",
        4.0 * sigma,
        started.elapsed()
    );
    assert!((ratio - 1.0).abs() < 4.0 * sigma, "MSD/6Dt = {ratio}");
}

// ---------------------------------------------------------------------------------------------
// B2: equipartition
// ---------------------------------------------------------------------------------------------

/// <v_x^2> m / kT over `steps` steps after `burn` steps, with the estimator's sigma for a
/// Gaussian AR(1) velocity of one-step correlation `c`:
/// Var(mean of v^2) = 2 (kT/m)^2 (1 + c^2) / (1 - c^2) / (3 N steps).
fn equipartition(kind: IntegratorKind, dt: f64, c: f64, burn: usize, steps: usize) -> (f64, f64) {
    let ph = phys(&case_05_c05());
    let p = free_brownian(kind, dt, 21);
    let mut sim = Simulation::new(p, None).expect("placement");
    for _ in 0..burn {
        sim.step().expect("no blow-up");
    }
    let n = sim.state().len();
    let mut sum = 0.0;
    for _ in 0..steps {
        sim.step().expect("no blow-up");
        sum += sim
            .state()
            .velocity_m_per_s
            .iter()
            .map(|v| v.length_squared())
            .sum::<f64>();
    }
    let samples = (3 * n * steps) as f64;
    let ratio = sum / samples * ph.mass / ph.kt;
    let sigma = (2.0 * (1.0 + c * c) / (1.0 - c * c) / samples).sqrt();
    (ratio, sigma)
}

/// B2, BAOAB at dt = tau_p: on a free particle the O step is the exact OU update, so
/// <v^2> m/kT = 1 exactly. One-step velocity correlation c = e^-1, 2e4 steps x 500 x 3 samples:
/// sigma = sqrt(2 x 1.313 / 3e7) = 2.96e-4, tolerance 4 sigma = 0.12 %.
#[test]
fn b2_langevin_equipartition_is_exact_at_dt_tau_p() {
    let started = Instant::now();
    let tau = phys(&case_05_c05()).tau;
    let (ratio, sigma) = equipartition(IntegratorKind::Langevin, tau, (-1.0f64).exp(), 20, 20_000);
    eprintln!(
        "B2 langevin dt = tau_p: <v^2> m/kT = {ratio:.5} (expected 1, 4 sigma {:.5}); {:.1?}",
        4.0 * sigma,
        started.elapsed()
    );
    assert!((ratio - 1.0).abs() < 4.0 * sigma, "<v^2> m/kT = {ratio}");
}

/// B2, the paper's explicit Euler at dt = 0.02 tau_p: the stationary variance of
/// v' = (1 - a) v + noise (a = dt/tau_p) is (kT/m) / (1 - a/2) = 1.010101 kT/m. One-step
/// correlation c = 0.98, 1e5 steps x 500 x 3 samples: sigma = sqrt(2 x 49.5 / 1.5e8) = 8.1e-4,
/// tolerance 4 sigma = 0.32 %; the unbiased value 1 is 12 sigma away, so the test tells them apart.
#[test]
fn b2_euler_equipartition_has_the_known_bias_at_dt_0_02_tau_p() {
    let started = Instant::now();
    let tau = phys(&case_05_c05()).tau;
    let a = 0.02;
    let (ratio, sigma) = equipartition(IntegratorKind::Euler, a * tau, 1.0 - a, 500, 100_000);
    let expected = 1.0 / (1.0 - 0.5 * a);
    eprintln!(
        "B2 euler dt = 0.02 tau_p: <v^2> m/kT = {ratio:.5} (expected {expected:.5}, 4 sigma \
         {:.5}); {:.1?}",
        4.0 * sigma,
        started.elapsed()
    );
    assert!(
        (ratio - expected).abs() < 4.0 * sigma,
        "<v^2> m/kT = {ratio}"
    );
}

// ---------------------------------------------------------------------------------------------
// B3 and E5: harmonic trap
// ---------------------------------------------------------------------------------------------

/// Stationary <x^2> k/kT of the engine's scheme in a harmonic trap F = -k x, from `chains`
/// independent particles (3 components each) run `steps` steps after `burn` steps. Returns the
/// per-component chain means (independent samples of the time average).
fn trap_chain_means(
    integ: &Integrator,
    k: f64,
    kt: f64,
    chains: usize,
    burn: usize,
    steps: usize,
    seed: u64,
) -> Vec<f64> {
    let mut st = Particles::at_rest(vec![DVec3::ZERO; chains]);
    let mut noise = NoiseSource::new(seed, 7);
    let mut f = vec![DVec3::ZERO; chains];
    let mut acc = vec![DVec3::ZERO; chains];
    for s in 0..burn + steps {
        for (fi, x) in f.iter_mut().zip(&st.position_m) {
            *fi = -k * *x;
        }
        integ.before_forces(&mut st, &f, &mut noise);
        for (fi, x) in f.iter_mut().zip(&st.position_m) {
            *fi = -k * *x;
        }
        integ.after_forces(&mut st, &f);
        if s >= burn {
            for (a, x) in acc.iter_mut().zip(&st.position_m) {
                *a += *x * *x;
            }
        }
    }
    let scale = k / kt / steps as f64;
    acc.iter()
        .flat_map(|a| [a.x * scale, a.y * scale, a.z * scale])
        .collect()
}

/// B3, overdamped Euler-Maruyama, k dt / gamma = 0.1: <x^2> k/kT = 1/(1 - 0.05) = 1.052632.
/// x is AR(1) with c = 0.9, so Var(mean of x^2) = 2 (kT/k)^2 (1 + c^2)/(1 - c^2) / samples;
/// 100 particles x 3 x 1e5 steps: sigma = sqrt(2 x 9.526 / 3e7) = 7.97e-4, tolerance
/// 4 sigma = 0.32 % (the correct-amplitude value 1 is 66 sigma away). The tolerance uses the
/// spread of the 300 independent chain means, which agrees with the analytic sigma.
#[test]
fn b3_overdamped_harmonic_trap_has_the_euler_maruyama_variance() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let dt = 1e-6;
    let a = 0.1;
    let k = a * ph.gamma / dt;
    let integ = integrator(IntegratorKind::Overdamped, dt, &ph, true);
    let means = trap_chain_means(&integ, k, ph.kt, 100, 400, 100_000, 31);
    let (ratio, sem) = mean_and_sem(&means);
    let c: f64 = 1.0 - a;
    let sigma = (2.0 * (1.0 + c * c) / (1.0 - c * c) / (300.0 * 1e5)).sqrt();
    let expected = 1.0 / (1.0 - 0.5 * a);
    eprintln!(
        "B3 overdamped k dt/gamma = 0.1: <x^2> k/kT = {ratio:.5} (expected {expected:.5}; sigma \
         analytic {sigma:.2e}, from chains {sem:.2e}); {:.1?}",
        started.elapsed()
    );
    assert!(
        (sem / sigma - 1.0).abs() < 0.25,
        "chain spread {sem} vs analytic {sigma}"
    );
    assert!(
        (ratio - expected).abs() < 4.0 * sigma,
        "<x^2> k/kT = {ratio}"
    );
}

/// B3, BAOAB in a harmonic trap samples the configurational distribution exactly at any stable
/// step (Leimkuhler & Matthews 2013): <x^2> k/kT = 1 at omega dt = 1 and gamma dt / m = 1.
/// Sigma from the spread of 300 independent chain means (each 2e5 steps, correlation time of x^2
/// about 2 steps): about 3e-4 relative, tolerance 4 sigma.
#[test]
fn b3_langevin_harmonic_trap_samples_kt_over_k_exactly() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let dt = ph.tau;
    let k = ph.mass / (dt * dt);
    let integ = integrator(IntegratorKind::Langevin, dt, &ph, true);
    let means = trap_chain_means(&integ, k, ph.kt, 100, 100, 200_000, 32);
    let (ratio, sem) = mean_and_sem(&means);
    eprintln!(
        "B3 langevin omega dt = 1: <x^2> k/kT = {ratio:.5} (expected 1, 4 sigma {:.5}); {:.1?}",
        4.0 * sem,
        started.elapsed()
    );
    assert!(sem < 1e-3, "sigma {sem}");
    assert!((ratio - 1.0).abs() < 4.0 * sem, "<x^2> k/kT = {ratio}");
}

/// Exact OU update over one step of the trap, given the engine's normal `xi` of that step:
/// with theta = k/gamma, u = theta dt, the step's Wiener increment is dW = sqrt(dt) xi, and the
/// stochastic integral I = int_0^dt e^{-theta (dt - s)} dW(s) is Gaussian with
/// Cov(I, dW) = (1 - e^-u)/theta and Var(I) = (1 - e^-2u)/(2 theta). Sampling I from its law
/// conditional on dW (with an independent normal `eta`) gives the exact solution
/// x(t + dt) = e^-u x(t) + sqrt(2 kT / gamma) I driven by the same Brownian path.
#[derive(Clone, Copy, Debug)]
struct ExactOu {
    decay: f64,
    /// sqrt(2kT/gamma) * Cov(I, dW)/dt * sqrt(dt): coefficient of xi.
    xi_coef: f64,
    /// sqrt(2kT/gamma) * sqrt(Var(I | dW)): coefficient of eta.
    eta_coef: f64,
}

impl ExactOu {
    fn new(theta: f64, dt: f64, kt: f64, gamma: f64) -> Self {
        let u = theta * dt;
        let one_minus_e = -(-u).exp_m1();
        let one_minus_e2 = -(-2.0 * u).exp_m1();
        let cov = one_minus_e / theta;
        let var_i = one_minus_e2 / (2.0 * theta);
        let var_cond = (var_i - cov * cov / dt).max(0.0);
        let amp = (2.0 * kt / gamma).sqrt();
        Self {
            decay: (-u).exp(),
            xi_coef: amp * cov / dt.sqrt(),
            eta_coef: amp * var_cond.sqrt(),
        }
    }

    fn step(&self, x: DVec3, xi: DVec3, eta: DVec3) -> DVec3 {
        self.decay * x + self.xi_coef * xi + self.eta_coef * eta
    }
}

/// Runs the engine's overdamped scheme in the trap next to the exact OU solution driven by the
/// same increments; calls `visit(step, em, exact)` after every step.
#[allow(clippy::too_many_arguments)]
fn coupled_trap(
    ph: &Phys,
    k: f64,
    dt: f64,
    chains: usize,
    steps: usize,
    x0: DVec3,
    seed: u64,
    mut visit: impl FnMut(usize, &[DVec3], &[DVec3]),
) {
    let integ = integrator(IntegratorKind::Overdamped, dt, ph, true);
    let exact = ExactOu::new(k / ph.gamma, dt, ph.kt, ph.gamma);
    let mut st = Particles::at_rest(vec![x0; chains]);
    let mut ex = vec![x0; chains];
    let mut noise = NoiseSource::new(seed, 3);
    let mut own = NoiseSource::new(seed, 4);
    let mut f = vec![DVec3::ZERO; chains];
    for s in 0..steps {
        for (fi, x) in f.iter_mut().zip(&st.position_m) {
            *fi = -k * *x;
        }
        let mut replay = noise.clone();
        integ.before_forces(&mut st, &f, &mut noise);
        for x in ex.iter_mut() {
            let xi = replay.standard_normal();
            *x = exact.step(*x, xi, own.standard_normal());
        }
        for (fi, x) in f.iter_mut().zip(&st.position_m) {
            *fi = -k * *x;
        }
        integ.after_forces(&mut st, &f);
        visit(s, &st.position_m, &ex);
    }
}

/// E4, strong order of the noise: OU process x' = -theta x + sqrt(2kT/gamma) W' with
/// theta = k/gamma, from x0 = 2 sqrt(kT/k) (each axis) to T = 2/theta. The engine's
/// Euler-Maruyama step and the exact solution are driven by the same Wiener increments (replayed
/// from a clone of the engine's NoiseSource; the part of the exact stochastic integral not fixed
/// by dW is drawn from a second, independent NoiseSource). Error = E[(x_EM(T) - x(T))^2]^{1/2}
/// over 3 x 4000 paths per step size (relative sigma of an rms from 12000 samples about 0.6 %),
/// theta dt = 2/10 ... 2/160. Expected slope 1 (additive noise: EM = Milstein).
#[test]
fn e4_euler_maruyama_strong_order_is_one() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let theta = 1e5;
    let k = theta * ph.gamma;
    let t_end = 2.0 / theta;
    let x0 = DVec3::splat(2.0 * (ph.kt / k).sqrt());
    let chains = 4000;
    let mut dts = Vec::new();
    let mut errs = Vec::new();
    for (level, steps) in [10usize, 20, 40, 80, 160].into_iter().enumerate() {
        let dt = t_end / steps as f64;
        let mut sq = 0.0;
        coupled_trap(
            &ph,
            k,
            dt,
            chains,
            steps,
            x0,
            40 + level as u64,
            |s, em, ex| {
                if s + 1 == steps {
                    sq = em
                        .iter()
                        .zip(ex)
                        .map(|(a, b)| (*a - *b).length_squared())
                        .sum::<f64>();
                }
            },
        );
        let rms = (sq / (3 * chains) as f64).sqrt() / (ph.kt / k).sqrt();
        eprintln!(
            "E4: theta dt = {:.4}: rms strong error / sqrt(kT/k) = {rms:.4e}",
            theta * dt
        );
        dts.push(dt);
        errs.push(rms);
    }
    let slope = log_log_slope(&dts, &errs);
    eprintln!(
        "E4: slope {slope:.3} (expected 1 +- 0.15); {:.1?}",
        started.elapsed()
    );
    assert!((slope - 1.0).abs() < 0.15, "strong order slope {slope}");
}

/// E5, weak order: the B3 bias <x^2> k/kT - 1 = (a/2)/(1 - a/2) of Euler-Maruyama against
/// a = k dt / gamma = 0.025, 0.05, 0.1, 0.2 must fit slope 1 +- 0.15, and equal 0.02564 at
/// a = 0.05. Variance reduction: the bias is estimated as <x_EM^2 - x_ex^2> k/kT, where x_ex is
/// the exact OU chain driven by the same increments, whose stationary <x_ex^2> is kT/k exactly;
/// the coupled difference has a far smaller variance than x_EM^2 alone. Sigma from the spread of
/// 3 x 200 independent chain means (each 20/a burn-in steps and 4000/a sampled steps); it is
/// about 1 % of the bias at each a.
#[test]
fn e5_euler_maruyama_weak_order_is_one() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let dt = 1e-6;
    let chains = 200;
    let mut dts = Vec::new();
    let mut biases = Vec::new();
    for (level, a) in [0.025f64, 0.05, 0.1, 0.2].into_iter().enumerate() {
        let k = a * ph.gamma / dt;
        let burn = (20.0 / a) as usize;
        let steps = (4000.0 / a) as usize;
        let mut acc = vec![DVec3::ZERO; chains];
        let x0 = DVec3::ZERO;
        coupled_trap(
            &ph,
            k,
            dt,
            chains,
            burn + steps,
            x0,
            50 + level as u64,
            |s, em, ex| {
                if s >= burn {
                    for ((c, e), x) in acc.iter_mut().zip(em).zip(ex) {
                        *c += *e * *e - *x * *x;
                    }
                }
            },
        );
        let scale = k / ph.kt / steps as f64;
        let means: Vec<f64> = acc
            .iter()
            .flat_map(|c| [c.x * scale, c.y * scale, c.z * scale])
            .collect();
        let (bias, sem) = mean_and_sem(&means);
        let expected = 0.5 * a / (1.0 - 0.5 * a);
        eprintln!("E5: k dt/gamma = {a}: bias = {bias:.5} +- {sem:.1e} (expected {expected:.5})");
        assert!(
            (bias - expected).abs() < 4.0 * sem,
            "a = {a}: bias {bias}, expected {expected}"
        );
        if a == 0.05 {
            assert!((expected - 0.02564).abs() < 1e-5);
        }
        dts.push(a);
        biases.push(bias);
    }
    let slope = log_log_slope(&dts, &biases);
    eprintln!(
        "E5: slope {slope:.3} (expected 1 +- 0.15); {:.1?}",
        started.elapsed()
    );
    assert!((slope - 1.0).abs() < 0.15, "weak order slope {slope}");
}

// ---------------------------------------------------------------------------------------------
// B4: constant force
// ---------------------------------------------------------------------------------------------

/// Mean and variance of the z displacement (and the mean x, y) of `chains` particles under a
/// constant force `f0` along z, between step `from` and step `to`.
fn drift_under_constant_force(
    integ: &Integrator,
    f0: f64,
    chains: usize,
    from: usize,
    to: usize,
    seed: u64,
) -> (f64, f64, f64) {
    let mut st = Particles::at_rest(vec![DVec3::ZERO; chains]);
    let mut noise = NoiseSource::new(seed, 9);
    let f = vec![DVec3::new(0.0, 0.0, f0); chains];
    let mut start = st.position_m.clone();
    for s in 0..to {
        if s == from {
            start = st.position_m.clone();
        }
        integ.before_forces(&mut st, &f, &mut noise);
        integ.after_forces(&mut st, &f);
    }
    let n = chains as f64;
    let dz: Vec<f64> = st
        .position_m
        .iter()
        .zip(&start)
        .map(|(a, b)| a.z - b.z)
        .collect();
    let mean_z = dz.iter().sum::<f64>() / n;
    let var_z = dz.iter().map(|d| (d - mean_z).powi(2)).sum::<f64>() / (n - 1.0);
    let mean_xy = st
        .position_m
        .iter()
        .zip(&start)
        .map(|(a, b)| a.x - b.x + a.y - b.y)
        .sum::<f64>()
        / (2.0 * n);
    (mean_z, var_z, mean_xy)
}

/// B4: under a constant force F0 the mean displacement is F0 t / gamma (noise and drag
/// consistent). F0 is chosen so that the drift over the interval is 20 rms diffusion lengths
/// sqrt(2 D t). N = 2000 particles: sigma of the mean = sqrt(2 D t / N), i.e. 1/(20 sqrt(2000)) =
/// 0.112 % of the drift; tolerance 4 sigma = 0.45 %. The spread of the displacements must be the
/// free-diffusion one, 2 D t (sigma of a variance from N samples: sqrt(2/N) = 3.2 %; tolerance
/// 4 sigma). Overdamped: from t = 0 (exact at any dt). Inertial (BAOAB dt = 0.1 tau_p, explicit
/// Euler dt = 0.02 tau_p): from rest, measured between 50 tau_p and 250 tau_p, when the transient
/// has died out (e^-50). BAOAB's drift velocity is (F0/gamma) (h/2) coth(h/2), h = dt/tau_p, i.e.
/// 8e-4 fast at h = 0.1; explicit Euler's is exactly F0/gamma. The spread of an inertial
/// displacement over the interval is 2 D (t - tau_p (1 - e^-(t/tau_p))) + O(e^-50), i.e. 2 D t to
/// 0.5 %.
#[test]
fn b4_constant_force_gives_mean_drift_f0_t_over_gamma() {
    let started = Instant::now();
    let ph = phys(&case_05_c05());
    let chains = 2000;
    let cases = [
        (IntegratorKind::Overdamped, 1e-7, 0usize, 1000usize),
        (IntegratorKind::Langevin, 0.1 * ph.tau, 500, 2500),
        (IntegratorKind::Euler, 0.02 * ph.tau, 2500, 12_500),
    ];
    for (i, (kind, dt, from, to)) in cases.into_iter().enumerate() {
        let t = (to - from) as f64 * dt;
        let diffusion_length = (2.0 * ph.diff * t).sqrt();
        let f0 = 20.0 * diffusion_length * ph.gamma / t;
        let integ = integrator(kind, dt, &ph, true);
        let (mean_z, var_z, mean_xy) =
            drift_under_constant_force(&integ, f0, chains, from, to, 60 + i as u64);
        let expected = f0 * t / ph.gamma;
        let sigma = diffusion_length / (chains as f64).sqrt();
        let var_expected = if kind == IntegratorKind::Overdamped {
            2.0 * ph.diff * t
        } else {
            2.0 * ph.diff * (t - ph.tau * (1.0 - (-t / ph.tau).exp()))
        };
        let var_sigma = (2.0 / chains as f64).sqrt();
        eprintln!(
            "B4 {}: <dz> gamma/(F0 t) = {:.5} (4 sigma {:.5}); Var dz / 2Dt' = {:.4} (4 sigma \
             {:.4}); <dx,dy>/sqrt(2Dt) = {:.4}",
            kind.name(),
            mean_z / expected,
            4.0 * sigma / expected,
            var_z / var_expected,
            4.0 * var_sigma,
            mean_xy / diffusion_length
        );
        assert!(
            (mean_z - expected).abs() < 4.0 * sigma,
            "{}: drift {mean_z} vs {expected}",
            kind.name()
        );
        assert!(
            (var_z / var_expected - 1.0).abs() < 4.0 * var_sigma,
            "{}: variance ratio {}",
            kind.name(),
            var_z / var_expected
        );
        assert!(
            mean_xy.abs() < 4.0 * sigma / 2f64.sqrt(),
            "{}: transverse drift {mean_xy}",
            kind.name()
        );
    }
    eprintln!("B4: {:.1?}", started.elapsed());
}

// ---------------------------------------------------------------------------------------------
// E1-E3: deterministic convergence orders through the Simulation
// ---------------------------------------------------------------------------------------------

/// Separation (m) of a head-to-tail pair of 40-C40 released at rest 2 d_p apart, after `steps`
/// steps of `dt` (magnetism and drag on, no contact force, no noise).
fn inertial_approach(kind: IntegratorKind, dt: f64, steps: usize) -> f64 {
    let base = Parameters {
        magnetic_force: true,
        contact_force: false,
        drag_force: true,
        ..case_40_c40()
    };
    let p = two_body(base, kind, dt);
    // The pair stays inside the inner radius of the dipole near/far switch, so the whole dipole
    // force is the near part evaluated every step (no held far field).
    assert!(p.dipole_near_inner_dp >= 2.0, "far field would act");
    let start = pair_along_z(&p, 2.0);
    let mut sim = Simulation::new(p, Some(&start)).expect("placement");
    for _ in 0..steps {
        sim.step().expect("no blow-up");
    }
    let x = &sim.state().position_m;
    sim.periodic_box().minimum_image(x[1] - x[0]).length()
}

/// E1: deterministic inertial two-body approach (40-C40, St ~ 1, head-to-tail from 2 d_p at
/// rest to T = 8 us, where r is about 1.3 d_p). Error = |r_dt(T) - r_ref(T)| with the reference
/// the same scheme at dt_min/64. BAOAB without noise (velocity Verlet around an exact drag step)
/// must give slope 2, symplectic Euler slope 1, each +- 0.15, over dt = T/100 ... T/1600.
#[test]
fn e1_inertial_two_body_approach_converges_at_order_2_langevin_1_euler() {
    let started = Instant::now();
    let t_end = 8e-6;
    let levels = [100usize, 200, 400, 800, 1600];
    for (kind, order) in [
        (IntegratorKind::Langevin, 2.0),
        (IntegratorKind::Euler, 1.0),
    ] {
        let n_ref = 1600 * 64;
        let r_ref = inertial_approach(kind, t_end / n_ref as f64, n_ref);
        let d = case_40_c40().particle_diameter_m;
        let mut dts = Vec::new();
        let mut errs = Vec::new();
        for n in levels {
            let dt = t_end / n as f64;
            let err = (inertial_approach(kind, dt, n) - r_ref).abs() / d;
            eprintln!(
                "E1 {}: dt = T/{n}: |r - r_ref| / d_p = {err:.3e}",
                kind.name()
            );
            dts.push(dt);
            errs.push(err);
        }
        let slope = log_log_slope(&dts, &errs);
        eprintln!(
            "E1 {}: r_ref(T) = {:.5} d_p, slope {slope:.3} (expected {order} +- 0.15)",
            kind.name(),
            r_ref / d
        );
        assert!(
            r_ref / d > 1.05 && r_ref / d < 1.9,
            "r(T) = {} d_p",
            r_ref / d
        );
        assert!(
            (slope - order).abs() < 0.15,
            "{}: slope {slope}",
            kind.name()
        );
    }
    eprintln!("E1: {:.1?}", started.elapsed());
}

/// Time (s) at which an overdamped head-to-tail pair of 05-C05 released 2 d_p apart first
/// reaches r = d_p, by linear interpolation between steps (no contact force, no noise).
fn overdamped_approach_time(dt: f64) -> f64 {
    let base = Parameters {
        magnetic_force: true,
        contact_force: false,
        drag_force: true,
        ..case_05_c05()
    };
    let p = two_body(base, IntegratorKind::Overdamped, dt);
    assert!(p.dipole_near_inner_dp >= 2.0, "far field would act");
    let d = p.particle_diameter_m;
    let start = pair_along_z(&p, 2.0);
    let mut sim = Simulation::new(p, Some(&start)).expect("placement");
    let sep = |sim: &Simulation| {
        let x = &sim.state().position_m;
        sim.periodic_box().minimum_image(x[1] - x[0]).length()
    };
    let mut r_prev = sep(&sim);
    loop {
        let t_prev = sim.time_s();
        sim.step().expect("no blow-up");
        let r = sep(&sim);
        if r <= d {
            return t_prev + (sim.time_s() - t_prev) * (r_prev - d) / (r_prev - r);
        }
        r_prev = r;
        assert!(sim.time_s() < 1e-4, "no approach");
    }
}

/// E2 (with A8): overdamped two-body approach from 2 d_p to contact takes
/// t = (r0^5 - d^5) / (5K), K = mu0 m^2 / (pi^2 eta d_p) = 5.395 us for 05-C05. Euler-Maruyama
/// without noise is forward Euler: the error of the crossing time must fit slope 1 +- 0.15 over
/// dt = t/250 ... t/4000, and be below 1e-3 relative at the finest step (A8).
#[test]
fn e2_overdamped_two_body_approach_time_converges_at_order_1() {
    let started = Instant::now();
    let p = case_05_c05();
    let ph = phys(&p);
    let mu0 = 4e-7 * PI;
    let kk = mu0 * ph.moment * ph.moment / (PI * PI * p.viscosity_pa_s * ph.d);
    let t_exact = (32.0 - 1.0) * ph.d.powi(5) / (5.0 * kk);
    assert!(
        (t_exact / 5.395e-6 - 1.0).abs() < 1e-3,
        "A8 time {t_exact:e}"
    );
    let mut dts = Vec::new();
    let mut errs = Vec::new();
    for n in [250usize, 500, 1000, 2000, 4000] {
        let dt = t_exact / n as f64;
        let t = overdamped_approach_time(dt);
        let err = (t - t_exact).abs() / t_exact;
        eprintln!("E2: dt = t/{n}: t = {t:.6e} s, relative error {err:.3e}");
        dts.push(dt);
        errs.push(err);
    }
    let slope = log_log_slope(&dts, &errs);
    eprintln!(
        "E2: t_exact = {t_exact:.6e} s, slope {slope:.3} (expected 1 +- 0.15); {:.1?}",
        started.elapsed()
    );
    assert!(
        errs[errs.len() - 1] < 1e-3,
        "A8 at dt = t/4000: {}",
        errs[errs.len() - 1]
    );
    assert!((slope - 1.0).abs() < 0.15, "slope {slope}");
}

/// A Hertz head-on collision measured at one step size: contact duration (onset and end by
/// linear interpolation of r across d_p, which is exact to O(dt^3) there because r'' = 0 at
/// touching) and maximum overlap (parabola through the three samples around the largest).
/// Returns (duration, peak overlap, relative speed after the contact).
fn hertz_collision(dt: f64, v_rel: f64, gap_dp: f64) -> (f64, f64, f64) {
    let base = Parameters {
        magnetic_force: false,
        contact_force: true,
        drag_force: false,
        ..case_05_c05()
    };
    let p = two_body(base, IntegratorKind::Langevin, dt);
    let d = p.particle_diameter_m;
    let start = pair_along_z(&p, 1.0 + gap_dp);
    let mut sim = Simulation::new(p, Some(&start)).expect("placement");
    sim.state_mut().velocity_m_per_s[0] = DVec3::new(0.0, 0.0, 0.5 * v_rel);
    sim.state_mut().velocity_m_per_s[1] = DVec3::new(0.0, 0.0, -0.5 * v_rel);
    sim.refresh();
    let sep = |sim: &Simulation| {
        let x = &sim.state().position_m;
        sim.periodic_box().minimum_image(x[1] - x[0]).length()
    };
    let mut r_prev = sep(&sim);
    let mut t_on = None;
    let mut overlaps: Vec<f64> = Vec::new();
    loop {
        let t_prev = sim.time_s();
        sim.step().expect("no blow-up");
        let r = sep(&sim);
        let t_cross = t_prev + (sim.time_s() - t_prev) * (r_prev - d) / (r_prev - r);
        if t_on.is_none() && r < d {
            t_on = Some(t_cross);
        }
        if t_on.is_some() {
            overlaps.push(d - r);
        }
        if let Some(t0) = t_on
            && r >= d
        {
            let k = overlaps
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, _)| k)
                .unwrap();
            assert!(
                k > 0 && k + 1 < overlaps.len(),
                "too few samples in contact"
            );
            let (a, b, c) = (overlaps[k - 1], overlaps[k], overlaps[k + 1]);
            let peak = b + (c - a) * (c - a) / (8.0 * (2.0 * b - a - c));
            let v = &sim.state().velocity_m_per_s;
            return (t_cross - t0, peak, v[1].z - v[0].z);
        }
        r_prev = r;
        assert!(sim.step_count() < 10_000_000, "no end of contact");
    }
}

/// E3 (with A6): Hertz head-on collision of two 05-C05 particles at a relative speed of
/// 0.1 m/s, contact force only (no drag, no noise: BAOAB reduces to velocity Verlet). Exact:
/// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), t_c = 2 I delta_max / v with
/// I = int_0^1 (1 - x^(5/2))^(-1/2) dx = 0.4 Gamma(0.4) Gamma(1/2) / Gamma(0.9) = 1.4716376
/// (2I = 2.94328; 2.86827 with the (m*^2/(R* E*^2
/// v))^(1/5) form). The errors of t_c and delta_max at dt = t_c/25 ... t_c/400 must fit slope
/// 2 +- 0.15 (the contact on/off must not drop the order), and at dt = t_c/200 both must be within
/// 0.5 % (A6), with the speed restored to 1e-3.
#[test]
fn e3_hertz_collision_converges_at_order_2_for_velocity_verlet() {
    let started = Instant::now();
    let p = case_05_c05();
    let ph = phys(&p);
    let e_star = p.shell_youngs_modulus_pa / (2.0 * (1.0 - p.shell_poisson_ratio.powi(2)));
    let r_star = 0.25 * ph.d;
    let m_star = 0.5 * ph.mass;
    let v = 0.1;
    let delta_max = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    // I by the substitution x = 1 - u^2 (smooth integrand 2u / sqrt(1 - (1 - u^2)^(5/2))),
    // composite Simpson on u in (0, 1].
    let integrand = |u: f64| {
        if u == 0.0 {
            2.0 / 2.5f64.sqrt()
        } else {
            2.0 * u / (1.0 - (1.0 - u * u).powf(2.5)).sqrt()
        }
    };
    let m = 20_000;
    let h = 1.0 / m as f64;
    let mut s = integrand(0.0) + integrand(1.0);
    for i in 1..m {
        s += integrand(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    let integral = s * h / 3.0;
    assert!(
        (integral - 1.471_637_592_162).abs() < 1e-9,
        "I = {integral}"
    );
    let t_c = 2.0 * integral * delta_max / v;
    let t_c_paper = 2.868 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2);
    assert!(
        (t_c / t_c_paper - 1.0).abs() < 2e-4,
        "t_c {t_c:e} vs 2.868 form {t_c_paper:e}"
    );
    // A gap of 3.7 delta_max: the onset falls at a different phase of the step grid at each dt.
    let gap_dp = 3.7 * delta_max / ph.d;
    let mut dts = Vec::new();
    let mut err_t = Vec::new();
    let mut err_d = Vec::new();
    for n in [25usize, 50, 100, 200, 400] {
        let dt = t_c / n as f64;
        let (tc, dm, v_after) = hertz_collision(dt, v, gap_dp);
        let (et, ed) = ((tc / t_c - 1.0).abs(), (dm / delta_max - 1.0).abs());
        let restitution = v_after / v;
        eprintln!(
            "E3: dt = t_c/{n}: t_c error {et:.3e}, delta_max error {ed:.3e}, restitution \
             {restitution:.6}"
        );
        if n == 200 {
            assert!(et < 5e-3 && ed < 5e-3, "A6 at t_c/200: {et} {ed}");
            assert!(
                (restitution - 1.0).abs() < 1e-3,
                "restitution {restitution}"
            );
        }
        dts.push(dt);
        err_t.push(et);
        err_d.push(ed);
    }
    let slope_t = log_log_slope(&dts, &err_t);
    let slope_d = log_log_slope(&dts, &err_d);
    eprintln!(
        "E3: t_c = {t_c:.5e} s, delta_max = {delta_max:.5e} m; slopes t_c {slope_t:.3}, \
         delta_max {slope_d:.3} (expected 2 +- 0.15); {:.1?}",
        started.elapsed()
    );
    assert!((slope_t - 2.0).abs() < 0.15, "t_c slope {slope_t}");
    assert!((slope_d - 2.0).abs() < 0.15, "delta_max slope {slope_d}");
}
