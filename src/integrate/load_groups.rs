//! The hard-sphere contact loads of independent groups of pairs, solved on several threads.
//!
//! Two candidate pairs influence each other's loads only through a chain of candidate pairs that
//! share particles: a pair's load enters the velocities of its two particles, and through them
//! the constraints of the pairs on those particles, nothing else. So the connected components of
//! the candidate graph (every pair that may touch within the step, held or open) are independent
//! linear complementarity problems: a pair that opens or closes changes only the active graph
//! inside its own candidate component, and [`solve_exact`] gives each loads that meet its
//! conditions whether it is solved alone or with the others. They are not always the same loads:
//! the pivoting rule counts the infeasible pairs of the whole part, so the other components of a
//! part can change the rounds a component goes through and which of the active sets within the
//! speed tolerance it ends on (a thread count picks one realisation).
//!
//! The components are dealt to as many parts as the simulation has threads; each part is solved by
//! [`solve_exact`] with a scratch of its own (its kept structure, Schur complements and sparse
//! factorisations), the parts concurrently on the simulation's [`Workers`]. One thread is the
//! serial solve itself, with no deal and no copy.
//!
//! The deal is deterministic: it depends on the pairs, their warm loads and the last deal only,
//! never on timing, so the same seed and thread count reproduce a run. It balances an estimated
//! cost: that of one solve of each held component inside a candidate component, from its
//! particles and loops ([`held_component_cost`]), times its mean solves per deal since the last
//! rebalance (the active-set rounds after the first solve again only the components a flipped
//! pair touches, and these are mostly the bundles, so weighing one solve alone leaves the parts
//! unbalanced). It is sticky, because a component that moves
//! leaves its kept factorisations behind: a component stays in the part its lowest particle was
//! in, new ones go to the cheapest part, and only every [`REBALANCE_DEALS`] deals, when the
//! parts' costs differ by more than [`IMBALANCE`] of the total, do components move.
//!
//! Units: N for loads, m/s for velocities, kg/s for friction.

use super::contact_loads::{ContactPair, LoadSolverState, SPARSE_SOLVE_LOOPS, solve_exact};
use crate::neighbours::pair_key;
use crate::workers::Workers;
use glam::DVec3;
use petgraph::unionfind::UnionFind;

/// The parts' estimated costs may differ by this fraction of the total before a component moves.
const IMBALANCE: f64 = 0.1;
/// Components move between parts only every this many deals (about 50 steps), on their mean
/// solves per deal over that window: a bundle's solves per step jump between one and several, so
/// moving on each deal's costs would move a component on most deals and throw away its kept
/// factorisations each time.
const REBALANCE_DEALS: usize = 64;
/// The estimated cost of a candidate pair's flip checks, in tenths of a tree particle's solve.
const PAIR_COST: usize = 1;
/// No part yet (a particle outside every candidate component at the last deal).
const NO_PART: u8 = u8::MAX;

/// One part: its pairs (copies, in pair order), where they came from, and its solver state.
#[derive(Clone, Debug, Default)]
struct Part {
    /// Copies of its pairs, made by its own thread at each solve.
    pairs: Vec<ContactPair>,
    /// Index of each of `pairs` in the full list (made at each new deal).
    origin: Vec<u32>,
    tree: LoadSolverState,
    converged: bool,
    /// The loads of `pairs` after the part's solve.
    loads: Vec<f64>,
}

/// A candidate component at a deal.
#[derive(Clone, Copy, Debug)]
struct Component {
    /// Its lowest particle (its identity from one deal to the next).
    lowest: u32,
    cost: usize,
    part: u8,
}

/// The grouped solver: the parts, their threads and the last deal.
#[derive(Clone, Debug)]
pub struct LoadGroups {
    parts: Vec<Part>,
    workers: Workers,
    /// The part of every particle's candidate component at the last deal.
    last_part: Vec<u8>,
    /// The part of every candidate component's union-find root at this deal.
    part_of_root: Vec<u8>,
    components: Vec<Component>,
    /// Deals since components last moved between parts.
    deals_since_rebalance: usize,
    /// The pairs of the last assignment (keys, in pair order) and the part of each.
    dealt_keys: Vec<u64>,
    pair_part: Vec<u8>,
}

