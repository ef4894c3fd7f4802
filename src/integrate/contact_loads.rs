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
//!   Components with loops (a chain closed through the periodic boundary, zipped chains) are
//!   solved by a dense Cholesky factorisation of their (small) system.
//! * [`gauss_seidel`]: projected Gauss-Seidel, over-relaxed, warm-started from the loads given. It
//!   confirms the exact solution (one sweep) and finishes whatever the active-set rounds left.
//!
//! Units: N for loads, m/s for velocities, kg/s for friction.

use glam::{DMat3, DVec3};
use nalgebra::{DMatrix, DVector};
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
}

/// Over-relaxation factor of the Gauss-Seidel sweeps.
const OVER_RELAXATION: f64 = 1.6;
/// Most active-set rounds before the Gauss-Seidel sweeps take over.
const ACTIVE_SET_ROUNDS: usize = 20;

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
    let diagonal = 2.0 * mobility;
    let mut sweeps = 0;
    let mut largest_change = 0.0;
    while sweeps < max_sweeps {
        sweeps += 1;
        largest_change = 0.0f64;
        for c in pairs.iter_mut() {
            let (i, j) = (c.i as usize, c.j as usize);
            let u = c.normal.dot(velocity[j] - velocity[i]);
            let violation = -c.gap_m / dt - u;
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

/// Scratch space of [`solve_exact`], kept between calls.
#[derive(Clone, Debug, Default)]
pub struct TreeScratch {
    active: Vec<bool>,
    /// CSR adjacency of the active graph: offsets per particle, then (pair index) entries.
    offsets: Vec<u32>,
    entries: Vec<u32>,
    cyclic_root: Vec<bool>,
    visited: Vec<bool>,
    order: Vec<u32>,
    parent_pair: Vec<u32>,
    stack: Vec<u32>,
    response_a: Vec<DVec3>,
    response_b: Vec<DMat3>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    velocity: Vec<DVec3>,
}

const NO_PARENT: u32 = u32::MAX;

/// The active-set method with exact solves of every active component. On exit the loads are
/// exact unless the rounds ran out (then [`gauss_seidel`] finishes). `tolerance` is the
/// speed (m/s) by which a constraint may be violated before its pair is activated. Returns the
/// active-set rounds used.
pub fn solve_exact(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
    scratch: &mut TreeScratch,
) -> usize {
    let n = force_n.len();
    scratch.active.clear();
    scratch.active.extend(pairs.iter().map(|c| c.load_n > 0.0));
    let mut rounds = 0;
    while rounds < ACTIVE_SET_ROUNDS {
        rounds += 1;
        solve_trees(pairs, force_n, mobility, dt, scratch, n);
        constrained_velocities(pairs, force_n, mobility, &mut scratch.velocity);
        let mut changed = false;
        for (k, c) in pairs.iter().enumerate() {
            if scratch.active[k] {
                if c.load_n < 0.0 {
                    scratch.active[k] = false;
                    changed = true;
                }
            } else {
                let u = c
                    .normal
                    .dot(scratch.velocity[c.j as usize] - scratch.velocity[c.i as usize]);
                if u < -c.gap_m / dt - tolerance_m_per_s {
                    scratch.active[k] = true;
                    changed = true;
                }
            }
        }
        for (k, c) in pairs.iter_mut().enumerate() {
            if !scratch.active[k] {
                c.load_n = 0.0;
            }
        }
        if !changed {
            break;
        }
    }
    for c in pairs.iter_mut() {
        c.load_n = c.load_n.max(0.0);
    }
    rounds
}

/// One linear solve: every active component gets its exact loads (which may be negative).
fn solve_trees(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    s: &mut TreeScratch,
    n: usize,
) {
    // Components and their loops.
    let mut sets = UnionFind::<u32>::new(n);
    s.cyclic_root.clear();
    s.cyclic_root.resize(n, false);
    let mut closes_loop = Vec::new();
    for (k, c) in pairs.iter().enumerate() {
        if s.active[k] && !sets.union(c.i, c.j) {
            closes_loop.push(c.i);
        }
    }
    for p in closes_loop {
        let root = sets.find(p) as usize;
        s.cyclic_root[root] = true;
    }
    // CSR adjacency of the active pairs.
    s.offsets.clear();
    s.offsets.resize(n + 1, 0);
    for (k, c) in pairs.iter().enumerate() {
        if s.active[k] {
            s.offsets[c.i as usize + 1] += 1;
            s.offsets[c.j as usize + 1] += 1;
        }
    }
    for p in 0..n {
        s.offsets[p + 1] += s.offsets[p];
    }
    s.entries.clear();
    s.entries.resize(s.offsets[n] as usize, 0);
    let mut fill: Vec<u32> = s.offsets[..n].to_vec();
    for (k, c) in pairs.iter().enumerate() {
        if s.active[k] {
            for p in [c.i as usize, c.j as usize] {
                s.entries[fill[p] as usize] = k as u32;
                fill[p] += 1;
            }
        }
    }
    s.visited.clear();
    s.visited.resize(n, false);
    s.parent_pair.clear();
    s.parent_pair.resize(n, NO_PARENT);
    s.response_a.resize(n, DVec3::ZERO);
    s.response_b.resize(n, DMat3::ZERO);
    s.alpha.clear();
    s.alpha.resize(pairs.len(), 0.0);
    s.beta.clear();
    s.beta.resize(pairs.len(), 0.0);
    solve_components_with_loops(pairs, force_n, mobility, dt, s, &sets);
    for root in 0..n {
        if s.visited[root]
            || s.offsets[root] == s.offsets[root + 1]
            || s.cyclic_root[sets.find(root as u32) as usize]
        {
            continue;
        }
        // Depth-first order from the root (the smallest index of the component).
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
        // Leaves up: each particle's response to a force on it.
        for idx in (0..s.order.len()).rev() {
            let p = s.order[idx] as usize;
            let mut k_matrix = DMat3::IDENTITY;
            let mut drive = force_n[p];
            for e in s.offsets[p]..s.offsets[p + 1] {
                let k = s.entries[e as usize] as usize;
                if k as u32 == s.parent_pair[p] {
                    continue;
                }
                let (child, n_pc) = child_and_normal(&pairs[k], p);
                let w = n_pc.dot(s.response_b[child] * n_pc);
                let target = -pairs[k].gap_m / dt;
                let alpha = (target - n_pc.dot(s.response_a[child])) / w;
                let beta = 1.0 / w;
                s.alpha[k] = alpha;
                s.beta[k] = beta;
                k_matrix += mobility * beta * outer(n_pc);
                drive -= alpha * n_pc;
            }
            let inverse = k_matrix.inverse();
            s.response_a[p] = inverse * (mobility * drive);
            s.response_b[p] = inverse * mobility;
        }
        // Root down: velocities and loads.
        s.velocity.resize(n, DVec3::ZERO);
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

/// The active components with loops (rare: a chain closed on itself through the periodic
/// boundary, or chains zipped side by side), each by a dense Cholesky solve of
/// `A lambda = t - J mu F` with `A = J mu J^T`. A component whose `A` is singular (a self-stress,
/// e.g. a straight ring) is regularised by 1e-12 of its diagonal, which picks the smallest loads.
fn solve_components_with_loops(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    s: &TreeScratch,
    sets: &UnionFind<u32>,
) {
    let mut members: Vec<(u32, u32)> = pairs
        .iter()
        .enumerate()
        .filter(|(k, c)| s.active[*k] && s.cyclic_root[sets.find(c.i) as usize])
        .map(|(k, c)| (sets.find(c.i), k as u32))
        .collect();
    if members.is_empty() {
        return;
    }
    members.sort_unstable();
    for component in members.chunk_by(|a, b| a.0 == b.0) {
        let index: Vec<usize> = component.iter().map(|(_, k)| *k as usize).collect();
        let m = index.len();
        let mut a = DMatrix::<f64>::zeros(m, m);
        let mut b = DVector::<f64>::zeros(m);
        for (r, &kr) in index.iter().enumerate() {
            let cr = &pairs[kr];
            b[r] = -cr.gap_m / dt
                - mobility
                    * cr.normal
                        .dot(force_n[cr.j as usize] - force_n[cr.i as usize]);
            for (q, &kq) in index.iter().enumerate() {
                let cq = &pairs[kq];
                // Sum over the particles the two pairs share of mu s_pr s_pq n_r . n_q.
                let mut entry = 0.0;
                for (p, sign_r) in [(cr.i, -1.0), (cr.j, 1.0)] {
                    for (pq, sign_q) in [(cq.i, -1.0), (cq.j, 1.0)] {
                        if p == pq {
                            entry += sign_r * sign_q;
                        }
                    }
                }
                if entry != 0.0 {
                    a[(r, q)] = mobility * entry * cr.normal.dot(cq.normal);
                }
            }
        }
        let solution = match a.clone().cholesky() {
            Some(ch) => ch.solve(&b),
            None => {
                let scale = 1e-12 * 2.0 * mobility;
                for r in 0..m {
                    a[(r, r)] += scale;
                }
                match a.cholesky() {
                    Some(ch) => ch.solve(&b),
                    None => continue,
                }
            }
        };
        for (r, &k) in index.iter().enumerate() {
            pairs[k].load_n = solution[r];
        }
    }
}
