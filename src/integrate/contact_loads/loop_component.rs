//! The exact loads of one contact component with many loops, by a sparse Cholesky factorisation
//! of its pair-space system.
//!
//! With mobility `mu`, pair `b = (i, j)` (unit normal `n_b` from i to j) sees the relative
//! normal speed `u_b = n_b . (v_j - v_i)`, and `v_p = mu (F_p + sum_b lambda_b s_pb n_b)` with
//! `s_pb = +1` if p is the pair's j, `-1` if its i. Asking every pair of the component for
//! `u_b = t_b - c_b lambda_b` (`t_b = -g_b / dt`, compliance `c_b`; see [`super`]) gives the
//! linear system
//!
//! ```text
//!   (mu J J^T + C) lambda = t - mu J F,   (J J^T)_ab = s_pa s_pb n_a . n_b  (p shared by a, b)
//! ```
//!
//! symmetric positive (semi-)definite, with one off-diagonal entry per two pairs that share a
//! particle. The spanning-tree method of [`super`] needs `k + 2` tree solves and a dense `k x k`
//! factorisation for `k` loops, so a bundle of chains zipped side by side (100-150 particles,
//! about as many loops) costs O(n^2) per solve; this sparse factorisation (faer's `L L^T` behind
//! an approximate-minimum-degree ordering) costs about O(n) for these elongated, quasi
//! one-dimensional contact graphs.
//!
//! Kept per set of pairs ([`super::loop_pattern`]): the ordering, the upper triangle of the
//! matrix in that order with the recipe of every entry, and the pattern of `L` from faer's
//! symbolic simplicial factorisation with the elimination-tree reach of each of its columns
//! ([`super::kept_cholesky`]). Each call only fills the values and runs the numeric up-looking
//! factorisation and the two triangular solves, in the kept order, with faer's operations in
//! faer's order, so faer's bits. The set is that of every candidate pair between the component's
//! particles, active or not (an inactive pair has an identity row and no load), so the weak side
//! contacts of a bundle that open and close from step to step do not make a new symbolic
//! factorisation. The numeric factorisation is redone for each new geometry, so the loads are
//! exact up to rounding (the Brownian drive changes the right-hand side completely every step,
//! so refining a kept factor would need several solves, each about as dear as a factorisation).
//!
//! Within one active-set solve (an *epoch*: the same geometry, drive and step, only the activity
//! changes from round to round) the factorisation of the epoch's first round is kept as a base,
//! and a later round whose activity differs from it in a few pairs is solved from it exactly,
//! through the small capacitance system of those pairs ([`super::loop_update`]): one pair of
//! triangular solves per pair that flipped, once per epoch, instead of a factorisation per
//! round. A round that needs too many new columns, or whose update misses the equations of its
//! flipped pairs, gets a new factorisation, which becomes the base.
//!
//! A kept set serves a call whose pairs it holds, with at most one in [`SUPERSET_SLACK`] more
//! (the others solved as open pairs), and sets are forgotten after [`CACHE_EPOCHS`] unused
//! active-set solves. The limits are measured: `docs/speed-and-accuracy.md`.
//!
//! A singular system (a self-stress: a loop whose contacts cannot all be loaded independently,
//! e.g. a straight ring through the periodic boundary) is regularised by 1e-12 of the largest
//! diagonal entry, growing tenfold until it factorises, which picks the smallest loads.
//!
//! Units: N for loads, m/s for speeds, (m/s)/N for the mobility and compliances.

use super::kept_cholesky::KeptCholesky;
use super::problem::ContactPair;
use crate::neighbours::pair_key;
use faer::sparse::SymbolicSparseColMat;
use glam::DVec3;

