//! Backward Euler for the stiff pair forces of overdamped dynamics: the Hertz contact and the
//! double layer, implicit per pair along the line of centres (`docs/model.md`, "12.
//! Integrators").
//!
//! Overdamped particles move with mobility `mu = 1/gamma`. Over a step `dt` the soft forces
//! (dipoles, the Brownian displacement as a force) are explicit, `v_hat = mu F`, and the stiff
//! pair forces are taken at the end of the step: pair `b` with unit normal `n_b` (fixed over the
//! step) and start gap `g_b` ends at the linearised gap `g_b + dt u_b`, `u_b = n_b . (v_j - v_i)`,
//! and its force is `f(g_b + dt u_b)` ([`PairLaw`]). The velocities solve
//!
//! ```text
//! v = mu (F + sum_b lambda_b s_b n_b),   lambda_b = f(g_b + dt u_b(v)),
//! ```
//!
//! the stationary point of the strictly convex `Phi(v) = gamma dt |v - v_hat|^2 / 2 +
//! sum_b U(g_b + dt u_b)`. Each Newton iteration linearises every force about a gap `g_b`,
//! `lambda_b = f(g_b) - k_b (g_0b + dt u_b - g_b)`, i.e. a pair with compliance `1/(k_b dt)`,
//! and is one exact solve of [`contact_loads::solve_linear`] (chains and trees in O(n), loops
//! through their Schur complement).
//!
//! The linearisation gap is the one the pair's current load implies, `g_b = f^-1(lambda_b)`:
//! Newton's method on the loads, not on the gaps. With `2 mu k dt` in the hundreds the loads are
//! nearly those of rigid contacts and barely move between steps, while the end gaps move with
//! each Brownian displacement (2 nm per step for 06-C05, several Debye lengths): Newton on the
//! gaps overshoots deep into the exponential wall and climbs back one Debye length per
//! iteration (ten iterations per step), Newton on the loads converges in two or three from the
//! last step's loads. A pair without a positive load (it opens, or it has no warm load) is
//! linearised about its end gap instead.
//!
//! A pair whose relaxation per step `2 mu k dt` stays below `weak_relaxation` (at its start gap
//! and at its warm-start end gap) is explicit instead: its force at the start gap joins the soft
//! forces. That keeps the long EDL tails of neighbouring chains (tens of nanometres apart) out of
//! the solve, where they would only close loops; explicit Euler on such a pair is stable and
//! accurate because `2 k dt / gamma` is small. An explicit pair whose end gap in the converged
//! solve turns out stiff (the step moved it further than its free motion said) is made implicit
//! and the iterations go on.
//!
//! The iterations stop on the gap error a mismatch `r_b = |lambda_b - f(g_b + dt u_b)|` leaves,
//! not on the mismatch itself: linearised about the solution, the load is off by
//! `r_b / (1 + 2 mu k_b dt)` and the end gap by `2 mu dt` times that. A bond in its well
//! (`2 mu k dt` in the hundreds) turns a mismatch into a gap error a hundred times smaller than
//! the weakest implicit pair does (`2 mu k dt = weak_relaxation`), so each pair's mismatch is
//! scaled by `(1 + weak_relaxation) / (1 + 2 mu k_b dt)` before it is compared with the
//! tolerance: every pair stops at the gap error the weakest one stops at,
//! `tolerance_n 2 mu dt / (1 + weak_relaxation)`, and the well bonds, whose loads move most
//! from step to step, take no iteration that only moves their gaps from 1e-13 m to round-off
//! (`docs/speed-and-accuracy.md`).
//!
//! The step is L-stable: a pair settles in its EDL well or Hertz contact in one step whatever
//! `k dt / gamma`, and the fixed point is the exact force balance. Its thermal motion inside the
//! well is damped by the factor `1 / (1 + k dt / gamma)` of the relative variance, so a stiff
//! pair's state at a sample is drawn from its Boltzmann weight ([`crate::analysis::thermal_well`]).
//! Units: N, m, m/s, kg/s.

