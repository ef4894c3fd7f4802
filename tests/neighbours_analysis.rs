//! Neighbour lists against the brute-force oracle, the analysis identities (A10: one fragment
//! across the boundary, `CN = 2 (1 - N_clusters / N)` for chains, `docs/model.md` §13), the
//! minimum-image dipole sum against an explicit replica sum (A9), and determinism.

use coreshell_view::analysis::{AnalysisCriteria, analyse, analyse_brute_force};
use coreshell_view::forces::magnetic;
use coreshell_view::initial::random_positions_dp;
use coreshell_view::model::{IntegratorKind, Parameters, PeriodicBox};
use coreshell_view::neighbours::{NeighbourList, brute_force_pairs};
use coreshell_view::presets;
use coreshell_view::run::{RunConfig, run};
use coreshell_view::simulation::Simulation;
use coreshell_view::workers::Workers;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

fn random_box(n: usize, l: f64, seed: u64) -> Vec<DVec3> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
            ) * l
        })
        .collect()
}

#[test]
fn cell_grid_pairs_equal_brute_force_pairs() {
    let bx = PeriodicBox { length_m: 20.0 };
    let pos = random_box(800, 20.0, 7);
    let mut list = NeighbourList::new(1.5, 0.3);
    list.rebuild(&pos, &bx);
    assert_eq!(list.pairs(), brute_force_pairs(&pos, &bx, 1.8).as_slice());
    assert!(!list.pairs().is_empty());
}

/// Grids of 5 to 9 cells per side (every cell of a particle's 5 x 5 x 5 wraps somewhere, and at
/// 5 the search covers the whole box), dilute boxes whose grid is coarser than the distance
/// allows, and a box too small for a grid, on one, two and three threads: the brute-force pairs
/// every time.
#[test]
fn cell_grid_pairs_equal_brute_force_pairs_on_small_grids_and_any_thread_count() {
    let bx = PeriodicBox { length_m: 10.0 };
    let cases = [
        (300, 4.0),
        (300, 3.9),
        (300, 3.3),
        (300, 2.9),
        (300, 2.5),
        (300, 2.2),
        (300, 4.5),
        (60, 1.5),
        (60, 1.0),
    ];
    for (k, (n, distance)) in cases.into_iter().enumerate() {
        let pos = random_box(n, 10.0, 20 + k as u64);
        let want = brute_force_pairs(&pos, &bx, distance);
        assert!(!want.is_empty());
        for threads in [1, 2, 3] {
            let mut list =
                NeighbourList::new(distance - 0.1, 0.1).with_workers(Workers::new(threads));
            list.rebuild(&pos, &bx);
            assert_eq!(
                list.pairs(),
                want.as_slice(),
                "{n} particles, distance {distance}, {threads} threads"
            );
        }
    }
}

#[test]
fn pairs_across_the_periodic_boundary_are_found() {
    let bx = PeriodicBox { length_m: 10.0 };
    let pos = vec![
        DVec3::new(0.1, 5.0, 5.0),
        DVec3::new(9.9, 5.0, 5.0),   // across x
        DVec3::new(5.0, 0.05, 9.95), // across y and z from the next
        DVec3::new(5.0, 9.95, 0.05),
        DVec3::new(0.02, 0.02, 0.02), // across the corner from the next
        DVec3::new(9.98, 9.98, 9.98),
    ];
    let mut list = NeighbourList::new(0.5, 0.1);
    list.rebuild(&pos, &bx);
    assert_eq!(list.pairs(), &[[0, 1], [2, 3], [4, 5]]);
    assert_eq!(list.pairs(), brute_force_pairs(&pos, &bx, 0.6).as_slice());
}

#[test]
fn verlet_list_stays_complete_over_many_rebuilds() {
    let bx = PeriodicBox { length_m: 15.0 };
    let mut pos = random_box(500, 15.0, 11);
    let (cutoff, skin) = (1.0, 0.2);
    let mut list = NeighbourList::new(cutoff, skin);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut rebuilds = 0;
    for _ in 0..400 {
        if list.update(&pos, &bx) {
            rebuilds += 1;
        }
        // Every pair within the cut-off must be in the list.
        let listed: std::collections::HashSet<[u32; 2]> = list.pairs().iter().copied().collect();
        for p in brute_force_pairs(&pos, &bx, cutoff) {
            assert!(
                listed.contains(&p),
                "pair {p:?} missing after {rebuilds} rebuilds"
            );
        }
        for x in pos.iter_mut() {
            let step = DVec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            ) * 0.04;
            *x = bx.wrap(*x + step).0;
        }
    }
    assert!(
        rebuilds > 5,
        "only {rebuilds} rebuilds: the test did not exercise the skin"
    );
}

