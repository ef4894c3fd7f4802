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
//!   sparse Cholesky factorisation of its pair-space system ([`super::loop_component`]): when it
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

use super::loop_component::LoopComponentSolver;
use crate::neighbours::pair_key;
use glam::{DMat3, DVec3};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use petgraph::unionfind::UnionFind;

/// A pair that touches or may touch within the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPair {
    /// Smaller particle index.
    pub i: u32,
    /// Larger particle index.
    pub j: u32,
    /// Unit vector from i to j.
    pub normal: DVec3,
    /// Surface gap, m (0 for a pair held at contact).
    pub gap_m: f64,
    /// Contact load, N (the warm start on entry, the solution on exit).
    pub load_n: f64,
    /// Compliance `c_b`, (m/s)/N: the pair asks `u_b = t_b - c_b lambda_b` instead of
    /// `u_b >= t_b` (a linearised stiff pair force, [`solve_linear`]); 0 for a hard contact.
    pub compliance: f64,
}

/// Over-relaxation factor of the Gauss-Seidel sweeps.
const OVER_RELAXATION: f64 = 1.6;
/// Most active-set rounds before the Gauss-Seidel sweeps take over (single pivots may need many
/// more than the few rounds of block pivoting).
const ACTIVE_SET_ROUNDS: usize = 200;
/// Single pivots in a row on the most infeasible pair (open pairs first) before the index rule
/// takes over ([`solve_exact`]).
const LARGEST_VIOLATION_PIVOTS: usize = 25;

/// Fills `velocity` with `mu F + ` the loads' contributions.
pub fn constrained_velocities(
    pairs: &[ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    velocity: &mut Vec<DVec3>,
) {
    velocity.clear();
    velocity.extend(force_n.iter().map(|f| *f * mobility));
    for c in pairs {
        let dv = c.normal * (c.load_n * mobility);
        velocity[c.j as usize] += dv;
        velocity[c.i as usize] -= dv;
    }
}

/// Projected Gauss-Seidel on the loads of `pairs` (warm-started from their loads) until no load
/// changes by more than `tolerance_n` or `max_sweeps` sweeps; `velocity` is refilled from the
/// loads first and holds the constrained velocities on exit. Returns the sweeps and the last
/// sweep's largest load change.
pub fn gauss_seidel(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_n: f64,
    max_sweeps: u32,
    velocity: &mut Vec<DVec3>,
) -> (u32, f64) {
    constrained_velocities(pairs, force_n, mobility, velocity);
    if pairs.is_empty() {
        return (0, 0.0);
    }
    let mut sweeps = 0;
    let mut largest_change = 0.0;
    while sweeps < max_sweeps {
        sweeps += 1;
        largest_change = 0.0f64;
        for c in pairs.iter_mut() {
            let (i, j) = (c.i as usize, c.j as usize);
            let u = c.normal.dot(velocity[j] - velocity[i]);
            let violation = -c.gap_m / dt - c.compliance * c.load_n - u;
            let diagonal = 2.0 * mobility + c.compliance;
            let new_load = (c.load_n + OVER_RELAXATION * violation / diagonal).max(0.0);
            let change = new_load - c.load_n;
            if change != 0.0 {
                let dv = c.normal * (change * mobility);
                velocity[j] += dv;
                velocity[i] -= dv;
                c.load_n = new_load;
                largest_change = largest_change.max(change.abs());
            }
        }
        if largest_change <= tolerance_n {
            break;
        }
    }
    (sweeps, largest_change)
}

/// Marks on a set of items that are all cleared at once: each use is a new generation, and an
/// item is marked in the current use when its stamp is the current generation (no pass to clear
/// the marks, nor a list of the items marked).
#[derive(Clone, Debug, Default)]
struct GenerationMarks {
    stamp: Vec<u32>,
    generation: u32,
}

impl GenerationMarks {
    /// Starts a use on `len` items, none marked.
    fn clear_all(&mut self, len: usize) {
        if self.stamp.len() != len || self.generation == u32::MAX {
            self.stamp.clear();
            self.stamp.resize(len, 0);
            self.generation = 0;
        }
        self.generation += 1;
    }

    /// Whether this use has marked item `k`.
    fn is_marked(&self, k: usize) -> bool {
        self.stamp[k] == self.generation
    }

    /// Marks item `k`; false when this use had marked it already.
    fn mark(&mut self, k: usize) -> bool {
        let fresh = self.stamp[k] != self.generation;
        self.stamp[k] = self.generation;
        fresh
    }
}

/// Scratch space of [`solve_exact`], kept between calls.
#[derive(Clone, Debug, Default)]
pub struct TreeScratch {
    active: Vec<bool>,
    /// CSR adjacency of the active graph: offsets per particle, then (pair index) entries.
    offsets: Vec<u32>,
    entries: Vec<u32>,
    is_loop: Vec<bool>,
    schur_cache: Vec<SchurEntry>,
    calls: u64,
    fill: Vec<u32>,
    extra: Vec<DVec3>,
    visited: Vec<bool>,
    order: Vec<u32>,
    parent_pair: Vec<u32>,
    stack: Vec<u32>,
    response_a: Vec<DVec3>,
    response_b: Vec<DMat3>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    velocity: Vec<DVec3>,
    /// The pairs of the components that go to `loop_solver`, by component (CSR over the
    /// components' slots in `many_loops`), in pair order.
    sparse_offsets: Vec<u32>,
    /// The roots of the components that go to `loop_solver`, ascending.
    many_loops: Vec<u32>,
    /// The depth-first orders of every component of the forest, one after the other, and each
    /// component's range in it with its root.
    component_order: Vec<u32>,
    components: Vec<(u32, u32, u32)>,
    /// What the structure was built for: the pairs' keys and activity, the particle count and
    /// the sparse threshold (None: nothing built yet).
    structure_keys: Vec<u64>,
    structure_active: Vec<bool>,
    structure_for: Option<(usize, usize)>,
    /// How many times the structure was built.
    structure_builds: u64,
    /// Solve only the components that a pair flipped by the last active-set round touches
    /// (`flipped_pairs`): the others keep their loads. The pairs are those of the round before.
    only_flipped: bool,
    /// The last [`solve_exact`] ended on a round that flipped no pair: its loads are exact and
    /// `velocity` holds their constrained velocities.
    converged: bool,
    /// The pairs the last round flipped.
    flipped_pairs: Vec<u32>,
    /// Each pair's violation as a speed at the last round ([`violation_of`]).
    violation: Vec<f64>,
    /// The infeasible held pairs of a round that opens, most infeasible first.
    openings: Vec<u32>,
    /// Every pair by particle (CSR, pair order), for the current [`solve_exact`] once it needs a
    /// second round.
    incident_offsets: Vec<u32>,
    incident: Vec<u32>,
    /// The particles of the components a later round solved again.
    resolved: Vec<u32>,
    /// The particles whose velocities a later round made again, and marks against repeats (also
    /// those of the particles of the pairs a round opens, [`open_apart`]).
    changed: Vec<u32>,
    particle_marks: GenerationMarks,
    /// The pairs whose violation a later round made again.
    pair_marks: GenerationMarks,
    /// The index in `components` of every particle's component (`u32::MAX`: in none).
    component_of: Vec<u32>,
    /// The components a later round solves again, ascending.
    touched_components: Vec<u32>,
    /// The search of [`held_path_joins_ends`]: the particles it reached, and its queue.
    reach_marks: GenerationMarks,
    reach_queue: Vec<u32>,
    /// The loop-closing pairs by component root (CSR over the particles), in pair order.
    loop_offsets: Vec<u32>,
    loop_pairs: Vec<u32>,
    sparse_members: Vec<u32>,
    /// The slot in `many_loops` of the component each pair is a member of (`u32::MAX`: none).
    sparse_slot_of_pair: Vec<u32>,
    /// How many particles each slot's component has.
    sparse_particles: Vec<u32>,
    loop_solver: LoopComponentSolver,
    /// Counts the linear solves that are not a later round of an active-set solve
    /// (`only_flipped` false): the solves of one epoch (the rounds of one [`solve_exact`])
    /// share the pairs' geometry, drive and step, so the sparse solver may update one
    /// factorisation between them.
    epoch: u64,
    /// Solves of each component since [`TreeScratch::reset_solve_counts`], by the component's
    /// lowest particle (the root of its depth-first order).
    solve_counts: Vec<u16>,
}

const NO_PARENT: u32 = u32::MAX;

impl TreeScratch {
    /// How many times the component whose lowest particle is `lowest` was solved (in any
    /// active-set round) since the last reset.
    pub fn solve_count(&self, lowest: usize) -> u16 {
        self.solve_counts.get(lowest).copied().unwrap_or(0)
    }

    /// Restarts the solve counts.
    pub fn reset_solve_counts(&mut self) {
        self.solve_counts.fill(0);
    }

    /// The constrained velocities of the last [`solve_exact`] when it converged (its last round
    /// flipped no pair, so its loads are the exact solution), None when its rounds ran out.
    pub fn converged_velocities(&self) -> Option<&[DVec3]> {
        self.converged.then_some(self.velocity.as_slice())
    }

    /// True when the kept structure ([`build_structure`]) was built for these pairs, in this
    /// order, `n` particles and this sparse threshold, whatever the activity.
    fn structure_pairs_are(
        &self,
        pairs: &[ContactPair],
        n: usize,
        sparse_solve_loops: usize,
    ) -> bool {
        self.structure_for == Some((n, sparse_solve_loops))
            && self.structure_keys.len() == pairs.len()
            && pairs
                .iter()
                .zip(&self.structure_keys)
                .all(|(c, &key)| pair_key(c.i, c.j) == key)
    }
}

/// The active-set method with exact solves of every active component. On exit the loads are
/// exact unless the rounds ran out (then [`gauss_seidel`] finishes). `tolerance_m_per_s` is the
/// speed by which a constraint may be violated before its pair is activated, and the residual
/// speed at which a kept loop factorisation counts as converged. Returns the active-set rounds
/// used.
///
/// Flipping every infeasible pair at once (block principal pivoting: a held pair with a negative
/// load opens, an open pair whose approach exceeds its gap closes) usually ends in one to three
/// rounds but can cycle: in a bundle of 06-C05 (about 100 particles, 200 candidate pairs) the
/// same pairs opened and closed until the rounds ran out on thousands of steps, and the
/// Gauss-Seidel sweeps that then took over stopped at their limit of 500 unconverged (11.7 sweeps
/// per step on average over 0.4 s of a one-thread run of seed 1). So, after Júdice and Pires'
/// hybrid, the rounds go by the count of infeasible pairs:
///
/// * a round after one that brought the count below its fewest so far (and the first) flips
///   every infeasible open pair, the closings, at once; when there is none, it opens the
///   infeasible held pairs that share no particle with a more infeasible one ([`open_apart`]).
///   A bundle's near-singular system gives its held pairs' loads large swings along its soft
///   modes, so opening every pair with a negative load at once overshoots, where closing the
///   pairs that would overlap does not: in the bundle phase of 06-C05's seed 3 near t = 1 s
///   (3e-3 s from a checkpoint, one thread) closing first took 44 % fewer numeric
///   factorisations of the bundles than flipping every infeasible pair in these rounds (7,262
///   against 13,010) and 7 % fewer solves. Pairs on different particles pass little load
///   between them: over 2e-3 s from checkpoints of seed 4's bundle phase (t = 0.77 and 1 s,
///   one thread, 280-pair bundles, about 9 openings and 9 closings per solve) opening those
///   together took 7.6 active-set rounds per solve against 14.7 for the most infeasible pair
///   alone, and 13-14 % fewer instructions (2.6 % fewer from seed 3's checkpoint); opening
///   every infeasible held pair, apart or not, took 2-23 % more instructions than opening the
///   most infeasible one alone, and keeping the openings two contacts apart as many as one;
/// * a round after one that did not flips a single pair: the most infeasible open pair, or,
///   when none is open, the most infeasible held pair (the violation as a speed: a negative load
///   times the pair's diagonal `2 mu + c_b`, or the approach beyond the gap), for up to
///   [`LARGEST_VIOLATION_PIVOTS`] single pivots in a row (closings first: 6,852 factorisations
///   against 7,262, 5 % fewer solves). With the rounds of the first bullet flipping every
///   infeasible pair, single pivots on the most infeasible pair needed 16.1 rounds on average on
///   80 hard solves recorded there (more than three rounds each), where ten more block rounds and
///   then single pivots by index (the rule before) needed 28.4, and by index alone 24.8;
/// * then the infeasible pair with the highest index (Murty's least-index rule in reverse
///   order), which cannot cycle on the positive definite systems of contact loads, so the
///   method always ends: the count can fall below its fewest only finitely often.
///
/// Over 2e-3 s from that checkpoint (callgrind, one thread) the closings first took 4.92e9
/// instructions where flipping every infeasible pair after progress took 6.17e9.
///
/// A later round solves only the components a flipped pair touches, and remakes only the
/// velocities of their particles and the violations of the pairs on those (the same sums in the
/// same order as a full pass, so the same loads to the bit; the tests check every round against
/// a full pass): 11 % fewer instructions over the 2e-3 s above, the loads and metrics unchanged.
///
/// The loads of held pairs are exact on their active set; the tolerance lets the rules end on
/// different active sets whose velocities differ by about the tolerance (in a near-singular
/// bundle the loads along its soft modes may then differ much more, without moving anything).
pub fn solve_exact(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
    scratch: &mut TreeScratch,
) -> usize {
    solve_exact_pivoting(
        pairs,
        force_n,
        mobility,
        dt,
        tolerance_m_per_s,
        Pivoting::Hybrid,
        scratch,
    )
}

/// How the rounds of [`solve_exact_pivoting`] choose the pairs they flip.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pivoting {
    /// The rule of [`solve_exact`].
    Hybrid,
    /// Every infeasible pair in every round (block principal pivoting), which can cycle: the
    /// tests show the cycles the hybrid ends.
    #[cfg(test)]
    Block,
}

