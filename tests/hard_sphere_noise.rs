//! The Brownian displacement of the adaptive overdamped steppers (`hard_sphere_noise`) against
//! equipartition and free diffusion.
//!
//! A head-to-tail dimer at contact rolls about the field in the well
//! `U(theta) = -3 K cos^2(theta) / d^3`, `K = mu0 m^2 / (4 pi)`, whose Boltzmann weight
//! `sin(theta) exp(-U / kT)` gives `<theta^2> = 2 kT / (F_ht d)` to first order in
//! `kT / (F_ht d)` (1e-5 in 06-C05), with `F_ht = 6 K / d^4`. The rolling mode has stiffness
//! `F_ht / d` per unit arc and relative mobility `2 / gamma`, so a step `dt` has
//! `a = 2 F_ht dt / (gamma d)` (0.58 at 06-C05's longest step). Euler-Maruyama samples an
//! Ornstein-Uhlenbeck mode's variance `kT / (k (1 - a/2))`: 41 % too large there.
//! Leimkuhler-Matthews samples it exactly at any stable step.
//!
//! Free diffusion with Leimkuhler-Matthews noise: the displacement over `n` steps is
//! `sigma (xi_0 / 2 + xi_1 + ... + xi_{n-1} + xi_n / 2)`, so its mean square is
//! `6 D dt (n - 1/2)` (the diffusion coefficient is exact; half a step is lost at the start).
//!
//! On the overdamped-implicit path the double-layer well of a head-to-tail pair is a mode whose
//! repulsion (stiffness `k_i`) is taken at the end of the step and whose dipole attraction
//! (softening `k_m`) at its start. With `mu = 2 / gamma`, `a = k_i mu dt`, `b = k_m mu dt` and
//! `c = (1 + b) / (1 + a)`, the gap follows `x' = c x + sqrt(2 kT mu dt) eta / (1 + a)`; Euler's
//! fresh `eta` gives the stationary variance `s^2 / (1 - c^2)`, Leimkuhler-Matthews' shared
//! one `s^2 / (2 (1 - c))` (`s^2 = 2 kT mu dt / (1 + a)^2`), against Boltzmann's
//! `kT / (k_i - k_m)`: there Euler is the closer, which is why `auto` picks it.

mod common;

use common::REL_SD_SQUARED_DISPLACEMENT;
use coreshell_view::forces::pair_law::PairLaw;
use coreshell_view::model::{IntegratorKind, NoiseIncrement, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;

/// Two 06-C05 particles in a box so large that images play no role, on `integrator` with
/// `noise`, one thread, the full dipole sum every step and one sample a second.
fn isolated_pair(integrator: IntegratorKind, noise: NoiseIncrement, seed: u64) -> Parameters {
    Parameters {
        n_particles: 2,
        volume_fraction: 1e-6,
        integrator,
        hard_sphere_noise: noise,
        dipole_far_every_steps: 1,
        sample_interval_s: 1.0,
        duration_s: 1.0,
        threads: 1,
        seed,
        ..Parameters::default()
    }
}

/// A 06-C05 dimer at contact along the field.
fn dimer(noise: NoiseIncrement, seed: u64) -> Simulation {
    let params = isolated_pair(IntegratorKind::HardSphere, noise, seed);
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)];
    Simulation::new(params, Some(&start)).expect("set up")
}

/// `<theta^2>` of the dimer's axis against the field over `steps` steps after `burn` steps, in
/// units of `2 kT / (F_ht d)`, with its standard error from 40 batch means; and `a`.
fn rolling_variance(
    noise: NoiseIncrement,
    seed: u64,
    burn: usize,
    steps: usize,
) -> (f64, f64, f64) {
    let mut sim = dimer(noise, seed);
    let p = sim.params().clone();
    let s = Species::from_parameters(&p);
    let f_ht = sim.field().pair.head_to_tail_contact_force_n();
    let d = p.particle_diameter_m;
    let expected = 2.0 * p.thermal_energy_j() / (f_ht * d);
    sim.set_horizon_s(1.0);
    let theta2 = |sim: &Simulation| {
        let x = sim.state().position_m.clone();
        let r = sim.periodic_box().minimum_image(x[1] - x[0]);
        let cos = r.z.abs() / r.length();
        let theta = cos.min(1.0).acos();
        theta * theta
    };
    for _ in 0..burn {
        sim.step().expect("stable");
    }
    let batches = 40;
    let per = steps / batches;
    let mut means = Vec::with_capacity(batches);
    let mut dt_sum = 0.0;
    for _ in 0..batches {
        let mut sum = 0.0;
        for _ in 0..per {
            sim.step().expect("stable");
            dt_sum += sim.dt_s();
            sum += theta2(&sim);
        }
        means.push(sum / per as f64 / expected);
    }
    let mean = means.iter().sum::<f64>() / batches as f64;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (batches - 1) as f64;
    let dt = dt_sum / (batches * per) as f64;
    let a = 2.0 * f_ht * dt / (s.friction_kg_per_s * d);
    (mean, (var / batches as f64).sqrt(), a)
}