impl LoadGroups {
    /// A solver with a part per thread of `workers` (at most 255).
    pub fn new(workers: Workers) -> Self {
        let parts = workers.threads().min(usize::from(NO_PART));
        Self {
            parts: vec![Part::default(); parts],
            workers,
            last_part: Vec::new(),
            part_of_root: Vec::new(),
            components: Vec::new(),
            deals_since_rebalance: 0,
            dealt_keys: Vec::new(),
            pair_part: Vec::new(),
        }
    }

    /// The active-set loads of `pairs` ([`solve_exact`] on every part). Returns true when every
    /// part converged; `velocity` then holds the constrained velocities of the exact loads. False:
    /// some part ran out of active-set rounds and the loads need [`super::contact_loads::gauss_seidel`].
    pub fn solve_exact(
        &mut self,
        pairs: &mut [ContactPair],
        force_n: &[DVec3],
        mobility: f64,
        dt: f64,
        tolerance_m_per_s: f64,
        velocity: &mut Vec<DVec3>,
    ) -> bool {
        if self.parts.len() == 1 {
            let tree = &mut self.parts[0].tree;
            solve_exact(pairs, force_n, mobility, dt, tolerance_m_per_s, tree);
            return match tree.converged_velocities() {
                Some(v) => {
                    velocity.clear();
                    velocity.extend_from_slice(v);
                    true
                }
                None => false,
            };
        }
        let n = force_n.len();
        self.deal(pairs, n);
        let all: &[ContactPair] = pairs;
        let solve_part = |part: &mut Part| {
            part.pairs.clear();
            part.pairs
                .extend(part.origin.iter().map(|&k| all[k as usize]));
            part.converged = if part.pairs.is_empty() {
                true
            } else {
                let p = &mut part.pairs;
                solve_exact(p, force_n, mobility, dt, tolerance_m_per_s, &mut part.tree);
                part.tree.converged_velocities().is_some()
            };
            // The loads alone, on the part's thread: the calling thread then reads 8 bytes per
            // pair from the other threads' caches, not the 56 of a pair.
            part.loads.clear();
            part.loads.extend(part.pairs.iter().map(|c| c.load_n));
        };
        self.workers.for_each(&mut self.parts, &solve_part);
        let mut converged = true;
        for part in &self.parts {
            for (&load, &k) in part.loads.iter().zip(&part.origin) {
                pairs[k as usize].load_n = load;
            }
            converged &= part.converged;
        }
        if converged {
            // A particle's pairs are all in its candidate component, so the part that solved
            // them made its velocity with the same sums in the same order as a pass over every
            // pair would ([`super::contact_loads::constrained_velocities`]); one without pairs
            // moves with its force. (A part without pairs solved nothing, and no particle is
            // in it.)
            let by_part: Vec<&[DVec3]> = self
                .parts
                .iter()
                .map(|part| part.tree.converged_velocities().unwrap_or_default())
                .collect();
            velocity.clear();
            velocity.extend((0..n).map(|p| match self.last_part[p] {
                NO_PART => force_n[p] * mobility,
                at => by_part[usize::from(at)][p],
            }));
        }
        converged
    }

    /// Deals the candidate components of `pairs` (on `n` particles) to the parts: each part's
    /// `origin` lists the pairs it solves, which it copies itself on its thread. The same
    /// candidate pairs as at the last deal keep their parts unless it is time to rebalance.
    fn deal(&mut self, pairs: &[ContactPair], n: usize) {
        self.deals_since_rebalance += 1;
        let rebalance = self.deals_since_rebalance >= REBALANCE_DEALS;
        let same_pairs = self.dealt_keys.len() == pairs.len()
            && self.last_part.len() == n
            && pairs
                .iter()
                .zip(&self.dealt_keys)
                .all(|(c, &key)| pair_key(c.i, c.j) == key);
        if rebalance || !same_pairs {
            self.assign(pairs, n, rebalance);
            self.dealt_keys.clear();
            self.dealt_keys
                .extend(pairs.iter().map(|c| pair_key(c.i, c.j)));
            for part in &mut self.parts {
                part.origin.clear();
            }
            for (k, &at) in self.pair_part.iter().enumerate() {
                self.parts[usize::from(at)].origin.push(k as u32);
            }
        }
        if rebalance {
            self.deals_since_rebalance = 0;
            for part in &mut self.parts {
                part.tree.reset_solve_counts();
            }
        }
    }

