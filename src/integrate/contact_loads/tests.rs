use super::loop_component::LoopComponentSolver;
use super::pivoting::{ACTIVE_SET_ROUNDS, Pivoting, solve_exact_pivoting};
use super::problem::RoundInputs;
use super::tree_elimination::{SPARSE_SOLVE_LOOPS, solve_components};
use super::*;
use crate::neighbours::pair_key;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Pairs between every two of `centres` closer than 1.0001 (unit diameter), at contact.
fn touching_pairs(centres: &[DVec3]) -> Vec<ContactPair> {
    let mut out = Vec::new();
    for i in 0..centres.len() {
        for j in (i + 1)..centres.len() {
            let r = centres[j] - centres[i];
            if r.length() < 1.0001 {
                out.push(ContactPair {
                    i: i as u32,
                    j: j as u32,
                    normal: r.normalize(),
                    gap_m: 0.0,
                    load_n: 0.0,
                    compliance: 0.0,
                });
            }
        }
    }
    out
}

/// A vector with components uniform in `[-half_width, half_width)`.
fn random_vector(rng: &mut Xoshiro256PlusPlus, half_width: f64) -> DVec3 {
    DVec3::new(
        rng.random_range(-half_width..half_width),
        rng.random_range(-half_width..half_width),
        rng.random_range(-half_width..half_width),
    )
}

/// Largest violation of the complementarity conditions, in units of the force scale.
fn kkt_violation(pairs: &[ContactPair], force: &[DVec3], mobility: f64) -> f64 {
    let mut v = Vec::new();
    constrained_velocities(pairs, force, mobility, &mut v);
    pairs
        .iter()
        .map(|c| {
            let u = c.normal.dot(v[c.j as usize] - v[c.i as usize]) / mobility;
            let slack = u.min(0.0).abs(); // u >= 0 (targets are 0 at contact)
            let sign = c.load_n.min(0.0).abs();
            let complementary = (c.load_n * u).abs().sqrt();
            slack.max(sign).max(complementary)
        })
        .fold(0.0, f64::max)
}

#[test]
fn exact_loads_satisfy_complementarity_on_chains_rings_and_ladders() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    // A chain, a closed hexagon (one loop), a ladder of two touching chains (many loops),
    // and a triangle pulled apart on one side.
    let hexagon: Vec<DVec3> = (0..6)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 6.0;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let chain: Vec<DVec3> = (0..8).map(|k| DVec3::new(0.0, 0.0, k as f64)).collect();
    let ladder: Vec<DVec3> = (0..10)
        .map(|k| {
            DVec3::new(
                (k % 2) as f64 * 0.866_025_403_784_438_6,
                0.0,
                k as f64 * 0.5,
            )
        })
        .collect();
    let triangle = vec![
        DVec3::ZERO,
        DVec3::X,
        DVec3::new(0.5, 0.866_025_403_784_438_6, 0.0),
    ];
    for centres in [chain, hexagon, ladder, triangle] {
        let base = touching_pairs(&centres);
        for trial in 0..50 {
            let force: Vec<DVec3> = centres
                .iter()
                .map(|_| random_vector(&mut rng, 1.0))
                .collect();
            // Pull everything together on odd trials, so most pairs carry loads.
            let centre = centres.iter().sum::<DVec3>() / centres.len() as f64;
            let force: Vec<DVec3> = force
                .iter()
                .zip(&centres)
                .map(|(f, x)| *f + (trial % 2) as f64 * 3.0 * (centre - *x))
                .collect();
            let mut pairs = base.clone();
            let mut scratch = LoadSolverState::default();
            solve_exact(&mut pairs, &force, 0.5, 1.0, 1e-12, &mut scratch);
            let mut velocity = Vec::new();
            let (sweeps, _) =
                gauss_seidel(&mut pairs, &force, 0.5, 1.0, 1e-9, 10_000, &mut velocity);
            let violation = kkt_violation(&pairs, &force, 0.5);
            assert!(
                violation < 1e-6,
                "{} particles, trial {trial}: KKT violation {violation:e}",
                centres.len()
            );
            assert!(
                sweeps <= 3,
                "the exact loads needed {sweeps} Gauss-Seidel sweeps"
            );
        }
    }
}

