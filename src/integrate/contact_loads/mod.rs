//! The contact loads of overdamped hard spheres: a linear complementarity problem and its solvers.
//!
//! Particles move with mobility `mu = 1/gamma`: `v_p = mu (F_p + sum_b lambda_b s_pb n_b)`, where
//! pair `b = (i, j)` has the unit normal `n_b` from i to j, pushes j by `+lambda_b n_b` and i by
//! `-lambda_b n_b`. Each pair asks `u_b = n_b . (v_j - v_i) >= t_b` (the target `t_b = -g_b/dt`
//! lets an open gap `g_b` close within the step but not overlap), with `lambda_b >= 0` and
//! `lambda_b (u_b - t_b) = 0`.
//!
//! * [`solve_exact`]: an active-set method whose linear solves are exact and O(n) on
//!   every component of the active contact graph that is a tree (chains and branched chains, the
//!   structures of this model). A tree is eliminated from its leaves: a subtree answers a force
//!   `f` on its root with the root velocity `a + B f` (`B` a 3x3 mobility), so each bond's load
//!   is a linear function of its parent's velocity; the root then fixes all of them top-down.
//!   A component with loops (a chain closed on itself through the periodic boundary, chains
//!   zipped side by side) is solved on a spanning tree, its few loop-closing pairs through their
//!   Schur complement (one more tree solve per loop to build it). The Cholesky factor of that
//!   complement is kept between calls and refined against the exact residual while it converges
//!   (the geometry moves little per step), and rebuilt when it does not, when the loop pairs
//!   change, or after 200 uses. A component with 2 loops or more (chains zipped into a bundle,
//!   where the `k x k` complement of `k` loops makes a solve O(k^2)) is solved instead by the
//!   sparse Cholesky factorisation of its pair-space system ([`loop_component`]): when it
//!   was introduced (from 8 loops), 2.0x fewer instructions per step than the Schur path in a
//!   bundle phase of 06-C05 (callgrind, 1e-3 s from t = 0.7 s of seed 0), about the same where
//!   the loop components are still small (from 0.5 s), the same loads to 1e-9. Once the sparse
//!   solve kept its structures and updated its factorisations within a step, the threshold of 2
//!   took 2.2 % and 2.3 % fewer instructions than 8 over 2e-3 s from seed 1's checkpoints at
//!   t = 0.6 and 0.85 s, 0.5 % fewer from seed 3's, the same from seed 4's at t = 1 s (callgrind,
//!   one thread; 3 and 4 loops: 1.9-2.2 %, 0-0.5 %; 1 loop: 1.9 %, 2.0 %, 0.5 %, 0), and
//!   1.12-1.16 s against 1.15-1.26 s on seed 1's 1e-2 s from t = 0.85 s (both threads,
//!   alternated 4x).
//!
//!   The structure of a solve (spanning forest, adjacency, depth-first orders, loop pairs) depends
//!   only on the pairs and their activity; it is kept and reused while both stay the same, as they
//!   do for most solves late in a run.
//! * [`gauss_seidel`]: projected Gauss-Seidel, over-relaxed, warm-started from the loads given. It
//!   finishes whatever the active-set rounds left when they run out (the hard-sphere stepper
//!   skips it when they converged: a confirming sweep moved no load beyond the tolerance).
//!
//! Units: N for loads, m/s for velocities, kg/s for friction.

mod csr;
mod gauss_seidel;
mod kept_cholesky;
mod loop_component;
mod loop_pattern;
mod loop_update;
mod pivoting;
mod problem;
mod state;
mod structure;
#[cfg(test)]
mod tests;
mod tree_elimination;

pub use gauss_seidel::gauss_seidel;
pub use pivoting::solve_exact;
pub use problem::{ContactPair, constrained_velocities};
pub use state::LoadSolverState;
pub(super) use tree_elimination::SPARSE_SOLVE_LOOPS;
pub use tree_elimination::solve_linear;
