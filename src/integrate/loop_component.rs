//! The exact loads of one contact component with many loops, by a sparse Cholesky factorisation
//! of its pair-space system.
//!
//! With mobility `mu`, pair `b = (i, j)` (unit normal `n_b` from i to j) sees the relative
//! normal speed `u_b = n_b . (v_j - v_i)`, and `v_p = mu (F_p + sum_b lambda_b s_pb n_b)` with
//! `s_pb = +1` if p is the pair's j, `-1` if its i. Asking every pair of the component for
//! `u_b = t_b - c_b lambda_b` (`t_b = -g_b / dt`, compliance `c_b`; see
//! [`super::contact_loads`]) gives the linear system
//!
//! ```text
//!   (mu J J^T + C) lambda = t - mu J F,   (J J^T)_ab = s_pa s_pb n_a . n_b  (p shared by a, b)
//! ```
//!
//! symmetric positive (semi-)definite, with one off-diagonal entry per two pairs that share a
//! particle. The spanning-tree method of [`super::contact_loads`] needs `k + 2` tree solves and a
//! dense `k x k` factorisation for `k` loops, so a bundle of chains zipped side by side (100-150
//! particles, about as many loops) costs O(n^2) per solve; this sparse factorisation (faer's
//! `L L^T` behind an approximate-minimum-degree ordering) costs about O(n) for these elongated,
//! quasi one-dimensional contact graphs.
//!
//! Kept per set of pairs: an approximate-minimum-degree ordering (faer's AMD), the upper
//! triangle of the matrix in that order with the recipe of every entry, its symbolic simplicial
//! factorisation (elimination tree and the pattern of `L`) and the storage of `L`; each call only
//! fills the values and runs faer's numeric up-looking factorisation and the two triangular
//! solves, in the kept order (faer's high-level `Llt` re-permutes the matrix on every call,
//! 7 % of a bundle-phase step of 06-C05). The
//! set is that of every candidate pair between the component's particles, active or not (an
//! inactive pair has an identity row and no load), so the weak side contacts of a bundle that
//! open and close from step to step do not make a new symbolic factorisation: keying on the
//! active pairs alone took 28 % more instructions over 1e-3 s from t = 0.7 s of 06-C05's seed 0
//! and 9 % more from t = 0.9 s of seed 1 (callgrind). The numeric factorisation is redone on
//! every call, so the loads are exact up to rounding: refining a kept factor of an earlier step's
//! matrix instead, as the Schur complements of [`super::contact_loads`] are, took 5 % more
//! instructions in the bundle phase of 06-C05 (the Brownian drive changes the right-hand
//! side completely every step, so it needed several refinements, each a pair of triangular
//! solves about as dear as the factorisation).
//!
//! A singular system (a self-stress: a loop whose contacts cannot all be loaded independently,
//! e.g. a straight ring through the periodic boundary) is regularised by 1e-12 of the largest
//! diagonal entry, growing tenfold until it factorises, which picks the smallest loads.
//!
//! Units: N for loads, m/s for speeds, (m/s)/N for the mobility and compliances.

use super::contact_loads::ContactPair;
use crate::neighbours::pair_key;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::simplicial::{
    self, SimplicialLltRef, SymbolicSimplicialCholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};
use glam::DVec3;

/// What is kept between solves, and the scratch of one solve.
#[derive(Clone, Debug, Default)]
pub struct LoopComponentSolver {
    cache: Vec<Entry>,
    calls: u64,
    /// Local index of each particle in the component being solved (`u32::MAX`: not in it).
    local: Vec<u32>,
    /// The local pairs incident on each local particle, CSR.
    incident_offsets: Vec<u32>,
    incident: Vec<u32>,
    particles: Vec<u32>,
    /// This call's normals, activity and compliances of the local pairs.
    normals: Vec<DVec3>,
    active: Vec<bool>,
    compliances: Vec<f64>,
    values: Vec<f64>,
    /// The right-hand side, then the loads, in elimination order.
    rhs: Vec<f64>,
}

/// One stored entry of the upper triangle: the local pairs of its row and column (equal on the
/// diagonal) and the sign `s_pa s_pb` of the particle they share.
#[derive(Clone, Copy, Debug)]
struct Recipe {
    row: u32,
    col: u32,
    sign: f64,
}

/// The kept state of one set of pairs.
#[derive(Clone, Debug)]
struct Entry {
    keys: Vec<u64>,
    /// Elimination position of every local pair (the inverse AMD permutation).
    position: Vec<u32>,
    /// Upper triangle of the permuted system, by column, rows ascending (the diagonal last).
    pattern: SymbolicSparseColMat<u32>,
    recipe: Vec<Recipe>,
    symbolic: SymbolicSimplicialCholesky<u32>,
    /// The values of `L` (pattern in `symbolic`).
    factor: Vec<f64>,
    last_call: u64,
}

/// Calls a kept set may go unused before it is forgotten.
const CACHE_CALLS: u64 = 16;
/// The first regularisation of a singular system, relative to its largest diagonal entry.
const FIRST_SHIFT: f64 = 1e-12;