/// [`solve_exact`] with the pivoting rule given.
fn solve_exact_pivoting(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
    pivoting: Pivoting,
    scratch: &mut TreeScratch,
) -> usize {
    let n = force_n.len();
    let inputs = RoundInputs {
        force_n,
        mobility,
        dt,
        tolerance_m_per_s,
    };
    scratch.active.clear();
    scratch.active.extend(pairs.iter().map(|c| c.load_n > 0.0));
    scratch.flipped_pairs.clear();
    let mut rounds = 0;
    let mut converged = false;
    let mut infeasible = 0;
    let mut fewest_infeasible = usize::MAX;
    let mut single_pivots = 0;
    while rounds < ACTIVE_SET_ROUNDS {
        rounds += 1;
        // After the first round only the components a flipped pair touches are solved again
        // (the loads of the others depend on nothing that changed), and only the velocities and
        // violations those can have changed are made again.
        scratch.only_flipped = rounds > 1;
        if rounds == 2 {
            // Every pair by particle, in pair order (the pairs a later round's changed velocities
            // reach, and the bundle search of `absorb_flips_inside_bundles`), made only when a
            // solve needs a later round (most converge in their first).
            bucket_into(
                n,
                pairs
                    .iter()
                    .enumerate()
                    .flat_map(|(k, c)| [(c.i as usize, k as u32), (c.j as usize, k as u32)]),
                &mut scratch.incident_offsets,
                &mut scratch.incident,
                &mut scratch.fill,
            );
        }
        solve_trees(pairs, &inputs, scratch);
        if rounds == 1 {
            constrained_velocities(pairs, force_n, mobility, &mut scratch.velocity);
            scratch.violation.clear();
            for (c, &active) in pairs.iter().zip(&scratch.active) {
                let v = &scratch.velocity;
                let violation = violation_of(c, active, v, &inputs);
                scratch.violation.push(violation);
            }
            infeasible = scratch.violation.iter().filter(|&&v| v > 0.0).count();
        } else {
            infeasible = update_round_violations(pairs, &inputs, infeasible, scratch);
        }
        #[cfg(test)]
        assert_round_matches_a_full_pass(pairs, &inputs, infeasible, scratch);
        if infeasible == 0 {
            converged = true;
            break;
        }
        let progress = infeasible < fewest_infeasible;
        if progress {
            fewest_infeasible = infeasible;
            single_pivots = 0;
        }
        scratch.flipped_pairs.clear();
        let violation = &scratch.violation;
        let active = &scratch.active;
        let infeasible_pairs = || {
            violation
                .iter()
                .enumerate()
                .filter(|(_, v)| **v > 0.0)
                .map(|(k, _)| k as u32)
        };
        // The most infeasible of the open (`held` false) or held pairs, the lowest on a tie.
        let most_infeasible = |held: bool| {
            let (mut most, mut largest) = (None, 0.0);
            for k in infeasible_pairs().filter(|&k| active[k as usize] == held) {
                if violation[k as usize] > largest {
                    (most, largest) = (Some(k), violation[k as usize]);
                }
            }
            most
        };
        match pivoting {
            #[cfg(test)]
            Pivoting::Block => scratch.flipped_pairs.extend(infeasible_pairs()),
            Pivoting::Hybrid if progress => {
                scratch
                    .flipped_pairs
                    .extend(infeasible_pairs().filter(|&k| !active[k as usize]));
                if scratch.flipped_pairs.is_empty() {
                    scratch.openings.clear();
                    scratch
                        .openings
                        .extend(infeasible_pairs().filter(|&k| active[k as usize]));
                    let marks = &mut scratch.particle_marks;
                    let (openings, flipped) = (&mut scratch.openings, &mut scratch.flipped_pairs);
                    open_apart(pairs, violation, n, openings, marks, flipped);
                }
            }
            Pivoting::Hybrid => {
                single_pivots += 1;
                let pivot = if single_pivots <= LARGEST_VIOLATION_PIVOTS {
                    most_infeasible(false).or_else(|| most_infeasible(true))
                } else {
                    infeasible_pairs().next_back()
                };
                scratch.flipped_pairs.extend(pivot);
            }
        }
        for &k in &scratch.flipped_pairs {
            let k = k as usize;
            scratch.active[k] = !scratch.active[k];
        }
        // An open pair has no load: after the first round only the pairs just opened had one.
        if rounds == 1 {
            for (c, &active) in pairs.iter_mut().zip(&scratch.active) {
                if !active {
                    c.load_n = 0.0;
                }
            }
        } else {
            for &k in &scratch.flipped_pairs {
                if !scratch.active[k as usize] {
                    pairs[k as usize].load_n = 0.0;
                }
            }
        }
    }
    scratch.only_flipped = false;
    scratch.converged = converged;
    for c in pairs.iter_mut() {
        c.load_n = c.load_n.max(0.0);
    }
    rounds
}