    /// The part of every pair (`pair_part`) and of every particle (`last_part`): the candidate
    /// components with their estimated costs, balanced (components move only on a `rebalance`).
    fn assign(&mut self, pairs: &[ContactPair], n: usize, rebalance: bool) {
        let parts = self.parts.len();
        if self.last_part.len() != n {
            self.last_part.clear();
            self.last_part.resize(n, NO_PART);
        }
        // Candidate components, and the held components inside them with their loops.
        let mut candidates = UnionFind::<u32>::new(n);
        let mut held = UnionFind::<u32>::new(n);
        let mut is_held = vec![false; n];
        let mut loop_pairs = Vec::new();
        for c in pairs {
            candidates.union(c.i, c.j);
            if c.load_n > 0.0 {
                is_held[c.i as usize] = true;
                is_held[c.j as usize] = true;
                if !held.union(c.i, c.j) {
                    loop_pairs.push(c.i);
                }
            }
        }
        let mut held_particles = vec![0usize; n];
        // Each held component's solves per deal since the last rebalance (counted by its lowest
        // particle, the root of its depth-first order), in tenths, at least one solve.
        let mut held_solves = vec![0usize; n];
        let window = self.deals_since_rebalance.max(1);
        for p in (0..n).filter(|&p| is_held[p]) {
            let root = held.find(p as u32) as usize;
            if held_particles[root] == 0 {
                let solves: usize = self
                    .parts
                    .iter()
                    .map(|part| usize::from(part.tree.solve_count(p)))
                    .sum();
                held_solves[root] = (10 * solves / window).max(10);
            }
            held_particles[root] += 1;
        }
        let mut held_loops = vec![0usize; n];
        for &p in &loop_pairs {
            held_loops[held.find(p) as usize] += 1;
        }
        // Cost by candidate root: its held components, and a unit per pair (its flip checks).
        let mut cost = vec![0usize; n];
        let mut lowest = vec![u32::MAX; n];
        for c in pairs {
            let root = candidates.find(c.i) as usize;
            cost[root] += PAIR_COST;
            lowest[root] = lowest[root].min(c.i);
        }
        for r in (0..n).filter(|&r| held_particles[r] > 0) {
            cost[candidates.find(r as u32) as usize] +=
                held_solves[r] * held_component_cost(held_particles[r], held_loops[r]) / 10;
        }
        self.components.clear();
        self.components
            .extend((0..n).filter(|&r| cost[r] > 0).map(|r| Component {
                lowest: lowest[r],
                cost: cost[r],
                part: self.last_part[lowest[r] as usize],
            }));
        balance(&mut self.components, parts, rebalance);
        // Every particle's part, through its component's root.
        self.part_of_root.clear();
        self.part_of_root.resize(n, NO_PART);
        for c in &self.components {
            self.part_of_root[candidates.find(c.lowest) as usize] = c.part;
        }
        self.last_part.fill(NO_PART);
        self.pair_part.clear();
        for c in pairs {
            let at = self.part_of_root[candidates.find(c.i) as usize];
            self.last_part[c.i as usize] = at;
            self.last_part[c.j as usize] = at;
            self.pair_part.push(at);
        }
    }
}

/// The estimated cost of solving a held component of `particles` particles with `loops`
/// loop-closing pairs, in tenths of the cost of a particle of a tree: a Schur complement costs
/// about 2.5 tree particles per particle, the sparse factorisation about `p + 3 l` tree
/// particles (fitted to measured first-round solve times: `docs/speed-and-accuracy.md`).
fn held_component_cost(particles: usize, loops: usize) -> usize {
    match loops {
        0 => 10 * particles,
        l if l < SPARSE_SOLVE_LOOPS => 25 * particles,
        l => 10 * particles + 30 * l,
    }
}

