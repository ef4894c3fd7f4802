//! The implicit fast path for scenes with a double layer (`integrator = "overdamped-implicit"`):
//! the well statistics against direct quadrature of the Boltzmann weight (and the Hertz-only
//! law against the hard-sphere bond statistics), the two-body force balance and thermal gap
//! against their analytic values, and the paper's metrics against the faithful inertial path on a
//! small scene (the bar: minimum surface gap within 0.3 nm).

mod common;

use common::checkpoints::{metrics_at, on_threads};
use common::paired::{Bar, assert_paired, paper_metrics};
use coreshell_view::analysis::Metrics;
use coreshell_view::analysis::thermal_bond::ThermalBond;
use coreshell_view::analysis::thermal_well::ThermalWell;
use coreshell_view::forces::edl::edl_energy_j;
use coreshell_view::forces::magnetic::parallel_dipole_force_on_j;
use coreshell_view::forces::pair_law::PairLaw;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::presets;
use coreshell_view::simulation::Simulation;
use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// 06-C05 at `sigma_mc` mC/m^2.
fn case(sigma_mc: f64) -> (Parameters, PairConstants) {
    let p = Parameters {
        surface_charge_c_per_m2: sigma_mc * 1e-3,
        ..Parameters::default()
    };
    let c = PairConstants::new(&p, &Species::from_parameters(&p));
    (p, c)
}

/// Mean, standard deviation and the quantiles at `levels` of `exp(-(U(g) + L g) / kT)`, by the
/// trapezoid rule on 200,000 intervals over +-30 spreads (independent of the crate's tables).
fn boltzmann_oracle(law: &PairLaw, kt: f64, load: f64, levels: &[f64]) -> (f64, f64, Vec<f64>) {
    let g_star = law.gap_for_load_m(load);
    let sigma = (kt / law.stiffness_n_per_m(g_star)).sqrt();
    let reference = law.energy_j(g_star) + load * g_star;
    let n = 200_000;
    let (lo, hi) = (g_star - 30.0 * sigma, g_star + 60.0 * sigma);
    let h = (hi - lo) / n as f64;
    let weight = |g: f64| (-(law.energy_j(g) + load * g - reference) / kt).exp();
    let mut cumulative = vec![0.0; n + 1];
    let (mut z, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (g0, g1) = (lo + k as f64 * h, lo + (k + 1) as f64 * h);
        let (w0, w1) = (weight(g0), weight(g1));
        let area = 0.5 * h * (w0 + w1);
        cumulative[k + 1] = cumulative[k] + area;
        z += area;
        m1 += 0.5 * h * (w0 * g0 + w1 * g1);
        m2 += 0.5 * h * (w0 * g0 * g0 + w1 * g1 * g1);
    }
    let mean = m1 / z;
    let std = (m2 / z - mean * mean).sqrt();
    let quantiles = levels
        .iter()
        .map(|q| {
            let k = cumulative.partition_point(|c| *c < q * z).min(n);
            lo + k as f64 * h
        })
        .collect();
    (mean, std, quantiles)
}