/// A flat strip of `rows` touching chains of `length` particles, side by side in a
/// triangular lattice (unit spacing), with `(rows - 1) (2 length - 2)` loops.
fn strip(rows: usize, length: usize) -> Vec<DVec3> {
    (0..rows * length)
        .map(|k| {
            let (row, column) = (k / length, k % length);
            DVec3::new(
                column as f64 + 0.5 * (row % 2) as f64,
                row as f64 * 0.866_025_403_784_438_6,
                0.0,
            )
        })
        .collect()
}

/// The touching pairs of `centres` with random gaps (within 0.01) and compliances (0.05 to
/// 0.5 of the mobility).
fn compliant_pairs(
    centres: &[DVec3],
    mobility: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<ContactPair> {
    let mut pairs = touching_pairs(centres);
    for c in &mut pairs {
        c.gap_m = rng.random_range(-0.01..0.01);
        c.compliance = mobility * rng.random_range(0.05..0.5);
    }
    pairs
}

/// Tilts every normal by up to 1e-3 (a step's change of geometry) and draws new forces.
fn next_trial(
    pairs: &mut [ContactPair],
    centres: &[DVec3],
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<DVec3> {
    for c in pairs.iter_mut() {
        c.normal = (c.normal + random_vector(rng, 1e-3)).normalize();
    }
    centres.iter().map(|_| random_vector(rng, 1.0)).collect()
}

/// The loads of one [`solve_components`] call on a copy of `base` with the given activity
/// and warm loads (inactive pairs start at 0).
#[allow(clippy::too_many_arguments)]
fn component_loads(
    base: &[ContactPair],
    active: &[bool],
    warm: &[f64],
    force: &[DVec3],
    mobility: f64,
    dt: f64,
    sparse_solve_loops: usize,
    scratch: &mut LoadSolverState,
) -> Vec<f64> {
    let mut pairs = base.to_vec();
    for ((c, load), on) in pairs.iter_mut().zip(warm).zip(active) {
        c.load_n = if *on { *load } else { 0.0 };
    }
    scratch.round.active = active.to_vec();
    let inputs = RoundInputs {
        force_n: force,
        mobility,
        dt,
        tolerance_m_per_s: 1e-13,
    };
    solve_components(&mut pairs, &inputs, sparse_solve_loops, scratch);
    pairs.iter().map(|c| c.load_n).collect()
}

/// The largest difference between two load sets, and the largest load of the first.
fn largest_difference(a: &[f64], b: &[f64]) -> (f64, f64) {
    let scale = a.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    (worst, scale)
}

#[test]
fn a_kept_structure_gives_the_loads_of_a_fresh_one() {
    // The same pairs and activity at a moving geometry: the structure is built once and the
    // loads match a solve from scratch, on the Schur path and on the sparse one.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mobility, dt) = (0.5, 0.1);
    let centres = strip(3, 8);
    let mut base = compliant_pairs(&centres, mobility, &mut rng);
    let active: Vec<bool> = (0..base.len()).map(|k| k % 7 != 3).collect();
    let cold = vec![0.0; base.len()];
    for sparse_solve_loops in [usize::MAX, 1] {
        let mut kept = LoadSolverState::default();
        for _trial in 0..6 {
            let force = next_trial(&mut base, &centres, &mut rng);
            let solve = |scratch: &mut LoadSolverState| {
                let (warm, loops) = (&cold, sparse_solve_loops);
                component_loads(&base, &active, warm, &force, mobility, dt, loops, scratch)
            };
            let fresh = solve(&mut LoadSolverState::default());
            let again = solve(&mut kept);
            let (worst, scale) = largest_difference(&fresh, &again);
            assert!(scale > 0.1, "degenerate loads: {scale:e}");
            assert!(worst <= 1e-9 * scale, "{worst:e} of {scale:e}");
        }
        assert_eq!(kept.structure.builds, 1, "the structure was rebuilt");
    }
}

#[test]
fn flips_inside_a_bundle_keep_its_structure_and_give_the_loads_of_a_fresh_one() {
    // A strip of three zipped chains on the sparse solve; pairs between its particles close
    // and then open again one at a time, then held pairs open (what the active-set rounds in
    // a bundle do): the structure is built once and every solve matches one from scratch. A
    // particle cut off from the bundle needs a new structure.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let (mobility, dt) = (0.5, 0.1);
    let centres = strip(3, 8);
    let base = compliant_pairs(&centres, mobility, &mut rng);
    let force = next_trial(&mut base.clone(), &centres, &mut rng);
    let warm = vec![0.0; base.len()];
    let mut active: Vec<bool> = (0..base.len()).map(|k| k % 7 != 3).collect();
    let toggled: Vec<usize> = (0..base.len()).filter(|k| k % 7 == 3).take(4).collect();
    let sparse = 1;
    let mut kept = LoadSolverState::default();
    let check = |active: &[bool], kept: &mut LoadSolverState| {
        let fresh = component_loads(
            &base,
            active,
            &warm,
            &force,
            mobility,
            dt,
            sparse,
            &mut LoadSolverState::default(),
        );
        let again = component_loads(&base, active, &warm, &force, mobility, dt, sparse, kept);
        let (worst, scale) = largest_difference(&fresh, &again);
        assert!(scale > 0.1, "degenerate loads: {scale:e}");
        assert!(worst <= 1e-9 * scale, "{worst:e} of {scale:e}");
    };
    check(&active, &mut kept);
    for &k in toggled.iter().chain(&toggled) {
        active[k] = !active[k];
        check(&active, &mut kept);
    }
    // Held pairs open, each between particles with two other held pairs left: the strip
    // stays whole.
    let mut opened: Vec<u32> = Vec::new();
    for k in 0..base.len() {
        let c = base[k];
        let held = |p: u32, active: &[bool]| {
            (0..base.len())
                .filter(|&b| active[b] && (base[b].i == p || base[b].j == p))
                .count()
        };
        let fresh_ends = !opened.contains(&c.i) && !opened.contains(&c.j);
        if active[k] && fresh_ends && held(c.i, &active) >= 3 && held(c.j, &active) >= 3 {
            active[k] = false;
            opened.extend([c.i, c.j]);
            check(&active, &mut kept);
        }
        if opened.len() == 6 {
            break;
        }
    }
    assert_eq!(opened.len(), 6);
    assert_eq!(
        kept.structure.builds, 1,
        "a flip inside the bundle rebuilt the structure"
    );
    // Every pair of particle 0 opens: it leaves the bundle.
    for (k, c) in base.iter().enumerate() {
        if c.i == 0 {
            active[k] = false;
        }
    }
    check(&active, &mut kept);
    assert_eq!(
        kept.structure.builds, 2,
        "a particle left the bundle in the kept structure"
    );
}

#[test]
fn sparse_loop_solve_matches_the_schur_complement_path() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let mobility = 0.5;
    let dt = 0.1;
    for (rows, length) in [(2, 6), (2, 40), (3, 15), (4, 12)] {
        let centres = strip(rows, length);
        let mut base = compliant_pairs(&centres, mobility, &mut rng);
        assert!(
            base.len() + 1 - centres.len() >= SPARSE_SOLVE_LOOPS,
            "the strip has too few loops to test the sparse path"
        );
        // The sparse solver keeps its pattern and symbolic factorisation across the trials
        // (the first builds them, the later ones reuse them at a slightly different geometry).
        let mut kept = LoadSolverState::default();
        // A few pairs inactive: the Schur path leaves them out, the sparse one keeps them in
        // its pattern with no load.
        let mut active: Vec<bool> = (0..base.len()).map(|_| rng.random::<f64>() > 0.1).collect();
        let mut sparse_loads: Vec<f64> = vec![0.0; base.len()];
        for _trial in 0..10 {
            let force = next_trial(&mut base, &centres, &mut rng);
            // Contacts open and close between the trials.
            let flip = rng.random_range(0..active.len());
            active[flip] = !active[flip];
            let solve = |sparse_solve_loops: usize, scratch: &mut LoadSolverState, warm: &[f64]| {
                let loops = sparse_solve_loops;
                component_loads(&base, &active, warm, &force, mobility, dt, loops, scratch)
            };
            let schur = solve(usize::MAX, &mut LoadSolverState::default(), &sparse_loads);
            let sparse = solve(1, &mut kept, &sparse_loads);
            sparse_loads.clone_from(&sparse);
            let (worst, scale) = largest_difference(&schur, &sparse);
            assert!(scale > 0.1, "the loads are degenerate: {scale:e}");
            assert!(
                worst <= 1e-9 * scale,
                "{rows} x {length} strip: loads differ by {worst:e} of {scale:e}"
            );
            // The loads really solve u_b = t_b - c_b lambda_b on every pair.
            let mut pairs = base.clone();
            for (c, load) in pairs.iter_mut().zip(&sparse) {
                c.load_n = *load;
            }
            let mut v = Vec::new();
            constrained_velocities(&pairs, &force, mobility, &mut v);
            for (c, on) in pairs.iter().zip(&active) {
                if !on {
                    assert_eq!(c.load_n, 0.0, "an inactive pair carries a load");
                    continue;
                }
                let u = c.normal.dot(v[c.j as usize] - v[c.i as usize]);
                let target = -c.gap_m / dt - c.compliance * c.load_n;
                assert!((u - target).abs() <= 1e-9 * mobility * scale);
            }
        }
    }
}

/// The bundle of `tests/data/cycling-bundle-loads.txt` (a candidate component of 06-C05 and
/// its warm start, where a run spent thousands of steps in Gauss-Seidel sweeps): its pairs,
/// the force on each of its particles, the mobility, the step and the speed tolerance.
fn cycling_bundle() -> (Vec<ContactPair>, Vec<DVec3>, f64, f64, f64) {
    let text = include_str!("../../../tests/data/cycling-bundle-loads.txt");
    let (mut pairs, mut force_n) = (Vec::new(), Vec::new());
    let mut scalars = [0.0; 3];
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let real = |k: usize| -> f64 { words[k].parse().expect("a number") };
        match words[0] {
            "mobility" => scalars = [real(1), real(3), real(5)],
            "pair" => pairs.push(ContactPair {
                i: words[1].parse().expect("an index"),
                j: words[2].parse().expect("an index"),
                normal: DVec3::new(real(3), real(4), real(5)),
                gap_m: real(6),
                load_n: real(7),
                compliance: real(8),
            }),
            "force" => force_n.push(DVec3::new(real(1), real(2), real(3))),
            other => panic!("unknown line kind {other}"),
        }
    }
    let [mobility, dt, tolerance] = scalars;
    (pairs, force_n, mobility, dt, tolerance)
}

