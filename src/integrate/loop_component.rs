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
//! Kept per set of pairs: the pattern of the matrix with the recipe of every entry, and its
//! symbolic factorisation (an approximate-minimum-degree ordering and the elimination tree). The
//! set is that of every candidate pair between the component's particles, active or not (an
//! inactive pair has an identity row and no load), so the weak side contacts of a bundle that
//! open and close from step to step do not make a new symbolic factorisation: 5 % fewer
//! instructions in the bundle phase of 06-C05 than keying on the active pairs alone. The numeric factorisation is
//! redone on every call, so the loads are exact up to rounding: refining a kept factor of an
//! earlier step's matrix instead, as the Schur complements of [`super::contact_loads`] are, took
//! 5 % more instructions in the bundle phase of 06-C05 (the Brownian drive changes the right-hand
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
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{MatMut, Side};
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
    values: Vec<f64>,
    loads: Vec<f64>,
}

/// The kept state of one set of pairs.
#[derive(Clone, Debug)]
struct Entry {
    keys: Vec<u64>,
    /// Lower triangle of the system, by column (pair), the diagonal first in each column.
    pattern: SymbolicSparseColMat<u32>,
    /// Per stored entry: the two local pairs and the particle they share (`u32::MAX` on the
    /// diagonal).
    recipe: Vec<[u32; 3]>,
    symbolic: SymbolicLlt<u32>,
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
        self.fill_values(&entry, pairs, component, active, mobility);
        self.loads.clear();
        self.loads.extend(component.iter().map(|&b| {
            let c = &pairs[b];
            if active[b] {
                -c.gap_m / dt
                    - mobility * c.normal.dot(force_n[c.j as usize] - force_n[c.i as usize])
            } else {
                0.0
            }
        }));
        let llt = self.factorise(&entry);
        let n = self.loads.len();
        llt.solve_in_place(MatMut::from_column_major_slice_mut(&mut self.loads, n, 1));
        for (&b, &load) in component.iter().zip(&self.loads) {
            pairs[b].load_n = load;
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

    /// The pattern, recipe and symbolic factorisation of a new set of pairs (of `n` particles).
    fn new_entry(
        &mut self,
        pairs: &[ContactPair],
        component: &[usize],
        keys: Vec<u64>,
        n: usize,
    ) -> Entry {
        self.index_particles(pairs, component, n);
        let m = component.len();
        let mut col_ptr = Vec::with_capacity(m + 1);
        let mut row_idx = Vec::new();
        let mut recipe = Vec::new();
        let mut below: Vec<[u32; 3]> = Vec::new();
        col_ptr.push(0u32);
        for (a, &b) in component.iter().enumerate() {
            below.clear();
            for p in [pairs[b].i, pairs[b].j] {
                let q = self.local[p as usize] as usize;
                let incident = &self.incident
                    [self.incident_offsets[q] as usize..self.incident_offsets[q + 1] as usize];
                below.extend(
                    incident
                        .iter()
                        .filter(|&&c| c as usize > a)
                        .map(|&c| [c, a as u32, p]),
                );
            }
            below.sort_unstable();
            row_idx.push(a as u32);
            recipe.push([a as u32, a as u32, u32::MAX]);
            for entry in &below {
                row_idx.push(entry[0]);
                recipe.push(*entry);
            }
            col_ptr.push(row_idx.len() as u32);
        }
        for &p in &self.particles {
            self.local[p as usize] = u32::MAX;
        }
        let pattern = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
        let symbolic = SymbolicLlt::try_new(pattern.as_ref(), Side::Lower)
            .expect("a symbolic Cholesky factorisation of a small pattern");
        Entry {
            keys,
            pattern,
            recipe,
            symbolic,
            last_call: self.calls,
        }
    }

    /// The entries of `mu J J^T + C` at the current geometry, in the order of the entry's pattern;
    /// an inactive pair's row and column are those of the identity, scaled by `2 mu`.
    fn fill_values(
        &mut self,
        entry: &Entry,
        pairs: &[ContactPair],
        component: &[usize],
        active: &[bool],
        mobility: f64,
    ) {
        // The normal of pair `a` seen from its particle `p` (pointing away from p's partner).
        let signed_normal = |a: u32, p: u32| {
            let c = &pairs[component[a as usize]];
            if c.j == p { c.normal } else { -c.normal }
        };
        self.values.clear();
        self.values
            .extend(entry.recipe.iter().map(|&[row, col, shared]| {
                let (row_active, col_active) = (
                    active[component[row as usize]],
                    active[component[col as usize]],
                );
                if shared == u32::MAX {
                    2.0 * mobility
                        + if col_active {
                            pairs[component[col as usize]].compliance
                        } else {
                            0.0
                        }
                } else if !(row_active && col_active) {
                    0.0
                } else {
                    mobility * signed_normal(row, shared).dot(signed_normal(col, shared))
                }
            }));
    }

    /// The numeric factorisation of the current values, shifted until it exists.
    fn factorise(&mut self, entry: &Entry) -> Llt<u32, f64> {
        let diagonal = &entry.pattern.col_ptr()[..entry.pattern.ncols()];
        let scale = diagonal
            .iter()
            .map(|&start| self.values[start as usize])
            .fold(f64::MIN_POSITIVE, f64::max);
        let mut shift = 0.0;
        loop {
            let matrix = SparseColMatRef::new(entry.pattern.as_ref(), &self.values);
            if let Ok(llt) = Llt::try_new_with_symbolic(entry.symbolic.clone(), matrix, Side::Lower)
            {
                return llt;
            }
            let add = if shift == 0.0 {
                FIRST_SHIFT * scale
            } else {
                shift * 9.0
            };
            for &start in diagonal {
                self.values[start as usize] += add;
            }
            shift += add;
        }
    }
}