#[test]
fn a_dimer_rolls_with_the_boltzmann_variance_under_leimkuhler_matthews_noise() {
    let (lm, lm_se, a) = rolling_variance(NoiseIncrement::LeimkuhlerMatthews, 3, 2_000, 40_000);
    let (euler, euler_se, a_euler) = rolling_variance(NoiseIncrement::Euler, 3, 2_000, 40_000);
    let euler_expected = 1.0 / (1.0 - 0.5 * a_euler);
    eprintln!(
        "<theta^2> / (2 kT / F_ht d): Leimkuhler-Matthews {lm:.4} +- {lm_se:.4} (a = {a:.3}), \
         Euler {euler:.4} +- {euler_se:.4} (a = {a_euler:.3}, Ornstein-Uhlenbeck {euler_expected:.4})"
    );
    assert!(a > 0.3, "the test needs a long step: a = {a}");
    assert!(
        (lm - 1.0).abs() < 4.0 * lm_se + 0.01,
        "Leimkuhler-Matthews {lm} +- {lm_se}"
    );
    assert!(
        (euler - euler_expected).abs() < 4.0 * euler_se + 0.01 * euler_expected,
        "Euler {euler} +- {euler_se} against {euler_expected}"
    );
}

#[test]
fn free_diffusion_with_leimkuhler_matthews_noise_has_the_exact_diffusion_coefficient() {
    // 500 free particles (no dipoles) so dilute that they meet no one over the run.
    let params = Parameters {
        n_particles: 500,
        volume_fraction: 1e-4,
        magnetic_force: false,
        integrator: IntegratorKind::HardSphere,
        hard_sphere_noise: NoiseIncrement::LeimkuhlerMatthews,
        sample_interval_s: 1.0,
        duration_s: 1.0,
        threads: 1,
        seed: 5,
        ..Parameters::default()
    };
    let d = params.thermal_energy_j() / Species::from_parameters(&params).friction_kg_per_s;
    let mut sim = Simulation::new(params, None).expect("set up");
    sim.set_horizon_s(1.0);
    let l = sim.periodic_box().length_m;
    let unwrapped = |sim: &Simulation| -> Vec<DVec3> {
        (0..sim.state().len())
            .map(|i| sim.state().unwrapped_m(i, l))
            .collect()
    };
    let (windows, n) = (400usize, 10usize);
    let (mut window_sum, mut step_sum) = (0.0, 0.0);
    let mut last = unwrapped(&sim);
    for _ in 0..windows {
        let start = last.clone();
        let mut dt_sum = 0.0;
        for _ in 0..n {
            sim.step().expect("stable");
            let dt = sim.dt_s();
            dt_sum += dt;
            let now = unwrapped(&sim);
            step_sum += now
                .iter()
                .zip(&last)
                .map(|(a, b)| (*a - *b).length_squared())
                .sum::<f64>()
                / (6.0 * d * dt);
            last = now;
        }
        let dt = dt_sum / n as f64;
        assert!(
            (sim.dt_s() / dt - 1.0).abs() < 1e-12,
            "free particles take equal steps"
        );
        window_sum += last
            .iter()
            .zip(&start)
            .map(|(a, b)| (*a - *b).length_squared())
            .sum::<f64>()
            / (6.0 * d * dt * (n as f64 - 0.5));
    }
    let particles = sim.state().len();
    let ratio = window_sum / (particles * windows) as f64;
    let sigma = REL_SD_SQUARED_DISPLACEMENT / ((particles * windows) as f64).sqrt();
    // One step moves by the mean of two draws: half the Euler step's mean square. Neighbouring
    // steps share a draw (their displacements correlate by 1/2, their squares by 1/4), which
    // widens the standard error of the mean by sqrt(1 + 2/4).
    let step_ratio = step_sum / (particles * windows * n) as f64;
    let step_sigma = 0.5 * REL_SD_SQUARED_DISPLACEMENT * 1.5f64.sqrt()
        / ((particles * windows * n) as f64).sqrt();
    eprintln!(
        "MSD over {n} steps / 6 D dt (n - 1/2) = {ratio:.5} (4 sigma {:.5}); \
         one step / 6 D dt = {step_ratio:.5} (4 sigma {:.5})",
        4.0 * sigma,
        4.0 * step_sigma
    );
    assert!((ratio - 1.0).abs() < 4.0 * sigma, "MSD ratio {ratio}");
    // Euler's n / (n - 1/2) = 1.053 is far outside.
    assert!(4.0 * sigma < 0.5 * (n as f64 / (n as f64 - 0.5) - 1.0));
    assert!(
        (step_ratio - 0.5).abs() < 4.0 * step_sigma,
        "one-step ratio {step_ratio}"
    );
}

/// A 06-C05 pair at 15 mC/m^2 head to tail near its double-layer balance, on the implicit path
/// with the longest step `max_step_s`.
fn well_pair(noise: NoiseIncrement, max_step_s: f64, seed: u64) -> Simulation {
    let params = Parameters {
        surface_charge_c_per_m2: 15e-3,
        hard_sphere_max_step_s: max_step_s,
        ..isolated_pair(IntegratorKind::OverdampedImplicit, noise, seed)
    };
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.005)];
    Simulation::new(params, Some(&start)).expect("set up")
}