#[test]
fn rounds_of_one_epoch_update_its_first_factorisation_to_the_loads_of_a_fresh_one() {
    use super::loop_update::{MAX_NEW_COLUMNS, MAX_UPDATE_PAIRS};
    let (pairs, force_n, mobility, dt, _) = cycling_bundle();
    let members: Vec<u32> = (0..pairs.len() as u32).collect();
    let base: Vec<bool> = pairs.iter().map(|c| c.load_n > 0.0).collect();
    let mut kept = LoopComponentSolver::default();
    let mut loads = pairs.clone();
    kept.solve(&mut loads, &members, &base, &force_n, mobility, dt, 1);
    assert_eq!(kept.factorisations(), 1);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    // MAX_UPDATE_PAIRS distinct pairs, held and open ones, flipped one, then two, ... then
    // all of them from the first activity (as single pivots after a factorisation add one
    // flip per round), then back, and twice more in the other order: every activity is an
    // update in one epoch, the later ones reusing the columns made before.
    let open_pairs = base.iter().filter(|held| !**held).count();
    assert!(open_pairs >= 4, "the fixture has {open_pairs} open pairs");
    let open_wanted = (MAX_UPDATE_PAIRS / 2).min(open_pairs);
    let mut chosen: Vec<usize> = Vec::new();
    while chosen.len() < MAX_UPDATE_PAIRS {
        // Held and open pairs in turn, held ones once the fixture's open pairs are used.
        let b = rng.random_range(0..pairs.len());
        let opened = chosen.iter().filter(|&&c| !base[c]).count();
        let held = opened >= open_wanted || chosen.len().is_multiple_of(2);
        if !chosen.contains(&b) && base[b] == held {
            chosen.push(b);
        }
    }
    let mut counts: Vec<usize> = (1..=MAX_UPDATE_PAIRS).collect();
    counts.extend((1..MAX_UPDATE_PAIRS).rev());
    let mut largest_difference = 0.0f64;
    for (round, &flips) in counts.iter().cycle().take(3 * counts.len()).enumerate() {
        let mut active = base.clone();
        let order: Vec<usize> = if round < counts.len() {
            chosen.clone()
        } else {
            chosen.iter().rev().copied().collect()
        };
        for &b in order.iter().take(flips) {
            active[b] = !active[b];
        }
        kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
        let mut fresh_loads = pairs.clone();
        LoopComponentSolver::default().solve(
            &mut fresh_loads,
            &members,
            &active,
            &force_n,
            mobility,
            dt,
            1,
        );
        let scale = fresh_loads
            .iter()
            .map(|c| c.load_n.abs())
            .fold(0.0, f64::max);
        for (b, (u, f)) in loads.iter().zip(&fresh_loads).enumerate() {
            if !active[b] {
                assert_eq!(u.load_n, 0.0, "an open pair got a load");
            }
            largest_difference = largest_difference.max((u.load_n - f.load_n).abs() / scale);
        }
    }
    // The activity of the base itself gives its loads back.
    let mut again = pairs.clone();
    kept.solve(&mut again, &members, &base, &force_n, mobility, dt, 1);
    let mut first = pairs.clone();
    LoopComponentSolver::default().solve(&mut first, &members, &base, &force_n, mobility, dt, 1);
    assert!(again.iter().zip(&first).all(|(a, b)| a.load_n == b.load_n));
    assert_eq!(kept.factorisations(), 1, "every round was an update");
    assert!(
        largest_difference < 1e-9,
        "updated loads off the fresh ones by {largest_difference:e} of the largest"
    );
    // Pairs beyond the limit of new columns are factorised anew, and that factorisation is
    // the new base; so are pairs beyond the limit of flips, and a new epoch.
    let mut active = base.clone();
    for b in (0..pairs.len())
        .filter(|b| !chosen.contains(b))
        .take(MAX_NEW_COLUMNS + 1)
    {
        active[b] = !active[b];
    }
    kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
    assert_eq!(kept.factorisations(), 2);
    let rebased = active.clone();
    for a in active.iter_mut().take(MAX_UPDATE_PAIRS + 1) {
        *a = !*a;
    }
    kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
    assert_eq!(kept.factorisations(), 3);
    kept.solve(&mut loads, &members, &rebased, &force_n, mobility, dt, 2);
    assert_eq!(kept.factorisations(), 4);
}

