//! The update of a kept factorisation within one epoch: the loads at a new activity from the
//! epoch's base factorisation, through the capacitance system of the pairs that flipped.
//!
//! The update is exact algebra (a low-rank correction of the base solve), so its loads equal a
//! fresh factorisation's to the rounding of the triangular solves; the tests compare them on a
//! near-singular bundle up to [`MAX_UPDATE_PAIRS`] flips. The limits: `docs/speed-and-accuracy.md`.

use super::loop_component::{Base, Entry, LoopComponentSolver, NO_COLUMN};
use glam::DVec3;
use nalgebra::{DMatrix, DVector};

/// Most pairs whose activity may differ from the base factorisation's for an update
/// ([`LoopComponentSolver::update_from_base`]); beyond, a new factorisation.
pub(super) const MAX_UPDATE_PAIRS: usize = 24;
/// Most of those pairs whose column (a pair of triangular solves) the epoch has not made yet;
/// beyond, a new factorisation.
pub(super) const MAX_NEW_COLUMNS: usize = 8;
/// Largest residual of an updated solve's equations, relative to the largest drive.
const UPDATE_RESIDUAL: f64 = 1e-9;

impl LoopComponentSolver {
    /// The loads at this call's activity from the base factorisation of the same epoch (left in
    /// `self.rhs`, in elimination order), through the capacitance system of the pairs whose
    /// activity differs from the base's; false, leaving the loads unset, when they are more than
    /// [`MAX_UPDATE_PAIRS`] or need more than [`MAX_NEW_COLUMNS`] new columns, the capacitance
    /// system is singular, or the loads do not meet their equations to [`UPDATE_RESIDUAL`].
    ///
    /// With the base matrix `M0` (rows of the base's active pairs from `A = mu J J^T + C`, an
    /// inactive pair's row `2 mu e_f`) and its loads `x0 = M0^-1 r0`, the loads at the new
    /// activity are `x = x0 + sum_f y_f z_f`, `z_f = M0^-1 g_f`, over the flipped pairs `f`:
    /// a pair that closed gets `g_f = 2 mu e_f - sum_{i held in the base} A_if e_i` (its load
    /// `y_f` then acts on the base's held pairs as their right-hand side would see it), a pair
    /// that opened `g_f = e_f` (a free right-hand side on its row). The `k x k` system for `y`
    /// asks each opened pair for `x_f = 0` and each closed pair for `(A x)_f = r_f` over the
    /// pairs held now. Each `z_f` costs one pair of triangular solves, made once per epoch.
    pub(super) fn update_from_base(&mut self, entry: &mut Entry, mobility: f64) -> bool {
        let Some(mut base) = entry.base.take() else {
            return false;
        };
        let updated = self.update_with(entry, &mut base, mobility);
        entry.base = Some(base);
        updated
    }

