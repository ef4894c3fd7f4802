//! A new set of pairs for the sparse solve: its local particles, the pattern of its system, the
//! ordering and the symbolic factorisation.

use super::csr::bucket_into;
use super::kept_cholesky::KeptCholesky;
use super::loop_component::{Entry, Geometry, LoopComponentSolver, Recipe, ends};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMat;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::simplicial::{self, SymbolicSimplicialCholesky};

impl LoopComponentSolver {
    /// Local particle indices and the incidence lists of the pairs `keys`.
    fn index_particles(&mut self, keys: &[u64], n: usize) {
        if self.local.len() != n {
            self.local.clear();
            self.local.resize(n, u32::MAX);
        }
        self.particles.clear();
        for &key in keys {
            for p in ends(key) {
                if self.local[p as usize] == u32::MAX {
                    self.local[p as usize] = self.particles.len() as u32;
                    self.particles.push(p);
                }
            }
        }
        self.incident_offsets.clear();
        self.incident_offsets.resize(self.particles.len() + 1, 0);
        for &key in keys {
            for p in ends(key) {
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
        for (a, &key) in keys.iter().enumerate() {
            for p in ends(key) {
                let q = self.local[p as usize] as usize;
                self.incident[fill[q] as usize] = a as u32;
                fill[q] += 1;
            }
        }
    }

    /// The ordering, pattern, recipe and symbolic factorisation of a new set of pairs (of `n`
    /// particles).
    pub(super) fn new_entry(&mut self, keys: Vec<u64>, n: usize) -> Entry {
        self.entries_built += 1;
        self.index_particles(&keys, n);
        let m = keys.len();
        let (below, lower) = self.pairs_sharing_particles(&keys);
        let position = elimination_positions(&lower);
        let (pattern, recipe) = upper_pattern(&below, &position);
        let (symbolic, parent) = symbolic_factorisation(pattern.as_ref());
        let cholesky = KeptCholesky::new(pattern.as_ref(), &symbolic, &parent);
        let (mut neighbour_offsets, mut neighbours) = (Vec::new(), Vec::new());
        bucket_into(
            m,
            below.iter().flat_map(|r| {
                [
                    (r.row as usize, (r.col, r.sign)),
                    (r.col as usize, (r.row, r.sign)),
                ]
            }),
            &mut neighbour_offsets,
            &mut neighbours,
            &mut Vec::new(),
        );
        let sorted = keys.is_sorted();
        Entry {
            keys,
            position,
            pattern,
            recipe,
            cholesky,
            neighbour_offsets,
            neighbours,
            base: None,
            geometry: Geometry::default(),
            last_epoch: 0,
            sorted,
        }
    }

    /// Every pair of the local pairs `keys` that share a particle, as (row, col, sign) with
    /// row > col by column, and the lower pattern in the original order for the ordering
    /// ([`Self::index_particles`] made the incidence lists; the local indices are cleared).
    fn pairs_sharing_particles(
        &mut self,
        keys: &[u64],
    ) -> (Vec<Recipe>, SymbolicSparseColMat<u32>) {
        let m = keys.len();
        let mut below: Vec<Recipe> = Vec::new();
        let mut col_ptr = Vec::with_capacity(m + 1);
        let mut row_idx: Vec<u32> = Vec::new();
        col_ptr.push(0u32);
        let sign_at = |a: usize, p: u32| if ends(keys[a])[1] == p { 1.0 } else { -1.0 };
        for (a, &key) in keys.iter().enumerate() {
            let first = below.len();
            for p in ends(key) {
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
        (below, lower)
    }
}

/// The elimination position of every local pair in faer's approximate-minimum-degree ordering
/// of the lower pattern `lower`.
fn elimination_positions(lower: &SymbolicSparseColMat<u32>) -> Vec<u32> {
    let m = lower.ncols();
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
    position
}

/// The upper triangle of the permuted system in elimination order (by column, rows ascending,
/// the diagonal last) and the recipe of each of its entries, from the pairs sharing a particle
/// `below` and the elimination `position` of every local pair.
fn upper_pattern(below: &[Recipe], position: &[u32]) -> (SymbolicSparseColMat<u32>, Vec<Recipe>) {
    let m = position.len();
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
    (pattern, recipe)
}

/// faer's symbolic simplicial factorisation of the upper triangle `upper` (by column, rows
/// ascending, the diagonal last) and its elimination tree (the parent of each column, `-1` at a
/// root).
pub(super) fn symbolic_factorisation(
    upper: faer::sparse::SymbolicSparseColMatRef<'_, u32>,
) -> (SymbolicSimplicialCholesky<u32>, Vec<i32>) {
    let m = upper.ncols();
    let mut parent = vec![0i32; m];
    let mut col_counts = vec![0u32; m];
    let etree = simplicial::prefactorize_symbolic_cholesky(
        &mut parent,
        &mut col_counts,
        upper,
        MemStack::new(&mut MemBuffer::new(
            simplicial::prefactorize_symbolic_cholesky_scratch::<u32>(m, upper.compute_nnz()),
        )),
    );
    let symbolic = simplicial::factorize_simplicial_symbolic_cholesky(
        upper,
        etree,
        &col_counts,
        MemStack::new(&mut MemBuffer::new(
            simplicial::factorize_simplicial_symbolic_cholesky_scratch::<u32>(m),
        )),
    )
    .expect("a symbolic Cholesky factorisation of a small pattern");
    (symbolic, parent)
}
