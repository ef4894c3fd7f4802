//! The hard-sphere fast path (`integrator = "hard-sphere"`): the bond statistics against the
//! Boltzmann weight, the dynamics against the overdamped two-body law and the chain tensions, and
//! the paper's metrics against the faithful inertial path on a small scene (a fast path is judged
//! on the contact metrics, not only on the chains: `docs/model.md` §14).

mod common;

use common::boltzmann::{overlap_mean_and_quantile, overlap_probability};
use common::checkpoints::{metrics_at_checkpoints, on_threads};
use common::paired::{Bar, assert_paired, paper_metrics};
use coreshell_view::analysis::Metrics;
use coreshell_view::analysis::thermal_bond::ThermalBond;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn pair_constants(dp_um: f64, dc_um: f64) -> (Parameters, PairConstants) {
    let p = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        ..Parameters::default()
    };
    let c = PairConstants::new(&p, &Species::from_parameters(&p));
    (p, c)
}

#[test]
fn bond_overlap_probability_matches_the_boltzmann_weight() {
    // 06-C05, 10-C05 and 20-C05 (`docs/model.md` §14 tabulates the fractions), at loads from
    // a tenth of the pair force to three times it.
    for (dp, dc) in [(0.6, 0.5), (1.0, 0.5), (2.0, 0.5), (4.8, 4.0)] {
        let (p, c) = pair_constants(dp, dc);
        let kt = p.thermal_energy_j();
        let bond = ThermalBond::new(c.hertz_prefactor, kt);
        for factor in [0.1, 0.5, 1.0, 1.202, 3.0] {
            let f = factor * c.head_to_tail_contact_force_n();
            let expected = overlap_probability(f, c.hertz_prefactor, kt);
            let got = bond.overlap_probability(f);
            assert!(
                (got - expected).abs() < 2e-4,
                "d_p {dp} um, load {factor} F_ht: {got} vs quadrature {expected}"
            );
        }
    }
}

#[test]
fn sampled_bond_separations_follow_the_boltzmann_weight() {
    let (p, c) = pair_constants(0.6, 0.5);
    let kt = p.thermal_energy_j();
    let bond = ThermalBond::new(c.hertz_prefactor, kt);
    let f = 1.202 * c.head_to_tail_contact_force_n();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let n = 400_000;
    let samples: Vec<f64> = (0..n)
        .map(|_| bond.sample_separation_m(f, &mut rng))
        .collect();
    let mut overlaps: Vec<f64> = samples.iter().filter(|s| **s < 0.0).map(|s| -s).collect();
    let gaps: Vec<f64> = samples.iter().copied().filter(|s| *s >= 0.0).collect();
    let p_expected = overlap_probability(f, c.hertz_prefactor, kt);
    let p_got = overlaps.len() as f64 / n as f64;
    let se = (p_expected * (1.0 - p_expected) / n as f64).sqrt();
    assert!(
        (p_got - p_expected).abs() < 4.0 * se,
        "overlapped fraction {p_got} vs {p_expected} (4 SE = {})",
        4.0 * se
    );
    // The gap is exponential with mean kT/F.
    let mean_gap = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let se_gap = (kt / f) / (gaps.len() as f64).sqrt();
    assert!(
        (mean_gap - kt / f).abs() < 4.0 * se_gap,
        "mean gap {mean_gap:e} vs kT/F {:e}",
        kt / f
    );
    // The overlap: mean and quantiles up to the upper tail (the minimum surface distance is an
    // upper-tail statistic; below the 1 % level the overlaps are sub-femtometre).
    overlaps.sort_by(f64::total_cmp);
    let mean = overlaps.iter().sum::<f64>() / overlaps.len() as f64;
    let (mean_expected, _) = overlap_mean_and_quantile(f, c.hertz_prefactor, kt, 0.5);
    assert!(
        (mean / mean_expected - 1.0).abs() < 3e-3,
        "mean overlap {mean:e} vs {mean_expected:e}"
    );
    for level in [0.01, 0.1, 0.5, 0.9, 0.99, 0.999] {
        let (_, q_expected) = overlap_mean_and_quantile(f, c.hertz_prefactor, kt, level);
        let q = overlaps[((level * overlaps.len() as f64) as usize).min(overlaps.len() - 1)];
        let tolerance = if level > 0.99 { 0.02 } else { 0.01 };
        eprintln!("overlap quantile {level}: {q:e} vs {q_expected:e}");
        assert!(
            (q / q_expected - 1.0).abs() < tolerance,
            "overlap quantile {level}: {q:e} vs {q_expected:e}"
        );
    }
}

