//! The structure of a linear solve and its updates: built from the pairs and their activity, kept
//! while they stay the same.
//!
//! The structure is the spanning forest of the active pairs (union-find in pair order), its CSR
//! adjacency, the depth-first order of every component with each particle's parent pair, the
//! loop-closing pairs by component, and the bundles (components with at least the sparse
//! threshold of loops) with their members. It depends on nothing numeric, so a kept structure
//! gives the same loads, to the bit, as one built afresh (the tests check both).

use super::csr::{bucket_into, csr_row};
use super::problem::ContactPair;
use super::state::LoadSolverState;
use crate::neighbours::pair_key;
use petgraph::unionfind::UnionFind;

pub(super) const NO_PARENT: u32 = u32::MAX;

impl LoadSolverState {
    /// True when the kept structure ([`build_structure`]) was built for these pairs, in this
    /// order, `n` particles and this sparse threshold, whatever the activity.
    pub(super) fn structure_pairs_are(
        &self,
        pairs: &[ContactPair],
        n: usize,
        sparse_solve_loops: usize,
    ) -> bool {
        self.structure.built_for == Some((n, sparse_solve_loops))
            && self.structure.keys.len() == pairs.len()
            && pairs
                .iter()
                .zip(&self.structure.keys)
                .all(|(c, &key)| pair_key(c.i, c.j) == key)
    }
}

/// The structure of one linear solve, which depends only on the pairs and their activity: the
/// spanning forest of the active pairs (union-find in pair order; the pairs that close a loop
/// are left out), its CSR adjacency, the depth-first order of every component, the loop pairs by
/// component, and the members of the components that go to the sparse solve. Kept in `s` with
/// what it was built for, so a solve with the same pairs and activity as the last (most solves
/// late in a run) skips it.
pub(super) fn build_structure(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    s: &mut LoadSolverState,
) {
    let root_of = build_forest(pairs, n, s);
    sort_out_bundles(pairs, n, sparse_solve_loops, &root_of, s);
    order_components(pairs, n, &root_of, s);
    s.structure.keys.clear();
    s.structure
        .keys
        .extend(pairs.iter().map(|c| pair_key(c.i, c.j)));
    s.structure.active.clone_from(&s.round.active);
    s.structure.built_for = Some((n, sparse_solve_loops));
    s.structure.builds += 1;
}

/// The spanning forest of the active pairs (union-find in pair order; a pair that closes a loop
/// is left out and marked), its CSR adjacency and the loop pairs by component root. Returns the
/// root of every particle's component.
fn build_forest(pairs: &[ContactPair], n: usize, s: &mut LoadSolverState) -> Vec<u32> {
    let mut sets = UnionFind::<u32>::new(n);
    s.structure.is_loop.clear();
    s.structure.is_loop.resize(pairs.len(), false);
    for (k, c) in pairs.iter().enumerate() {
        if s.round.active[k] && !sets.union(c.i, c.j) {
            s.structure.is_loop[k] = true;
        }
    }
    // The root of every particle's component, once (the lookups below are many).
    let root_of = sets.into_labeling();
    // CSR adjacency of the forest.
    let (active, is_loop) = (&s.round.active, &s.structure.is_loop);
    let in_forest = |k: usize| active[k] && !is_loop[k];
    bucket_into(
        n,
        pairs
            .iter()
            .enumerate()
            .filter(|(k, _)| in_forest(*k))
            .flat_map(|(k, c)| [(c.i as usize, k as u32), (c.j as usize, k as u32)]),
        &mut s.structure.offsets,
        &mut s.structure.entries,
        &mut s.scratch.fill,
    );
    // Loop pairs by component (the root of the component's first particle), in pair order.
    bucket_into(
        n,
        pairs
            .iter()
            .enumerate()
            .filter(|(k, _)| is_loop[*k])
            .map(|(k, c)| (root_of[c.i as usize] as usize, k as u32)),
        &mut s.structure.loop_offsets,
        &mut s.structure.loop_pairs,
        &mut s.scratch.fill,
    );
    root_of
}