/// What is kept between solves, and the scratch of one solve.
#[derive(Clone, Debug, Default)]
pub struct LoopComponentSolver {
    pub(super) cache: Vec<Entry>,
    /// Numeric factorisations made so far.
    pub(super) factorisations: u64,
    /// Entries (orderings and symbolic factorisations) built so far.
    pub(super) entries_built: u64,
    /// Local index of each particle in the component being solved (`u32::MAX`: not in it).
    pub(super) local: Vec<u32>,
    /// The local pairs incident on each local particle, CSR.
    pub(super) incident_offsets: Vec<u32>,
    pub(super) incident: Vec<u32>,
    pub(super) particles: Vec<u32>,
    /// This call's normals, compliances and drive of the local pairs (the entry's, lent to the
    /// call).
    pub(super) geometry: Geometry,
    /// This call's activity of the local pairs.
    pub(super) active: Vec<bool>,
    pub(super) values: Vec<f64>,
    /// The local pairs whose activity differs from the base's.
    pub(super) flipped: Vec<u32>,
    /// The right-hand side, then the loads, in elimination order.
    pub(super) rhs: Vec<f64>,
    /// The local index in the entry of each of the call's pairs.
    pub(super) slot: Vec<u32>,
    /// The call's pair keys, in the call's order.
    pub(super) keys: Vec<u64>,
    /// The flipped pairs whose column an update still has to make.
    pub(super) fresh: Vec<u32>,
    /// An update's loads, in elimination order (swapped into `rhs` when they are kept).
    pub(super) update_loads: Vec<f64>,
}

/// The geometry and drive of an entry's local pairs in one epoch, kept with the entry: the
/// rounds of an active-set solve change only the activity, and a part's bundles take turns in
/// each round, so a geometry kept in the solver alone would be that of the bundle solved last
/// and be filled again for nearly every call.
#[derive(Clone, Debug, Default)]
pub(super) struct Geometry {
    /// The epoch it was filled for (None: never filled).
    pub(super) filled_for: Option<u64>,
    /// The local index of each of the pairs of the call it was filled for.
    pub(super) slots: Vec<u32>,
    pub(super) normals: Vec<DVec3>,
    pub(super) compliances: Vec<f64>,
    /// The drive `t_b - mu n_b . (F_j - F_i)` of every local pair, active or not.
    pub(super) drive: Vec<f64>,
}

/// One stored entry of the upper triangle: the local pairs of its row and column (equal on the
/// diagonal) and the sign `s_pa s_pb` of the particle they share.
#[derive(Clone, Copy, Debug)]
pub(super) struct Recipe {
    pub(super) row: u32,
    pub(super) col: u32,
    pub(super) sign: f64,
}

/// The kept state of one set of pairs.
#[derive(Clone, Debug)]
pub(super) struct Entry {
    pub(super) keys: Vec<u64>,
    /// Elimination position of every local pair (the inverse AMD permutation).
    pub(super) position: Vec<u32>,
    /// Upper triangle of the permuted system, by column, rows ascending (the diagonal last).
    pub(super) pattern: SymbolicSparseColMat<u32>,
    pub(super) recipe: Vec<Recipe>,
    /// The factor `L` of the pattern, with the reach of each of its columns.
    pub(super) cholesky: KeptCholesky,
    /// The local pairs that share a particle with each (CSR by local pair), with the sign
    /// `s_pa s_pb` of the particle they share.
    pub(super) neighbour_offsets: Vec<u32>,
    pub(super) neighbours: Vec<(u32, f64)>,
    /// The factorisation the updates of the current epoch start from ([`Base`]).
    pub(super) base: Option<Base>,
    /// The geometry of the epoch of its last use.
    pub(super) geometry: Geometry,
    /// The epoch of its last use.
    pub(super) last_epoch: u64,
    /// Its keys are ascending (as a step's candidates are), so it may serve as a superset.
    pub(super) sorted: bool,
}

/// A factorisation made in one epoch (one active-set solve: the same geometry, drive and step)
/// and what the updates from it have computed so far. Its buffers are reused by the next epoch's
/// base of the same entry.
#[derive(Clone, Debug, Default)]
pub(super) struct Base {
    pub(super) epoch: u64,
    /// The local index of each of the pairs it was made for.
    pub(super) slots: Vec<u32>,
    /// The activity it was made at, by local pair.
    pub(super) active: Vec<bool>,
    /// Its loads, in elimination order.
    pub(super) loads: Vec<f64>,
    /// The couplings `A_ab = mu s_pa s_pb n_a . n_b` of the entry's neighbour lists (made at
    /// the first update).
    pub(super) coupling: Vec<f64>,
    /// The slot in `columns` of each local pair's column ([`NO_COLUMN`]: none yet).
    pub(super) column_of: Vec<u32>,
    /// The columns `M0^-1 g_f` made so far, in elimination order, one after the other (each as
    /// long as the entry has pairs).
    pub(super) columns: Vec<f64>,
}