/// Gives every component a part: components without one (new, or from a larger part count) go,
/// largest first, to the cheapest part; then, when `rebalance` is set, while the dearest and the
/// cheapest part differ by more than [`IMBALANCE`] of the total, the component of the dearest
/// part that best evens the two moves to the cheapest. Ties go to the lower part and the lower
/// particle.
fn balance(components: &mut [Component], parts: usize, rebalance: bool) {
    let mut load = vec![0usize; parts];
    for c in components.iter().filter(|c| usize::from(c.part) < parts) {
        load[usize::from(c.part)] += c.cost;
    }
    let cheapest = |load: &[usize]| (0..parts).min_by_key(|&k| (load[k], k)).unwrap_or(0);
    let mut unplaced: Vec<usize> = (0..components.len())
        .filter(|&k| usize::from(components[k].part) >= parts)
        .collect();
    unplaced.sort_by_key(|&k| (std::cmp::Reverse(components[k].cost), components[k].lowest));
    for k in unplaced {
        let to = cheapest(&load);
        components[k].part = to as u8;
        load[to] += components[k].cost;
    }
    let total: usize = load.iter().sum();
    let rounds = if rebalance { components.len() } else { 0 };
    for _ in 0..rounds {
        let to = cheapest(&load);
        let from = (0..parts)
            .max_by_key(|&k| (load[k], parts - k))
            .unwrap_or(0);
        let gap = load[from] - load[to];
        if (gap as f64) <= IMBALANCE * total as f64 {
            return;
        }
        // Moving a cost w changes the gap to |gap - 2w|; only w < gap narrows it.
        let best = (0..components.len())
            .filter(|&k| usize::from(components[k].part) == from && components[k].cost < gap)
            .min_by_key(|&k| (gap.abs_diff(2 * components[k].cost), components[k].lowest));
        let Some(k) = best else { return };
        components[k].part = to as u8;
        load[from] -= components[k].cost;
        load[to] += components[k].cost;
    }
}

// Checkpoints: the last deal between threads, the solve counts that steer the next one (with
// one thread there is no deal), and each part's kept solver state with its factorisations
// ([`LoadSolverState`]'s `SavedState`).
impl LoadGroups {
    /// Whether a part holds a kept factorisation (the next solve's bits depend on it).
    pub fn keeps_factorisations(&self) -> bool {
        self.parts.iter().any(|p| p.tree.keeps_factorisations())
    }
}