/// Mean and standard deviation; sorts the samples.
fn sample_statistics(samples: &mut [f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let std = (samples.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    samples.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (mean, std)
}

#[test]
fn well_draws_follow_the_boltzmann_weight_of_the_double_layer() {
    // 06-C05 at 15 and 10 mC/m^2 (at 10 the well touches the Hertz wall), loads from a third of
    // the pair force to three times it (off the table's nodes).
    let levels = [0.001, 0.1, 0.5, 0.9, 0.999];
    for sigma in [15.0, 10.0] {
        let (p, c) = case(sigma);
        let kt = p.thermal_energy_j();
        let law = PairLaw::new(&c, true, true);
        let f_ht = c.head_to_tail_contact_force_n();
        let well = ThermalWell::new(law, kt);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        for factor in [0.33, 1.0, 1.202, 3.1] {
            let load = factor * f_ht;
            let g_star = law.gap_for_load_m(load);
            let (mean, std, quantiles) = boltzmann_oracle(&law, kt, load, &levels);
            let n = 200_000;
            let mut samples: Vec<f64> = (0..n)
                .map(|_| well.sample_gap_m(g_star, &mut rng))
                .collect();
            let (s_mean, s_std) = sample_statistics(&mut samples);
            let se = std / (n as f64).sqrt();
            let what = format!(
                "sigma {sigma}, load {factor} F_ht, g* {:.3} nm",
                g_star * 1e9
            );
            assert!(
                (s_mean - mean).abs() < 4.0 * se + 1e-3 * std,
                "{what}: mean {s_mean:e} vs {mean:e}"
            );
            assert!(
                (s_std / std - 1.0).abs() < 0.01,
                "{what}: spread {s_std:e} vs {std:e}"
            );
            // The fraction of draws below each of the oracle's quantiles: binomial, 4 SE.
            for (q, x_q) in levels.iter().zip(&quantiles) {
                let below = samples.partition_point(|g| g < x_q) as f64 / n as f64;
                let se_q = (q * (1.0 - q) / n as f64).sqrt();
                assert!(
                    (below - q).abs() < 4.0 * se_q + 1e-4,
                    "{what}: level {q}: {below}"
                );
            }
        }
    }
}

#[test]
fn the_chain_bond_well_of_06_c05_at_15_mc_has_the_spread_of_the_model_reference() {
    // `docs/model.md` §6: a 0.14 nm thermal spread of the gap, and near the Derjaguin limit
    // the log-gamma law of the exponential well, var = psi'(b) / kappa^2 with b = L / (kappa kT).
    let (p, c) = case(15.0);
    let kt = p.thermal_energy_j();
    let law = PairLaw::new(&c, true, true);
    let load = 1.202 * c.head_to_tail_contact_force_n();
    let g_star = law.gap_for_load_m(load);
    let kappa_eff = law.stiffness_n_per_m(g_star) / load;
    let (_, std, _) = boltzmann_oracle(&law, kt, load, &[]);
    assert!((0.12e-9..0.16e-9).contains(&std), "spread {std:e}");
    assert!(
        (2.0e-9..3.0e-9).contains(&g_star),
        "chain bond gap {g_star:e} (docs/model.md: 2.5 nm)"
    );
    let b = load / (kappa_eff * kt);
    let trigamma = 1.0 / b + 1.0 / (2.0 * b * b) + 1.0 / (6.0 * b * b * b);
    let log_gamma_std = trigamma.sqrt() / kappa_eff;
    assert!(
        (std / log_gamma_std - 1.0).abs() < 0.01,
        "{std:e} vs log-gamma {log_gamma_std:e}"
    );
}

#[test]
fn without_the_double_layer_the_well_is_the_hertz_bond() {
    // Two independent implementations: the Hertz-only pair law through the generic well table,
    // and the scaled Hertz bond statistics of the hard-sphere path.
    let (p, c) = case(0.0);
    let kt = p.thermal_energy_j();
    let law = PairLaw::new(&c, true, false);
    let f_ht = c.head_to_tail_contact_force_n();
    let well = ThermalWell::new(law, kt);
    let bond = ThermalBond::new(c.hertz_prefactor, kt);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for factor in [0.5, 1.202, 3.0] {
        let load = factor * f_ht;
        let g_star = law.gap_for_load_m(load);
        let n = 200_000;
        let draws: Vec<f64> = (0..n)
            .map(|_| well.sample_gap_m(g_star, &mut rng))
            .collect();
        let contact = draws.iter().filter(|g| **g < 0.0).count() as f64 / n as f64;
        let expected = bond.overlap_probability(load);
        let se = (expected * (1.0 - expected) / n as f64).sqrt();
        assert!(
            (contact - expected).abs() < 4.0 * se + 2e-3,
            "load {factor}: {contact} vs {expected}"
        );
        let mean = draws.iter().sum::<f64>() / n as f64;
        let bond_mean = (0..n)
            .map(|_| bond.sample_separation_m(load, &mut rng))
            .sum::<f64>()
            / n as f64;
        assert!(
            (mean - bond_mean).abs() < 0.02 * bond.length_unit_m(),
            "load {factor}: {mean:e} vs {bond_mean:e}"
        );
    }
}

/// Two particles head to tail in a box so large that the images do not matter.
fn pair_scene(sigma_mc: f64, brownian: bool) -> Parameters {
    Parameters {
        n_particles: 2,
        volume_fraction: 1e-6,
        surface_charge_c_per_m2: sigma_mc * 1e-3,
        integrator: IntegratorKind::OverdampedImplicit,
        brownian_force: brownian,
        dipole_far_every_steps: 1,
        sample_interval_s: 1e-4,
        duration_s: 1e-2,
        threads: 1,
        ..Parameters::default()
    }
}

#[test]
fn a_head_to_tail_pair_settles_where_the_double_layer_balances_the_dipoles() {
    let params = pair_scene(15.0, false);
    let d = params.particle_diameter_m;
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.1)];
    let mut sim = Simulation::new(params, Some(&start)).expect("set up");
    let c = sim.field().pair;
    let law = PairLaw::new(&c, true, true);
    while sim.time_s() < 5e-3 {
        sim.set_horizon_s(5e-3);
        sim.step().expect("stable");
    }
    // F_EDL(h) = 6 mu0 m^2 / (4 pi (d + h)^4), by bisection; the pull is the library's force
    // on a head-to-tail pair.
    let balance = common::head_to_tail_balance_gap_m(&law, c.dipole_prefactor, d);
    let pull = parallel_dipole_force_on_j(c.dipole_prefactor, DVec3::Z * (d + balance))
        .z
        .abs();
    assert!(
        (pull / (6.0 * c.dipole_prefactor / (d + balance).powi(4)) - 1.0).abs() < 1e-12,
        "the head-to-tail pull is 6 P / r^4"
    );
    let gap = common::pair_gap_m(&sim);
    assert!(
        (3.0e-9..3.2e-9).contains(&balance),
        "pair balance {balance:e} (docs/model.md: 3.1 nm)"
    );
    assert!(
        (gap - balance).abs() < 1e-12,
        "gap {gap:e} vs balance {balance:e}"
    );
    // No noise: the analysis reports the geometric gap.
    let m = sim.analyse().metrics;
    assert!((m.min_surface_gap_m - gap).abs() < 1e-15);
    assert_eq!(m.n_contacts, 0);
}