fn criteria(radius: f64) -> AnalysisCriteria {
    AnalysisCriteria {
        radius_m: radius,
        aligned_gap_max_m: 0.05 * 2.0 * radius,
        aligned_cos_min: 30f64.to_radians().cos(),
    }
}

#[test]
fn a10_chain_of_40_in_the_paper_box_is_one_fragment() {
    let l = (std::f64::consts::PI * 500.0 / (6.0 * 0.0039)).cbrt();
    assert!((l - 40.6413).abs() < 1e-3);
    let bx = PeriodicBox { length_m: l };
    let c = criteria(0.5);
    // 40 particles 0.999999 d_p apart along z, shifted so the chain straddles the boundary.
    let pos: Vec<DVec3> = (0..40)
        .map(|k| bx.wrap(DVec3::new(3.0, 4.0, 25.0 + k as f64 * 0.999_999)).0)
        .collect();
    let a = analyse_brute_force(&pos, &bx, &c);
    assert_eq!(
        a.metrics.n_contacts, 39,
        "no contact across the 1.64 d_p gap (L = 40.64 d_p)"
    );
    assert_eq!(a.metrics.n_chains, 1);
    assert!((a.metrics.largest_fragment_ratio - 1.0).abs() < 1e-15);
    assert_eq!(a.metrics.singlet_ratio, 0.0);
    assert!(a.cluster_of.iter().all(|c| *c == Some(0)));
    assert!((a.metrics.min_surface_gap_m + 1e-6).abs() < 1e-9);
}

#[test]
fn a10_coordination_identity_for_acyclic_contact_graphs() {
    let bx = PeriodicBox { length_m: 60.0 };
    let c = criteria(0.5);
    let mut pos = Vec::new();
    // Chains of lengths 1..=8 along z, well apart.
    for (k, len) in (1..=8).enumerate() {
        for i in 0..len {
            pos.push(DVec3::new(
                5.0 + 6.0 * k as f64,
                7.0,
                3.0 + 0.9999 * i as f64,
            ));
        }
    }
    let a = analyse_brute_force(&pos, &bx, &c);
    let n = pos.len() as f64;
    let clusters = 8.0; // including the singlet
    assert!((a.metrics.coordination_number - 2.0 * (1.0 - clusters / n)).abs() < 1e-12);
    assert_eq!(a.metrics.n_chains, 7);
    assert!((a.metrics.singlet_ratio - 1.0 / n).abs() < 1e-15);
    assert!((a.metrics.largest_fragment_ratio - 8.0 / n).abs() < 1e-15);
    assert!((a.metrics.mean_chain_size - 35.0 / 7.0).abs() < 1e-12);
}

#[test]
fn aligned_chains_count_separated_but_aligned_particles() {
    let bx = PeriodicBox { length_m: 30.0 };
    let c = criteria(0.5);
    // A column with 3 nm-like gaps (0.01 d_p) and a tilted neighbour at 60 degrees.
    let mut pos: Vec<DVec3> = (0..5)
        .map(|i| DVec3::new(10.0, 10.0, 10.0 + 1.01 * i as f64))
        .collect();
    let tilt = 60f64.to_radians();
    pos.push(pos[4] + 1.01 * DVec3::new(tilt.sin(), 0.0, tilt.cos()));
    let a = analyse_brute_force(&pos, &bx, &c);
    assert_eq!(a.metrics.n_contacts, 0);
    assert_eq!(a.metrics.singlet_ratio, 1.0);
    assert_eq!(a.metrics.aligned_n_chains, 1);
    assert!((a.metrics.aligned_largest_fragment_ratio - 5.0 / 6.0).abs() < 1e-15);
    assert!((a.metrics.aligned_singlet_ratio - 1.0 / 6.0).abs() < 1e-15);
}