/// Adds to `flipped` the pairs of `openings` (infeasible held pairs) that share no
/// particle with a more infeasible one added before (the lower index on a tie): the openings of
/// a round after progress with nothing to close ([`solve_exact`]). Pairs that share a particle
/// pass much of a load between them, so opening both at once overshoots; pairs apart do so
/// much less. `marks` marks the particles of the pairs it adds (`n` particles).
fn open_apart(
    pairs: &[ContactPair],
    violation: &[f64],
    n: usize,
    openings: &mut [u32],
    marks: &mut GenerationMarks,
    flipped: &mut Vec<u32>,
) {
    openings.sort_by(|&a, &b| {
        violation[b as usize]
            .total_cmp(&violation[a as usize])
            .then(a.cmp(&b))
    });
    marks.clear_all(n);
    for &k in openings.iter() {
        let c = &pairs[k as usize];
        let (i, j) = (c.i as usize, c.j as usize);
        if !marks.is_marked(i) && !marks.is_marked(j) {
            marks.mark(i);
            marks.mark(j);
            flipped.push(k);
        }
    }
}

/// How far pair `c` is from feasible, as a speed (positive: infeasible): a held (`active`) pair's
/// negative load times its diagonal `2 mu + c_b`, an open pair's approach beyond its gap and the
/// tolerance, at the velocities `velocity`.
#[inline]
fn violation_of(c: &ContactPair, active: bool, velocity: &[DVec3], inputs: &RoundInputs) -> f64 {
    if active {
        -c.load_n * (2.0 * inputs.mobility + c.compliance)
    } else {
        let u = c
            .normal
            .dot(velocity[c.j as usize] - velocity[c.i as usize]);
        -c.gap_m / inputs.dt - inputs.tolerance_m_per_s - u
    }
}

/// What every round of one active-set solve ([`solve_exact_pivoting`]) and every linear solve
/// ([`solve_trees`]) is made for: the forces on the particles (N), the mobility (m/s per N), the
/// step (s) and the speed tolerance (m/s).
#[derive(Clone, Copy, Debug)]
struct RoundInputs<'a> {
    force_n: &'a [DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
}

/// The tests' check of every round: the velocities, violations and infeasible count kept by
/// [`update_round_violations`] are those a full pass over every pair makes, to the bit.
#[cfg(test)]
fn assert_round_matches_a_full_pass(
    pairs: &[ContactPair],
    inputs: &RoundInputs,
    infeasible: usize,
    s: &TreeScratch,
) {
    let mut velocity = Vec::new();
    constrained_velocities(pairs, inputs.force_n, inputs.mobility, &mut velocity);
    assert_eq!(velocity, s.velocity, "kept velocities");
    let violation: Vec<f64> = (0..pairs.len())
        .map(|k| violation_of(&pairs[k], s.active[k], &velocity, inputs))
        .collect();
    assert_eq!(violation, s.violation, "kept violations");
    assert_eq!(
        violation.iter().filter(|&&v| v > 0.0).count(),
        infeasible,
        "kept infeasible count"
    );
}

/// After a later active-set round: the velocities of the particles whose loads may have changed
/// (those of the components solved again, `s.resolved`, and of the pairs just flipped), made
/// again from scratch as [`constrained_velocities`] makes them (the same sums in the same
/// order), then the violations of every pair on those particles. Returns the count of
/// infeasible pairs, from the last round's `infeasible`.
fn update_round_violations(
    pairs: &[ContactPair],
    inputs: &RoundInputs,
    mut infeasible: usize,
    s: &mut TreeScratch,
) -> usize {
    let mobility = inputs.mobility;
    s.changed.clear();
    let flipped_ends = s.flipped_pairs.iter().flat_map(|&k| {
        let c = &pairs[k as usize];
        [c.i, c.j]
    });
    s.particle_marks.clear_all(inputs.force_n.len());
    for p in s.resolved.iter().copied().chain(flipped_ends) {
        if s.particle_marks.mark(p as usize) {
            s.changed.push(p);
        }
    }
    for &p in &s.changed {
        let p = p as usize;
        let mut v = inputs.force_n[p] * mobility;
        for &k in csr_row(&s.incident_offsets, &s.incident, p) {
            let c = &pairs[k as usize];
            let dv = c.normal * (c.load_n * mobility);
            if c.j as usize == p {
                v += dv;
            } else {
                v -= dv;
            }
        }
        s.velocity[p] = v;
    }
    s.pair_marks.clear_all(pairs.len());
    for at in 0..s.changed.len() {
        let p = s.changed[at] as usize;
        for e in s.incident_offsets[p]..s.incident_offsets[p + 1] {
            let k = s.incident[e as usize] as usize;
            if !s.pair_marks.mark(k) {
                continue;
            }
            let violation = violation_of(&pairs[k], s.active[k], &s.velocity, inputs);
            infeasible -= usize::from(s.violation[k] > 0.0);
            infeasible += usize::from(violation > 0.0);
            s.violation[k] = violation;
        }
    }
    infeasible
}

/// The exact loads of compliant pairs, no complementarity: every pair with a finite compliance
/// gets the load with `u_b = t_b - c_b lambda_b` (which may be negative), a pair with an infinite
/// compliance none. Used by the Newton iterations of stiff pair forces
/// ([`super::stiff_pairs`]); the components are solved as in [`solve_exact`] (trees by
/// elimination, loops through their Schur complement, many loops by a sparse factorisation). `velocity` holds the velocities on exit.
pub fn solve_linear(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
    scratch: &mut TreeScratch,
    velocity: &mut Vec<DVec3>,
) {
    scratch.active.clear();
    scratch
        .active
        .extend(pairs.iter().map(|c| c.compliance.is_finite()));
    for c in pairs.iter_mut().filter(|c| !c.compliance.is_finite()) {
        c.load_n = 0.0;
    }
    let inputs = RoundInputs {
        force_n,
        mobility,
        dt,
        tolerance_m_per_s,
    };
    solve_trees(pairs, &inputs, scratch);
    constrained_velocities(pairs, force_n, mobility, velocity);
}

/// One linear solve: every active component gets its exact loads (which may be negative); the
/// sparse factorisation takes the components with [`SPARSE_SOLVE_LOOPS`] loops or more.
fn solve_trees(pairs: &mut [ContactPair], inputs: &RoundInputs, s: &mut TreeScratch) {
    solve_components(pairs, inputs, SPARSE_SOLVE_LOOPS, s);
}

