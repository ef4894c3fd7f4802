//! The state the contact-load solver keeps from call to call, and its scratch.
//!
//! [`LoadSolverState`] is what makes a solve cheap when the contacts change little from one step
//! to the next: the structure of the last linear solve ([`SolveStructure`], reused while the
//! pairs and their activity stay the same), the kept factorisations of loop Schur complements
//! ([`SchurEntry`]) and of bundles ([`LoopComponentSolver`]), the epoch counter that tells the
//! rounds of one active-set solve apart, and the converged velocities of the last solve. The
//! round in progress ([`RoundState`]) is shared by the pivoting and the elimination; the
//! scratch ([`SolveScratch`]) holds buffers only, valid within one call.
//!
//! Invariant: everything kept is checked against what it was built for (pair keys, activity,
//! particle count, epoch) before it is reused, so a kept state gives loads that meet the same
//! conditions as a fresh one (not always the same bits: a kept Schur factorisation is refined to
//! the tolerance).

use super::loop_component::LoopComponentSolver;
use glam::{DMat3, DVec3};
use nalgebra::{Cholesky, Dyn};

/// Marks on a set of items that are all cleared at once: each use is a new generation, and an
/// item is marked in the current use when its stamp is the current generation (no pass to clear
/// the marks, nor a list of the items marked).
#[derive(Clone, Debug, Default)]
pub(super) struct GenerationMarks {
    stamp: Vec<u32>,
    generation: u32,
}

impl GenerationMarks {
    /// Starts a use on `len` items, none marked.
    pub(super) fn clear_all(&mut self, len: usize) {
        if self.stamp.len() != len || self.generation == u32::MAX {
            self.stamp.clear();
            self.stamp.resize(len, 0);
            self.generation = 0;
        }
        self.generation += 1;
    }

    /// Whether this use has marked item `k`.
    pub(super) fn is_marked(&self, k: usize) -> bool {
        self.stamp[k] == self.generation
    }

    /// Marks item `k`; false when this use had marked it already.
    pub(super) fn mark(&mut self, k: usize) -> bool {
        let fresh = self.stamp[k] != self.generation;
        self.stamp[k] = self.generation;
        fresh
    }
}

/// The state of the contact-load solver kept between calls ([`super::solve_exact`],
/// [`super::solve_linear`]): one per independent group of pairs, owned by its caller.
#[derive(Clone, Debug, Default)]
pub struct LoadSolverState {
    /// The structure of the last linear solve.
    pub(super) structure: SolveStructure,
    /// The round of the active-set solve in progress.
    pub(super) round: RoundState,
    /// Buffers of one call.
    pub(super) scratch: SolveScratch,
    /// Kept factorisations of the Schur complements of components with few loops.
    pub(super) schur_cache: Vec<SchurEntry>,
    /// Linear solves so far (the age of a kept Schur factorisation).
    pub(super) calls: u64,
    /// The sparse solve of the components with many loops, with its kept factorisations.
    pub(super) loop_solver: LoopComponentSolver,
    /// Counts the linear solves that are not a later round of an active-set solve
    /// (`only_flipped` false): the solves of one epoch (the rounds of one [`super::solve_exact`])
    /// share the pairs' geometry, drive and step, so the sparse solver may update one
    /// factorisation between them.
    pub(super) epoch: u64,
    /// Solves of each component since [`LoadSolverState::reset_solve_counts`], by the
    /// component's lowest particle (the root of its depth-first order).
    pub(super) solve_counts: Vec<u16>,
    /// The last [`super::solve_exact`] ended on a round that flipped no pair: its loads are exact
    /// and `velocity` holds their constrained velocities.
    pub(super) converged: bool,
    /// The constrained velocities of the last round, m/s.
    pub(super) velocity: Vec<DVec3>,
}

/// The structure of one linear solve, which depends only on the pairs and their activity
/// (built by [`super::structure`]): the spanning forest of the active pairs, the depth-first
/// order of each of its components, the loop-closing pairs and the bundles that go to the sparse
/// solve, with what it was built for.
#[derive(Clone, Debug, Default)]
pub(super) struct SolveStructure {
    /// CSR adjacency of the forest: offsets per particle, then (pair index) entries.
    pub(super) offsets: Vec<u32>,
    pub(super) entries: Vec<u32>,
    /// Which pairs close a loop (active, left out of the forest).
    pub(super) is_loop: Vec<bool>,
    /// Each particle's pair to its parent in the depth-first order (`NO_PARENT` at a root).
    pub(super) parent_pair: Vec<u32>,
    /// The pairs of the components that go to `loop_solver`, by component (CSR over the
    /// components' slots in `many_loops`), in pair order.
    pub(super) sparse_offsets: Vec<u32>,
    pub(super) sparse_members: Vec<u32>,
    /// The roots of the components that go to `loop_solver`, ascending.
    pub(super) many_loops: Vec<u32>,
    /// The slot in `many_loops` of the component each pair is a member of (`u32::MAX`: none).
    pub(super) sparse_slot_of_pair: Vec<u32>,
    /// How many particles each slot's component has.
    pub(super) sparse_particles: Vec<u32>,
    /// The depth-first orders of every component of the forest, one after the other, and each
    /// component's range in it with its root.
    pub(super) component_order: Vec<u32>,
    pub(super) components: Vec<(u32, u32, u32)>,
    /// The index in `components` of every particle's component (`u32::MAX`: in none).
    pub(super) component_of: Vec<u32>,
    /// The loop-closing pairs by component root (CSR over the particles), in pair order.
    pub(super) loop_offsets: Vec<u32>,
    pub(super) loop_pairs: Vec<u32>,
    /// What the structure was built for: the pairs' keys and activity, the particle count and
    /// the sparse threshold (None: nothing built yet).
    pub(super) keys: Vec<u64>,
    pub(super) active: Vec<bool>,
    pub(super) built_for: Option<(usize, usize)>,
    /// How many times the structure was built.
    pub(super) builds: u64,
}

