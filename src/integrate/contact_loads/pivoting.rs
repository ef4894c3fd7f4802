//! The active-set method on the contact loads: the rounds of pivoting and the violations they
//! keep.

use super::csr::{bucket_into, csr_row};
use super::problem::{ContactPair, RoundInputs, constrained_velocities};
use super::state::{GenerationMarks, LoadSolverState};
use super::tree_elimination::solve_trees;
use glam::DVec3;

/// Most active-set rounds before the Gauss-Seidel sweeps take over (single pivots may need many
/// more than the few rounds of block pivoting).
pub(super) const ACTIVE_SET_ROUNDS: usize = 200;

/// Single pivots in a row on the most infeasible pair (open pairs first) before the index rule
/// takes over ([`solve_exact`]).
const LARGEST_VIOLATION_PIVOTS: usize = 25;

/// The active-set method with exact solves of every active component. On exit the loads are
/// exact unless the rounds ran out (then [`super::gauss_seidel`] finishes). `tolerance_m_per_s`
/// is the speed by which a constraint may be violated before its pair is activated, and the
/// residual speed at which a kept loop factorisation counts as converged. Returns the active-set
/// rounds used.
///
/// Flipping every infeasible pair at once (block principal pivoting: a held pair with a negative
/// load opens, an open pair whose approach exceeds its gap closes) usually ends in one to three
/// rounds but can cycle in a bundle's near-singular system. So, after Júdice and Pires' hybrid,
/// the rounds go by the count of infeasible pairs:
///
/// * a round after one that brought the count below its fewest so far (and the first) flips
///   every infeasible open pair, the closings, at once; when there is none, it opens the
///   infeasible held pairs that share no particle with a more infeasible one ([`open_apart`]).
///   A bundle's held loads swing along its soft modes, so opening every pair with a negative
///   load at once overshoots, where closing the pairs that would overlap does not; pairs on
///   different particles pass little load between them, so they may open together;
/// * a round after one that did not flips a single pair: the most infeasible open pair, or,
///   when none is open, the most infeasible held pair (the violation as a speed: a negative load
///   times the pair's diagonal `2 mu + c_b`, or the approach beyond the gap), for up to
///   [`LARGEST_VIOLATION_PIVOTS`] single pivots in a row;
/// * then the infeasible pair with the highest index (Murty's least-index rule in reverse
///   order), which cannot cycle on the positive definite systems of contact loads, so the
///   method always ends: the count can fall below its fewest only finitely often.
///
/// The measurements behind these rules: `docs/speed-and-accuracy.md`.
///
/// A later round solves only the components a flipped pair touches, and remakes only the
/// velocities of their particles and the violations of the pairs on those: the same sums in the
/// same order as a full pass, so the same loads to the bit (the tests check every round against
/// a full pass).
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
    scratch: &mut LoadSolverState,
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
pub(super) enum Pivoting {
    /// The rule of [`solve_exact`].
    Hybrid,
    /// Every infeasible pair in every round (block principal pivoting), which can cycle: the
    /// tests show the cycles the hybrid ends.
    #[cfg(test)]
    Block,
}

/// [`solve_exact`] with the pivoting rule given.
pub(super) fn solve_exact_pivoting(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    tolerance_m_per_s: f64,
    pivoting: Pivoting,
    scratch: &mut LoadSolverState,
) -> usize {
    let n = force_n.len();
    let inputs = RoundInputs {
        force_n,
        mobility,
        dt,
        tolerance_m_per_s,
    };
    scratch.round.active.clear();
    scratch
        .round
        .active
        .extend(pairs.iter().map(|c| c.load_n > 0.0));
    scratch.round.flipped_pairs.clear();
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
        scratch.round.only_flipped = rounds > 1;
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
                &mut scratch.round.incident_offsets,
                &mut scratch.round.incident,
                &mut scratch.scratch.fill,
            );
        }
        solve_trees(pairs, &inputs, scratch);
        if rounds == 1 {
            infeasible = first_round_violations(pairs, &inputs, scratch);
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
        choose_pivots(pairs, n, pivoting, progress, &mut single_pivots, scratch);
        flip_pivots(pairs, rounds == 1, scratch);
    }
    scratch.round.only_flipped = false;
    scratch.converged = converged;
    for c in pairs.iter_mut() {
        c.load_n = c.load_n.max(0.0);
    }
    rounds
}

/// The violations of every pair after a first round, from the constrained velocities of its
/// loads (made in full); returns the count of infeasible pairs.
fn first_round_violations(
    pairs: &[ContactPair],
    inputs: &RoundInputs,
    scratch: &mut LoadSolverState,
) -> usize {
    let RoundInputs {
        force_n, mobility, ..
    } = *inputs;
    constrained_velocities(pairs, force_n, mobility, &mut scratch.velocity);
    scratch.round.violation.clear();
    for (c, &active) in pairs.iter().zip(&scratch.round.active) {
        let v = &scratch.velocity;
        let violation = violation_of(c, active, v, inputs);
        scratch.round.violation.push(violation);
    }
    scratch.round.violation.iter().filter(|&&v| v > 0.0).count()
}