/// The mean and spread of a thermal pair's gap at the samples, and those of the Boltzmann weight
/// `exp(-(U_EDL(g) + U_ht(g)) / kT)` along the axis (the angular factor changes the radial force
/// by kT/r, 1e-5 of the pull), at the step limits `implicit_limit_scale` times the hard-sphere
/// path's: `(sampled mean, exact mean, sampled spread, exact spread)`, m.
fn thermal_pair_gap(limit_scale: f64) -> (f64, f64, f64, f64) {
    let params = Parameters {
        implicit_limit_scale: limit_scale,
        ..pair_scene(15.0, true)
    };
    let d = params.particle_diameter_m;
    let kt = params.thermal_energy_j();
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.006)];
    let mut sim = Simulation::new(params, Some(&start)).expect("set up");
    let c = sim.field().pair;
    let energy = |g: f64| {
        let r = d + g;
        edl_energy_j(c.edl_prefactor, c.kappa_per_m, d, r) - 2.0 * c.dipole_prefactor / r.powi(3)
    };
    let (mut z, mut m1, mut m2) = (0.0, 0.0, 0.0);
    let e0 = energy(3e-9);
    for k in 0..100_000 {
        let g = 1e-9 + 4e-9 * k as f64 / 100_000.0;
        let w = (-(energy(g) - e0) / kt).exp();
        z += w;
        m1 += w * g;
        m2 += w * g * g;
    }
    let (mean, std) = (m1 / z, (m2 / z - (m1 / z).powi(2)).sqrt());
    let mut gaps = Vec::new();
    let mut t = 0.0;
    for sample in 0..3000 {
        t += 2e-5;
        sim.set_horizon_s(t);
        while sim.time_s() < t {
            sim.step().expect("stable");
        }
        if sample >= 100 {
            gaps.push(sim.analyse().metrics.min_surface_gap_m);
        }
    }
    let n = gaps.len() as f64;
    let s_mean = gaps.iter().sum::<f64>() / n;
    let s_std = (gaps.iter().map(|g| (g - s_mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (s_mean, mean, s_std, std)
}

#[test]
fn a_thermal_pair_samples_the_boltzmann_gap_of_its_well() {
    // At the hard-sphere path's step limits the sampler itself is checked: 0.01 nm on the mean
    // (a few standard errors of the 2,900 correlated samples, whose spread is 0.14 nm) and 10 %
    // on the spread.
    let (s_mean, mean, s_std, std) = thermal_pair_gap(1.0);
    assert!(
        (s_mean - mean).abs() < 0.01e-9,
        "mean gap {s_mean:e} vs {mean:e}"
    );
    assert!(
        (s_std / std - 1.0).abs() < 0.1,
        "spread {s_std:e} vs {std:e}"
    );
}

#[test]
fn at_the_default_wider_step_a_thermal_pair_keeps_its_boltzmann_gap_within_a_tenth_of_the_bar() {
    // The default step limits (`implicit_limit_scale` = 2, a 4x longer longest step) cost some
    // of that: the mean gap moves by 0.015 nm here, held to 0.03 nm, a tenth of the 0.3 nm
    // bar on the minimum gap (`docs/speed-and-accuracy.md`); the spread to 10 %.
    let (s_mean, mean, s_std, std) = thermal_pair_gap(Parameters::default().implicit_limit_scale);
    eprintln!("default scale: mean {s_mean:e} vs {mean:e}, spread {s_std:e} vs {std:e}");
    assert!(
        (s_mean - mean).abs() < 0.03e-9,
        "mean gap {s_mean:e} vs {mean:e}"
    );
    assert!(
        (s_std / std - 1.0).abs() < 0.1,
        "spread {s_std:e} vs {std:e}"
    );
}

/// 06-C05 at `sigma_mc` mC/m^2, N = 250 (same volume fraction), one seed.
fn scene(seed: u64, integrator: IntegratorKind, sigma_mc: f64) -> Parameters {
    Parameters {
        n_particles: 250,
        seed,
        integrator,
        surface_charge_c_per_m2: sigma_mc * 1e-3,
        threads: 1,
        duration_s: 1e-4,
        sample_interval_s: 1e-5,
        ..Parameters::default()
    }
}

#[test]
fn implicit_metrics_match_the_faithful_inertial_path_at_15_mc() {
    // No contacts: chains at a 2-3 nm gap.
    compare_with_the_faithful_path(15.0);
}

#[test]
fn implicit_metrics_match_the_faithful_inertial_path_at_10_mc() {
    // The onset of hindering: the well meets the Hertz wall and bonds are contacts part of the
    // time, so every contact metric depends on the well's thermal state.
    compare_with_the_faithful_path(10.0);
}

fn compare_with_the_faithful_path(sigma_mc: f64) {
    let checkpoints = [2.5e-5, 5e-5, 1e-4];
    let seeds: Vec<u64> = (1..=6).collect();
    let run = |kind: IntegratorKind| -> Vec<Vec<Metrics>> {
        on_threads(&seeds, |seed| {
            metrics_at(scene(seed, kind, sigma_mc), &checkpoints)
        })
    };
    let reference = run(IntegratorKind::Langevin);
    let fast = run(IntegratorKind::OverdampedImplicit);
    // The bar for the EDL scenes.
    let metrics = paper_metrics((
        "min surface gap (nm)",
        |m| m.min_surface_gap_m * 1e9,
        Bar::Absolute(0.3),
    ));
    let label = format!("implicit, sigma {sigma_mc} mC/m^2");
    assert_paired(&label, &checkpoints, &fast, &reference, &metrics);
}

#[test]
fn the_same_seed_gives_the_same_implicit_run() {
    let run = |seed: u64| {
        metrics_at(
            scene(seed, IntegratorKind::OverdampedImplicit, 15.0),
            &[2e-5, 4e-5],
        )
    };
    let a = run(3);
    assert_eq!(a, run(3), "a seed must reproduce its run exactly");
    assert_ne!(a, run(4), "another seed gives another run");
}

#[test]
fn fast_picks_the_implicit_path_when_the_double_layer_is_on_at_any_time() {
    let pick = |name: &str| presets::fast_integrator(&presets::load(name).expect("shipped"));
    assert_eq!(pick("06-C05"), IntegratorKind::HardSphere);
    assert_eq!(pick("06-C05-sigma15"), IntegratorKind::OverdampedImplicit);
    // Off at the start, switched on by the schedule.
    assert_eq!(pick("edl-breakup"), IntegratorKind::OverdampedImplicit);
}

#[test]
fn the_scene_default_switches_stepper_when_the_double_layer_is_switched() {
    // A touching pair under `integrator = auto`: hard spheres hold it at contact; switching the
    // double layer on (a schedule entry or a live control) moves it to the implicit pair law,
    // which opens the contact to the balance gap (3.1 nm at 15 mC/m^2, the test above); off
    // again, the hard spheres close it.
    let params = Parameters {
        integrator: IntegratorKind::Auto,
        ..pair_scene(0.0, false)
    };
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)];
    let mut sim = Simulation::new(params, Some(&start)).expect("set up");
    let run_until = |sim: &mut Simulation, t: f64| {
        sim.set_horizon_s(t);
        while sim.time_s() < t {
            sim.step().expect("stable");
        }
    };
    assert_eq!(sim.params().integrator_in_use(), IntegratorKind::HardSphere);
    run_until(&mut sim, 1e-3);
    assert!(
        common::pair_gap_m(&sim).abs() < 1e-12,
        "held at contact: {:e}",
        common::pair_gap_m(&sim)
    );
    assert_eq!(sim.hard_sphere_bonds().len(), 1);
    sim.change_parameters(|p| p.surface_charge_c_per_m2 = 15e-3);
    assert_eq!(
        sim.params().integrator_in_use(),
        IntegratorKind::OverdampedImplicit
    );
    run_until(&mut sim, 6e-3);
    let open = common::pair_gap_m(&sim);
    assert!((3.0e-9..3.2e-9).contains(&open), "balance gap {open:e}");
    assert!(sim.hard_sphere_bonds().is_empty());
    sim.change_parameters(|p| p.surface_charge_c_per_m2 = 0.0);
    assert_eq!(sim.params().integrator_in_use(), IntegratorKind::HardSphere);
    run_until(&mut sim, 8e-3);
    assert!(
        common::pair_gap_m(&sim).abs() < 1e-12,
        "closed again: {:e}",
        common::pair_gap_m(&sim)
    );
}