impl LoopComponentSolver {
    /// Sets `pairs[b].load_n` for every pair `b` in `component` to its exact load, which may be
    /// negative. `component` holds, in pair order, the indices of the active pairs of one
    /// connected component (`active[b]`) and of the inactive pairs between its particles, which
    /// get no load: they only keep the pattern, and so the symbolic factorisation, the same
    /// while contacts of the component open and close. `force_n` holds the external force on
    /// every particle, N.
    pub fn solve(
        &mut self,
        pairs: &mut [ContactPair],
        component: &[usize],
        active: &[bool],
        force_n: &[DVec3],
        mobility: f64,
        dt: f64,
    ) {
        self.calls += 1;
        let keys: Vec<u64> = component
            .iter()
            .map(|&b| pair_key(pairs[b].i, pairs[b].j))
            .collect();
        let mut entry = match self.cache.iter().position(|e| e.keys == keys) {
            Some(at) => self.cache.swap_remove(at),
            None => self.new_entry(pairs, component, keys, force_n.len()),
        };
        entry.last_call = self.calls;
        self.gather(pairs, component, active);
        self.fill_values(&entry, mobility);
        let m = component.len();
        self.rhs.clear();
        self.rhs.resize(m, 0.0);
        for (a, &b) in component.iter().enumerate() {
            if active[b] {
                let c = &pairs[b];
                self.rhs[entry.position[a] as usize] = -c.gap_m / dt
                    - mobility * c.normal.dot(force_n[c.j as usize] - force_n[c.i as usize]);
            }
        }
        self.factorise(&mut entry);
        SimplicialLltRef::new(&entry.symbolic, &entry.factor).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.rhs, m, 1),
            Par::Seq,
            MemStack::new(&mut []),
        );
        for (a, &b) in component.iter().enumerate() {
            pairs[b].load_n = self.rhs[entry.position[a] as usize];
        }
        self.cache.push(entry);
        let calls = self.calls;
        self.cache.retain(|e| calls - e.last_call < CACHE_CALLS);
    }

    /// Local particle indices and the incidence lists of the component's pairs.
    fn index_particles(&mut self, pairs: &[ContactPair], component: &[usize], n: usize) {
        if self.local.len() != n {
            self.local.clear();
            self.local.resize(n, u32::MAX);
        }
        self.particles.clear();
        for &b in component {
            for p in [pairs[b].i, pairs[b].j] {
                if self.local[p as usize] == u32::MAX {
                    self.local[p as usize] = self.particles.len() as u32;
                    self.particles.push(p);
                }
            }
        }
        self.incident_offsets.clear();
        self.incident_offsets.resize(self.particles.len() + 1, 0);
        for &b in component {
            for p in [pairs[b].i, pairs[b].j] {
                self.incident_offsets[self.local[p as usize] as usize + 1] += 1;
            }
        }
        for q in 0..self.particles.len() {
            self.incident_offsets[q + 1] += self.incident_offsets[q];
        }
        self.incident.clear();
        self.incident
            .resize(self.incident_offsets[self.particles.len()] as usize, 0);
        let mut fill = self.incident_offsets[..self.particles.len()].to_vec();
        for (a, &b) in component.iter().enumerate() {
            for p in [pairs[b].i, pairs[b].j] {
                let q = self.local[p as usize] as usize;
                self.incident[fill[q] as usize] = a as u32;
                fill[q] += 1;
            }
        }
    }

    /// The ordering, pattern, recipe and symbolic factorisation of a new set of pairs (of `n`
    /// particles).
    fn new_entry(
        &mut self,
        pairs: &[ContactPair],
        component: &[usize],
        keys: Vec<u64>,
        n: usize,
    ) -> Entry {
        self.index_particles(pairs, component, n);
        let m = component.len();
        // Every pair of local pairs that share a particle, as (row, col, sign) with row > col,
        // and the lower pattern in the original order for the ordering.
        let mut below: Vec<Recipe> = Vec::new();
        let mut col_ptr = Vec::with_capacity(m + 1);
        let mut row_idx: Vec<u32> = Vec::new();
        col_ptr.push(0u32);
        let sign_at = |a: usize, p: u32| {
            if pairs[component[a]].j == p {
                1.0
            } else {
                -1.0
            }
        };
        for (a, &b) in component.iter().enumerate() {
            let first = below.len();
            for p in [pairs[b].i, pairs[b].j] {
                let q = self.local[p as usize] as usize;
                let incident = &self.incident
                    [self.incident_offsets[q] as usize..self.incident_offsets[q + 1] as usize];
                below.extend(
                    incident
                        .iter()
                        .filter(|&&c| c as usize > a)
                        .map(|&c| Recipe {
                            row: c,
                            col: a as u32,
                            sign: sign_at(a, p) * sign_at(c as usize, p),
                        }),
                );
            }
            below[first..].sort_unstable_by_key(|r| r.row);
            row_idx.push(a as u32);
            row_idx.extend(below[first..].iter().map(|r| r.row));
            col_ptr.push(row_idx.len() as u32);
        }
        for &p in &self.particles {
            self.local[p as usize] = u32::MAX;
        }
        let lower = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
        let mut order = vec![0u32; m];
        let mut position = vec![0u32; m];
        amd::order(
            &mut order,
            &mut position,
            lower.as_ref(),
            amd::Control::default(),
            MemStack::new(&mut MemBuffer::new(amd::order_scratch::<u32>(
                m,
                lower.compute_nnz(),
            ))),
        )
        .expect("an ordering of a small pattern");
        // The upper triangle in elimination order: (col, row) ascending, the diagonal last.
        let mut upper: Vec<(u32, u32, Recipe)> = (0..m as u32)
            .map(|a| {
                let at = position[a as usize];
                let diagonal = Recipe {
                    row: a,
                    col: a,
                    sign: 0.0,
                };
                (at, at, diagonal)
            })
            .chain(below.iter().map(|r| {
                let (x, y) = (position[r.row as usize], position[r.col as usize]);
                (x.max(y), x.min(y), *r)
            }))
            .collect();
        upper.sort_unstable_by_key(|&(col, row, _)| (col, row));
        let mut col_ptr = vec![0u32; m + 1];
        for &(col, _, _) in &upper {
            col_ptr[col as usize + 1] += 1;
        }
        for k in 0..m {
            col_ptr[k + 1] += col_ptr[k];
        }
        let row_idx: Vec<u32> = upper.iter().map(|&(_, row, _)| row).collect();
        let recipe: Vec<Recipe> = upper.iter().map(|&(_, _, r)| r).collect();
        let pattern = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
        let mut etree = vec![0i32; m];
        let mut col_counts = vec![0u32; m];
        let etree = simplicial::prefactorize_symbolic_cholesky(
            &mut etree,
            &mut col_counts,
            pattern.as_ref(),
            MemStack::new(&mut MemBuffer::new(
                simplicial::prefactorize_symbolic_cholesky_scratch::<u32>(m, pattern.compute_nnz()),
            )),
        );
        let symbolic = simplicial::factorize_simplicial_symbolic_cholesky(
            pattern.as_ref(),
            etree,
            &col_counts,
            MemStack::new(&mut MemBuffer::new(
                simplicial::factorize_simplicial_symbolic_cholesky_scratch::<u32>(m),
            )),
        )
        .expect("a symbolic Cholesky factorisation of a small pattern");
        let factor = vec![0.0; symbolic.len_val()];
        Entry {
            keys,
            position,
            pattern,
            recipe,
            symbolic,
            factor,
            last_call: self.calls,
        }
    }

    /// This call's normals, activity and compliances of the component's pairs.
    fn gather(&mut self, pairs: &[ContactPair], component: &[usize], active: &[bool]) {
        self.normals.clear();
        self.normals
            .extend(component.iter().map(|&b| pairs[b].normal));
        self.active.clear();
        self.active.extend(component.iter().map(|&b| active[b]));
        self.compliances.clear();
        self.compliances
            .extend(component.iter().map(|&b| pairs[b].compliance));
    }

    /// The entries of `mu J J^T + C` at the current geometry, in the order of the entry's pattern;
    /// an inactive pair's row and column are those of the identity, scaled by `2 mu`.
    fn fill_values(&mut self, entry: &Entry, mobility: f64) {
        let (normals, active, compliances) = (&self.normals, &self.active, &self.compliances);
        self.values.clear();
        self.values.extend(entry.recipe.iter().map(|r| {
            let (row, col) = (r.row as usize, r.col as usize);
            if row == col {
                2.0 * mobility + if active[col] { compliances[col] } else { 0.0 }
            } else if active[row] && active[col] {
                mobility * r.sign * normals[row].dot(normals[col])
            } else {
                0.0
            }
        }));
    }

    /// The numeric factorisation of the current values into `entry.factor`, the diagonal shifted
    /// until it exists.
    fn factorise(&mut self, entry: &mut Entry) {
        // The diagonal is the last entry of each column of the upper triangle.
        let diagonal = &entry.pattern.col_ptr()[1..];
        let scale = diagonal
            .iter()
            .map(|&end| self.values[end as usize - 1])
            .fold(f64::MIN_POSITIVE, f64::max);
        let m = entry.pattern.ncols();
        let mut scratch = MemBuffer::new(simplicial::factorize_simplicial_numeric_llt_scratch::<
            u32,
            f64,
        >(m));
        let mut shift = 0.0;
        loop {
            let matrix = SparseColMatRef::new(entry.pattern.as_ref(), &self.values);
            if simplicial::factorize_simplicial_numeric_llt(
                &mut entry.factor,
                matrix,
                LltRegularization::default(),
                &entry.symbolic,
                MemStack::new(&mut scratch),
            )
            .is_ok()
            {
                return;
            }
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
    }
}
