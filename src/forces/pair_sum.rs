//! The all-pairs sum behind the dipole force, split over threads deterministically.
//!
//! The rows `i` of the pair triangle (`j > i`, minimum image) are cut into as many contiguous
//! ranges as the [`Workers`] have threads, holding equal numbers of pairs; each part accumulates
//! into its own force buffer with Newton's third law, and the buffers are added in part order.
//! The result therefore depends on the part count (the run's `threads` parameter), never on how
//! the parts are scheduled: the same seed and thread count give the same run. One part is the
//! plain serial double loop.
//!
//! The parts run on the simulation's own workers, not on rayon's pool: the workers spin between
//! the parallel sections of a step, and a second pool beside them would compete with them for
//! the same cores ([`crate::workers`]).

use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::workers::Workers;
use glam::DVec3;

/// The force on the first particle of a run of pairs that share it (a Verlet list is ordered by
/// its first particle `i`), summed in a register and stored once at the end of the run: the same
/// additions in the same order as adding to `force_n[i]` pair by pair, without a store and a
/// reload between them.
#[derive(Clone, Copy, Debug)]
pub struct RunSum {
    /// The run's particle (`usize::MAX` before the first pair).
    particle: usize,
    /// Its force so far, N.
    force_n: DVec3,
}

impl RunSum {
    /// Before the first pair.
    pub const fn new() -> Self {
        Self {
            particle: usize::MAX,
            force_n: DVec3::ZERO,
        }
    }

    /// Goes on with the run of particle `i`, storing the last run's sum if `i` starts a new one.
    #[inline(always)]
    pub fn enter(&mut self, i: usize, force_n: &mut [DVec3]) {
        if i != self.particle {
            self.store(force_n);
            self.particle = i;
            self.force_n = force_n[i];
        }
    }

    /// Subtracts a pair's force on its second particle from the run's particle.
    #[inline(always)]
    pub fn subtract(&mut self, force_on_j: DVec3) {
        self.force_n -= force_on_j;
    }

    /// Stores the run's sum (after the last pair).
    #[inline(always)]
    pub fn store(&self, force_n: &mut [DVec3]) {
        if self.particle != usize::MAX {
            force_n[self.particle] = self.force_n;
        }
    }
}

impl Default for RunSum {
    fn default() -> Self {
        Self::new()
    }
}

/// Adds `force_on_j(r)` for every pair (`r = x_j - x_i`, minimum image; `-force` on i) to
/// `force_n`, in a part per thread of `workers`. Positions must be wrapped into the box.
pub fn add_pair_forces<F>(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    workers: &Workers,
    force_on_j: F,
    force_n: &mut [DVec3],
) where
    F: Fn(DVec3) -> DVec3 + Sync,
{
    let rows = |rows: std::ops::Range<usize>, buffer: &mut [DVec3]| {
        accumulate_rows(position_m, bx, rows, &force_on_j, buffer);
    };
    add_rows(position_m.len(), workers, rows, force_n);
}

/// [`add_pair_forces`] with the rows' sum given: `add_rows_to(rows, buffer)` must add the forces
/// of the pairs of `rows` (every `j > i`) to `buffer` as [`accumulate_rows`] does (a faster
/// equivalent, [`super::dipole_x4`]).
pub fn add_rows<R>(n: usize, workers: &Workers, add_rows_to: R, force_n: &mut [DVec3])
where
    R: Fn(std::ops::Range<usize>, &mut [DVec3]) + Sync,
{
    let parts = workers.threads().clamp(1, n.max(1));
    if parts == 1 {
        add_rows_to(0..n, force_n);
        return;
    }
    let bounds = balanced_row_bounds(n, parts);
    let mut partial: Vec<(std::ops::Range<usize>, Vec<DVec3>)> = (0..parts)
        .map(|k| (bounds[k]..bounds[k + 1], vec![DVec3::ZERO; n]))
        .collect();
    workers.for_each(&mut partial, &|(rows, buffer): &mut (
        std::ops::Range<usize>,
        Vec<DVec3>,
    )| {
        add_rows_to(rows.clone(), buffer);
    });
    for (_, buffer) in &partial {
        for (f, b) in force_n.iter_mut().zip(buffer) {
            *f += *b;
        }
    }
}