use super::contact_loads::{self, ContactPair, LoadSolverState};
use crate::forces::pair_law::{InverseTolerance, LoadPoint, PairLaw};
use glam::DVec3;

/// Most Newton iterations of one solve.
const MAX_NEWTON: u32 = 40;

/// How close to its load a pair's linearisation point must be: the tangent at a gap whose force
/// is `L (1 + e)` leaves a mismatch of about `e^2 L / 2` where the iterations converge, so a
/// fraction 1e-3 of the load (a mismatch of 5e-7 of the load, against a tolerance of 1e-4 of the
/// head-to-tail pull) costs no iteration; one Newton step of the inversion from the last
/// iteration's gap usually reaches it (`crate::forces::pair_law`, the inverse).
const LINEARISATION_TOLERANCE: InverseTolerance = InverseTolerance {
    gap_m: 0.0,
    relative_force: 1e-3,
};

/// Scratch space of [`solve_stiff`], kept between calls.
#[derive(Clone, Debug, Default)]
pub struct StiffScratch {
    tree: LoadSolverState,
    start_gap: Vec<f64>,
    /// Gap at which each pair was last linearised (the guess of the next inversion), m.
    linear_gap: Vec<f64>,
    speed: Vec<f64>,
    loads: Vec<f64>,
    explicit: Vec<bool>,
    force: Vec<DVec3>,
}

/// What one solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffSolve {
    /// Newton iterations.
    pub iterations: u32,
    /// Largest mismatch `|lambda_b - f(end gap)|` left, each pair's scaled to the weakest
    /// implicit pair's of the same gap error by `(1 + w) / (1 + 2 mu k_b dt)`
    /// ([`StiffSettings::tolerance_n`]), N.
    pub load_mismatch_n: f64,
}

/// How [`solve_stiff`] treats the pairs and when it stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffSettings {
    /// The largest accepted mismatch between a load and the force at its end gap of the
    /// weakest implicit pair (relaxation per step `2 mu k dt = weak_relaxation`), N; a stiffer
    /// pair's is larger in proportion to `1 + 2 mu k dt`, so that every pair stops at the same
    /// gap error, at most `tolerance_n 2 mu dt / (1 + weak_relaxation)` (module docs).
    pub tolerance_n: f64,
    /// Pairs whose relaxation per step `2 mu k dt` stays below this are explicit.
    pub weak_relaxation: f64,
}