impl crate::checkpoint::SavedState for LoadGroups {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.usize(self.parts.len());
        for part in &self.parts {
            w.u32s(&part.origin);
            let counts: Vec<u32> = part.tree.solve_counts().iter().map(|&c| c.into()).collect();
            w.u32s(&counts);
            crate::checkpoint::SavedState::save_state(&part.tree, w)?;
        }
        w.bytes(&self.last_part);
        w.usize(self.deals_since_rebalance);
        w.u64s(&self.dealt_keys);
        w.bytes(&self.pair_part);
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        let parts = r.usize()?;
        if parts != self.parts.len() {
            return Err(crate::checkpoint::StateError::Corrupt(format!(
                "the load solve has {parts} parts, the run {}",
                self.parts.len()
            )));
        }
        for part in &mut self.parts {
            part.origin = r.u32s()?;
            let counts = r.u32s()?;
            let counts = counts
                .into_iter()
                .map(|c| u16::try_from(c).unwrap_or(u16::MAX))
                .collect();
            part.tree.set_solve_counts(counts);
            crate::checkpoint::SavedState::load_state(&mut part.tree, r)?;
        }
        self.last_part = r.bytes()?.to_vec();
        self.deals_since_rebalance = r.usize()?;
        self.dealt_keys = r.u64s()?;
        self.pair_part = r.bytes()?.to_vec();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::contact_loads::constrained_velocities;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Separate structures of unit spheres: chains, a ring (one loop) and a triangular strip
    /// (many loops: the sparse solve), 3 apart; every pair closer than 1.2 is a candidate with
    /// its gap, and the touching ones start held.
    fn scene(rng: &mut Xoshiro256PlusPlus) -> (Vec<DVec3>, Vec<ContactPair>) {
        let mut centres = Vec::new();
        let mut place = |offset: DVec3, shape: &[DVec3]| {
            centres.extend(shape.iter().map(|c| *c + offset));
        };
        let chain: Vec<DVec3> = (0..9).map(|k| DVec3::new(0.0, 0.0, k as f64)).collect();
        let ring: Vec<DVec3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 6.0;
                DVec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let strip: Vec<DVec3> = (0..30)
            .map(|k| {
                let (row, column) = (k / 10, k % 10);
                DVec3::new(
                    column as f64 + 0.5 * (row % 2) as f64,
                    row as f64 * 0.866_025_403_784_438_6,
                    0.0,
                )
            })
            .collect();
        place(DVec3::ZERO, &chain);
        place(DVec3::new(4.0, 0.0, 0.0), &ring);
        place(DVec3::new(0.0, 5.0, 0.0), &strip);
        place(DVec3::new(-4.0, 0.0, 0.0), &chain[..5]);
        place(DVec3::new(-4.0, -4.0, 0.0), &chain);
        // A particle with no candidate pair: it moves with its own force.
        place(DVec3::new(8.0, 8.0, 0.0), &[DVec3::ZERO]);
        let mut pairs = Vec::new();
        for i in 0..centres.len() {
            for j in (i + 1)..centres.len() {
                let r = centres[j] - centres[i];
                let gap = r.length() - 1.0;
                if gap < 0.2 {
                    let touching = gap < 1e-9;
                    pairs.push(ContactPair {
                        i: i as u32,
                        j: j as u32,
                        normal: r.normalize(),
                        gap_m: if touching { 0.0 } else { gap },
                        load_n: if touching {
                            rng.random_range(0.1..1.0)
                        } else {
                            0.0
                        },
                        compliance: 0.0,
                    });
                }
            }
        }
        (centres, pairs)
    }

    /// The loads, velocities and convergence of one grouped solve of `pairs`.
    fn solve_on(
        groups: &mut LoadGroups,
        pairs: &[ContactPair],
        force: &[DVec3],
    ) -> (Vec<f64>, Vec<DVec3>, bool) {
        let mut pairs = pairs.to_vec();
        let mut velocity = Vec::new();
        let converged = groups.solve_exact(&mut pairs, force, 0.5, 0.1, 1e-13, &mut velocity);
        (
            pairs.iter().map(|c| c.load_n).collect(),
            velocity,
            converged,
        )
    }