/// Adds `force_on_j(r)` of the pairs of `rows` (every `j > i`) to `force_n`, row by row, the
/// force on `i` summed over its row in a register.
pub fn accumulate_rows<F>(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    rows: std::ops::Range<usize>,
    force_on_j: &F,
    force_n: &mut [DVec3],
) where
    F: Fn(DVec3) -> DVec3,
{
    for i in rows {
        let mut fi = DVec3::ZERO;
        let partners = (i + 1)..position_m.len();
        accumulate_partners(
            position_m,
            bx.length_m,
            i,
            partners,
            force_on_j,
            &mut fi,
            force_n,
        );
        force_n[i] += fi;
    }
}

/// The pairs `(i, j)` for `j` in `partners` (minimum image in a box of side `box_length_m`):
/// adds `force_on_j(r)` to `force_n[j]` and subtracts it from `fi`, the force on `i` that the
/// caller sums over its row.
#[inline(always)]
pub fn accumulate_partners<F>(
    position_m: &[DVec3],
    box_length_m: f64,
    i: usize,
    partners: std::ops::Range<usize>,
    force_on_j: &F,
    fi: &mut DVec3,
    force_n: &mut [DVec3],
) where
    F: Fn(DVec3) -> DVec3,
{
    let half = 0.5 * box_length_m;
    let xi = position_m[i];
    for j in partners {
        let f = force_on_j(wrapped_minimum_image(
            position_m[j] - xi,
            half,
            box_length_m,
        ));
        *fi -= f;
        force_n[j] += f;
    }
}

/// Row boundaries `0 = b_0 < ... < b_parts = n` with about equal pair counts per range.
fn balanced_row_bounds(n: usize, parts: usize) -> Vec<usize> {
    let total = n * n.saturating_sub(1) / 2;
    let mut bounds = vec![0usize; parts + 1];
    let mut row = 0usize;
    let mut done = 0usize;
    for (k, b) in bounds.iter_mut().enumerate().skip(1) {
        let target = total * k / parts;
        while row < n && done < target {
            done += n - 1 - row;
            row += 1;
        }
        *b = if k == parts { n } else { row };
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_cover_every_row_once_with_balanced_pairs() {
        let b = balanced_row_bounds(1000, 4);
        assert_eq!((b[0], b[4]), (0, 1000));
        let pairs = |r: std::ops::Range<usize>| r.map(|i| 999 - i).sum::<usize>();
        for k in 0..4 {
            let p = pairs(b[k]..b[k + 1]) as f64;
            assert!((p / (499_500.0 / 4.0) - 1.0).abs() < 0.01, "part {k}: {p}");
        }
    }

    #[test]
    fn partitioned_sums_agree_with_the_serial_sum() {
        let bx = PeriodicBox { length_m: 10.0 };
        let mut noise = crate::forces::brownian::NoiseSource::new(3, 0);
        let pos: Vec<DVec3> = (0..300)
            .map(|_| bx.wrap(noise.standard_normal() * 3.0).0)
            .collect();
        let kernel = |r: DVec3| r / r.length_squared().powi(2);
        let mut serial = vec![DVec3::ZERO; 300];
        add_pair_forces(&pos, &bx, &Workers::serial(), kernel, &mut serial);
        for parts in [2, 3, 8] {
            let mut split = vec![DVec3::ZERO; 300];
            add_pair_forces(&pos, &bx, &Workers::new(parts), kernel, &mut split);
            let mut again = vec![DVec3::ZERO; 300];
            add_pair_forces(&pos, &bx, &Workers::sequential(parts), kernel, &mut again);
            assert_eq!(split, again, "deterministic for a given part count");
            for (a, b) in split.iter().zip(&serial) {
                assert!(
                    (*a - *b).length() <= 1e-12 * b.length().max(1e-30),
                    "{a} vs {b}"
                );
            }
        }
    }
}