/// Solves the backward Euler step for the pairs (their gaps are the start gaps, their loads the
/// warm start; on exit the loads are the end-of-step forces, or the start-gap forces of the
/// explicit pairs, and the gaps unchanged). `velocity` holds the velocities on exit.
#[allow(clippy::too_many_arguments)]
pub fn solve_stiff(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    law: &PairLaw,
    settings: &StiffSettings,
    s: &mut StiffScratch,
    velocity: &mut Vec<DVec3>,
) -> StiffSolve {
    s.start_gap.clear();
    s.start_gap.extend(pairs.iter().map(|c| c.gap_m));
    // Weak pairs are explicit: their start-gap force joins the soft forces. A pair is weak when
    // it is at its start gap and at the end gap of its free (warm-start) motion.
    contact_loads::constrained_velocities(pairs, force_n, mobility, velocity);
    let weak_stiffness = settings.weak_relaxation / (2.0 * mobility * dt);
    let mut explicit_force = std::mem::take(&mut s.force);
    split_weak_pairs(
        pairs,
        force_n,
        dt,
        law,
        weak_stiffness,
        velocity,
        &mut explicit_force,
        s,
    );
    for (k, c) in pairs.iter_mut().enumerate() {
        c.load_n = if s.explicit[k] { 0.0 } else { s.loads[k] };
    }
    contact_loads::constrained_velocities(pairs, &explicit_force, mobility, velocity);
    s.speed.clear();
    s.speed
        .extend(pairs.iter().map(|c| relative_speed(c, velocity)));
    // The first inversion of a warm load starts from the start gap, where the last step left the
    // pair at the balance of that load (the end gap moves with the noise).
    s.linear_gap.clear();
    s.linear_gap.extend_from_slice(&s.start_gap);
    let mut result = StiffSolve::default();
    // The loop solves must be tighter than the Newton tolerance by the loop's stiffness: at half
    // of it the Newton iterations stall at their bound on bundled chains.
    let speed_tolerance = 1e-3 * settings.tolerance_n * mobility;
    // A pair's relaxation per step `2 mu k dt` is this times its stiffness.
    let relaxation = 2.0 * mobility * dt;
    for iteration in 1..=MAX_NEWTON {
        result.iterations = iteration;
        linearise(pairs, dt, law, s);
        contact_loads::solve_linear(
            pairs,
            &explicit_force,
            mobility,
            dt,
            speed_tolerance,
            &mut s.tree,
            velocity,
        );
        let mut mismatch = 0.0f64;
        for (k, c) in pairs.iter().enumerate() {
            s.speed[k] = relative_speed(c, velocity);
            if s.explicit[k] {
                continue;
            }
            s.loads[k] = c.load_n;
            let end_gap = s.start_gap[k] + dt * s.speed[k];
            let (force_n, stiffness) = law.force_and_stiffness(end_gap);
            // The mismatch as the weakest implicit pair's of the same gap error.
            let scale = (1.0 + settings.weak_relaxation) / (1.0 + relaxation * stiffness);
            mismatch = mismatch.max((c.load_n.max(0.0) - force_n).abs() * scale);
        }
        result.load_mismatch_n = mismatch;
        if mismatch <= settings.tolerance_n {
            // An explicit pair whose end gap is stiff after all (the step moved it further than
            // its free motion said: at large steps such a pair passed into a deep overlap
            // unresisted) is made implicit, and the iterations go on.
            let flipped =
                make_stiff_pairs_implicit(pairs, dt, law, weak_stiffness, &mut explicit_force, s);
            if !flipped {
                break;
            }
            result.load_mismatch_n = f64::INFINITY;
        }
    }
    for (k, c) in pairs.iter_mut().enumerate() {
        c.gap_m = s.start_gap[k];
        c.load_n = s.loads[k];
        c.compliance = 0.0;
    }
    s.force = explicit_force;
    result
}

/// The relative normal speed `u_b = n_b . (v_j - v_i)` of pair `c` at the velocities `v`, m/s.
fn relative_speed(c: &ContactPair, v: &[DVec3]) -> f64 {
    c.normal.dot(v[c.j as usize] - v[c.i as usize])
}

/// Marks the weak pairs explicit (stiffness below `weak_stiffness` at the start gap and at the
/// end gap of the warm-start motion `velocity`, i.e. at the smaller of the two, the stiffness
/// being non-increasing in the gap: [`PairLaw`]) and adds their start-gap force to
/// `explicit_force` (which starts as `force_n`); `s.loads` gets the explicit pairs' forces and
/// the others' warm loads.
#[allow(clippy::too_many_arguments)]
fn split_weak_pairs(
    pairs: &[ContactPair],
    force_n: &[DVec3],
    dt: f64,
    law: &PairLaw,
    weak_stiffness: f64,
    velocity: &[DVec3],
    explicit_force: &mut Vec<DVec3>,
    s: &mut StiffScratch,
) {
    explicit_force.clear();
    explicit_force.extend_from_slice(force_n);
    s.explicit.clear();
    s.loads.clear();
    for (k, c) in pairs.iter().enumerate() {
        let g0 = s.start_gap[k];
        let g1 = g0 + dt * relative_speed(c, velocity);
        // The stiffness never increases with the gap, so the pair is weak at both ends when it
        // is at the nearer one: one evaluation.
        let weak = law.stiffness_n_per_m(g0.min(g1)) < weak_stiffness;
        s.explicit.push(weak);
        if weak {
            let f = law.force_n(g0);
            explicit_force[c.j as usize] += f * c.normal;
            explicit_force[c.i as usize] -= f * c.normal;
            s.loads.push(f);
        } else {
            s.loads.push(c.load_n);
        }
    }
}