#[test]
fn athermal_bonds_sit_at_the_hertz_overlap() {
    let (_, c) = pair_constants(0.6, 0.5);
    let bond = ThermalBond::new(c.hertz_prefactor, 0.0);
    let f = c.head_to_tail_contact_force_n();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    assert_eq!(bond.overlap_probability(f), 1.0);
    let expected = -(f / c.hertz_prefactor).powf(2.0 / 3.0);
    let got = bond.sample_separation_m(f, &mut rng);
    assert!(
        (got / expected - 1.0).abs() < 1e-12,
        "{got:e} vs {expected:e}"
    );
}

/// Noise-free hard spheres in a box so large that the periodic images do not matter.
fn isolated(n: usize, drift_dp: f64) -> Parameters {
    Parameters {
        n_particles: n,
        volume_fraction: 1e-6,
        integrator: IntegratorKind::HardSphere,
        brownian_force: false,
        dipole_far_every_steps: 1,
        hard_sphere_max_drift_dp: drift_dp,
        sample_interval_s: 1e-3,
        duration_s: 1e-3,
        threads: 1,
        ..Parameters::default()
    }
}

/// Time for a head-to-tail pair released at `r0_dp` to touch.
fn approach_time_s(drift_dp: f64, r0_dp: f64) -> f64 {
    approach_time_with(isolated(2, drift_dp), r0_dp)
}

fn approach_time_with(params: Parameters, r0_dp: f64) -> f64 {
    let d = params.particle_diameter_m;
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, r0_dp)];
    let mut sim = Simulation::new(params, Some(&start)).expect("set up");
    for _ in 0..1_000_000 {
        sim.step().expect("stable");
        let p = &sim.state().position_m;
        let gap = sim.periodic_box().minimum_image(p[1] - p[0]).length() - d;
        assert!(gap > -1e-9 * d, "overlap {gap:e} m");
        if gap < 1e-9 * d {
            return sim.time_s();
        }
    }
    panic!("no contact");
}

#[test]
fn two_body_approach_follows_the_overdamped_law_at_first_order() {
    // dr/dt = -K / r^4 with K = mu0 m^2 / (pi^2 eta d_p): t = (r0^5 - d^5) / (5 K)
    // (`docs/model.md` §11).
    let params = isolated(2, 0.01);
    let s = Species::from_parameters(&params);
    let d = params.particle_diameter_m;
    let k = coreshell_view::model::parameters::MU0 * s.moment_a_m2 * s.moment_a_m2
        / (std::f64::consts::PI.powi(2) * params.viscosity_pa_s * d);
    let r0 = 2.0;
    let exact = ((r0 * d).powi(5) - d.powi(5)) / (5.0 * k);
    let errors: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|drift| (approach_time_s(*drift, r0) / exact - 1.0).abs())
        .collect();
    eprintln!("relative errors at drift 0.02, 0.01, 0.005 d_p: {errors:?}");
    // Forward Euler in r^-4: about 2.5 x the drift fraction.
    assert!(
        errors[1] < 0.03,
        "relative error {} at the default drift",
        errors[1]
    );
    // First order: halving the drift limit halves the error (ratios 1.6-2.6 allowed).
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.6..2.6).contains(&ratio),
            "error ratio {ratio} ({errors:?})"
        );
    }
}

#[test]
fn predicted_steps_keep_the_two_body_law() {
    // The predicted step (the default, one solve per step) and the two-solve step against the
    // same analytic time.
    let params = isolated(2, 0.01);
    let s = Species::from_parameters(&params);
    let d = params.particle_diameter_m;
    let k = coreshell_view::model::parameters::MU0 * s.moment_a_m2 * s.moment_a_m2
        / (std::f64::consts::PI.powi(2) * params.viscosity_pa_s * d);
    let exact = ((2.0 * d).powi(5) - d.powi(5)) / (5.0 * k);
    let two_solves = Parameters {
        hard_sphere_predict_step: false,
        ..params.clone()
    };
    let error = (approach_time_with(params, 2.0) / exact - 1.0).abs();
    let reference = (approach_time_with(two_solves, 2.0) / exact - 1.0).abs();
    eprintln!("relative error: predicted {error}, two solves {reference}");
    assert!(error < 0.03, "relative error {error} with predicted steps");
    assert!(
        reference < 0.03,
        "relative error {reference} with two solves per step"
    );
}