/// The round of an active-set solve that the pivoting hands to the elimination and back.
#[derive(Clone, Debug, Default)]
pub(super) struct RoundState {
    /// Which pairs are held (active) in this round.
    pub(super) active: Vec<bool>,
    /// Solve only the components that a pair flipped by the last active-set round touches
    /// (`flipped_pairs`): the others keep their loads. The pairs are those of the round before.
    pub(super) only_flipped: bool,
    /// The pairs the last round flipped.
    pub(super) flipped_pairs: Vec<u32>,
    /// Each pair's violation as a speed at the last round (`violation_of`).
    pub(super) violation: Vec<f64>,
    /// Every pair by particle (CSR, pair order), for the current [`super::solve_exact`] once it
    /// needs a second round.
    pub(super) incident_offsets: Vec<u32>,
    pub(super) incident: Vec<u32>,
    /// The particles of the components a later round solved again.
    pub(super) resolved: Vec<u32>,
}

/// Buffers of one call, with no meaning between calls.
#[derive(Clone, Debug, Default)]
pub(super) struct SolveScratch {
    /// The cursor of a counting sort (`super::csr::bucket_into`).
    pub(super) fill: Vec<u32>,
    /// Extra forces on the particles of the component being solved (loop loads), N.
    pub(super) extra: Vec<DVec3>,
    /// The depth-first search of a structure build.
    pub(super) visited: Vec<bool>,
    pub(super) stack: Vec<u32>,
    /// The depth-first order of the component being solved.
    pub(super) order: Vec<u32>,
    /// The elimination of one tree: each subtree's answer `a + B f` to a force on its root, and
    /// each bond's load as `alpha + beta (n . v_parent)`.
    pub(super) response_a: Vec<DVec3>,
    pub(super) response_b: Vec<DMat3>,
    pub(super) alpha: Vec<f64>,
    pub(super) beta: Vec<f64>,
    /// The infeasible held pairs of a round that opens, most infeasible first.
    pub(super) openings: Vec<u32>,
    /// The particles whose velocities a later round made again, and marks against repeats (also
    /// those of the particles of the pairs a round opens, `open_apart`).
    pub(super) changed: Vec<u32>,
    pub(super) particle_marks: GenerationMarks,
    /// The pairs whose violation a later round made again.
    pub(super) pair_marks: GenerationMarks,
    /// The components a later round solves again, ascending.
    pub(super) touched_components: Vec<u32>,
    /// The search of `held_path_joins_ends`: the particles it reached, and its queue.
    pub(super) reach_marks: GenerationMarks,
    pub(super) reach_queue: Vec<u32>,
}

/// A kept factorisation of one component's Schur complement.
#[derive(Clone, Debug)]
pub(super) struct SchurEntry {
    /// The component's loop pairs.
    pub(super) keys: Vec<u64>,
    /// The Cholesky factor of the complement.
    pub(super) cholesky: Cholesky<f64, Dyn>,
    /// Uses since it was made.
    pub(super) uses: u32,
    /// The call that last used it.
    pub(super) last_call: u64,
}

impl LoadSolverState {
    /// How many times the component whose lowest particle is `lowest` was solved (in any
    /// active-set round) since the last reset.
    pub fn solve_count(&self, lowest: usize) -> u16 {
        self.solve_counts.get(lowest).copied().unwrap_or(0)
    }

    /// Restarts the solve counts.
    pub fn reset_solve_counts(&mut self) {
        self.solve_counts.fill(0);
    }

    /// Whether a kept factorisation (a loop's Schur complement, a bundle's sparse solve) is
    /// held: the next solve's bits then depend on it, and it is not saved in a checkpoint.
    pub fn keeps_factorisations(&self) -> bool {
        !self.schur_cache.is_empty() || !self.loop_solver.cache.is_empty()
    }

    /// The solve counts by lowest particle (checkpoints: they steer the deal between threads).
    pub fn solve_counts(&self) -> &[u16] {
        &self.solve_counts
    }

    /// Sets the solve counts read from a checkpoint.
    pub fn set_solve_counts(&mut self, counts: Vec<u16>) {
        self.solve_counts = counts;
    }

    /// The constrained velocities of the last [`solve_exact`] when it converged (its last round
    /// flipped no pair, so its loads are the exact solution), None when its rounds ran out.
    pub fn converged_velocities(&self) -> Option<&[DVec3]> {
        self.converged.then_some(self.velocity.as_slice())
    }
}