/// Linearises each implicit pair's force for one Newton iteration: about the gap its load
/// implies while it has one (Newton on the loads), else about its end gap (a pair that opens, or
/// one without a warm load); an explicit pair gets an infinite compliance (no load in the linear
/// solve).
fn linearise(pairs: &mut [ContactPair], dt: f64, law: &PairLaw, s: &mut StiffScratch) {
    for (k, c) in pairs.iter_mut().enumerate() {
        if s.explicit[k] {
            c.compliance = f64::INFINITY;
            c.gap_m = s.start_gap[k];
            c.load_n = 0.0;
            continue;
        }
        let point = if s.loads[k] > 0.0 {
            law.load_point_near(s.loads[k], s.linear_gap[k], LINEARISATION_TOLERANCE)
        } else {
            let end_gap = s.start_gap[k] + dt * s.speed[k];
            let (force_n, stiffness_n_per_m) = law.force_and_stiffness(end_gap);
            LoadPoint {
                gap_m: end_gap,
                force_n,
                stiffness_n_per_m,
            }
        };
        let (g, f, stiffness) = (point.gap_m, point.force_n, point.stiffness_n_per_m);
        s.linear_gap[k] = g;
        if stiffness > 0.0 {
            // lambda = f - k (g0 + dt u - g): the target speed (g - g0)/dt + f/(k dt) less
            // the compliance 1/(k dt), written as the gap the solver divides by dt.
            let inv_k = 1.0 / stiffness;
            c.compliance = inv_k / dt;
            c.gap_m = s.start_gap[k] - g - f * inv_k;
        } else {
            c.compliance = f64::INFINITY;
            c.gap_m = s.start_gap[k];
        }
        c.load_n = s.loads[k];
    }
}

/// Makes implicit every explicit pair whose end gap turns out stiff, taking its start-gap force
/// back out of `explicit_force`; true when there was one.
fn make_stiff_pairs_implicit(
    pairs: &[ContactPair],
    dt: f64,
    law: &PairLaw,
    weak_stiffness: f64,
    explicit_force: &mut [DVec3],
    s: &mut StiffScratch,
) -> bool {
    let mut flipped = false;
    for (k, c) in pairs.iter().enumerate() {
        let end_gap = s.start_gap[k] + dt * s.speed[k];
        if s.explicit[k] && law.stiffness_n_per_m(end_gap) >= weak_stiffness {
            s.explicit[k] = false;
            let f = s.loads[k];
            explicit_force[c.j as usize] -= f * c.normal;
            explicit_force[c.i as usize] += f * c.normal;
            flipped = true;
        }
    }
    flipped
}

impl StiffScratch {
    /// Whether a kept factorisation is held (the next solve's bits depend on it).
    pub fn keeps_factorisations(&self) -> bool {
        self.tree.keeps_factorisations()
    }
}