#[test]
fn list_based_analysis_equals_brute_force_analysis() {
    // The geometric analysis of the faithful path (the hard-sphere one samples bond states).
    let params = Parameters {
        n_particles: 300,
        integrator: IntegratorKind::Langevin,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(params, None).unwrap();
    // Push particles into contact groups: move every third particle next to its predecessor.
    let d = sim.params().particle_diameter_m;
    let bx = *sim.periodic_box();
    for i in (1..300).step_by(3) {
        let p = sim.state().position_m[i - 1];
        sim.state_mut().position_m[i] = bx.wrap(p + DVec3::new(0.0, 0.0, 0.9999 * d)).0;
    }
    sim.refresh();
    let fast = sim.analyse();
    let slow = analyse_brute_force(&sim.state().position_m, &bx, sim.criteria());
    assert_eq!(fast, slow);
    assert!(fast.metrics.n_contacts >= 90, "{}", fast.metrics.n_contacts);
    let again = analyse(
        &sim.state().position_m,
        &bx,
        sim.neighbours(),
        sim.criteria(),
    );
    assert_eq!(again, slow);
}

/// Relative rms difference of two force sets.
fn rms_error(a: &[DVec3], b: &[DVec3], which: &[usize]) -> f64 {
    let num: f64 = which.iter().map(|&i| (a[i] - b[i]).length_squared()).sum();
    let den: f64 = which.iter().map(|&i| b[i].length_squared()).sum();
    (num / den).sqrt()
}

#[test]
fn a9_minimum_image_dipole_sum_against_replica_sum() {
    let l = (std::f64::consts::PI * 500.0 / (6.0 * 0.0039)).cbrt();
    let bx = PeriodicBox { length_m: l };
    let pos = random_positions_dp(500, l, 5).unwrap();
    let mut mi = vec![DVec3::ZERO; 500];
    magnetic::add_all_pair_forces(1.0, &pos, &bx, None, &Workers::serial(), &mut mi);
    let r1 = magnetic::replica_sum_forces(1.0, &pos, &bx, 1);
    let r2 = magnetic::replica_sum_forces(1.0, &pos, &bx, 2);
    let r3 = magnetic::replica_sum_forces(1.0, &pos, &bx, 3);
    let all: Vec<usize> = (0..500).collect();
    let err = rms_error(&mi, &r3, &all);
    // About 5e-4 of the rms force for a random state; pass at twice that.
    assert!(err < 1.04e-3, "minimum image vs replica: {err:e}");
    assert!(
        err > 1e-5,
        "the comparison must see the periodic images: {err:e}"
    );
    // The replica sum converges: |F2 - F3| << |F1 - F3|.
    let d23 = rms_error(&r2, &r3, &all);
    let d13 = rms_error(&r1, &r3, &all);
    assert!(d23 < 0.5 * d13, "replica convergence {d23:e} vs {d13:e}");
    // A cut-off at 10 d_p is worse than the minimum image (`docs/model.md` §7).
    let mut cut = vec![DVec3::ZERO; 500];
    magnetic::add_all_pair_forces(1.0, &pos, &bx, Some(10.0), &Workers::new(2), &mut cut);
    assert!(rms_error(&cut, &r3, &all) > 2.0 * err);
}

fn metrics_csv(seed: u64, steps: f64) -> String {
    let mut preset = presets::load("06-C05").unwrap();
    presets::apply_set(&mut preset, "n_particles=60").unwrap();
    presets::apply_set(&mut preset, "threads=2").unwrap();
    presets::apply_set(&mut preset, &format!("seed={seed}")).unwrap();
    let mut sim = Simulation::new(preset.params.clone(), None).unwrap();
    let dt = sim.dt_s();
    presets::apply_set(
        &mut preset,
        &format!("sample_interval_s={}", steps * dt / 10.0),
    )
    .unwrap();
    presets::apply_set(&mut preset, &format!("duration_s={}", steps * dt)).unwrap();
    sim.change_parameters(|p| *p = preset.params.clone());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.csv");
    let cfg = RunConfig {
        schedule: vec![],
        metrics_path: Some(path.clone()),
        frames: None,
        frame_interval_s: 1.0,
        progress: false,
        stop_signal: Arc::new(AtomicUsize::new(0)),
    };
    run(&mut sim, cfg).unwrap();
    // Drop the wall-clock column, the only one allowed to differ.
    std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect()
}

#[test]
fn same_seed_gives_an_identical_metrics_csv() {
    let a = metrics_csv(42, 3000.0);
    let b = metrics_csv(42, 3000.0);
    assert_eq!(a, b);
    assert!(a.lines().count() >= 10, "{a}");
    let c = metrics_csv(43, 3000.0);
    assert_ne!(a, c, "a different seed must give a different run");
}
