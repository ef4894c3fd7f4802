//! The statistics of comparing a configuration's ensemble of runs with the reference's: the
//! worst z per metric over the checkpoints, and the permutation p of the worst z over all of
//! them (see the [`work_precision`](super::work_precision) module docs for the definitions).
//!
//! The metrics are the paper's contact metrics (overlap > 0: singlet ratio, coordination number,
//! largest fragment ratio) with the minimum surface gap, and the aligned-chain metrics (the same
//! three of the graph of aligned bonds, which the sweep plots beside the contact ones). Both get
//! their z; the permutation p is of the worst z over the contact metrics and the gap only (the
//! aligned-chain metrics are shown beside them, not tested).

use super::ensemble::Trajectory;
use super::report_table::Row;
use crate::analysis::Metrics;

/// The compared metrics: the [`CONTACT_METRICS`] of [`Row::max_z`], then the aligned-chain
/// ones of [`Row::max_z_aligned`].
const COMPARED: usize = CONTACT_METRICS + 3;

/// How many of the compared metrics are the contact metrics and the gap, which the permutation
/// test takes.
const CONTACT_METRICS: usize = 4;

/// Index of the minimum surface gap among the compared metrics.
const GAP: usize = 3;

/// Mean and standard error of every compared metric at one checkpoint.
pub type CheckpointStats = [(f64, f64); COMPARED];