// Checkpoints: only the load solver's kept state lasts from one solve to the next; the rest is
// set up again by every solve.
impl crate::checkpoint::SavedState for StiffScratch {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.tree.save_state(w)
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.tree.load_state(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stokes friction of a 06-C05 particle, kg/s.
    const GAMMA: f64 = 5.65e-9;

    /// 06-C05 at 15 mC/m^2: d = 0.6 um, kappa^-1 = 3 nm.
    fn law() -> PairLaw {
        let d = 6e-7;
        let eps = 8.8541878128e-12 * 80.0;
        let kappa = 1.0 / 3e-9;
        let q = 4.0 * std::f64::consts::PI * (0.5 * d) * (0.5 * d) * 15e-3;
        let one_plus = 1.0 + kappa * 0.5 * d;
        PairLaw::from_parts(
            d,
            4.0 / 3.0 * 3.7e10 * (1.5e-7f64).sqrt(),
            q * q / (4.0 * std::f64::consts::PI * eps * one_plus * one_plus),
            kappa,
            d + 36e-9,
        )
    }

    /// One backward Euler step of 06-C05 particles, every pair implicit.
    fn step(
        pairs: &mut [ContactPair],
        force: &[DVec3],
        dt: f64,
        law: &PairLaw,
        tolerance_n: f64,
        velocity: &mut Vec<DVec3>,
    ) -> StiffSolve {
        step_with(pairs, force, dt, law, tolerance_n, 0.0, velocity)
    }

    /// [`step`] with pairs below the relaxation `weak_relaxation` explicit.
    fn step_with(
        pairs: &mut [ContactPair],
        force: &[DVec3],
        dt: f64,
        law: &PairLaw,
        tolerance_n: f64,
        weak_relaxation: f64,
        velocity: &mut Vec<DVec3>,
    ) -> StiffSolve {
        let settings = StiffSettings {
            tolerance_n,
            weak_relaxation,
        };
        let mobility = 1.0 / GAMMA;
        let mut scratch = StiffScratch::default();
        solve_stiff(
            pairs,
            force,
            mobility,
            dt,
            law,
            &settings,
            &mut scratch,
            velocity,
        )
    }

    fn pair(i: u32, j: u32, normal: DVec3, gap_m: f64) -> ContactPair {
        ContactPair {
            i,
            j,
            normal,
            gap_m,
            load_n: 0.0,
            compliance: 0.0,
        }
    }

    /// Two particles pulled together by `F` land where the EDL force balances `F` in one long
    /// step from any start gap: backward Euler of the gap, `g1 = g0 + 2 mu dt (f(g1) - F)`,
    /// leaves `|g1 - g_eq| = |g1 - g0| / (1 + 2 mu dt k)`, below 1e-12 m here.
    #[test]
    fn a_pulled_pair_lands_at_the_force_balance_in_one_step() {
        let law = law();
        let pull = 6.5e-10;
        let dt = 1e-3;
        let gap_eq = law.gap_for_load_m(pull);
        for start in [30e-9, 10e-9, 1e-9, 1e-11, -5e-9] {
            let mut pairs = vec![pair(0, 1, DVec3::Z, start)];
            let force = [DVec3::Z * pull, -DVec3::Z * pull];
            let mut v = Vec::new();
            // The tolerance of the weakest implicit pair: a well pair over this long step has
            // a relaxation of 7e4, so its own mismatch may be 7e4 times larger.
            let out = step(&mut pairs, &force, dt, &law, 1e-14 * pull, &mut v);
            let end_gap = start + dt * (v[1] - v[0]).z;
            assert!(
                out.iterations < MAX_NEWTON && out.load_mismatch_n <= 1e-14 * pull,
                "{out:?}"
            );
            let discrete = law.force_n(end_gap) - pull - (end_gap - start) * GAMMA / (2.0 * dt);
            assert!(discrete.abs() < 1e-8 * pull, "{start}: {discrete}");
            assert!(
                (end_gap - gap_eq).abs() < 1e-12,
                "{start}: {end_gap} vs {gap_eq}"
            );
            assert!((pairs[0].load_n - law.force_n(end_gap)).abs() <= 1e-9 * pull);
        }
    }

    /// A short step is backward Euler on the relative coordinate: `g1 = g0 - 2 mu dt (F - f(g1))`.
    #[test]
    fn a_short_step_is_backward_euler_of_the_gap() {
        let law = law();
        let pull = 6.5e-10;
        let dt = 1e-9;
        let g0 = 4e-9;
        let mut pairs = vec![pair(0, 1, DVec3::X, g0)];
        let force = [DVec3::X * pull, -DVec3::X * pull];
        let mut v = Vec::new();
        step(&mut pairs, &force, dt, &law, 1e-12 * pull, &mut v);
        let g1 = g0 + dt * (v[1] - v[0]).x;
        let residual = g1 - g0 + 2.0 * dt / GAMMA * (pull - law.force_n(g1));
        assert!(residual.abs() < 1e-20, "{residual}");
    }

    /// A chain of five held by a pull on its ends: every bond carries the pull.
    #[test]
    fn a_chain_carries_its_end_pull_through_every_bond() {
        let law = law();
        let pull = 3e-10;
        let n = 5;
        let mut pairs: Vec<ContactPair> =
            (0..n - 1).map(|k| pair(k, k + 1, DVec3::Z, 8e-9)).collect();
        let mut force = vec![DVec3::ZERO; n as usize];
        force[0] = DVec3::Z * pull;
        force[n as usize - 1] = -DVec3::Z * pull;
        let mut v = Vec::new();
        step(&mut pairs, &force, 1.0, &law, 1e-16 * pull, &mut v);
        // One step of 1 s leaves a force offset of (gap change) gamma / (2 dt), 1e-17 N.
        for c in &pairs {
            assert!((c.load_n - pull).abs() < 1e-6 * pull, "{c:?}");
        }
    }

    /// The iterations stop on the gap error: at a step of 06-C05's (2e-6 s), a chain of a bond
    /// in its well (relaxation per step in the hundreds), a weak implicit pair further out
    /// (relaxation 2) and a pair beyond the weak threshold, with warm loads off by a tenth, ends
    /// every gap within the bound `tolerance 2 mu dt / (1 + w)` of the gaps solved to
    /// round-off, the well bond's included (whose own mismatch may be a hundred times the
    /// tolerance).
    #[test]
    fn every_pair_stops_within_the_gap_error_of_the_weakest_implicit_pair() {
        let law = law();
        let (mobility, dt, w) = (1.0 / GAMMA, 2e-6, 0.5);
        let relaxation = |g: f64| 2.0 * mobility * law.stiffness_n_per_m(g) * dt;
        let gap_at = |target: f64| {
            let (mut lo, mut hi) = (0.0, law.range_m());
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if relaxation(mid) > target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let gaps = [3e-9, gap_at(2.0), gap_at(0.2)];
        assert!(relaxation(gaps[0]) > 100.0, "{}", relaxation(gaps[0]));
        let pull = 6.5e-10;
        let n = gaps.len() + 1;
        let mut force = vec![DVec3::ZERO; n];
        force[0] = DVec3::Z * pull;
        force[n - 1] = -DVec3::Z * 0.3 * pull;
        force[1] = DVec3::new(1e-12, -3e-12, 2e-12);
        force[2] = DVec3::new(-2e-12, 1e-12, 4e-12);
        let start: Vec<ContactPair> = gaps
            .iter()
            .enumerate()
            .map(|(k, &g)| {
                let mut c = pair(k as u32, k as u32 + 1, DVec3::Z, g);
                c.load_n = 0.9 * law.force_n(g);
                c
            })
            .collect();
        let end_gaps = |tolerance_n: f64| {
            let mut pairs = start.clone();
            let mut v = Vec::new();
            let out = step_with(&mut pairs, &force, dt, &law, tolerance_n, w, &mut v);
            assert!(
                out.iterations < MAX_NEWTON && out.load_mismatch_n <= tolerance_n,
                "{out:?}"
            );
            let gaps: Vec<f64> = pairs
                .iter()
                .map(|c| c.gap_m + dt * relative_speed(c, &v))
                .collect();
            gaps
        };
        let tolerance = 1e-4 * pull;
        let loose = end_gaps(tolerance);
        let exact = end_gaps(1e-4 * tolerance);
        let bound = tolerance * 2.0 * mobility * dt / (1.0 + w);
        for (k, (a, b)) in loose.iter().zip(&exact).enumerate() {
            assert!(
                (a - b).abs() <= bound,
                "pair {k}: {a:e} vs {b:e}, bound {bound:e}"
            );
        }
    }
}