    /// [`Self::update_from_base`] with the base taken out of its entry.
    fn update_with(&mut self, entry: &Entry, base: &mut Base, mobility: f64) -> bool {
        self.flipped.clear();
        self.flipped.extend(
            (0..self.active.len())
                .filter(|&a| self.active[a] != base.active[a])
                .map(|a| a as u32),
        );
        let k = self.flipped.len();
        if k == 0 {
            self.rhs.clone_from(&base.loads);
            return true;
        }
        // The flipped pairs whose column z_f this epoch has not made yet.
        self.fresh.clear();
        self.fresh.extend(
            self.flipped
                .iter()
                .filter(|&&f| base.column_of[f as usize] == NO_COLUMN),
        );
        let fresh = &self.fresh;
        if k > MAX_UPDATE_PAIRS || fresh.len() > MAX_NEW_COLUMNS {
            return false;
        }
        make_new_columns(entry, base, fresh, &self.geometry.normals, mobility);
        let m = self.active.len();
        let at = |a: usize| entry.position[a] as usize;
        let base = &*base;
        let column = |f: u32| {
            let at = base.column_of[f as usize] as usize * m;
            &base.columns[at..at + m]
        };
        // (A v)_f over the pairs held now, for v in elimination order (f held).
        let held_row = |f: usize, v: &[f64]| -> f64 {
            let first = entry.neighbour_offsets[f] as usize;
            let mut sum = (2.0 * mobility + self.geometry.compliances[f]) * v[at(f)];
            for (e, &(j, _)) in entry.neighbours_of(f).iter().enumerate() {
                let j = j as usize;
                if self.active[j] {
                    sum += base.coupling[first + e] * v[at(j)];
                }
            }
            sum
        };
        // The equations of the flipped pairs: x_f = 0 for a pair that opened (as a speed,
        // 2 mu x_f), (A x)_f = r_f for one that closed.
        let equation = |f: usize, v: &[f64], constant: bool| -> f64 {
            if self.active[f] {
                let drive = if constant {
                    self.geometry.drive[f]
                } else {
                    0.0
                };
                held_row(f, v) - drive
            } else {
                2.0 * mobility * v[at(f)]
            }
        };
        let mut capacitance = DMatrix::<f64>::zeros(k, k);
        let mut right = DVector::<f64>::zeros(k);
        for (r, &f) in self.flipped.iter().enumerate() {
            for (q, &g) in self.flipped.iter().enumerate() {
                capacitance[(r, q)] = equation(f as usize, column(g), false);
            }
            right[r] = -equation(f as usize, &base.loads, true);
        }
        let Some(y) = capacitance.lu().solve(&right) else {
            return false;
        };
        let loads = &mut self.update_loads;
        loads.clone_from(&base.loads);
        for (&g, &yq) in self.flipped.iter().zip(y.iter()) {
            for (x, zq) in loads.iter_mut().zip(column(g)) {
                *x += yq * zq;
            }
        }
        // The other pairs meet their equations by construction, to the rounding of the
        // triangular solves (checked against fresh factorisations on a near-singular bundle, up
        // to MAX_UPDATE_PAIRS flips, in the tests); the flipped ones meet theirs to the accuracy
        // of the k x k solve, checked here (checking every pair costs much more).
        let scale = self
            .geometry
            .drive
            .iter()
            .zip(&self.active)
            .filter(|(_, a)| **a)
            .map(|(d, _)| d.abs())
            .fold(f64::MIN_POSITIVE, f64::max);
        let worst = self
            .flipped
            .iter()
            .map(|&f| equation(f as usize, loads, true).abs())
            .fold(0.0, f64::max);
        if worst > UPDATE_RESIDUAL * scale {
            return false;
        }
        std::mem::swap(&mut self.rhs, &mut self.update_loads);
        true
    }
}

/// Makes the couplings of the base (at its first update) and the columns `z_f = M0^-1 g_f` of
/// the pairs `fresh` that the epoch has not made yet, solved together (one pass over the factor
/// for all of them), where the base keeps them.
fn make_new_columns(
    entry: &Entry,
    base: &mut Base,
    fresh: &[u32],
    normals: &[DVec3],
    mobility: f64,
) {
    let m = entry.position.len();
    let at = |a: usize| entry.position[a] as usize;
    if base.coupling.is_empty() {
        for a in 0..m {
            for &(b, sign) in entry.neighbours_of(a) {
                let coupling = mobility * sign * normals[a].dot(normals[b as usize]);
                base.coupling.push(coupling);
            }
        }
    }
    // The new columns, solved together (one pass over the factor for all of them), where
    // they are kept.
    if !fresh.is_empty() {
        let made = base.columns.len() / m;
        base.columns.resize((made + fresh.len()) * m, 0.0);
        let block = &mut base.columns[made * m..];
        for (column, &f) in block.chunks_exact_mut(m).zip(fresh) {
            let f = f as usize;
            if base.active[f] {
                column[at(f)] = 1.0;
            } else {
                column[at(f)] = 2.0 * mobility;
                let first = entry.neighbour_offsets[f] as usize;
                for (e, &(i, _)) in entry.neighbours_of(f).iter().enumerate() {
                    let i = i as usize;
                    if base.active[i] {
                        column[at(i)] = -base.coupling[first + e];
                    }
                }
            }
        }
        entry
            .cholesky
            .solve_sparse_columns_in_place(block, fresh.len());
        for (q, &f) in fresh.iter().enumerate() {
            base.column_of[f as usize] = (made + q) as u32;
        }
    }
}