/// One round of pivoting: fills `round.flipped_pairs` with the pairs the rule of
/// [`solve_exact`] flips after a round with infeasible pairs (`progress`: the round brought
/// their count below its fewest so far; `single_pivots`: the single pivots in a row so far).
fn choose_pivots(
    pairs: &[ContactPair],
    n: usize,
    pivoting: Pivoting,
    progress: bool,
    single_pivots: &mut usize,
    scratch: &mut LoadSolverState,
) {
    scratch.round.flipped_pairs.clear();
    let violation = &scratch.round.violation;
    let active = &scratch.round.active;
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
        Pivoting::Block => scratch.round.flipped_pairs.extend(infeasible_pairs()),
        Pivoting::Hybrid if progress => {
            scratch
                .round
                .flipped_pairs
                .extend(infeasible_pairs().filter(|&k| !active[k as usize]));
            if scratch.round.flipped_pairs.is_empty() {
                scratch.scratch.openings.clear();
                scratch
                    .scratch
                    .openings
                    .extend(infeasible_pairs().filter(|&k| active[k as usize]));
                let marks = &mut scratch.scratch.particle_marks;
                let (openings, flipped) = (
                    &mut scratch.scratch.openings,
                    &mut scratch.round.flipped_pairs,
                );
                open_apart(pairs, violation, n, openings, marks, flipped);
            }
        }
        Pivoting::Hybrid => {
            *single_pivots += 1;
            let pivot = if *single_pivots <= LARGEST_VIOLATION_PIVOTS {
                most_infeasible(false).or_else(|| most_infeasible(true))
            } else {
                infeasible_pairs().next_back()
            };
            scratch.round.flipped_pairs.extend(pivot);
        }
    }
}

/// Flips the activity of the pairs of `round.flipped_pairs`; an open pair has no load (after
/// the `first_round` every open pair is unloaded, later only the pairs just opened had one).
fn flip_pivots(pairs: &mut [ContactPair], first_round: bool, scratch: &mut LoadSolverState) {
    for &k in &scratch.round.flipped_pairs {
        let k = k as usize;
        scratch.round.active[k] = !scratch.round.active[k];
    }
    // An open pair has no load: after the first round only the pairs just opened had one.
    if first_round {
        for (c, &active) in pairs.iter_mut().zip(&scratch.round.active) {
            if !active {
                c.load_n = 0.0;
            }
        }
    } else {
        for &k in &scratch.round.flipped_pairs {
            if !scratch.round.active[k as usize] {
                pairs[k as usize].load_n = 0.0;
            }
        }
    }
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

/// The tests' check of every round: the velocities, violations and infeasible count kept by
/// [`update_round_violations`] are those a full pass over every pair makes, to the bit.
#[cfg(test)]
fn assert_round_matches_a_full_pass(
    pairs: &[ContactPair],
    inputs: &RoundInputs,
    infeasible: usize,
    s: &LoadSolverState,
) {
    let mut velocity = Vec::new();
    constrained_velocities(pairs, inputs.force_n, inputs.mobility, &mut velocity);
    assert_eq!(velocity, s.velocity, "kept velocities");
    let violation: Vec<f64> = (0..pairs.len())
        .map(|k| violation_of(&pairs[k], s.round.active[k], &velocity, inputs))
        .collect();
    assert_eq!(violation, s.round.violation, "kept violations");
    assert_eq!(
        violation.iter().filter(|&&v| v > 0.0).count(),
        infeasible,
        "kept infeasible count"
    );
}

/// After a later active-set round: the velocities of the particles whose loads may have changed
/// (those of the components solved again, `s.round.resolved`, and of the pairs just flipped), made
/// again from scratch as [`constrained_velocities`] makes them (the same sums in the same
/// order), then the violations of every pair on those particles. Returns the count of
/// infeasible pairs, from the last round's `infeasible`.
fn update_round_violations(
    pairs: &[ContactPair],
    inputs: &RoundInputs,
    mut infeasible: usize,
    s: &mut LoadSolverState,
) -> usize {
    let mobility = inputs.mobility;
    s.scratch.changed.clear();
    let flipped_ends = s.round.flipped_pairs.iter().flat_map(|&k| {
        let c = &pairs[k as usize];
        [c.i, c.j]
    });
    s.scratch.particle_marks.clear_all(inputs.force_n.len());
    for p in s.round.resolved.iter().copied().chain(flipped_ends) {
        if s.scratch.particle_marks.mark(p as usize) {
            s.scratch.changed.push(p);
        }
    }
    for &p in &s.scratch.changed {
        let p = p as usize;
        let mut v = inputs.force_n[p] * mobility;
        for &k in csr_row(&s.round.incident_offsets, &s.round.incident, p) {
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
    s.scratch.pair_marks.clear_all(pairs.len());
    for at in 0..s.scratch.changed.len() {
        let p = s.scratch.changed[at] as usize;
        for e in s.round.incident_offsets[p]..s.round.incident_offsets[p + 1] {
            let k = s.round.incident[e as usize] as usize;
            if !s.scratch.pair_marks.mark(k) {
                continue;
            }
            let violation = violation_of(&pairs[k], s.round.active[k], &s.velocity, inputs);
            infeasible -= usize::from(s.round.violation[k] > 0.0);
            infeasible += usize::from(violation > 0.0);
            s.round.violation[k] = violation;
        }
    }
    infeasible
}
