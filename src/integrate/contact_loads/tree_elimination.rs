//! One linear solve of the contact loads: trees by elimination from their leaves, loops through
//! the Schur complement of their loop-closing pairs (kept between calls), bundles by the sparse
//! factorisation.

use super::csr::csr_row;
use super::problem::{ContactPair, RoundInputs, constrained_velocities};
use super::state::{LoadSolverState, SchurEntry};
use super::structure::{absorb_flips_inside_bundles, build_structure};
use crate::neighbours::pair_key;
use glam::{DMat3, DVec3};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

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
    scratch: &mut LoadSolverState,
    velocity: &mut Vec<DVec3>,
) {
    scratch.round.active.clear();
    scratch
        .round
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
pub(super) fn solve_trees(
    pairs: &mut [ContactPair],
    inputs: &RoundInputs,
    s: &mut LoadSolverState,
) {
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
pub(super) fn solve_components(
    pairs: &mut [ContactPair],
    inputs: &RoundInputs,
    sparse_solve_loops: usize,
    s: &mut LoadSolverState,
) {
    let RoundInputs {
        force_n,
        mobility,
        dt,
        ..
    } = *inputs;
    let n = force_n.len();
    s.calls += 1;
    if !s.round.only_flipped {
        s.epoch += 1;
    }
    keep_or_build_structure(pairs, n, sparse_solve_loops, s);
    s.solve_counts.resize(n, 0);
    s.scratch.response_b.resize(n, DMat3::ZERO);
    s.scratch.response_a.resize(n, DVec3::ZERO);
    s.velocity.resize(n, DVec3::ZERO);
    // Each solve writes alpha and beta before it reads them, and clears the extra forces of its
    // own particles.
    s.scratch.extra.resize(n, DVec3::ZERO);
    s.scratch.alpha.resize(pairs.len(), 0.0);
    s.scratch.beta.resize(pairs.len(), 0.0);
    s.round.resolved.clear();
    select_touched_components(pairs, s);
    for t in 0..s.scratch.touched_components.len() {
        let (first, last, component) =
            s.structure.components[s.scratch.touched_components[t] as usize];
        let order = &s.structure.component_order[first as usize..last as usize];
        s.scratch.order.clear();
        s.scratch.order.extend_from_slice(order);
        for &p in order {
            s.scratch.extra[p as usize] = DVec3::ZERO;
        }
        if s.round.only_flipped {
            s.round.resolved.extend_from_slice(order);
        }
        let count = &mut s.solve_counts[order[0] as usize];
        *count = count.saturating_add(1);
        if let Ok(slot) = s.structure.many_loops.binary_search(&component) {
            let members = csr_row(
                &s.structure.sparse_offsets,
                &s.structure.sparse_members,
                slot,
            );
            s.loop_solver.solve(
                pairs,
                members,
                &s.round.active,
                force_n,
                mobility,
                dt,
                s.epoch,
            );
            continue;
        }
        factor(pairs, mobility, s);
        let own: Vec<usize> = csr_row(
            &s.structure.loop_offsets,
            &s.structure.loop_pairs,
            component as usize,
        )
        .iter()
        .map(|&k| k as usize)
        .collect();
        if own.is_empty() {
            substitute(pairs, force_n, dt, false, s);
            continue;
        }
        solve_loops_by_schur(pairs, &own, inputs, s);
    }
    // Forget factorisations no recent call used.
    let calls = s.calls;
    s.schur_cache
        .retain(|e| calls - e.last_call < SCHUR_CACHE_CALLS);
}

/// Keeps the structure of the last solve when it holds for these pairs and this activity
/// (directly or by absorbing flips inside bundles), and builds a new one otherwise.
fn keep_or_build_structure(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    s: &mut LoadSolverState,
) {
    // A later round has the pairs of the round before, whose structure was built or checked,
    // and its activity differs from that structure's by the pairs it flipped.
    let kept = if s.round.only_flipped {
        let flipped = std::mem::take(&mut s.round.flipped_pairs);
        let kept = absorb_flips_inside_bundles(
            pairs,
            n,
            sparse_solve_loops,
            flipped.iter().map(|&k| k as usize),
            s,
        );
        s.round.flipped_pairs = flipped;
        kept
    } else {
        s.structure_pairs_are(pairs, n, sparse_solve_loops)
            && (s.structure.active == s.round.active
                || absorb_flips_inside_bundles(pairs, n, sparse_solve_loops, 0..pairs.len(), s))
    };
    if !kept {
        build_structure(pairs, n, sparse_solve_loops, s);
    }
}

/// Fills `s.scratch.touched_components` with the components this solve must solve, ascending:
/// every component in a first round, those a flipped pair touches in a later one.
fn select_touched_components(pairs: &[ContactPair], s: &mut LoadSolverState) {
    s.scratch.touched_components.clear();
    if s.round.only_flipped {
        for &k in &s.round.flipped_pairs {
            let c = &pairs[k as usize];
            for p in [c.i, c.j] {
                let component = s.structure.component_of[p as usize];
                if component != u32::MAX {
                    s.scratch.touched_components.push(component);
                }
            }
        }
        s.scratch.touched_components.sort_unstable();
        s.scratch.touched_components.dedup();
    } else {
        s.scratch
            .touched_components
            .extend(0..s.structure.components.len() as u32);
    }
}

/// The loads of one component with loop-closing pairs `own` (its depth-first order and forest
/// factors in `s`): the loop loads from the Schur complement of the loop pairs (a kept
/// factorisation refined against the exact residual while it converges, else a new one), then
/// the tree loads under them.
fn solve_loops_by_schur(
    pairs: &mut [ContactPair],
    own: &[usize],
    inputs: &RoundInputs,
    s: &mut LoadSolverState,
) {
    let RoundInputs {
        force_n,
        dt,
        tolerance_m_per_s,
        ..
    } = *inputs;
    let relative_speed = |s: &LoadSolverState, c: &ContactPair| {
        c.normal
            .dot(s.velocity[c.j as usize] - s.velocity[c.i as usize])
    };
    let keys: Vec<u64> = own
        .iter()
        .map(|&l| pair_key(pairs[l].i, pairs[l].j))
        .collect();
    // The loop residual t_L - u_L at the loop loads `loads`.
    let residual = |pairs: &mut [ContactPair], s: &mut LoadSolverState, loads: &DVector<f64>| {
        for (r, &l) in own.iter().enumerate() {
            apply_load(&pairs[l], loads[r], &mut s.scratch.extra);
        }
        substitute(pairs, force_n, dt, false, s);
        for (r, &l) in own.iter().enumerate() {
            apply_load(&pairs[l], -loads[r], &mut s.scratch.extra);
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
            apply_load(&pairs[lq], 1.0, &mut s.scratch.extra);
            substitute(pairs, force_n, dt, true, s);
            for (r, &lr) in own.iter().enumerate() {
                schur[(r, q)] = relative_speed(s, &pairs[lr]);
            }
            schur[(q, q)] += pairs[lq].compliance;
            apply_load(&pairs[lq], -1.0, &mut s.scratch.extra);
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
        apply_load(&pairs[l], loads[r], &mut s.scratch.extra);
    }
    substitute(pairs, force_n, dt, false, s);
    for (r, &l) in own.iter().enumerate() {
        pairs[l].load_n = loads[r];
        apply_load(&pairs[l], -loads[r], &mut s.scratch.extra);
    }
}

/// Loops from which a component is solved by the sparse factorisation of its pair-space system
/// ([`LoopComponentSolver`]) instead of its spanning tree and loop Schur complement.
pub(crate) const SPARSE_SOLVE_LOOPS: usize = 2;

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

/// Leaves up, the geometry only: each particle's mobility `B_p` against a force on it with its
/// subtree held by its bonds, and each bond's `beta = 1 / (n^T B_child n)`.
fn factor(pairs: &[ContactPair], mobility: f64, s: &mut LoadSolverState) {
    for idx in (0..s.scratch.order.len()).rev() {
        let p = s.scratch.order[idx] as usize;
        let mut k_matrix = DMat3::IDENTITY;
        for e in s.structure.offsets[p]..s.structure.offsets[p + 1] {
            let k = s.structure.entries[e as usize] as usize;
            if k as u32 == s.structure.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let beta = 1.0 / (n_pc.dot(s.scratch.response_b[child] * n_pc) + pairs[k].compliance);
            s.scratch.beta[k] = beta;
            k_matrix += mobility * beta * outer(n_pc);
        }
        s.scratch.response_b[p] = k_matrix.inverse() * mobility;
    }
}

/// Leaves up the drive, root down the velocities and loads of the component in `s.scratch.order`.
/// `homogeneous`: no forces and no targets, only `s.scratch.extra` (a loop pair's unit load).
fn substitute(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    dt: f64,
    homogeneous: bool,
    s: &mut LoadSolverState,
) {
    for idx in (0..s.scratch.order.len()).rev() {
        let p = s.scratch.order[idx] as usize;
        let mut drive = s.scratch.extra[p];
        if !homogeneous {
            drive += force_n[p];
        }
        for e in s.structure.offsets[p]..s.structure.offsets[p + 1] {
            let k = s.structure.entries[e as usize] as usize;
            if k as u32 == s.structure.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let target = if homogeneous {
                0.0
            } else {
                -pairs[k].gap_m / dt
            };
            let alpha = (target - n_pc.dot(s.scratch.response_a[child])) * s.scratch.beta[k];
            s.scratch.alpha[k] = alpha;
            drive -= alpha * n_pc;
        }
        // a_p = K^-1 mu drive = B_p drive.
        s.scratch.response_a[p] = s.scratch.response_b[p] * drive;
    }
    let root = s.scratch.order[0] as usize;
    s.velocity[root] = s.scratch.response_a[root];
    for idx in 0..s.scratch.order.len() {
        let p = s.scratch.order[idx] as usize;
        let vp = s.velocity[p];
        for e in s.structure.offsets[p]..s.structure.offsets[p + 1] {
            let k = s.structure.entries[e as usize] as usize;
            if k as u32 == s.structure.parent_pair[p] {
                continue;
            }
            let (child, n_pc) = child_and_normal(&pairs[k], p);
            let load = s.scratch.alpha[k] + s.scratch.beta[k] * n_pc.dot(vp);
            pairs[k].load_n = load;
            s.velocity[child] =
                s.scratch.response_a[child] + s.scratch.response_b[child] * (load * n_pc);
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
