//! The numeric half of a sparse Cholesky factorisation `A = L L^T` whose pattern is kept from
//! call to call, and its triangular solves: the same IEEE operations in the same order as faer's
//! simplicial up-looking factorisation and solves, so the same bits, with what depends on the
//! pattern alone worked out once.
//!
//! faer's `factorize_simplicial_numeric_llt` finds, for every column `k`, the columns `j < k`
//! with `L_kj != 0` (the elimination-tree reach of the column's pattern) by walking the tree
//! again at each call, and divides by `L_jj` for every such pair, which puts the division's
//! latency on the path of every update of the factorisation. Here the reach of each column
//! and the place of `L_kj` in the values are kept with the pattern ([`KeptCholesky::new`]), and
//! the reciprocal `1 / L_jj` is computed once, when column `j` is finished, and kept for the
//! columns after it and for the solves (`1.0 / x` is the same number wherever it is computed).
//!
//! Column `k` of the up-looking factorisation, with `x` the column of `A` scattered into zeros:
//! `d = x_k`; for each `j` of the reach in faer's order, `l_kj = x_j (1/L_jj)`,
//! `x_i -= L_ij l_kj` over the rows `i` of column `j` above `k`, `d -= l_kj l_kj`; then
//! `L_kk = sqrt(d)`, which must be positive. The forward solve takes `y_j = g_j (1/L_jj)`,
//! `g_i -= L_ij y_j`; the backward solve `z_j = (y_j - sum_i L_ij z_i) (1/L_jj)`, the sum from
//! the last row of the column up.
//!
//! Units: whatever the matrix carries (here (m/s)/N).

use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::cholesky::simplicial::SymbolicSimplicialCholesky;

/// A kept pattern of `L` with its values.
#[derive(Clone, Debug)]
pub(super) struct KeptCholesky {
    /// `L` by column, faer's simplicial layout: the diagonal first, then the rows ascending.
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
    /// For each column `k`, the columns `j` of its reach in faer's order, each with the index
    /// in `values` of `L_kj` (CSR by `k`).
    reach_offsets: Vec<u32>,
    reach: Vec<(u32, u32)>,
    /// The values of `L`, in the layout of `row_idx`.
    values: Vec<f64>,
    /// `1 / L_jj` of every column.
    recip_diagonal: Vec<f64>,
    /// A column being factorised (all zeros between calls).
    scratch: Vec<f64>,
}

impl KeptCholesky {
    /// The kept pattern for the upper triangle `upper` (by column, rows ascending, the diagonal
    /// last) with the symbolic factorisation `symbolic` made from it and its elimination tree
    /// `parent` (the parent of each column, `-1` at a root).
    pub fn new(
        upper: SymbolicSparseColMatRef<'_, u32>,
        symbolic: &SymbolicSimplicialCholesky<u32>,
        parent: &[i32],
    ) -> Self {
        let m = upper.ncols();
        let l = symbolic.factor();
        let col_ptr = l.col_ptr().to_vec();
        let row_idx = l.row_idx().to_vec();
        // The reach of column k as faer walks it (`ereach`): for each row i < k of the column,
        // in order, the path up the tree from i to the first column already visited, each path
        // put before the paths found earlier.
        let mut visited = vec![u32::MAX; m];
        let mut path = Vec::new();
        let mut stack = Vec::new();
        let mut next_slot: Vec<u32> = col_ptr[..m].to_vec();
        let mut reach_offsets = Vec::with_capacity(m + 1);
        let mut reach = Vec::with_capacity(row_idx.len().saturating_sub(m));
        reach_offsets.push(0u32);
        for k in 0..m {
            visited[k] = k as u32;
            stack.clear();
            for &i in upper.row_idx_of_col_raw(k) {
                let mut i = i as usize;
                if i >= k {
                    continue;
                }
                path.clear();
                while visited[i] != k as u32 {
                    path.push(i as u32);
                    visited[i] = k as u32;
                    i = usize::try_from(parent[i]).expect("a column below k has a parent");
                }
                // Later paths go first: prepend this one.
                stack.splice(0..0, path.iter().copied());
            }
            for &j in &stack {
                let j = j as usize;
                next_slot[j] += 1;
                reach.push((j as u32, next_slot[j]));
            }
            reach_offsets.push(reach.len() as u32);
        }
        Self {
            values: vec![0.0; row_idx.len()],
            recip_diagonal: vec![0.0; m],
            scratch: vec![0.0; m],
            col_ptr,
            row_idx,
            reach_offsets,
            reach,
        }
    }