/// The components with `sparse_solve_loops` loops or more (the bundles), which go to the sparse
/// solve, and their members: the active pairs and the inactive ones between their particles.
fn sort_out_bundles(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    root_of: &[u32],
    s: &mut LoadSolverState,
) {
    let active = &s.round.active;
    // The components with many loops go to the sparse solve (ascending).
    s.structure.many_loops.clear();
    s.structure.many_loops.extend(
        (0..n)
            .filter(|&r| {
                (s.structure.loop_offsets[r + 1] - s.structure.loop_offsets[r]) as usize
                    >= sparse_solve_loops
            })
            .map(|r| r as u32),
    );
    // Their members by component, in pair order: the active pairs and the inactive ones
    // between their particles.
    let mut slot_of_root = vec![u32::MAX; n];
    for (slot, &root) in s.structure.many_loops.iter().enumerate() {
        slot_of_root[root as usize] = slot as u32;
    }
    bucket_into(
        s.structure.many_loops.len(),
        pairs.iter().enumerate().filter_map(|(k, c)| {
            let root = root_of[c.i as usize];
            let slot = slot_of_root[root as usize];
            (slot != u32::MAX && (active[k] || root_of[c.j as usize] == root))
                .then_some((slot as usize, k as u32))
        }),
        &mut s.structure.sparse_offsets,
        &mut s.structure.sparse_members,
        &mut s.scratch.fill,
    );
    s.structure.sparse_slot_of_pair.clear();
    s.structure
        .sparse_slot_of_pair
        .resize(pairs.len(), u32::MAX);
    for slot in 0..s.structure.many_loops.len() {
        for &k in csr_row(
            &s.structure.sparse_offsets,
            &s.structure.sparse_members,
            slot,
        ) {
            s.structure.sparse_slot_of_pair[k as usize] = slot as u32;
        }
    }
}

/// The depth-first order of every component of the forest (each particle's parent pair), the
/// component of every particle, and the particle count of each bundle.
fn order_components(pairs: &[ContactPair], n: usize, root_of: &[u32], s: &mut LoadSolverState) {
    s.scratch.visited.clear();
    s.scratch.visited.resize(n, false);
    s.structure.parent_pair.clear();
    s.structure.parent_pair.resize(n, NO_PARENT);
    s.structure.component_order.clear();
    s.structure.components.clear();
    for (start, &root) in root_of.iter().enumerate() {
        if s.scratch.visited[start] || s.structure.offsets[start] == s.structure.offsets[start + 1]
        {
            continue;
        }
        depth_first_order(pairs, s, start);
        let first = s.structure.component_order.len() as u32;
        s.structure
            .component_order
            .extend_from_slice(&s.scratch.order);
        s.structure
            .components
            .push((first, s.structure.component_order.len() as u32, root));
    }
    s.structure.component_of.clear();
    s.structure.component_of.resize(n, u32::MAX);
    for (at, &(first, last, _)) in s.structure.components.iter().enumerate() {
        for &p in &s.structure.component_order[first as usize..last as usize] {
            s.structure.component_of[p as usize] = at as u32;
        }
    }
    s.structure.sparse_particles.clear();
    s.structure
        .sparse_particles
        .extend(s.structure.many_loops.iter().map(|&root| {
            s.structure
                .components
                .iter()
                .find(|&&(_, _, r)| r == root)
                .map_or(0, |&(first, last, _)| last - first)
        }));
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
/// is left as it was built). This is what most active-set rounds in a bundle change, and
/// rebuilding the structure for each of them (over every pair of the step) would dominate a
/// bundle phase's cost.
pub(super) fn absorb_flips_inside_bundles(
    pairs: &[ContactPair],
    n: usize,
    sparse_solve_loops: usize,
    candidates: impl Iterator<Item = usize>,
    s: &mut LoadSolverState,
) -> bool {
    // The bundles with a pair that opened: a bundle whose pairs only closed stays whole with at
    // least its loops, as it was when the structure took it.
    let (mut opened_slots, mut opened): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    for k in candidates {
        if s.round.active[k] == s.structure.active[k] {
            continue;
        }
        let slot = s.structure.sparse_slot_of_pair[k];
        if slot == u32::MAX {
            return false;
        }
        if !s.round.active[k] {
            opened.push(k as u32);
            if !opened_slots.contains(&slot) {
                opened_slots.push(slot);
            }
        }
    }
    if opened_slots.is_empty() {
        s.structure.active.clone_from(&s.round.active);
        return true;
    }
    if s.round.only_flipped {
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
            let members = csr_row(
                &s.structure.sparse_offsets,
                &s.structure.sparse_members,
                slot,
            );
            let held = members
                .iter()
                .filter(|&&k| s.round.active[k as usize])
                .count();
            if held + 1 < s.structure.sparse_particles[slot] as usize + sparse_solve_loops {
                return false;
            }
        }
    } else {
        let mut sets = UnionFind::<u32>::new(n);
        for &slot in &opened_slots {
            let slot = slot as usize;
            let members = csr_row(
                &s.structure.sparse_offsets,
                &s.structure.sparse_members,
                slot,
            );
            let (mut held, mut joins) = (0u32, 0u32);
            for &k in members.iter().filter(|&&k| s.round.active[k as usize]) {
                let c = &pairs[k as usize];
                held += 1;
                joins += u32::from(sets.union(c.i, c.j));
            }
            // Whole: the held pairs join all the bundle's particles into one set.
            if joins + 1 != s.structure.sparse_particles[slot]
                || ((held - joins) as usize) < sparse_solve_loops
            {
                return false;
            }
        }
    }
    s.structure.active.clone_from(&s.round.active);
    true
}