/// The particles `[i, j]` of the pair with key `key` ([`pair_key`]).
pub(super) fn ends(key: u64) -> [u32; 2] {
    [(key >> 32) as u32, key as u32]
}

/// How many of the sorted keys `a` are in the sorted keys `b`.
fn shared(a: &[u64], b: &[u64]) -> usize {
    let (mut i, mut j, mut common) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                common += 1;
                i += 1;
                j += 1;
            }
        }
    }
    common
}

/// The index in the sorted keys `b` of each of `a`, every one of which is in `b`.
fn slots_in<'a>(a: &'a [u64], b: &'a [u64]) -> impl Iterator<Item = u32> + 'a {
    a.iter()
        .map(|k| b.binary_search(k).expect("a key of the superset") as u32)
}

/// No column made yet for a local pair ([`Base::column_of`]).
pub(super) const NO_COLUMN: u32 = u32::MAX;

impl Entry {
    pub(super) fn neighbours_of(&self, a: usize) -> &[(u32, f64)] {
        &self.neighbours[self.neighbour_offsets[a] as usize..self.neighbour_offsets[a + 1] as usize]
    }
}

/// Epochs (active-set solves: one or two per step and part) a kept set may go unused before it
/// is forgotten. Counted in calls, as it was, a bundle solved only in the first round of a step
/// was forgotten while another bundle of the same part went through its many rounds, and its
/// ordering and symbolic factorisation made again the next step.
const CACHE_EPOCHS: u64 = 16;
/// A kept set may have up to one in this many more pairs than a call's and serve it
/// ([`LoopComponentSolver::entry_for`]).
const SUPERSET_SLACK: usize = 8;
/// The first regularisation of a singular system, relative to its largest diagonal entry.
const FIRST_SHIFT: f64 = 1e-12;