/// [`solve_trees`] with the loop count from which a component goes to the sparse
/// factorisation given (the tests compare both paths on the same components).
///
/// The active pairs that close a loop (found by union-find in pair order) are left out of a
/// spanning forest; their loads `lambda_L` act on the forest as external forces. The forest is
/// solved exactly for the given forces, once more per loop pair with a unit load and no other
/// drive (the columns of the Schur complement `S`, the loop pairs' speed response), and the loop
/// loads follow from the small dense system `S lambda_L = t_L - u_L(0)`. A component with `k`
/// loops costs `k + 2` forest solves: chains and trees one. A component with at least
/// `sparse_solve_loops` loops is solved instead by the sparse factorisation of its pair-space
/// system ([`LoopComponentSolver`]), whose cost grows with its size, not with its loops squared.
fn solve_components(
    pairs: &mut [ContactPair],
    inputs: &RoundInputs,
    sparse_solve_loops: usize,
    s: &mut TreeScratch,
) {
    let RoundInputs {
        force_n,
        mobility,
        dt,
        tolerance_m_per_s,
    } = *inputs;
    let n = force_n.len();
    s.calls += 1;
    if !s.only_flipped {
        s.epoch += 1;
    }
    // A later round has the pairs of the round before, whose structure was built or checked,
    // and its activity differs from that structure's by the pairs it flipped.
    let kept = if s.only_flipped {
        let flipped = std::mem::take(&mut s.flipped_pairs);
        let kept = absorb_flips_inside_bundles(
            pairs,
            n,
            sparse_solve_loops,
            flipped.iter().map(|&k| k as usize),
            s,
        );
        s.flipped_pairs = flipped;
        kept
    } else {
        s.structure_pairs_are(pairs, n, sparse_solve_loops)
            && (s.structure_active == s.active
                || absorb_flips_inside_bundles(pairs, n, sparse_solve_loops, 0..pairs.len(), s))
    };
    if !kept {
        build_structure(pairs, n, sparse_solve_loops, s);
    }
    s.solve_counts.resize(n, 0);
    s.response_b.resize(n, DMat3::ZERO);
    s.response_a.resize(n, DVec3::ZERO);
    s.velocity.resize(n, DVec3::ZERO);
    // Each solve writes alpha and beta before it reads them, and clears the extra forces of its
    // own particles.
    s.extra.resize(n, DVec3::ZERO);
    s.alpha.resize(pairs.len(), 0.0);
    s.beta.resize(pairs.len(), 0.0);
    s.touched_components.clear();
    s.resolved.clear();
    if s.only_flipped {
        for &k in &s.flipped_pairs {
            let c = &pairs[k as usize];
            for p in [c.i, c.j] {
                let component = s.component_of[p as usize];
                if component != u32::MAX {
                    s.touched_components.push(component);
                }
            }
        }
        s.touched_components.sort_unstable();
        s.touched_components.dedup();
    } else {
        s.touched_components.extend(0..s.components.len() as u32);
    }
    for t in 0..s.touched_components.len() {
        let (first, last, component) = s.components[s.touched_components[t] as usize];
        let order = &s.component_order[first as usize..last as usize];
        s.order.clear();
        s.order.extend_from_slice(order);
        for &p in order {
            s.extra[p as usize] = DVec3::ZERO;
        }
        if s.only_flipped {
            s.resolved.extend_from_slice(order);
        }
        let count = &mut s.solve_counts[order[0] as usize];
        *count = count.saturating_add(1);
        if let Ok(slot) = s.many_loops.binary_search(&component) {
            let members = csr_row(&s.sparse_offsets, &s.sparse_members, slot);
            s.loop_solver
                .solve(pairs, members, &s.active, force_n, mobility, dt, s.epoch);
            continue;
        }
        factor(pairs, mobility, s);
        let own: Vec<usize> = csr_row(&s.loop_offsets, &s.loop_pairs, component as usize)
            .iter()
            .map(|&k| k as usize)
            .collect();
        if own.is_empty() {
            substitute(pairs, force_n, dt, false, s);
            continue;
        }
        // Loop loads from the Schur complement.
        let relative_speed = |s: &TreeScratch, c: &ContactPair| {
            c.normal
                .dot(s.velocity[c.j as usize] - s.velocity[c.i as usize])
        };
        let keys: Vec<u64> = own
            .iter()
            .map(|&l| pair_key(pairs[l].i, pairs[l].j))
            .collect();
        // The loop residual t_L - u_L at the loop loads `loads`.
        let residual = |pairs: &mut [ContactPair], s: &mut TreeScratch, loads: &DVector<f64>| {
            for (r, &l) in own.iter().enumerate() {
                apply_load(&pairs[l], loads[r], &mut s.extra);
            }
            substitute(pairs, force_n, dt, false, s);
            for (r, &l) in own.iter().enumerate() {
                apply_load(&pairs[l], -loads[r], &mut s.extra);
            }
            DVector::<f64>::from_iterator(
                own.len(),
                own.iter().zip(loads.iter()).map(|(&l, &load)| {
                    -pairs[l].gap_m / dt - pairs[l].compliance * load - relative_speed(s, &pairs[l])
                }),
            )
        };
        // A factorisation kept from earlier steps (the geometry moves little per step) is
        // refined against the exact residual; it is rebuilt when it stops converging or ages.
        let mut loads =
            DVector::<f64>::from_iterator(own.len(), own.iter().map(|&l| pairs[l].load_n.max(0.0)));
        let mut converged = false;
        if let Some(at) = s.schur_cache.iter().position(|e| e.keys == keys) {
            let mut entry = s.schur_cache.swap_remove(at);
            if entry.uses < SCHUR_MAX_USES {
                entry.uses += 1;
                entry.last_call = s.calls;
                for _ in 0..SCHUR_REFINEMENTS {
                    let r = residual(pairs, s, &loads);
                    if r.amax() <= tolerance_m_per_s {
                        converged = true;
                        break;
                    }
                    loads += entry.cholesky.solve(&r);
                }
            }
            if converged {
                s.schur_cache.push(entry);
            }
        }
        if !converged {
            let k = own.len();
            let mut schur = DMatrix::<f64>::zeros(k, k);
            for (q, &lq) in own.iter().enumerate() {
                apply_load(&pairs[lq], 1.0, &mut s.extra);
                substitute(pairs, force_n, dt, true, s);
                for (r, &lr) in own.iter().enumerate() {
                    schur[(r, q)] = relative_speed(s, &pairs[lr]);
                }
                schur[(q, q)] += pairs[lq].compliance;
                apply_load(&pairs[lq], -1.0, &mut s.extra);
            }
            let chol = factorise(schur);
            loads.fill(0.0);
            let r = residual(pairs, s, &loads);
            loads = chol.solve(&r);
            s.schur_cache.push(SchurEntry {
                keys,
                cholesky: chol,
                uses: 0,
                last_call: s.calls,
            });
        }
        for (r, &l) in own.iter().enumerate() {
            apply_load(&pairs[l], loads[r], &mut s.extra);
        }
        substitute(pairs, force_n, dt, false, s);
        for (r, &l) in own.iter().enumerate() {
            pairs[l].load_n = loads[r];
            apply_load(&pairs[l], -loads[r], &mut s.extra);
        }
    }
    // Forget factorisations no recent call used.
    let calls = s.calls;
    s.schur_cache
        .retain(|e| calls - e.last_call < SCHUR_CACHE_CALLS);
}

/// The structure of one linear solve, which depends only on the pairs and their activity: the
/// spanning forest of the active pairs (union-find in pair order; the pairs that close a loop
/// are left out), its CSR adjacency, the depth-first order of every component, the loop pairs by
/// component, and the members of the components that go to the sparse solve. Kept in `s` with
/// what it was built for, so a solve with the same pairs and activity as the last (most solves
/// late in a run: 55-78 % in 06-C05) skips it.
fn build_structure(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    s: &mut TreeScratch,
) {
    let mut sets = UnionFind::<u32>::new(n);
    s.is_loop.clear();
    s.is_loop.resize(pairs.len(), false);
    for (k, c) in pairs.iter().enumerate() {
        if s.active[k] && !sets.union(c.i, c.j) {
            s.is_loop[k] = true;
        }
    }
    // The root of every particle's component, once (the lookups below are many).
    let root_of = sets.into_labeling();
    // CSR adjacency of the forest.
    let (active, is_loop) = (&s.active, &s.is_loop);
    let in_forest = |k: usize| active[k] && !is_loop[k];
    bucket_into(
        n,
        pairs
            .iter()
            .enumerate()
            .filter(|(k, _)| in_forest(*k))
            .flat_map(|(k, c)| [(c.i as usize, k as u32), (c.j as usize, k as u32)]),
        &mut s.offsets,
        &mut s.entries,
        &mut s.fill,
    );
    // Loop pairs by component (the root of the component's first particle), in pair order.
    bucket_into(
        n,
        pairs
            .iter()
            .enumerate()
            .filter(|(k, _)| is_loop[*k])
            .map(|(k, c)| (root_of[c.i as usize] as usize, k as u32)),
        &mut s.loop_offsets,
        &mut s.loop_pairs,
        &mut s.fill,
    );
    // The components with many loops go to the sparse solve (ascending).
    s.many_loops.clear();
    s.many_loops.extend(
        (0..n)
            .filter(|&r| (s.loop_offsets[r + 1] - s.loop_offsets[r]) as usize >= sparse_solve_loops)
            .map(|r| r as u32),
    );
    // Their members by component, in pair order: the active pairs and the inactive ones
    // between their particles.
    let mut slot_of_root = vec![u32::MAX; n];
    for (slot, &root) in s.many_loops.iter().enumerate() {
        slot_of_root[root as usize] = slot as u32;
    }
    bucket_into(
        s.many_loops.len(),
        pairs.iter().enumerate().filter_map(|(k, c)| {
            let root = root_of[c.i as usize];
            let slot = slot_of_root[root as usize];
            (slot != u32::MAX && (active[k] || root_of[c.j as usize] == root))
                .then_some((slot as usize, k as u32))
        }),
        &mut s.sparse_offsets,
        &mut s.sparse_members,
        &mut s.fill,
    );
    s.sparse_slot_of_pair.clear();
    s.sparse_slot_of_pair.resize(pairs.len(), u32::MAX);
    for slot in 0..s.many_loops.len() {
        for &k in csr_row(&s.sparse_offsets, &s.sparse_members, slot) {
            s.sparse_slot_of_pair[k as usize] = slot as u32;
        }
    }
    s.visited.clear();
    s.visited.resize(n, false);
    s.parent_pair.clear();
    s.parent_pair.resize(n, NO_PARENT);
    s.component_order.clear();
    s.components.clear();
    for (start, &root) in root_of.iter().enumerate() {
        if s.visited[start] || s.offsets[start] == s.offsets[start + 1] {
            continue;
        }
        depth_first_order(pairs, s, start);
        let first = s.component_order.len() as u32;
        s.component_order.extend_from_slice(&s.order);
        s.components
            .push((first, s.component_order.len() as u32, root));
    }
    s.component_of.clear();
    s.component_of.resize(n, u32::MAX);
    for (at, &(first, last, _)) in s.components.iter().enumerate() {
        for &p in &s.component_order[first as usize..last as usize] {
            s.component_of[p as usize] = at as u32;
        }
    }
    s.sparse_particles.clear();
    s.sparse_particles.extend(s.many_loops.iter().map(|&root| {
        s.components
            .iter()
            .find(|&&(_, _, r)| r == root)
            .map_or(0, |&(first, last, _)| last - first)
    }));
    s.structure_keys.clear();
    s.structure_keys
        .extend(pairs.iter().map(|c| pair_key(c.i, c.j)));
    s.structure_active.clone_from(&s.active);
    s.structure_for = Some((n, sparse_solve_loops));
    s.structure_builds += 1;
}