#[test]
fn a_bundle_solved_on_a_kept_superset_of_its_pairs_gets_the_loads_of_its_own() {
    let (mut pairs, force_n, mobility, dt, _) = cycling_bundle();
    // In pair order, as the candidates of a step are.
    pairs.sort_by_key(|c| pair_key(c.i, c.j));
    let active: Vec<bool> = pairs.iter().map(|c| c.load_n > 0.0).collect();
    let all: Vec<u32> = (0..pairs.len() as u32).collect();
    let mut kept = LoopComponentSolver::default();
    let mut loads = pairs.clone();
    kept.solve(&mut loads, &all, &active, &force_n, mobility, dt, 1);
    // The same bundle with every 40th pair gone from its candidates: solved on the kept
    // set (no new entry), with the loads of a solve of its own pairs.
    let fewer: Vec<u32> = all.iter().copied().filter(|b| b % 40 != 7).collect();
    assert!(fewer.len() + pairs.len() / 8 >= pairs.len());
    for epoch in [2, 3] {
        kept.solve(&mut loads, &fewer, &active, &force_n, mobility, dt, epoch);
        let mut own = pairs.clone();
        LoopComponentSolver::default()
            .solve(&mut own, &fewer, &active, &force_n, mobility, dt, epoch);
        let scale = own.iter().map(|c| c.load_n.abs()).fold(0.0, f64::max);
        for b in fewer.iter().map(|&b| b as usize) {
            assert!(
                (loads[b].load_n - own[b].load_n).abs() <= 1e-9 * scale,
                "pair {b}: {:e} against {:e}",
                loads[b].load_n,
                own[b].load_n
            );
        }
    }
    assert_eq!(
        kept.entries_built(),
        1,
        "the kept superset served the smaller set"
    );
    // In one epoch, the set less one held pair, then it with two flips (an update), then the
    // whole set with the same flips (three flips from the first call, within the update
    // limit): the pair missing from the first call had no normal there, so the whole set is
    // factorised anew and gets its own loads.
    let mut flipped = active.clone();
    for b in [3, 11] {
        flipped[b] = !flipped[b];
    }
    let missing = (20..pairs.len()).find(|&b| active[b]).expect("a held pair");
    let one_fewer: Vec<u32> = all
        .iter()
        .copied()
        .filter(|&b| b as usize != missing)
        .collect();
    for (members, activity) in [
        (&one_fewer, &active),
        (&one_fewer, &flipped),
        (&all, &flipped),
    ] {
        kept.solve(&mut loads, members, activity, &force_n, mobility, dt, 5);
    }
    let mut own = pairs.clone();
    LoopComponentSolver::default().solve(&mut own, &all, &flipped, &force_n, mobility, dt, 5);
    let scale = own.iter().map(|c| c.load_n.abs()).fold(0.0, f64::max);
    for b in 0..pairs.len() {
        assert!(
            (loads[b].load_n - own[b].load_n).abs() <= 1e-9 * scale,
            "pair {b} after the set grew within an epoch: {:e} against {:e}",
            loads[b].load_n,
            own[b].load_n
        );
    }
    // Far fewer pairs make an entry of their own.
    let half: Vec<u32> = all.iter().copied().filter(|b| b % 2 == 0).collect();
    kept.solve(&mut loads, &half, &active, &force_n, mobility, dt, 6);
    assert_eq!(kept.entries_built(), 2);
}