impl LoopComponentSolver {
    /// Sets `pairs[b].load_n` for every pair `b` in `component` to its exact load, which may be
    /// negative. `component` holds, in pair order, the indices of the active pairs of one
    /// connected component (`active[b]`) and of the inactive pairs between its particles, which
    /// get no load: they only keep the pattern, and so the symbolic factorisation, the same
    /// while contacts of the component open and close. `force_n` holds the external force on
    /// every particle, N. Calls with the same `epoch` must have the same pairs' geometry,
    /// compliances, forces, mobility and step (the rounds of one active-set solve); only the
    /// activity may change between them.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        pairs: &mut [ContactPair],
        component: &[u32],
        active: &[bool],
        force_n: &[DVec3],
        mobility: f64,
        dt: f64,
        epoch: u64,
    ) {
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        keys.extend(
            component
                .iter()
                .map(|&b| pair_key(pairs[b as usize].i, pairs[b as usize].j)),
        );
        let mut entry = self.entry_for(&keys, force_n.len());
        self.keys = keys;
        entry.last_epoch = epoch;
        // This call's normals, activity, compliances and drive in the entry's local order; the
        // entry's pairs that are not among this call's are open, with no drive.
        let m = entry.keys.len();
        self.active.clear();
        self.active.resize(m, false);
        // A later round of the same epoch on the same entry and pairs has the same geometry and
        // drive (the rounds of one active-set solve change the activity only).
        std::mem::swap(&mut self.geometry, &mut entry.geometry);
        let g = &mut self.geometry;
        if g.filled_for == Some(epoch) && g.slots == self.slot {
            for (&b, &a) in component.iter().zip(&self.slot) {
                self.active[a as usize] = active[b as usize];
            }
        } else {
            g.normals.clear();
            g.normals.resize(m, DVec3::ZERO);
            g.compliances.clear();
            g.compliances.resize(m, 0.0);
            g.drive.clear();
            g.drive.resize(m, 0.0);
            for (&b, &a) in component.iter().zip(&self.slot) {
                let (b, a) = (b as usize, a as usize);
                let c = &pairs[b];
                g.normals[a] = c.normal;
                self.active[a] = active[b];
                g.compliances[a] = c.compliance;
                g.drive[a] = -c.gap_m / dt
                    - mobility * c.normal.dot(force_n[c.j as usize] - force_n[c.i as usize]);
            }
            g.filled_for = Some(epoch);
            g.slots.clone_from(&self.slot);
        }
        // An update needs the base's epoch and its pairs: a kept superset may serve calls of one
        // epoch on different pairs, and a pair absent from the base had no normal there.
        let updated = entry
            .base
            .as_ref()
            .is_some_and(|base| base.epoch == epoch && base.slots == self.slot)
            && self.update_from_base(&mut entry, mobility);
        if !updated {
            self.factorise_and_solve(&mut entry, mobility, epoch);
        }
        for (&b, &a) in component.iter().zip(&self.slot) {
            let a = a as usize;
            pairs[b as usize].load_n = if self.active[a] {
                self.rhs[entry.position[a] as usize]
            } else {
                0.0
            };
        }
        std::mem::swap(&mut self.geometry, &mut entry.geometry);
        self.cache.push(entry);
        self.cache
            .retain(|e| epoch.saturating_sub(e.last_epoch) < CACHE_EPOCHS);
    }

    /// The kept entry for the pairs `keys` (taken out of the cache) with `self.slot` the local
    /// index in it of each: one with these pairs, else one with at most [`SUPERSET_SLACK`] of
    /// them more, else a new one, for these pairs and those of the kept entry that shares the
    /// most with them, within the same slack. The pairs a bundle is solved on change from step
    /// to step as candidates come and go, and each new set costs an ordering and a symbolic
    /// factorisation; a pair that is not among a call's is solved as an open one (an identity
    /// row), so a superset gives the same loads with far fewer orderings.
    fn entry_for(&mut self, keys: &[u64], n: usize) -> Entry {
        self.slot.clear();
        if let Some(at) = self.cache.iter().position(|e| e.keys == keys) {
            self.slot.extend(0..keys.len() as u32);
            return self.cache.swap_remove(at);
        }
        if !keys.is_sorted() {
            self.slot.extend(0..keys.len() as u32);
            return self.new_entry(keys.to_vec(), n);
        }
        let slack = keys.len() / SUPERSET_SLACK;
        let sorted_entries = || self.cache.iter().enumerate().filter(|(_, e)| e.sorted);
        let superset = sorted_entries()
            .find(|(_, e)| {
                e.keys.len() <= keys.len() + slack && shared(keys, &e.keys) == keys.len()
            })
            .map(|(at, _)| at);
        if let Some(at) = superset {
            let entry = self.cache.swap_remove(at);
            self.slot.extend(slots_in(keys, &entry.keys));
            return entry;
        }
        let mut wider = keys.to_vec();
        let nearest = sorted_entries()
            .map(|(_, e)| (shared(keys, &e.keys), e))
            .max_by_key(|(common, _)| *common);
        if let Some((common, e)) = nearest
            && common > 0
            && e.keys.len() - common <= slack
        {
            wider.extend(e.keys.iter().filter(|k| keys.binary_search(k).is_err()));
            wider.sort_unstable();
        }
        self.slot.extend(slots_in(keys, &wider));
        self.new_entry(wider, n)
    }

    /// The loads by a new numeric factorisation at this call's activity (left in `self.rhs`, in
    /// elimination order), which becomes the base of the updates of this epoch unless it needed
    /// a regularising shift.
    fn factorise_and_solve(&mut self, entry: &mut Entry, mobility: f64, epoch: u64) {
        self.fill_values(entry, mobility);
        let m = entry.position.len();
        self.rhs.clear();
        self.rhs.resize(m, 0.0);
        for a in 0..m {
            if self.active[a] {
                self.rhs[entry.position[a] as usize] = self.geometry.drive[a];
            }
        }
        self.factorisations += 1;
        let shifted = self.factorise(entry);
        entry.cholesky.solve_in_place(&mut self.rhs);
        if shifted {
            entry.base = None;
            return;
        }
        // The couplings depend on the geometry only: a base of the same epoch and pairs has them.
        let old = entry.base.take();
        let same_geometry = old
            .as_ref()
            .is_some_and(|old| old.epoch == epoch && old.slots == self.slot);
        let mut base = old.unwrap_or_default();
        if !same_geometry {
            base.coupling.clear();
        }
        base.epoch = epoch;
        base.slots.clone_from(&self.slot);
        base.active.clone_from(&self.active);
        base.loads.clone_from(&self.rhs);
        base.column_of.clear();
        base.column_of.resize(m, NO_COLUMN);
        base.columns.clear();
        entry.base = Some(base);
    }

    /// Numeric factorisations made so far (the rest of the calls were updates).
    #[cfg(test)]
    pub fn factorisations(&self) -> u64 {
        self.factorisations
    }

    /// Entries (orderings and symbolic factorisations) built so far.
    #[cfg(test)]
    pub fn entries_built(&self) -> u64 {
        self.entries_built
    }

    /// The entries of `mu J J^T + C` at the current geometry, in the order of the entry's pattern;
    /// an inactive pair's row and column are those of the identity, scaled by `2 mu`.
    fn fill_values(&mut self, entry: &Entry, mobility: f64) {
        let (normals, compliances) = (&self.geometry.normals, &self.geometry.compliances);
        let active = &self.active;
        self.values.clear();
        // Branch-free on the activity (an open pair's entries are +0.0 by a mask on the bits):
        // which pairs are open changes from pair to pair, and the branches were mispredicted.
        let kept_if = |held: bool, value: f64| {
            f64::from_bits(value.to_bits() & 0u64.wrapping_sub(u64::from(held)))
        };
        self.values.extend(entry.recipe.iter().map(|r| {
            let (row, col) = (r.row as usize, r.col as usize);
            if row == col {
                2.0 * mobility + kept_if(active[col], compliances[col])
            } else {
                let coupling = mobility * r.sign * normals[row].dot(normals[col]);
                kept_if(active[row] & active[col], coupling)
            }
        }));
    }

    /// The numeric factorisation of the current values into `entry.cholesky`, the diagonal
    /// shifted until it exists; true when it was shifted.
    fn factorise(&mut self, entry: &mut Entry) -> bool {
        // The diagonal is the last entry of each column of the upper triangle.
        let diagonal = &entry.pattern.col_ptr()[1..];
        let scale = diagonal
            .iter()
            .map(|&end| self.values[end as usize - 1])
            .fold(f64::MIN_POSITIVE, f64::max);
        let mut shift = 0.0;
        while !entry
            .cholesky
            .factorise(entry.pattern.as_ref(), &self.values)
        {
            let add = if shift == 0.0 {
                FIRST_SHIFT * scale
            } else {
                shift * 9.0
            };
            for &end in diagonal {
                self.values[end as usize - 1] += add;
            }
            shift += add;
        }
        shift > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::loop_pattern::symbolic_factorisation;
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::llt::factor::LltRegularization;
    use faer::sparse::SparseColMatRef;
    use faer::sparse::linalg::cholesky::simplicial;
    use faer::sparse::linalg::cholesky::simplicial::SimplicialLltRef;
    use faer::{Conj, MatMut, Par};

    /// A strip of `rows` zipped chains of `length` touching unit spheres in the plane (a bundle
    /// with about as many loops as particles), with normals tilted a little so that no entry of
    /// the system is special.
    fn bundle(rows: usize, length: usize) -> Vec<ContactPair> {
        let centres: Vec<DVec3> = (0..rows * length)
            .map(|k| {
                let (row, column) = (k / length, k % length);
                let x = column as f64 + 0.5 * (row % 2) as f64;
                DVec3::new(x, row as f64 * 0.866_025_403_784_438_6, 0.0)
            })
            .collect();
        let mut pairs = Vec::new();
        for i in 0..centres.len() {
            for j in (i + 1)..centres.len() {
                let r = centres[j] - centres[i];
                if r.length() < 1.0001 {
                    let tilt = DVec3::new(0.0, 0.0, 1e-3 * ((i * 7 + j * 3) % 11) as f64);
                    pairs.push(ContactPair {
                        i: i as u32,
                        j: j as u32,
                        normal: (r + tilt).normalize(),
                        gap_m: 0.0,
                        load_n: 0.0,
                        compliance: 0.0,
                    });
                }
            }
        }
        pairs
    }

    /// The bits of two results, equal up to the sign of a zero (faer makes the zeros a sparse
    /// solve skips as 0 times a factor entry).
    fn assert_same_bits(ours: &[f64], faers: &[f64]) {
        assert_eq!(ours.len(), faers.len());
        assert!(faers.iter().any(|x| *x != 0.0));
        for (a, b) in ours.iter().zip(faers) {
            assert!(
                a.to_bits() == b.to_bits() || (*a == 0.0 && *b == 0.0),
                "{a} {b}"
            );
        }
    }

    /// A solver that has solved the bundle of `rows` zipped chains of `length` once (with every
    /// pair held, or every third one open), so its one entry holds that bundle's values.
    fn solved_bundle(rows: usize, length: usize, every_third_open: bool) -> LoopComponentSolver {
        let mut pairs = bundle(rows, length);
        let n = rows * length;
        let force: Vec<DVec3> = (0..n)
            .map(|p| DVec3::new((p % 5) as f64 - 2.0, (p % 3) as f64 - 1.0, 0.5))
            .collect();
        let component: Vec<u32> = (0..pairs.len() as u32).collect();
        let active: Vec<bool> = (0..pairs.len())
            .map(|b| !(every_third_open && b % 3 == 0))
            .collect();
        let mut solver = LoopComponentSolver::default();
        solver.solve(&mut pairs, &component, &active, &force, 1.0, 1e-3, 1);
        assert_eq!(solver.cache.len(), 1);
        solver
    }

    #[test]
    fn the_kept_factorisation_and_its_solves_give_the_bits_of_faers() {
        for (rows, length, every_third_open) in [(4, 12, false), (4, 12, true), (3, 30, true)] {
            let solver = solved_bundle(rows, length, every_third_open);
            let entry = &solver.cache[0];
            let m = entry.position.len();
            // faer's numeric factorisation of the same values on the same pattern.
            let (symbolic, _) = symbolic_factorisation(entry.pattern.as_ref());
            let mut faers = vec![0.0; symbolic.len_val()];
            simplicial::factorize_simplicial_numeric_llt(
                &mut faers,
                SparseColMatRef::new(entry.pattern.as_ref(), &solver.values),
                LltRegularization::default(),
                &symbolic,
                MemStack::new(&mut MemBuffer::new(
                    simplicial::factorize_simplicial_numeric_llt_scratch::<u32, f64>(m),
                )),
            )
            .expect("a positive definite bundle");
            assert_same_bits(entry.cholesky.values(), &faers);
            let by_faer = |block: &mut [f64], columns: usize| {
                SimplicialLltRef::new(&symbolic, &faers).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(block, m, columns),
                    Par::Seq,
                    MemStack::new(&mut []),
                );
            };
            // A dense right-hand side.
            let dense: Vec<f64> = (0..m).map(|a| ((a * 7) % 13) as f64 - 6.0).collect();
            let (mut ours, mut theirs) = (dense.clone(), dense);
            entry.cholesky.solve_in_place(&mut ours);
            by_faer(&mut theirs, 1);
            assert_same_bits(&ours, &theirs);
            // Blocks of one to nine columns (every remainder of the blocks of four) with one to
            // four nonzeros each, at positions spread over the elimination order (the first
            // nonzero late, early, or both).
            for columns in 1..=9 {
                let mut block = vec![0.0; m * columns];
                for (c, column) in block.chunks_exact_mut(m).enumerate() {
                    for nz in 0..=c.min(3) {
                        let at = (c * 37 + nz * 53 + 11) % m;
                        column[at] = 1.0 + 0.25 * nz as f64 - 0.5 * c as f64;
                    }
                }
                let mut theirs = block.clone();
                by_faer(&mut theirs, columns);
                entry
                    .cholesky
                    .solve_sparse_columns_in_place(&mut block, columns);
                assert_same_bits(&block, &theirs);
            }
        }
    }

    #[test]
    fn a_factorisation_after_a_failed_one_gives_the_bits_of_a_first_one() {
        let mut solver = solved_bundle(4, 12, false);
        let mut entry = solver.cache.pop().expect("the bundle's entry");
        let good = entry.cholesky.values().to_vec();
        // A negative diagonal fails at its column, halfway through the factor.
        let mut bad = solver.values.clone();
        let middle = entry.pattern.ncols() / 2;
        bad[entry.pattern.col_ptr()[middle + 1] as usize - 1] = -1.0;
        assert!(!entry.cholesky.factorise(entry.pattern.as_ref(), &bad));
        assert!(
            entry
                .cholesky
                .factorise(entry.pattern.as_ref(), &solver.values)
        );
        assert_same_bits(entry.cholesky.values(), &good);
    }
}