    #[test]
    fn grouped_solves_give_the_serial_loads_on_any_thread_count() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let (centres, mut pairs) = scene(&mut rng);
        let mut serial = LoadGroups::new(Workers::serial());
        let mut pooled = LoadGroups::new(Workers::new(2));
        let mut in_turn = LoadGroups::new(Workers::sequential(2));
        let mut three = LoadGroups::new(Workers::sequential(3));
        // Successive steps: the normals tilt, the forces are drawn afresh (some pull the
        // structures apart, so held pairs open and open ones close).
        for trial in 0..8 {
            for c in &mut pairs {
                let tilt = DVec3::new(
                    rng.random_range(-1e-3..1e-3),
                    rng.random_range(-1e-3..1e-3),
                    rng.random_range(-1e-3..1e-3),
                );
                c.normal = (c.normal + tilt).normalize();
            }
            let force: Vec<DVec3> = centres
                .iter()
                .map(|_| {
                    DVec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                })
                .collect();
            let (want, want_v, want_converged) = solve_on(&mut serial, &pairs, &force);
            let scale = want.iter().fold(0.0f64, |m, l| m.max(l.abs()));
            assert!(scale > 0.1, "trial {trial}: degenerate loads {scale:e}");
            assert!(want_converged, "trial {trial}: the serial rounds ran out");
            let pooled_result = solve_on(&mut pooled, &pairs, &force);
            assert_eq!(
                pooled_result,
                solve_on(&mut in_turn, &pairs, &force),
                "trial {trial}: the threads changed the result of the same split"
            );
            for (name, (got, got_v, converged)) in [
                ("two parts", pooled_result),
                ("three parts", solve_on(&mut three, &pairs, &force)),
            ] {
                assert!(converged, "trial {trial}, {name}: rounds ran out");
                for (k, (a, b)) in want.iter().zip(&got).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-9 * scale,
                        "trial {trial}, {name}, pair {k}: {a:e} vs {b:e}"
                    );
                }
                for (a, b) in want_v.iter().zip(&got_v) {
                    assert!(
                        (*a - *b).length() <= 1e-9 * scale,
                        "trial {trial}, {name}: {a} vs {b}"
                    );
                }
                // The velocities gathered from the parts are those of a pass over every pair at
                // the grouped loads, to the bit.
                let mut loaded = pairs.clone();
                loaded.iter_mut().zip(&got).for_each(|(c, l)| c.load_n = *l);
                let mut full_pass = Vec::new();
                constrained_velocities(&loaded, &force, 0.5, &mut full_pass);
                assert_eq!(
                    got_v, full_pass,
                    "trial {trial}, {name}: gathered velocities"
                );
            }
            // Every part got work: the split is real.
            for part in &three.parts {
                assert!(
                    !part.pairs.is_empty(),
                    "trial {trial}: an idle part of three"
                );
            }
            pairs.iter_mut().zip(&want).for_each(|(c, l)| c.load_n = *l);
        }
    }

    fn component(lowest: u32, cost: usize, part: u8) -> Component {
        Component { lowest, cost, part }
    }

    #[test]
    fn new_components_go_largest_first_to_the_cheapest_part() {
        let mut c = [
            component(0, 10, NO_PART),
            component(5, 40, NO_PART),
            component(9, 30, NO_PART),
            component(12, 20, NO_PART),
        ];
        balance(&mut c, 2, true);
        // 40 -> 0, 30 -> 1, 20 -> 1, 10 -> 0: 50 and 50.
        let parts: Vec<u8> = c.iter().map(|c| c.part).collect();
        assert_eq!(parts, [0, 0, 1, 1]);
    }

    #[test]
    fn components_stay_in_their_part_within_the_tolerated_imbalance() {
        // 55 against 45: a gap of 10 of 100 is tolerated, nothing moves.
        let mut c = [component(0, 55, 0), component(3, 45, 1)];
        balance(&mut c, 2, true);
        assert_eq!([c[0].part, c[1].part], [0, 1]);
        // 90 against 10: the 40 evens the gap of 80 exactly.
        let mut c = [
            component(0, 40, 0),
            component(1, 30, 0),
            component(2, 20, 0),
            component(3, 10, 1),
        ];
        balance(&mut c, 2, true);
        let parts: Vec<u8> = c.iter().map(|c| c.part).collect();
        assert_eq!(parts, [1, 0, 0, 1], "{c:?}");
    }

    #[test]
    fn between_rebalances_only_new_components_are_placed() {
        let mut c = [
            component(0, 90, 0),
            component(1, 10, 1),
            component(2, 30, NO_PART),
        ];
        balance(&mut c, 2, false);
        let parts: Vec<u8> = c.iter().map(|c| c.part).collect();
        assert_eq!(
            parts,
            [0, 1, 1],
            "the 90 stays, the new 30 joins the cheaper part"
        );
        balance(&mut c, 2, true);
        let parts: Vec<u8> = c.iter().map(|c| c.part).collect();
        // 90 against 40: the gap of 50 is beyond 13; moving the 90 itself cannot narrow it.
        assert_eq!(parts, [0, 1, 1]);
    }

    #[test]
    fn a_part_count_beyond_the_last_deals_replaces_stale_parts() {
        let mut c = [component(0, 10, 3), component(1, 10, 3)];
        balance(&mut c, 2, true);
        let parts: Vec<u8> = c.iter().map(|c| c.part).collect();
        assert_eq!(parts, [0, 1]);
    }
}