/// True when the held pairs of the bundle of pair `k` (an opened one) join its two particles: a
/// breadth-first search over `s.round.incident` from one end (the held pairs on a bundle's particles
/// are all its members).
fn held_path_joins_ends(pairs: &[ContactPair], k: usize, s: &mut LoadSolverState) -> bool {
    let slot = s.structure.sparse_slot_of_pair[k];
    let (from, to) = (pairs[k].i as usize, pairs[k].j as usize);
    s.scratch
        .reach_marks
        .clear_all(s.round.incident_offsets.len() - 1);
    s.scratch.reach_queue.clear();
    s.scratch.reach_queue.push(from as u32);
    s.scratch.reach_marks.mark(from);
    let mut at = 0;
    while at < s.scratch.reach_queue.len() {
        let p = s.scratch.reach_queue[at] as usize;
        at += 1;
        for e in s.round.incident_offsets[p]..s.round.incident_offsets[p + 1] {
            let b = s.round.incident[e as usize] as usize;
            if !s.round.active[b] || s.structure.sparse_slot_of_pair[b] != slot {
                continue;
            }
            let c = &pairs[b];
            let q = if c.i as usize == p { c.j } else { c.i } as usize;
            if q == to {
                return true;
            }
            if s.scratch.reach_marks.mark(q) {
                s.scratch.reach_queue.push(q as u32);
            }
        }
    }
    false
}

/// The depth-first order of the forest component of `root` (its smallest particle), with each
/// particle's parent pair.
pub(super) fn depth_first_order(pairs: &[ContactPair], s: &mut LoadSolverState, root: usize) {
    s.scratch.order.clear();
    s.scratch.stack.clear();
    s.scratch.stack.push(root as u32);
    s.scratch.visited[root] = true;
    while let Some(p) = s.scratch.stack.pop() {
        s.scratch.order.push(p);
        let p = p as usize;
        for e in s.structure.offsets[p]..s.structure.offsets[p + 1] {
            let k = s.structure.entries[e as usize];
            if k == s.structure.parent_pair[p] {
                continue;
            }
            let c = &pairs[k as usize];
            let q = if c.i as usize == p { c.j } else { c.i } as usize;
            s.scratch.visited[q] = true;
            s.structure.parent_pair[q] = k;
            s.scratch.stack.push(q as u32);
        }
    }
}