/// The gap of the pair's balance, its implicit stiffness `k_i` and its dipole softening `k_m`.
fn well_balance(sim: &Simulation) -> (f64, f64, f64) {
    let c = sim.field().pair;
    let d = sim.params().particle_diameter_m;
    let law = PairLaw::new(&c, true, true);
    let h = common::head_to_tail_balance_gap_m(&law, c.dipole_prefactor, d);
    // The pull 6 P / r^4 softens by its derivative, 4 pull / r.
    let pull = 6.0 * c.dipole_prefactor / (d + h).powi(4);
    (h, law.stiffness_n_per_m(h), 4.0 * pull / (d + h))
}

/// The variance of the pair's gap over `steps` steps after `burn`, with its standard error from
/// 40 batch means, and the mean step.
fn gap_variance(sim: &mut Simulation, burn: usize, steps: usize) -> (f64, f64, f64) {
    sim.set_horizon_s(1.0);
    for _ in 0..burn {
        sim.step().expect("stable");
    }
    let batches = 40;
    let per = steps / batches;
    let (mut gaps, mut dt_sum) = (Vec::with_capacity(steps), 0.0);
    for _ in 0..batches * per {
        sim.step().expect("stable");
        dt_sum += sim.dt_s();
        gaps.push(common::pair_gap_m(sim));
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let means: Vec<f64> = gaps
        .chunks(per)
        .map(|b| b.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / per as f64)
        .collect();
    let var = means.iter().sum::<f64>() / batches as f64;
    let spread = means.iter().map(|m| (m - var).powi(2)).sum::<f64>() / (batches - 1) as f64;
    (
        var,
        (spread / batches as f64).sqrt(),
        dt_sum / gaps.len() as f64,
    )
}

#[test]
fn on_the_implicit_path_euler_noise_is_closer_to_the_boltzmann_well_than_leimkuhler_matthews() {
    let probe = well_pair(NoiseIncrement::Euler, 0.0, 1);
    let (h, k_i, k_m) = well_balance(&probe);
    let p = probe.params().clone();
    let mu = 2.0 / Species::from_parameters(&p).friction_kg_per_s;
    let kt = p.thermal_energy_j();
    // A step with a = 2, where the two noises part clearly and the pair's sideways wander (its
    // second-order change of the distance) is a thousandth of the sampled spread.
    let dt = 2.0 / (k_i * mu);
    let boltzmann = kt / (k_i - k_m);
    let mut measured = Vec::new();
    for noise in [NoiseIncrement::Euler, NoiseIncrement::LeimkuhlerMatthews] {
        let mut sim = well_pair(noise, dt, 2);
        let (var, se, mean_dt) = gap_variance(&mut sim, 2_000, 40_000);
        assert!(
            (mean_dt / dt - 1.0).abs() < 1e-9,
            "the steps are the cap: {mean_dt:e} against {dt:e}"
        );
        let (a, b) = (k_i * mu * dt, k_m * mu * dt);
        let c = (1.0 + b) / (1.0 + a);
        let s2 = 2.0 * kt * mu * dt / (1.0 + a).powi(2);
        let expected = match noise {
            NoiseIncrement::Euler => s2 / (1.0 - c * c),
            _ => s2 / (2.0 * (1.0 - c)),
        };
        eprintln!(
            "{}: gap variance / Boltzmann {:.4} +- {:.4}, recursion {:.4} (balance {h:e} m, a = {a:.3}, b = {b:.4})",
            noise.name(),
            var / boltzmann,
            se / boltzmann,
            expected / boltzmann
        );
        assert!(
            (var - expected).abs() < 4.0 * se + 0.02 * expected,
            "{}: {var:e} +- {se:e} against {expected:e}",
            noise.name()
        );
        measured.push(var);
    }
    assert!(
        (measured[0] - boltzmann).abs() < (measured[1] - boltzmann).abs(),
        "Euler {:e} closer to {boltzmann:e} than Leimkuhler-Matthews {:e}",
        measured[0],
        measured[1]
    );
}

#[test]
fn the_default_noise_is_leimkuhler_matthews_on_hard_spheres_and_euler_on_the_implicit_path() {
    assert_eq!(
        Parameters::default().hard_sphere_noise,
        NoiseIncrement::Auto
    );
    let final_positions = |mut sim: Simulation| {
        sim.set_horizon_s(1.0);
        for _ in 0..50 {
            sim.step().expect("stable");
        }
        sim.state().position_m.clone()
    };
    let hard = |noise| final_positions(dimer(noise, 4));
    let auto = hard(NoiseIncrement::Auto);
    assert_eq!(auto, hard(NoiseIncrement::LeimkuhlerMatthews));
    assert_ne!(auto, hard(NoiseIncrement::Euler));
    let implicit = |noise| final_positions(well_pair(noise, 0.0, 4));
    let auto = implicit(NoiseIncrement::Auto);
    assert_eq!(auto, implicit(NoiseIncrement::Euler));
    assert_ne!(auto, implicit(NoiseIncrement::LeimkuhlerMatthews));
}