#[test]
fn a_touching_chain_is_held_by_the_analytic_bond_tensions() {
    // Ten particles head to tail: bond k carries sum over pairs across it of F_ht (d/r)^4, i.e.
    // sum_n c(n)/n^4 with c(n) pairs of separation n across the cut (1.19064 in the middle).
    let n = 10;
    let params = isolated(n, 0.01);
    let start: Vec<DVec3> = (0..n).map(|k| DVec3::new(0.0, 0.0, k as f64)).collect();
    let mut sim = Simulation::new(params, Some(&start)).expect("set up");
    let before = sim.state().position_m.clone();
    for _ in 0..20 {
        sim.step().expect("stable");
    }
    let d = sim.params().particle_diameter_m;
    let moved = sim
        .state()
        .position_m
        .iter()
        .zip(&before)
        .map(|(a, b)| sim.periodic_box().minimum_image(*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved < 1e-9 * d, "the chain moved {moved:e} m");
    let f_ht = sim.field().pair.head_to_tail_contact_force_n();
    let mut bonds = sim.hard_sphere_bonds();
    bonds.sort_by_key(|b| b.i);
    assert_eq!(bonds.len(), n - 1);
    for (k, b) in bonds.iter().enumerate() {
        let cut = k + 1; // particles 0..cut on one side
        let expected: f64 = (0..cut)
            .flat_map(|i| (cut..n).map(move |j| 1.0 / ((j - i) as f64).powi(4)))
            .sum();
        assert_eq!((b.i as usize, b.j as usize), (k, k + 1));
        assert!(
            (b.load_n / f_ht / expected - 1.0).abs() < 1e-6,
            "bond {k}: {} F_ht vs {expected}",
            b.load_n / f_ht
        );
    }
    let middle = bonds[4].load_n / f_ht;
    assert!((middle - 1.19064).abs() < 1e-5, "middle bond {middle}");
    // Without noise every bond is a contact at its Hertz overlap.
    let m = sim.analyse().metrics;
    assert_eq!(m.n_contacts, n - 1);
    assert_eq!(m.largest_fragment_ratio, 1.0);
}

/// 06-C05 at N = 250 (same volume fraction), one seed.
fn scene(seed: u64, integrator: IntegratorKind) -> Parameters {
    Parameters {
        n_particles: 250,
        seed,
        integrator,
        threads: 1,
        duration_s: 1e-4,
        sample_interval_s: 1e-5,
        ..Parameters::default()
    }
}

/// The metrics at each checkpoint, and the smallest geometric surface gap seen at them.
fn metrics_at(params: Parameters, checkpoints: &[f64]) -> (Vec<Metrics>, f64) {
    let mut sim = Simulation::new(params, None).expect("set up");
    let d = sim.params().particle_diameter_m;
    let mut min_geometric_gap = f64::INFINITY;
    let out = metrics_at_checkpoints(&mut sim, checkpoints, |sim| {
        let p = &sim.state().position_m;
        for i in 0..p.len() {
            for j in (i + 1)..p.len() {
                let gap = sim.periodic_box().minimum_image(p[j] - p[i]).length() - d;
                min_geometric_gap = min_geometric_gap.min(gap);
            }
        }
    });
    (out, min_geometric_gap / d)
}

#[test]
fn hard_sphere_metrics_match_the_faithful_inertial_path() {
    // Paired by seed (same start), K seeds, both paths on the two cores.
    let checkpoints = [2.5e-5, 5e-5, 1e-4];
    let seeds: Vec<u64> = (1..=6).collect();
    let run = |kind: IntegratorKind| -> Vec<(Vec<Metrics>, f64)> {
        on_threads(&seeds, |seed| metrics_at(scene(seed, kind), &checkpoints))
    };
    let reference = run(IntegratorKind::Langevin);
    let fast = run(IntegratorKind::HardSphere);
    for (_, gap_dp) in &fast {
        // What the projection leaves (the analysis counts no residual overlap as a contact).
        assert!(*gap_dp > -1e-5, "hard spheres overlapped by {gap_dp:e} d_p");
    }
    let metrics = paper_metrics((
        "min surface gap (pm)",
        |m| m.min_surface_gap_m * 1e12,
        Bar::StandardErrors { floor: 3.0 },
    ));
    let (fast, reference): (Vec<_>, Vec<_>) = (
        fast.into_iter().map(|(m, _)| m).collect(),
        reference.into_iter().map(|(m, _)| m).collect(),
    );
    assert_paired("hard-sphere", &checkpoints, &fast, &reference, &metrics);
}

#[test]
fn the_same_seed_gives_the_same_fast_run() {
    let run = |seed: u64, threads: usize| {
        let params = Parameters {
            threads,
            ..scene(seed, IntegratorKind::HardSphere)
        };
        let (m, _) = metrics_at(params, &[2e-5, 4e-5]);
        m
    };
    let a = run(3, 1);
    assert_eq!(a, run(3, 1), "a seed must reproduce its run exactly");
    assert_ne!(a, run(4, 1), "another seed gives another run");
    // Two threads split the load solve and the near-pair pass between them: the split, not the
    // scheduling, fixes the result.
    let b = run(3, 2);
    assert_eq!(
        b,
        run(3, 2),
        "a seed and thread count must reproduce the run exactly"
    );
}

/// The overlap the guard reads after a hard-sphere step comes from the projection's last sweep,
/// measured before the periodic wrap; after an implicit step it is measured on its own. Either
/// must be the closest pair's overlap over all pairs at the wrapped positions, to round-off, or
/// (0, 0) when no pair overlaps.
#[test]
fn the_guard_sees_the_closest_pairs_overlap_after_every_step() {
    // 25 touching chains of 10 along the field, one grid of them in x and y, starting across
    // the periodic boundary in z (the box is 32.3 d_p), so contacts and wraps are there from the
    // first step.
    let start: Vec<DVec3> = (0..250)
        .map(|k| {
            let (chain, link) = (k / 10, k % 10);
            let (a, b) = ((chain % 5) as f64, (chain / 5) as f64);
            DVec3::new(1.0 + 6.0 * a, 1.0 + 6.0 * b, 27.0 + link as f64)
        })
        .collect();
    let scenes = [
        IntegratorKind::HardSphere,
        IntegratorKind::OverdampedImplicit,
    ];
    for params in scenes.map(|integrator| scene(3, integrator)) {
        let integrator = params.integrator;
        let mut sim = Simulation::new(params, Some(&start)).expect("set up");
        let d = sim.params().particle_diameter_m;
        let mut overlapping_steps = 0;
        for step in 0..400 {
            sim.step().expect("stable");
            let p = &sim.state().position_m;
            let mut closest = (d, None);
            for i in 0..p.len() {
                for j in (i + 1)..p.len() {
                    let r = sim.periodic_box().minimum_image(p[j] - p[i]).length();
                    if r < closest.0 {
                        closest = (r, Some(i));
                    }
                }
            }
            let (overlap, particle) = sim.contact_overlap().expect("a contact solve");
            match closest {
                (r, Some(i)) => {
                    overlapping_steps += 1;
                    let expected = d - r;
                    assert!(
                        (overlap - expected).abs() <= 1e-9 * expected + 1e-15 * d,
                        "{integrator:?} step {step}: overlap {overlap:e} m, closest pair {expected:e} m"
                    );
                    assert_eq!(particle, i, "{integrator:?} step {step}");
                }
                (_, None) => {
                    assert_eq!((overlap, particle), (0.0, 0), "{integrator:?} step {step}")
                }
            }
        }
        // Hard spheres leave no overlap here (held pairs end at contact; the unit tests of
        // `hard_sphere` compare the projection's overlaps with measured ones); the implicit
        // law's loaded pairs overlap by their Hertz compression.
        if integrator == IntegratorKind::OverdampedImplicit {
            assert!(
                overlapping_steps > 0,
                "{integrator:?}: no step left an overlap, so nothing was compared"
            );
        }
    }
}

/// After the state is edited between steps ([`Simulation::state_mut`], then
/// [`Simulation::refresh`]), the guard's overlap is that of the edited positions, not the one the
/// last step's projection found.
#[test]
fn the_guard_measures_positions_edited_after_a_step() {
    // One chain of 10 touching particles along z; the rest far from it.
    let chain: Vec<DVec3> = (0..10)
        .map(|k| DVec3::new(1.0, 1.0, 5.0 + k as f64))
        .collect();
    let start = common::cluster_and_grid(&chain, 250);
    let mut sim =
        Simulation::new(scene(5, IntegratorKind::HardSphere), Some(&start)).expect("set up");
    sim.step().expect("stable");
    let d = sim.params().particle_diameter_m;
    let before = sim.contact_overlap().expect("a contact solve");
    assert!(before.0 < 1e-3 * d, "the step left {before:?}");
    // Push particle 5 into particle 4 (a pair of the step's candidates, held in contact).
    let toward = sim
        .periodic_box()
        .minimum_image(sim.state().position_m[4] - sim.state().position_m[5]);
    let push = 0.01 * d;
    let moved = sim
        .periodic_box()
        .wrap(sim.state().position_m[5] + toward.normalize() * push)
        .0;
    sim.state_mut().position_m[5] = moved;
    sim.refresh();
    let (overlap, particle) = sim.contact_overlap().expect("a contact solve");
    let r = sim
        .periodic_box()
        .minimum_image(sim.state().position_m[5] - sim.state().position_m[4])
        .length();
    assert!(
        (overlap - (d - r)).abs() <= 1e-9 * d,
        "overlap {overlap:e} m after the edit, the pushed pair {:e} m",
        d - r
    );
    assert!(
        overlap > 0.5 * push,
        "overlap {overlap:e} m, pushed {push:e} m"
    );
    assert_eq!(particle, 4);
}

/// `hard_sphere_bond_reach_dp` moves the analysis' bond reach away from the drift limit without
/// touching the dynamics: the same seed gives the same positions, bit for bit, and each run's
/// bonds lie within its own reach. On 06-C05 the pressed pairs sit within picometres of contact or
/// well away from it, so the bonds are the same for reaches of half and twice the drift limit;
/// a noise-free pair held just out of reach shows that the reach is read.
#[test]
fn the_bond_reach_changes_the_analysis_and_not_the_dynamics() {
    let drift_dp = Parameters::default().hard_sphere_max_drift_dp;
    let run = |reach_dp: f64| {
        let params = Parameters {
            hard_sphere_bond_reach_dp: reach_dp,
            ..scene(2, IntegratorKind::HardSphere)
        };
        let mut sim = Simulation::new(params, None).expect("set up");
        let t = 5e-5;
        sim.set_horizon_s(t);
        while sim.time_s() < t {
            sim.step().expect("stable");
        }
        let p = sim.state().position_m.clone();
        let gaps = bond_gaps_dp(&mut sim);
        (p, gaps)
    };
    let (at_drift, drift_gaps) = run(0.0);
    assert!(!drift_gaps.is_empty());
    assert!(drift_gaps.iter().all(|g| *g < drift_dp), "{drift_gaps:?}");
    for reach_dp in [0.5 * drift_dp, 2.0 * drift_dp] {
        let (positions, gaps) = run(reach_dp);
        assert_eq!(
            positions, at_drift,
            "reach {reach_dp} d_p changed the trajectory"
        );
        assert!(
            gaps.iter().all(|g| *g < reach_dp),
            "a bond beyond the reach {reach_dp} d_p: {gaps:?}"
        );
    }

    // Two noise-free particles head to tail at a gap of 0.009 d_p, with a drift limit of
    // 0.002 d_p: a step moves each by at most 0.002 d_p, so the pair is still 0.005 d_p or more
    // apart, a bond for a reach of 0.01 d_p and none for the drift limit, on the same positions.
    let pair = |reach_dp: f64| {
        let params = Parameters {
            hard_sphere_bond_reach_dp: reach_dp,
            ..isolated(2, 0.002)
        };
        let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.009)];
        let mut sim = Simulation::new(params, Some(&start)).expect("set up");
        sim.step().expect("stable");
        let p = sim.state().position_m.clone();
        (p, bond_gaps_dp(&mut sim))
    };
    let (near, none) = pair(0.0);
    let (far, one) = pair(0.01);
    assert_eq!(near, far, "the reach changed the step");
    assert!(none.is_empty(), "{none:?}");
    assert_eq!(one.len(), 1, "{one:?}");
    assert!((0.0049..0.009).contains(&one[0]), "{one:?}");
}

/// The surface gaps of the hard-sphere bonds at the current positions, particle diameters.
fn bond_gaps_dp(sim: &mut Simulation) -> Vec<f64> {
    let d = sim.params().particle_diameter_m;
    let p = sim.state().position_m.clone();
    let bx = *sim.periodic_box();
    sim.hard_sphere_bonds()
        .iter()
        .map(|b| bx.minimum_image(p[b.j as usize] - p[b.i as usize]).length() / d - 1.0)
        .collect()
}