fn metric_values(m: &Metrics) -> [f64; COMPARED] {
    [
        m.singlet_ratio,
        m.coordination_number,
        m.largest_fragment_ratio,
        m.min_surface_gap_m,
        m.aligned_singlet_ratio,
        m.aligned_coordination_number,
        m.aligned_largest_fragment_ratio,
    ]
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Mean and standard error per checkpoint and metric.
pub fn ensemble_stats(runs: &[Trajectory]) -> Vec<CheckpointStats> {
    stats_of(&runs.iter().collect::<Vec<_>>())
}

/// [`ensemble_stats`] of borrowed runs (a relabelled group of the permutation test).
fn stats_of(runs: &[&Trajectory]) -> Vec<CheckpointStats> {
    let k = runs.len() as f64;
    (0..runs[0].metrics.len())
        .map(|c| {
            std::array::from_fn(|m| {
                let xs: Vec<f64> = runs
                    .iter()
                    .map(|r| metric_values(&r.metrics[c])[m])
                    .collect();
                let (mean, sd) = mean_sd(&xs);
                (mean, sd / k.sqrt())
            })
        })
        .collect()
}

/// Compares a configuration's runs with the reference statistics (see the module docs for z);
/// the row's permutation p is left for [`permutation_p`], which needs the reference's runs.
pub fn compare(
    name: &str,
    threads: usize,
    runs: &[Trajectory],
    reference: &[CheckpointStats],
    n_particles: usize,
) -> Row {
    let (z, max_gap_diff_m) = largest_z(&ensemble_stats(runs), reference, runs.len(), n_particles);
    let mut max_z = [0.0; CONTACT_METRICS];
    max_z.copy_from_slice(&z[..CONTACT_METRICS]);
    let mut max_z_aligned = [0.0; COMPARED - CONTACT_METRICS];
    max_z_aligned.copy_from_slice(&z[CONTACT_METRICS..]);
    Row {
        name: name.to_string(),
        threads: Some(threads),
        wall_s: runs.iter().map(|r| r.wall.as_secs_f64()).sum(),
        steps: runs.iter().map(|r| r.steps).sum(),
        mean_dt_s: runs.iter().map(|r| r.mean_dt_s).sum::<f64>() / runs.len() as f64,
        max_z,
        max_z_aligned: Some(max_z_aligned),
        max_gap_diff_m,
        permutation_p: None,
    }
}

/// The largest z per metric over the checkpoints of `stats` against `reference`, and the largest
/// difference of the minimum gap's means, m. The standard errors have the floors of a count
/// metric's resolution, `1/(N sqrt K)` (2 for a coordination number) and 1 pm, with K the
/// compared ensemble's runs.
fn largest_z(
    stats: &[CheckpointStats],
    reference: &[CheckpointStats],
    k: usize,
    n_particles: usize,
) -> ([f64; COMPARED], f64) {
    let n = n_particles as f64;
    let root_k = (k as f64).sqrt();
    let ratio = 1.0 / (n * root_k);
    let floor = [ratio, 2.0 * ratio, ratio, 1e-12, ratio, 2.0 * ratio, ratio];
    let mut max_z = [0.0f64; COMPARED];
    let mut max_gap_diff_m = 0.0f64;
    for (s, r) in stats.iter().zip(reference) {
        for m in 0..COMPARED {
            let se = (r[m].1.max(floor[m]).powi(2) + s[m].1.max(floor[m]).powi(2)).sqrt();
            let z = (s[m].0 - r[m].0).abs() / se;
            max_z[m] = max_z[m].max(z);
        }
        max_gap_diff_m = max_gap_diff_m.max((s[GAP].0 - r[GAP].0).abs());
    }
    (max_z, max_gap_diff_m)
}

/// Relabellings of the permutation test.
pub const PERMUTATIONS: usize = 1000;

/// How often a configuration no different from the reference would do as badly: the
/// permutation p of the worst z over every checkpoint and contact metric (the gap included, the
/// aligned-chain metrics not). The runs of both are pooled
/// and split at random into groups of the two sizes [`PERMUTATIONS`] times (a seeded generator:
/// the same runs give the same p), and p = (1 + splits whose worst z is at least the observed
/// one) / (1 + PERMUTATIONS). With 40 correlated z values the worst passes 2 for most
/// configurations equal to their reference (`docs/history.md`, "An
/// independent replication"), so p, not the worst z against 2, says whether a difference is
/// real. None with fewer than 2 runs a side.
pub fn permutation_p(
    runs: &[Trajectory],
    reference: &[Trajectory],
    n_particles: usize,
) -> Option<f64> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    if runs.len() < 2 || reference.len() < 2 {
        return None;
    }
    let worst = |group: &[&Trajectory], against: &[&Trajectory]| {
        let (z, _) = largest_z(
            &stats_of(group),
            &stats_of(against),
            group.len(),
            n_particles,
        );
        z[..CONTACT_METRICS].iter().copied().fold(0.0f64, f64::max)
    };
    let mut pooled: Vec<&Trajectory> = runs.iter().chain(reference).collect();
    let observed = worst(&pooled[..runs.len()], &pooled[runs.len()..]);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0);
    let mut as_bad = 0usize;
    for _ in 0..PERMUTATIONS {
        pooled.shuffle(&mut rng);
        let (group, against) = pooled.split_at(runs.len());
        as_bad += usize::from(worst(group, against) >= observed);
    }
    Some((1 + as_bad) as f64 / (1 + PERMUTATIONS) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn traj(seed: u64, singlet: &[f64]) -> Trajectory {
        Trajectory {
            seed,
            metrics: singlet
                .iter()
                .map(|&s| Metrics {
                    singlet_ratio: s,
                    min_surface_gap_m: 1e-9,
                    ..Metrics::default()
                })
                .collect(),
            final_positions_m: vec![],
            wall: Duration::from_secs(1),
            cpu: None,
            budget_s: None,
            steps: 10,
            mean_dt_s: 1e-9,
        }
    }

    #[test]
    fn identical_ensembles_have_zero_error_and_shifted_ones_the_shift() {
        let reference: Vec<Trajectory> = [0.4, 0.5, 0.6, 0.5]
            .iter()
            .enumerate()
            .map(|(k, &s)| traj(k as u64, &[1.0, s]))
            .collect();
        let stats = ensemble_stats(&reference);
        let same = compare("same", 1, &reference, &stats, 1_000_000);
        assert_eq!(same.max_z, [0.0; 4]);
        // Shift every run by 0.1: sd = 0.0816, SE = 0.0408 for both, z = 0.1 / (0.0408 sqrt 2) = 1.73.
        let shifted: Vec<Trajectory> = reference
            .iter()
            .map(|t| traj(t.seed, &[1.0, t.metrics[1].singlet_ratio + 0.1]))
            .collect();
        let row = compare("shifted", 1, &shifted, &stats, 1_000_000);
        let se = (0.02f64 / 3.0).sqrt() / 2.0;
        assert!(
            (row.max_z[0] - 0.1 / (se * 2f64.sqrt())).abs() < 1e-9,
            "{:?}",
            row.max_z
        );
        assert_eq!(row.steps, 40);
    }

    #[test]
    fn aligned_chain_metrics_get_their_z_and_leave_the_permutation_p_alone() {
        // The same contact metrics, the aligned singlet ratio shifted by 0.1 in every run.
        let with_aligned = |offset: f64| -> Vec<Trajectory> {
            [0.4, 0.5, 0.6, 0.5]
                .iter()
                .enumerate()
                .map(|(k, &s)| {
                    let mut t = traj(k as u64, &[1.0, 0.5]);
                    t.metrics[1].aligned_singlet_ratio = s + offset;
                    t.metrics[1].aligned_coordination_number = 1.5;
                    t
                })
                .collect()
        };
        let reference = with_aligned(0.0);
        let shifted = with_aligned(0.1);
        let row = compare(
            "shifted",
            1,
            &shifted,
            &ensemble_stats(&reference),
            1_000_000,
        );
        assert_eq!(row.max_z, [0.0; 4]);
        let [single, cn, frag] = row.max_z_aligned.unwrap();
        let se = (0.02f64 / 3.0).sqrt() / 2.0;
        assert!((single - 0.1 / (se * 2f64.sqrt())).abs() < 1e-9, "{single}");
        assert_eq!((cn, frag), (0.0, 0.0));
        // No contact metric differs: every relabelling is as bad as the observed split.
        assert_eq!(permutation_p(&shifted, &reference, 1_000_000), Some(1.0));
    }

    #[test]
    fn the_permutation_p_is_large_for_the_same_law_and_smallest_for_a_clear_shift() {
        // Two ensembles from the same spread of values, and one shifted far beyond it.
        let values = [0.40, 0.47, 0.52, 0.55, 0.45, 0.60, 0.50, 0.43];
        let ensemble = |offset: f64, values: &[f64]| -> Vec<Trajectory> {
            values
                .iter()
                .enumerate()
                .map(|(k, &s)| traj(k as u64, &[1.0, s + offset]))
                .collect()
        };
        let reference = ensemble(0.0, &values[..4]);
        let same_law = ensemble(0.0, &values[4..]);
        let p = permutation_p(&same_law, &reference, 1_000_000).unwrap();
        assert!(p > 0.2, "p = {p} for runs of the same law");
        let shifted = ensemble(1.0, &values[4..]);
        let p = permutation_p(&shifted, &reference, 1_000_000).unwrap();
        // Only the observed split (and its mirror) is as bad: 2 of C(8, 4) = 70 splits.
        assert!(p < 0.06, "p = {p} for a shift of ten spreads");
        // The same runs give the same p.
        assert_eq!(permutation_p(&shifted, &reference, 1_000_000), Some(p));
        assert_eq!(permutation_p(&shifted[..1], &reference, 1_000_000), None);
    }
}