    /// The values of `L` (faer's simplicial layout).
    #[cfg(test)]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Factorises the matrix whose upper triangle has the kept pattern and the values
    /// `upper_values`; false, leaving the values unusable, when a pivot is not positive.
    pub fn factorise(
        &mut self,
        upper: SymbolicSparseColMatRef<'_, u32>,
        upper_values: &[f64],
    ) -> bool {
        let m = self.recip_diagonal.len();
        // Every entry of the scratch a column sets is consumed (set to zero again) within that
        // column, a failed one included.
        let x = &mut self.scratch;
        let upper_ptr = upper.col_ptr();
        for k in 0..m {
            let (start, end) = (upper_ptr[k] as usize, upper_ptr[k + 1] as usize);
            for (&i, &a) in upper.row_idx()[start..end]
                .iter()
                .zip(&upper_values[start..end])
            {
                x[i as usize] += a;
            }
            let mut d = x[k];
            x[k] = 0.0;
            let reach =
                &self.reach[self.reach_offsets[k] as usize..self.reach_offsets[k + 1] as usize];
            for &(j, slot) in reach {
                let (j, slot) = (j as usize, slot as usize);
                let xj = x[j];
                x[j] = 0.0;
                let lkj = xj * self.recip_diagonal[j];
                let first = self.col_ptr[j] as usize + 1;
                for (&i, &lij) in self.row_idx[first..slot]
                    .iter()
                    .zip(&self.values[first..slot])
                {
                    x[i as usize] -= lij * lkj;
                }
                d -= lkj * lkj;
                self.values[slot] = lkj;
            }
            // Not positive, or not a number.
            if d.is_nan() || d <= 0.0 {
                return false;
            }
            let lkk = d.sqrt();
            self.values[self.col_ptr[k] as usize] = lkk;
            self.recip_diagonal[k] = lkk.recip();
        }
        true
    }

    /// The rows and values of column `j` of `L` below its diagonal.
    #[inline]
    fn below_diagonal(&self, j: usize) -> (&[u32], &[f64]) {
        let (start, end) = (self.col_ptr[j] as usize + 1, self.col_ptr[j + 1] as usize);
        (&self.row_idx[start..end], &self.values[start..end])
    }

    /// Column `j` of the forward solve `L y = g` in place: `y_j = g_j (1/L_jj)`, then
    /// `g_i -= L_ij y_j` over the rows below it.
    #[inline]
    fn forward_column(&self, j: usize, v: &mut [f64]) {
        let yj = v[j] * self.recip_diagonal[j];
        v[j] = yj;
        let (rows, values) = self.below_diagonal(j);
        for (&i, &lij) in rows.iter().zip(values) {
            v[i as usize] -= lij * yj;
        }
    }

    /// Solves `L L^T z = g` in place (`v` holds `g`, in the factor's order).
    pub fn solve_in_place(&self, v: &mut [f64]) {
        for j in 0..v.len() {
            self.forward_column(j, v);
        }
        self.solve_transpose_block::<1>(v);
    }

    /// [`Self::solve_in_place`] on `columns` right-hand sides with few nonzeros each (`v`
    /// column-major): the forward solve skips the columns of `L` where the right-hand side is
    /// zero, so it visits only the elimination-tree ancestors of its nonzeros (the same products
    /// where it is nonzero, so the same bits up to the sign of a zero); the backward solve takes
    /// up to four columns in one pass over `L`, as faer's does (each column's operations the
    /// same as alone).
    pub fn solve_sparse_columns_in_place(&self, v: &mut [f64], columns: usize) {
        let m = v.len() / columns;
        for column in v.chunks_exact_mut(m) {
            for j in 0..m {
                if column[j] != 0.0 {
                    self.forward_column(j, column);
                }
            }
        }
        let mut rest = v;
        while !rest.is_empty() {
            let take = (rest.len() / m).min(4);
            let (block, tail) = rest.split_at_mut(take * m);
            match take {
                4 => self.solve_transpose_block::<4>(block),
                3 => self.solve_transpose_block::<3>(block),
                2 => self.solve_transpose_block::<2>(block),
                _ => self.solve_transpose_block::<1>(block),
            }
            rest = tail;
        }
    }

    /// Solves `L^T z = y` in place for the `C` columns of `block` (column-major).
    fn solve_transpose_block<const C: usize>(&self, block: &mut [f64]) {
        let m = self.recip_diagonal.len();
        assert_eq!(block.len(), C * m);
        for j in (0..m).rev() {
            let (rows, values) = self.below_diagonal(j);
            let mut sum = [0.0; C];
            for (&i, &lij) in rows.iter().zip(values).rev() {
                for (c, sum) in sum.iter_mut().enumerate() {
                    *sum += lij * block[c * m + i as usize];
                }
            }
            for (c, sum) in sum.iter().enumerate() {
                let zj = &mut block[c * m + j];
                *zj = (*zj - sum) * self.recip_diagonal[j];
            }
        }
    }
}