#[test]
fn single_pivots_end_the_block_pivoting_cycle_of_a_bundle_at_its_exact_loads() {
    let (pairs, force_n, mobility, dt, tolerance) = cycling_bundle();
    assert_eq!((pairs.len(), force_n.len()), (197, 102));
    // Pure block pivoting cycles from this warm start until its rounds run out.
    let mut block = pairs.clone();
    let mut scratch = LoadSolverState::default();
    let rounds = solve_exact_pivoting(
        &mut block,
        &force_n,
        mobility,
        dt,
        tolerance,
        Pivoting::Block,
        &mut scratch,
    );
    assert_eq!(rounds, ACTIVE_SET_ROUNDS);
    assert!(scratch.converged_velocities().is_none());
    // The hybrid converges, to loads that satisfy every complementarity condition.
    let mut hybrid = pairs.clone();
    let mut scratch = LoadSolverState::default();
    let rounds = solve_exact(&mut hybrid, &force_n, mobility, dt, tolerance, &mut scratch);
    // Closings first, openings of pairs apart and single pivots on the most infeasible pair
    // end it in 5 rounds (7 opening one pair at a time, 13 flipping every infeasible pair
    // after progress; ten block rounds and then the index rule took 27).
    assert!(rounds <= 10, "{rounds} rounds");
    assert!(scratch.converged_velocities().is_some());
    let mut velocity = Vec::new();
    constrained_velocities(&hybrid, &force_n, mobility, &mut velocity);
    let (mut held, mut worst_held, mut worst_open) = (0, 0.0f64, 0.0f64);
    for c in &hybrid {
        assert!(c.load_n >= 0.0);
        let u = c
            .normal
            .dot(velocity[c.j as usize] - velocity[c.i as usize]);
        let target = -c.gap_m / dt;
        if c.load_n > 0.0 {
            held += 1;
            worst_held = worst_held.max((u - target).abs());
        } else {
            worst_open = worst_open.max(target - u);
        }
    }
    assert!(held > 100, "{held} held pairs");
    // Held pairs close at exactly their gap (to rounding of speeds near 1e-3 m/s), open
    // ones no faster than the tolerance allows.
    assert!(
        worst_held < 1e-12,
        "held pair off its gap by {worst_held:e} m/s"
    );
    assert!(
        worst_open <= tolerance,
        "open pair closing too fast by {worst_open:e} m/s"
    );
}