/// Takes into the kept structure, built for these pairs, the changes of activity since it was
/// built that leave it valid, and returns true; returns false, changing nothing, when some change
/// needs a new structure.
///
/// The changes it takes are inside the components on the sparse solve (the bundles): any pair
/// among a bundle's members (its pairs and the open ones between its particles) may close or
/// open, as long as the bundle's held pairs still connect all its particles and leave it
/// `sparse_solve_loops` loops. The particles of every component and the bundles' members, and so
/// their kept factorisations, stay what they were, and the sparse solve reads which pairs are
/// held from the activity itself (the bundle's spanning forest, which only the tree solves read,
/// is left as it was built). This is what most active-set rounds in a bundle change, and a
/// structure rebuilt for each of them (every pair of the step) was 39 % of the time in the bundle
/// phase of a run where the rounds are many.
fn absorb_flips_inside_bundles(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    candidates: impl Iterator<Item = usize>,
    s: &mut TreeScratch,
) -> bool {
    // The bundles with a pair that opened: a bundle whose pairs only closed stays whole with at
    // least its loops, as it was when the structure took it.
    let (mut opened_slots, mut opened): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    for k in candidates {
        if s.active[k] == s.structure_active[k] {
            continue;
        }
        let slot = s.sparse_slot_of_pair[k];
        if slot == u32::MAX {
            return false;
        }
        if !s.active[k] {
            opened.push(k as u32);
            if !opened_slots.contains(&slot) {
                opened_slots.push(slot);
            }
        }
    }
    if opened_slots.is_empty() {
        s.structure_active.clone_from(&s.active);
        return true;
    }
    if s.only_flipped {
        // The bundle stays whole when the ends of every pair that opened are still joined by its
        // held pairs (a path around each opened pair), found by a search from one end that
        // usually stops a few pairs away in a bundle; the incidence lists of the current
        // active-set solve hold these pairs.
        for &k in &opened {
            if !held_path_joins_ends(pairs, k as usize, s) {
                return false;
            }
        }
        for &slot in &opened_slots {
            let slot = slot as usize;
            let members = csr_row(&s.sparse_offsets, &s.sparse_members, slot);
            let held = members.iter().filter(|&&k| s.active[k as usize]).count();
            if held + 1 < s.sparse_particles[slot] as usize + sparse_solve_loops {
                return false;
            }
        }
    } else {
        let mut sets = UnionFind::<u32>::new(n);
        for &slot in &opened_slots {
            let slot = slot as usize;
            let members = csr_row(&s.sparse_offsets, &s.sparse_members, slot);
            let (mut held, mut joins) = (0u32, 0u32);
            for &k in members.iter().filter(|&&k| s.active[k as usize]) {
                let c = &pairs[k as usize];
                held += 1;
                joins += u32::from(sets.union(c.i, c.j));
            }
            // Whole: the held pairs join all the bundle's particles into one set.
            if joins + 1 != s.sparse_particles[slot]
                || ((held - joins) as usize) < sparse_solve_loops
            {
                return false;
            }
        }
    }
    s.structure_active.clone_from(&s.active);
    true
}

/// True when the held pairs of the bundle of pair `k` (an opened one) join its two particles: a
/// breadth-first search over `s.incident` from one end (the held pairs on a bundle's particles
/// are all its members).
fn held_path_joins_ends(pairs: &[ContactPair], k: usize, s: &mut TreeScratch) -> bool {
    let slot = s.sparse_slot_of_pair[k];
    let (from, to) = (pairs[k].i as usize, pairs[k].j as usize);
    s.reach_marks.clear_all(s.incident_offsets.len() - 1);
    s.reach_queue.clear();
    s.reach_queue.push(from as u32);
    s.reach_marks.mark(from);
    let mut at = 0;
    while at < s.reach_queue.len() {
        let p = s.reach_queue[at] as usize;
        at += 1;
        for e in s.incident_offsets[p]..s.incident_offsets[p + 1] {
            let b = s.incident[e as usize] as usize;
            if !s.active[b] || s.sparse_slot_of_pair[b] != slot {
                continue;
            }
            let c = &pairs[b];
            let q = if c.i as usize == p { c.j } else { c.i } as usize;
            if q == to {
                return true;
            }
            if s.reach_marks.mark(q) {
                s.reach_queue.push(q as u32);
            }
        }
    }
    false
}

/// Row `row` of a CSR array built by [`bucket_into`].
fn csr_row<'a>(offsets: &[u32], entries: &'a [u32], row: usize) -> &'a [u32] {
    &entries[offsets[row] as usize..offsets[row + 1] as usize]
}

/// A counting sort into CSR: `offsets` (one more than `buckets`) and `entries` get, bucket by
/// bucket, the values `items` puts in each, in the order it yields them; `fill` is scratch.
pub(super) fn bucket_into<T: Copy + Default>(
    buckets: usize,
    items: impl Iterator<Item = (usize, T)> + Clone,
    offsets: &mut Vec<u32>,
    entries: &mut Vec<T>,
    fill: &mut Vec<u32>,
) {
    offsets.clear();
    offsets.resize(buckets + 1, 0);
    for (bucket, _) in items.clone() {
        offsets[bucket + 1] += 1;
    }
    for b in 0..buckets {
        offsets[b + 1] += offsets[b];
    }
    entries.clear();
    entries.resize(offsets[buckets] as usize, T::default());
    fill.clear();
    fill.extend_from_slice(&offsets[..buckets]);
    for (bucket, value) in items {
        entries[fill[bucket] as usize] = value;
        fill[bucket] += 1;
    }
}

/// A kept factorisation of one component's Schur complement.
#[derive(Clone, Debug)]
struct SchurEntry {
    /// The component's loop pairs.
    keys: Vec<u64>,
    cholesky: Cholesky<f64, Dyn>,
    uses: u32,
    last_call: u64,
}

/// Loops from which a component is solved by the sparse factorisation of its pair-space system
/// ([`LoopComponentSolver`]) instead of its spanning tree and loop Schur complement.
pub(super) const SPARSE_SOLVE_LOOPS: usize = 2;
/// Refinements of a kept factorisation before it is rebuilt.
const SCHUR_REFINEMENTS: usize = 6;
/// Uses of a kept factorisation before it is rebuilt anyway.
const SCHUR_MAX_USES: u32 = 200;
/// Solves a factorisation may go unused before it is forgotten.
const SCHUR_CACHE_CALLS: u64 = 16;

/// Adds the forces of `load` (N) on pair `c` to `extra`.
fn apply_load(c: &ContactPair, load: f64, extra: &mut [DVec3]) {
    extra[c.j as usize] += load * c.normal;
    extra[c.i as usize] -= load * c.normal;
}

