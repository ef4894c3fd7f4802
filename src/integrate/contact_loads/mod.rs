//! The contact loads of overdamped hard spheres: a linear complementarity problem and its solvers
//! (`docs/model.md`, "12. Integrators").
//!
//! Particles move with mobility `mu = 1/gamma`: `v_p = mu (F_p + sum_b lambda_b s_pb n_b)`, where
//! pair `b = (i, j)` has the unit normal `n_b` from i to j, pushes j by `+lambda_b n_b` and i by
//! `-lambda_b n_b`. Each pair asks `u_b = n_b . (v_j - v_i) >= t_b` (the target `t_b = -g_b/dt`
//! lets an open gap `g_b` close within the step but not overlap), with `lambda_b >= 0` and
//! `lambda_b (u_b - t_b) = 0`. A compliant pair (`c_b > 0`) asks `u_b = t_b - c_b lambda_b`
//! instead: the linearised stiff pair force of [`super::stiff_pairs`].
//!
//! The solver, one file per job:
//!
//! * `problem`: the pairs ([`ContactPair`]), their constrained velocities and what one solve is
//!   made for;
//! * `pivoting`: the active-set method ([`solve_exact`]), one round of pivoting at a time,
//!   keeping the violations of the pairs a round can change;
//! * `structure`: building the structure of a linear solve (spanning forest, depth-first orders,
//!   loop-closing pairs, bundles) and updating it when a round flips pairs inside a bundle;
//! * `tree_elimination`: one linear solve ([`solve_linear`] for compliant pairs): trees
//!   eliminated from their leaves in O(n), a component with one loop through the Schur
//!   complement of its loop-closing pair, with the complement's Cholesky factor kept between
//!   calls and refined against the exact residual while it converges;
//! * `loop_component`, `loop_pattern`, `loop_update`, `kept_cholesky`: a component with
//!   [`SPARSE_SOLVE_LOOPS`] loops or more (chains zipped into a bundle, where a `k x k`
//!   complement makes a solve O(k^2)) by the sparse Cholesky factorisation of its pair-space
//!   system, with its ordering and symbolic factorisation kept per set of pairs and its numeric
//!   factorisation updated within an active-set solve;
//! * `gauss_seidel`: projected Gauss-Seidel ([`gauss_seidel`]), which finishes what the
//!   active-set rounds left when they run out;
//! * `state`: the solver's long-lived state ([`LoadSolverState`]) and its scratch.
//!
//! A tree is eliminated from its leaves: a subtree answers a force `f` on its root with the root
//! velocity `a + B f` (`B` a 3x3 mobility), so each bond's load is a linear function of its
//! parent's velocity; the root then fixes all of them top-down. Chains and branched chains, the
//! structures of this model, are trees; a chain closed on itself through the periodic boundary
//! has one loop, chains zipped side by side have many. Why the thresholds are what they are:
//! `docs/speed-and-accuracy.md`.
//!
//! Invariant: the loads of held pairs are exact on their active set (to round-off); the active
//! set meets the complementarity conditions to the speed tolerance. Units: N for loads, m/s for
//! velocities, kg/s for friction, (m/s)/N for compliances.

mod csr;
mod gauss_seidel;
mod kept_cholesky;
mod loop_component;
mod loop_pattern;
mod loop_update;
mod pivoting;
mod problem;
mod saved_state;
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