/// The Cholesky factor of the symmetric positive (semi-)definite Schur complement; a singular
/// one (a self-stress, e.g. a straight ring) is regularised by 1e-12 of its diagonal, which picks
/// the smallest loads.
fn factorise(mut a: DMatrix<f64>) -> Cholesky<f64, Dyn> {
    let scale = (0..a.nrows())
        .map(|r| a[(r, r)].abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut shift = 0.0;
    loop {
        if let Some(ch) = a.clone().cholesky() {
            return ch;
        }
        let add = if shift == 0.0 {
            1e-12 * scale
        } else {
            shift * 9.0
        };
        for r in 0..a.nrows() {
            a[(r, r)] += add;
        }
        shift += add;
    }
}

/// The depth-first order of the forest component of `root` (its smallest particle), with each
/// particle's parent pair.
fn depth_first_order(pairs: &[ContactPair], s: &mut TreeScratch, root: usize) {
    s.order.clear();
    s.stack.clear();
    s.stack.push(root as u32);
    s.visited[root] = true;
    while let Some(p) = s.stack.pop() {
        s.order.push(p);
        let p = p as usize;
        for e in s.offsets[p]..s.offsets[p + 1] {
            let k = s.entries[e as usize];
            if k == s.parent_pair[p] {
                continue;
            }
            let c = &pairs[k as usize];
            let q = if c.i as usize == p { c.j } else { c.i } as usize;
            s.visited[q] = true;
            s.parent_pair[q] = k;
            s.stack.push(q as u32);
        }
    }
}

/// Leaves up, the geometry only: each particle's mobility `B_p` against a force on it with its
/// subtree held by its bonds, and each bond's `beta = 1 / (n^T B_child n)`.
fn factor(pairs: &[ContactPair], mobility: f64, s: &mut TreeScratch) {
    for idx in (0..s.order.len()).rev() {
        let p = s.order[idx] as usize;
        let mut k_matrix = DMat3::IDENTITY;
        for e in s.offsets[p]..s.offsets[p + 1] {
            let k = s.entries[e as usize] as usize;
            if k as u32 == s.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let beta = 1.0 / (n_pc.dot(s.response_b[child] * n_pc) + pairs[k].compliance);
            s.beta[k] = beta;
            k_matrix += mobility * beta * outer(n_pc);
        }
        s.response_b[p] = k_matrix.inverse() * mobility;
    }
}

/// Leaves up the drive, root down the velocities and loads of the component in `s.order`.
/// `homogeneous`: no forces and no targets, only `s.extra` (a loop pair's unit load).
fn substitute(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    dt: f64,
    homogeneous: bool,
    s: &mut TreeScratch,
) {
    for idx in (0..s.order.len()).rev() {
        let p = s.order[idx] as usize;
        let mut drive = s.extra[p];
        if !homogeneous {
            drive += force_n[p];
        }
        for e in s.offsets[p]..s.offsets[p + 1] {
            let k = s.entries[e as usize] as usize;
            if k as u32 == s.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let target = if homogeneous {
                0.0
            } else {
                -pairs[k].gap_m / dt
            };
            let alpha = (target - n_pc.dot(s.response_a[child])) * s.beta[k];
            s.alpha[k] = alpha;
            drive -= alpha * n_pc;
        }
        // a_p = K^-1 mu drive = B_p drive.
        s.response_a[p] = s.response_b[p] * drive;
    }
    let root = s.order[0] as usize;
    s.velocity[root] = s.response_a[root];
    for idx in 0..s.order.len() {
        let p = s.order[idx] as usize;
        let vp = s.velocity[p];
        for e in s.offsets[p]..s.offsets[p + 1] {
            let k = s.entries[e as usize] as usize;
            if k as u32 == s.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let load = s.alpha[k] + s.beta[k] * n_pc.dot(vp);
            pairs[k].load_n = load;
            s.velocity[child] = s.response_a[child] + s.response_b[child] * (load * n_pc);
        }
    }
}

/// The other particle of pair `c` seen from `parent`, and the normal from parent to it.
fn child_and_normal(c: &ContactPair, parent: usize) -> (usize, DVec3) {
    if c.i as usize == parent {
        (c.j as usize, c.normal)
    } else {
        (c.i as usize, -c.normal)
    }
}

fn outer(n: DVec3) -> DMat3 {
    DMat3::from_cols(n * n.x, n * n.y, n * n.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Pairs between every two of `centres` closer than 1.0001 (unit diameter), at contact.
    fn touching_pairs(centres: &[DVec3]) -> Vec<ContactPair> {
        let mut out = Vec::new();
        for i in 0..centres.len() {
            for j in (i + 1)..centres.len() {
                let r = centres[j] - centres[i];
                if r.length() < 1.0001 {
                    out.push(ContactPair {
                        i: i as u32,
                        j: j as u32,
                        normal: r.normalize(),
                        gap_m: 0.0,
                        load_n: 0.0,
                        compliance: 0.0,
                    });
                }
            }
        }
        out
    }

    /// A vector with components uniform in `[-half_width, half_width)`.
    fn random_vector(rng: &mut Xoshiro256PlusPlus, half_width: f64) -> DVec3 {
        DVec3::new(
            rng.random_range(-half_width..half_width),
            rng.random_range(-half_width..half_width),
            rng.random_range(-half_width..half_width),
        )
    }

    /// Largest violation of the complementarity conditions, in units of the force scale.
    fn kkt_violation(pairs: &[ContactPair], force: &[DVec3], mobility: f64) -> f64 {
        let mut v = Vec::new();
        constrained_velocities(pairs, force, mobility, &mut v);
        pairs
            .iter()
            .map(|c| {
                let u = c.normal.dot(v[c.j as usize] - v[c.i as usize]) / mobility;
                let slack = u.min(0.0).abs(); // u >= 0 (targets are 0 at contact)
                let sign = c.load_n.min(0.0).abs();
                let complementary = (c.load_n * u).abs().sqrt();
                slack.max(sign).max(complementary)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn exact_loads_satisfy_complementarity_on_chains_rings_and_ladders() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        // A chain, a closed hexagon (one loop), a ladder of two touching chains (many loops),
        // and a triangle pulled apart on one side.
        let hexagon: Vec<DVec3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 6.0;
                DVec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let chain: Vec<DVec3> = (0..8).map(|k| DVec3::new(0.0, 0.0, k as f64)).collect();
        let ladder: Vec<DVec3> = (0..10)
            .map(|k| {
                DVec3::new(
                    (k % 2) as f64 * 0.866_025_403_784_438_6,
                    0.0,
                    k as f64 * 0.5,
                )
            })
            .collect();
        let triangle = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 0.866_025_403_784_438_6, 0.0),
        ];
        for centres in [chain, hexagon, ladder, triangle] {
            let base = touching_pairs(&centres);
            for trial in 0..50 {
                let force: Vec<DVec3> = centres
                    .iter()
                    .map(|_| random_vector(&mut rng, 1.0))
                    .collect();
                // Pull everything together on odd trials, so most pairs carry loads.
                let centre = centres.iter().sum::<DVec3>() / centres.len() as f64;
                let force: Vec<DVec3> = force
                    .iter()
                    .zip(&centres)
                    .map(|(f, x)| *f + (trial % 2) as f64 * 3.0 * (centre - *x))
                    .collect();
                let mut pairs = base.clone();
                let mut scratch = TreeScratch::default();
                solve_exact(&mut pairs, &force, 0.5, 1.0, 1e-12, &mut scratch);
                let mut velocity = Vec::new();
                let (sweeps, _) =
                    gauss_seidel(&mut pairs, &force, 0.5, 1.0, 1e-9, 10_000, &mut velocity);
                let violation = kkt_violation(&pairs, &force, 0.5);
                assert!(
                    violation < 1e-6,
                    "{} particles, trial {trial}: KKT violation {violation:e}",
                    centres.len()
                );
                assert!(
                    sweeps <= 3,
                    "the exact loads needed {sweeps} Gauss-Seidel sweeps"
                );
            }
        }
    }

    /// A flat strip of `rows` touching chains of `length` particles, side by side in a
    /// triangular lattice (unit spacing), with `(rows - 1) (2 length - 2)` loops.
    fn strip(rows: usize, length: usize) -> Vec<DVec3> {
        (0..rows * length)
            .map(|k| {
                let (row, column) = (k / length, k % length);
                DVec3::new(
                    column as f64 + 0.5 * (row % 2) as f64,
                    row as f64 * 0.866_025_403_784_438_6,
                    0.0,
                )
            })
            .collect()
    }

    /// The touching pairs of `centres` with random gaps (within 0.01) and compliances (0.05 to
    /// 0.5 of the mobility).
    fn compliant_pairs(
        centres: &[DVec3],
        mobility: f64,
        rng: &mut Xoshiro256PlusPlus,
    ) -> Vec<ContactPair> {
        let mut pairs = touching_pairs(centres);
        for c in &mut pairs {
            c.gap_m = rng.random_range(-0.01..0.01);
            c.compliance = mobility * rng.random_range(0.05..0.5);
        }
        pairs
    }

    /// Tilts every normal by up to 1e-3 (a step's change of geometry) and draws new forces.
    fn next_trial(
        pairs: &mut [ContactPair],
        centres: &[DVec3],
        rng: &mut Xoshiro256PlusPlus,
    ) -> Vec<DVec3> {
        for c in pairs.iter_mut() {
            c.normal = (c.normal + random_vector(rng, 1e-3)).normalize();
        }
        centres.iter().map(|_| random_vector(rng, 1.0)).collect()
    }

    /// The loads of one [`solve_components`] call on a copy of `base` with the given activity
    /// and warm loads (inactive pairs start at 0).
    #[allow(clippy::too_many_arguments)]
    fn component_loads(
        base: &[ContactPair],
        active: &[bool],
        warm: &[f64],
        force: &[DVec3],
        mobility: f64,
        dt: f64,
        sparse_solve_loops: usize,
        scratch: &mut TreeScratch,
    ) -> Vec<f64> {
        let mut pairs = base.to_vec();
        for ((c, load), on) in pairs.iter_mut().zip(warm).zip(active) {
            c.load_n = if *on { *load } else { 0.0 };
        }
        scratch.active = active.to_vec();
        let inputs = RoundInputs {
            force_n: force,
            mobility,
            dt,
            tolerance_m_per_s: 1e-13,
        };
        solve_components(&mut pairs, &inputs, sparse_solve_loops, scratch);
        pairs.iter().map(|c| c.load_n).collect()
    }

    /// The largest difference between two load sets, and the largest load of the first.
    fn largest_difference(a: &[f64], b: &[f64]) -> (f64, f64) {
        let scale = a.iter().fold(0.0f64, |m, l| m.max(l.abs()));
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        (worst, scale)
    }

    #[test]
    fn a_kept_structure_gives_the_loads_of_a_fresh_one() {
        // The same pairs and activity at a moving geometry: the structure is built once and the
        // loads match a solve from scratch, on the Schur path and on the sparse one.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (mobility, dt) = (0.5, 0.1);
        let centres = strip(3, 8);
        let mut base = compliant_pairs(&centres, mobility, &mut rng);
        let active: Vec<bool> = (0..base.len()).map(|k| k % 7 != 3).collect();
        let cold = vec![0.0; base.len()];
        for sparse_solve_loops in [usize::MAX, 1] {
            let mut kept = TreeScratch::default();
            for _trial in 0..6 {
                let force = next_trial(&mut base, &centres, &mut rng);
                let solve = |scratch: &mut TreeScratch| {
                    let (warm, loops) = (&cold, sparse_solve_loops);
                    component_loads(&base, &active, warm, &force, mobility, dt, loops, scratch)
                };
                let fresh = solve(&mut TreeScratch::default());
                let again = solve(&mut kept);
                let (worst, scale) = largest_difference(&fresh, &again);
                assert!(scale > 0.1, "degenerate loads: {scale:e}");
                assert!(worst <= 1e-9 * scale, "{worst:e} of {scale:e}");
            }
            assert_eq!(kept.structure_builds, 1, "the structure was rebuilt");
        }
    }

    #[test]
    fn flips_inside_a_bundle_keep_its_structure_and_give_the_loads_of_a_fresh_one() {
        // A strip of three zipped chains on the sparse solve; pairs between its particles close
        // and then open again one at a time, then held pairs open (what the active-set rounds in
        // a bundle do): the structure is built once and every solve matches one from scratch. A
        // particle cut off from the bundle needs a new structure.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        let (mobility, dt) = (0.5, 0.1);
        let centres = strip(3, 8);
        let base = compliant_pairs(&centres, mobility, &mut rng);
        let force = next_trial(&mut base.clone(), &centres, &mut rng);
        let warm = vec![0.0; base.len()];
        let mut active: Vec<bool> = (0..base.len()).map(|k| k % 7 != 3).collect();
        let toggled: Vec<usize> = (0..base.len()).filter(|k| k % 7 == 3).take(4).collect();
        let sparse = 1;
        let mut kept = TreeScratch::default();
        let check = |active: &[bool], kept: &mut TreeScratch| {
            let fresh = component_loads(
                &base,
                active,
                &warm,
                &force,
                mobility,
                dt,
                sparse,
                &mut TreeScratch::default(),
            );
            let again = component_loads(&base, active, &warm, &force, mobility, dt, sparse, kept);
            let (worst, scale) = largest_difference(&fresh, &again);
            assert!(scale > 0.1, "degenerate loads: {scale:e}");
            assert!(worst <= 1e-9 * scale, "{worst:e} of {scale:e}");
        };
        check(&active, &mut kept);
        for &k in toggled.iter().chain(&toggled) {
            active[k] = !active[k];
            check(&active, &mut kept);
        }
        // Held pairs open, each between particles with two other held pairs left: the strip
        // stays whole.
        let mut opened: Vec<u32> = Vec::new();
        for k in 0..base.len() {
            let c = base[k];
            let held = |p: u32, active: &[bool]| {
                (0..base.len())
                    .filter(|&b| active[b] && (base[b].i == p || base[b].j == p))
                    .count()
            };
            let fresh_ends = !opened.contains(&c.i) && !opened.contains(&c.j);
            if active[k] && fresh_ends && held(c.i, &active) >= 3 && held(c.j, &active) >= 3 {
                active[k] = false;
                opened.extend([c.i, c.j]);
                check(&active, &mut kept);
            }
            if opened.len() == 6 {
                break;
            }
        }
        assert_eq!(opened.len(), 6);
        assert_eq!(
            kept.structure_builds, 1,
            "a flip inside the bundle rebuilt the structure"
        );
        // Every pair of particle 0 opens: it leaves the bundle.
        for (k, c) in base.iter().enumerate() {
            if c.i == 0 {
                active[k] = false;
            }
        }
        check(&active, &mut kept);
        assert_eq!(
            kept.structure_builds, 2,
            "a particle left the bundle in the kept structure"
        );
    }

    #[test]
    fn sparse_loop_solve_matches_the_schur_complement_path() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mobility = 0.5;
        let dt = 0.1;
        for (rows, length) in [(2, 6), (2, 40), (3, 15), (4, 12)] {
            let centres = strip(rows, length);
            let mut base = compliant_pairs(&centres, mobility, &mut rng);
            assert!(
                base.len() + 1 - centres.len() >= SPARSE_SOLVE_LOOPS,
                "the strip has too few loops to test the sparse path"
            );
            // The sparse solver keeps its pattern and symbolic factorisation across the trials
            // (the first builds them, the later ones reuse them at a slightly different geometry).
            let mut kept = TreeScratch::default();
            // A few pairs inactive: the Schur path leaves them out, the sparse one keeps them in
            // its pattern with no load.
            let mut active: Vec<bool> =
                (0..base.len()).map(|_| rng.random::<f64>() > 0.1).collect();
            let mut sparse_loads: Vec<f64> = vec![0.0; base.len()];
            for _trial in 0..10 {
                let force = next_trial(&mut base, &centres, &mut rng);
                // Contacts open and close between the trials.
                let flip = rng.random_range(0..active.len());
                active[flip] = !active[flip];
                let solve = |sparse_solve_loops: usize, scratch: &mut TreeScratch, warm: &[f64]| {
                    let loops = sparse_solve_loops;
                    component_loads(&base, &active, warm, &force, mobility, dt, loops, scratch)
                };
                let schur = solve(usize::MAX, &mut TreeScratch::default(), &sparse_loads);
                let sparse = solve(1, &mut kept, &sparse_loads);
                sparse_loads.clone_from(&sparse);
                let (worst, scale) = largest_difference(&schur, &sparse);
                assert!(scale > 0.1, "the loads are degenerate: {scale:e}");
                assert!(
                    worst <= 1e-9 * scale,
                    "{rows} x {length} strip: loads differ by {worst:e} of {scale:e}"
                );
                // The loads really solve u_b = t_b - c_b lambda_b on every pair.
                let mut pairs = base.clone();
                for (c, load) in pairs.iter_mut().zip(&sparse) {
                    c.load_n = *load;
                }
                let mut v = Vec::new();
                constrained_velocities(&pairs, &force, mobility, &mut v);
                for (c, on) in pairs.iter().zip(&active) {
                    if !on {
                        assert_eq!(c.load_n, 0.0, "an inactive pair carries a load");
                        continue;
                    }
                    let u = c.normal.dot(v[c.j as usize] - v[c.i as usize]);
                    let target = -c.gap_m / dt - c.compliance * c.load_n;
                    assert!((u - target).abs() <= 1e-9 * mobility * scale);
                }
            }
        }
    }

    /// The bundle of `tests/data/cycling-bundle-loads.txt` (a candidate component of 06-C05 and
    /// its warm start, where a run spent thousands of steps in Gauss-Seidel sweeps): its pairs,
    /// the force on each of its particles, the mobility, the step and the speed tolerance.
    fn cycling_bundle() -> (Vec<ContactPair>, Vec<DVec3>, f64, f64, f64) {
        let text = include_str!("../../tests/data/cycling-bundle-loads.txt");
        let (mut pairs, mut force_n) = (Vec::new(), Vec::new());
        let mut scalars = [0.0; 3];
        for line in text.lines().filter(|l| !l.starts_with('#')) {
            let words: Vec<&str> = line.split_whitespace().collect();
            let real = |k: usize| -> f64 { words[k].parse().expect("a number") };
            match words[0] {
                "mobility" => scalars = [real(1), real(3), real(5)],
                "pair" => pairs.push(ContactPair {
                    i: words[1].parse().expect("an index"),
                    j: words[2].parse().expect("an index"),
                    normal: DVec3::new(real(3), real(4), real(5)),
                    gap_m: real(6),
                    load_n: real(7),
                    compliance: real(8),
                }),
                "force" => force_n.push(DVec3::new(real(1), real(2), real(3))),
                other => panic!("unknown line kind {other}"),
            }
        }
        let [mobility, dt, tolerance] = scalars;
        (pairs, force_n, mobility, dt, tolerance)
    }

    #[test]
    fn rounds_of_one_epoch_update_its_first_factorisation_to_the_loads_of_a_fresh_one() {
        use super::super::loop_component::{MAX_NEW_COLUMNS, MAX_UPDATE_PAIRS};
        let (pairs, force_n, mobility, dt, _) = cycling_bundle();
        let members: Vec<u32> = (0..pairs.len() as u32).collect();
        let base: Vec<bool> = pairs.iter().map(|c| c.load_n > 0.0).collect();
        let mut kept = LoopComponentSolver::default();
        let mut loads = pairs.clone();
        kept.solve(&mut loads, &members, &base, &force_n, mobility, dt, 1);
        assert_eq!(kept.factorisations(), 1);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        // MAX_UPDATE_PAIRS distinct pairs, held and open ones, flipped one, then two, ... then
        // all of them from the first activity (as single pivots after a factorisation add one
        // flip per round), then back, and twice more in the other order: every activity is an
        // update in one epoch, the later ones reusing the columns made before.
        let open_pairs = base.iter().filter(|held| !**held).count();
        assert!(open_pairs >= 4, "the fixture has {open_pairs} open pairs");
        let open_wanted = (MAX_UPDATE_PAIRS / 2).min(open_pairs);
        let mut chosen: Vec<usize> = Vec::new();
        while chosen.len() < MAX_UPDATE_PAIRS {
            // Held and open pairs in turn, held ones once the fixture's open pairs are used.
            let b = rng.random_range(0..pairs.len());
            let opened = chosen.iter().filter(|&&c| !base[c]).count();
            let held = opened >= open_wanted || chosen.len().is_multiple_of(2);
            if !chosen.contains(&b) && base[b] == held {
                chosen.push(b);
            }
        }
        let mut counts: Vec<usize> = (1..=MAX_UPDATE_PAIRS).collect();
        counts.extend((1..MAX_UPDATE_PAIRS).rev());
        let mut largest_difference = 0.0f64;
        for (round, &flips) in counts.iter().cycle().take(3 * counts.len()).enumerate() {
            let mut active = base.clone();
            let order: Vec<usize> = if round < counts.len() {
                chosen.clone()
            } else {
                chosen.iter().rev().copied().collect()
            };
            for &b in order.iter().take(flips) {
                active[b] = !active[b];
            }
            kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
            let mut fresh_loads = pairs.clone();
            LoopComponentSolver::default().solve(
                &mut fresh_loads,
                &members,
                &active,
                &force_n,
                mobility,
                dt,
                1,
            );
            let scale = fresh_loads
                .iter()
                .map(|c| c.load_n.abs())
                .fold(0.0, f64::max);
            for (b, (u, f)) in loads.iter().zip(&fresh_loads).enumerate() {
                if !active[b] {
                    assert_eq!(u.load_n, 0.0, "an open pair got a load");
                }
                largest_difference = largest_difference.max((u.load_n - f.load_n).abs() / scale);
            }
        }
        // The activity of the base itself gives its loads back.
        let mut again = pairs.clone();
        kept.solve(&mut again, &members, &base, &force_n, mobility, dt, 1);
        let mut first = pairs.clone();
        LoopComponentSolver::default()
            .solve(&mut first, &members, &base, &force_n, mobility, dt, 1);
        assert!(again.iter().zip(&first).all(|(a, b)| a.load_n == b.load_n));
        assert_eq!(kept.factorisations(), 1, "every round was an update");
        assert!(
            largest_difference < 1e-9,
            "updated loads off the fresh ones by {largest_difference:e} of the largest"
        );
        // Pairs beyond the limit of new columns are factorised anew, and that factorisation is
        // the new base; so are pairs beyond the limit of flips, and a new epoch.
        let mut active = base.clone();
        for b in (0..pairs.len())
            .filter(|b| !chosen.contains(b))
            .take(MAX_NEW_COLUMNS + 1)
        {
            active[b] = !active[b];
        }
        kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
        assert_eq!(kept.factorisations(), 2);
        let rebased = active.clone();
        for a in active.iter_mut().take(MAX_UPDATE_PAIRS + 1) {
            *a = !*a;
        }
        kept.solve(&mut loads, &members, &active, &force_n, mobility, dt, 1);
        assert_eq!(kept.factorisations(), 3);
        kept.solve(&mut loads, &members, &rebased, &force_n, mobility, dt, 2);
        assert_eq!(kept.factorisations(), 4);
    }

    #[test]
    fn a_bundle_solved_on_a_kept_superset_of_its_pairs_gets_the_loads_of_its_own() {
        let (mut pairs, force_n, mobility, dt, _) = cycling_bundle();
        // In pair order, as the candidates of a step are.
        pairs.sort_by_key(|c| pair_key(c.i, c.j));
        let active: Vec<bool> = pairs.iter().map(|c| c.load_n > 0.0).collect();
        let all: Vec<u32> = (0..pairs.len() as u32).collect();
        let mut kept = LoopComponentSolver::default();
        let mut loads = pairs.clone();
        kept.solve(&mut loads, &all, &active, &force_n, mobility, dt, 1);
        // The same bundle with every 40th pair gone from its candidates: solved on the kept
        // set (no new entry), with the loads of a solve of its own pairs.
        let fewer: Vec<u32> = all.iter().copied().filter(|b| b % 40 != 7).collect();
        assert!(fewer.len() + pairs.len() / 8 >= pairs.len());
        for epoch in [2, 3] {
            kept.solve(&mut loads, &fewer, &active, &force_n, mobility, dt, epoch);
            let mut own = pairs.clone();
            LoopComponentSolver::default()
                .solve(&mut own, &fewer, &active, &force_n, mobility, dt, epoch);
            let scale = own.iter().map(|c| c.load_n.abs()).fold(0.0, f64::max);
            for b in fewer.iter().map(|&b| b as usize) {
                assert!(
                    (loads[b].load_n - own[b].load_n).abs() <= 1e-9 * scale,
                    "pair {b}: {:e} against {:e}",
                    loads[b].load_n,
                    own[b].load_n
                );
            }
        }
        assert_eq!(
            kept.entries_built(),
            1,
            "the kept superset served the smaller set"
        );
        // In one epoch, the set less one held pair, then it with two flips (an update), then the
        // whole set with the same flips (three flips from the first call, within the update
        // limit): the pair missing from the first call had no normal there, so the whole set is
        // factorised anew and gets its own loads.
        let mut flipped = active.clone();
        for b in [3, 11] {
            flipped[b] = !flipped[b];
        }
        let missing = (20..pairs.len()).find(|&b| active[b]).expect("a held pair");
        let one_fewer: Vec<u32> = all
            .iter()
            .copied()
            .filter(|&b| b as usize != missing)
            .collect();
        for (members, activity) in [
            (&one_fewer, &active),
            (&one_fewer, &flipped),
            (&all, &flipped),
        ] {
            kept.solve(&mut loads, members, activity, &force_n, mobility, dt, 5);
        }
        let mut own = pairs.clone();
        LoopComponentSolver::default().solve(&mut own, &all, &flipped, &force_n, mobility, dt, 5);
        let scale = own.iter().map(|c| c.load_n.abs()).fold(0.0, f64::max);
        for b in 0..pairs.len() {
            assert!(
                (loads[b].load_n - own[b].load_n).abs() <= 1e-9 * scale,
                "pair {b} after the set grew within an epoch: {:e} against {:e}",
                loads[b].load_n,
                own[b].load_n
            );
        }
        // Far fewer pairs make an entry of their own.
        let half: Vec<u32> = all.iter().copied().filter(|b| b % 2 == 0).collect();
        kept.solve(&mut loads, &half, &active, &force_n, mobility, dt, 6);
        assert_eq!(kept.entries_built(), 2);
    }

    #[test]
    fn single_pivots_end_the_block_pivoting_cycle_of_a_bundle_at_its_exact_loads() {
        let (pairs, force_n, mobility, dt, tolerance) = cycling_bundle();
        assert_eq!((pairs.len(), force_n.len()), (197, 102));
        // Pure block pivoting cycles from this warm start until its rounds run out.
        let mut block = pairs.clone();
        let mut scratch = TreeScratch::default();
        let rounds = solve_exact_pivoting(
            &mut block,
            &force_n,
            mobility,
            dt,
            tolerance,
            Pivoting::Block,
            &mut scratch,
        );
        assert_eq!(rounds, ACTIVE_SET_ROUNDS);
        assert!(scratch.converged_velocities().is_none());
        // The hybrid converges, to loads that satisfy every complementarity condition.
        let mut hybrid = pairs.clone();
        let mut scratch = TreeScratch::default();
        let rounds = solve_exact(&mut hybrid, &force_n, mobility, dt, tolerance, &mut scratch);
        // Closings first, openings of pairs apart and single pivots on the most infeasible pair
        // end it in 5 rounds (7 opening one pair at a time, 13 flipping every infeasible pair
        // after progress; ten block rounds and then the index rule took 27).
        assert!(rounds <= 10, "{rounds} rounds");
        assert!(scratch.converged_velocities().is_some());
        let mut velocity = Vec::new();
        constrained_velocities(&hybrid, &force_n, mobility, &mut velocity);
        let (mut held, mut worst_held, mut worst_open) = (0, 0.0f64, 0.0f64);
        for c in &hybrid {
            assert!(c.load_n >= 0.0);
            let u = c
                .normal
                .dot(velocity[c.j as usize] - velocity[c.i as usize]);
            let target = -c.gap_m / dt;
            if c.load_n > 0.0 {
                held += 1;
                worst_held = worst_held.max((u - target).abs());
            } else {
                worst_open = worst_open.max(target - u);
            }
        }
        assert!(held > 100, "{held} held pairs");
        // Held pairs close at exactly their gap (to rounding of speeds near 1e-3 m/s), open
        // ones no faster than the tolerance allows.
        assert!(
            worst_held < 1e-12,
            "held pair off its gap by {worst_held:e} m/s"
        );
        assert!(
            worst_open <= tolerance,
            "open pair closing too fast by {worst_open:e} m/s"
        );
    }
}
