//! Backward Euler for the stiff pair forces of overdamped dynamics: the Hertz contact and the
//! double layer, implicit per pair along the line of centres (notes/physics.md §2.2 (iv)).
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
//! sum_b U(g_b + dt u_b)`. Newton's method on `Phi` linearises each force about the current end
//! gap, `lambda_b = f_b - k_b dt (u_b' - u_b)`, i.e. a pair with compliance `1/(k_b dt)`: each
//! Newton step is one exact solve of [`contact_loads::solve_linear`] (chains and trees in O(n),
//! loops through their Schur complement), and a backtracking (Armijo) line search on `Phi` makes
//! the iteration converge from any start. The iterate is kept as loads, `v = mu (F + G^T
//! lambda)`, so a line search step is a step in the loads.
//!
//! The step is L-stable: a pair settles in its EDL well or Hertz contact in one step whatever
//! `k dt / gamma`, and the fixed point is the exact force balance. Its thermal motion inside the
//! well is damped by the factor `1 / (1 + k dt / gamma)` of the relative variance, so a stiff
//! pair's state at a sample is drawn from its Boltzmann weight ([`crate::analysis::thermal_well`]).
//! Units: N, m, m/s, kg/s.

use super::contact_loads::{self, ContactPair, TreeScratch};
use crate::forces::pair_law::PairLaw;
use glam::DVec3;

/// Most Newton iterations of one solve.
const MAX_NEWTON: u32 = 100;
/// Armijo's sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;
/// Shortest line-search step before the step is taken anyway.
const MIN_STEP: f64 = 1e-6;

/// Scratch space of [`solve_stiff`], kept between calls.
#[derive(Clone, Debug, Default)]
pub struct StiffScratch {
    tree: TreeScratch,
    start_gap: Vec<f64>,
    speed: Vec<f64>,
    trial_speed: Vec<f64>,
    loads: Vec<f64>,
    trial: Vec<DVec3>,
}

/// What one solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffSolve {
    /// Newton iterations.
    pub iterations: u32,
    /// Largest mismatch `|lambda_b - f(end gap)|` left, N.
    pub load_mismatch_n: f64,
}

/// Solves the backward Euler step for the pairs (their gaps are the start gaps, their loads the
/// warm start; on exit the loads are the end-of-step forces and the gaps unchanged).
/// `velocity` holds the velocities on exit. `tolerance_n`: the largest accepted mismatch
/// between a load and the force at its end gap.
#[allow(clippy::too_many_arguments)]
pub fn solve_stiff(
    pairs: &mut [ContactPair],
    force_n: &[DVec3],
    mobility: f64,
    dt: f64,
    law: &PairLaw,
    tolerance_n: f64,
    s: &mut StiffScratch,
    velocity: &mut Vec<DVec3>,
) -> StiffSolve {
    let m = pairs.len();
    s.start_gap.clear();
    s.start_gap.extend(pairs.iter().map(|c| c.gap_m));
    // The warm start: the loads given, as forces on the free velocities.
    contact_loads::constrained_velocities(pairs, force_n, mobility, velocity);
    let relative = |c: &ContactPair, v: &[DVec3]| c.normal.dot(v[c.j as usize] - v[c.i as usize]);
    s.speed.clear();
    s.speed.extend(pairs.iter().map(|c| relative(c, velocity)));
    s.loads.clear();
    s.loads.extend(pairs.iter().map(|c| c.load_n));
    let friction = 1.0 / mobility;
    let mut result = StiffSolve::default();
    let speed_tolerance = 1e-3 * tolerance_n * mobility;
    for iteration in 1..=MAX_NEWTON {
        result.iterations = iteration;
        // Linearise every force about its end gap at the current iterate.
        for (k, c) in pairs.iter_mut().enumerate() {
            let g = s.start_gap[k] + dt * s.speed[k];
            let f = law.force_n(g);
            let stiffness = law.stiffness_n_per_m(g);
            if stiffness > 0.0 {
                c.compliance = 1.0 / (stiffness * dt);
                // Target speed t = u + f / (k dt), written as the gap the solver divides by dt.
                c.gap_m = -dt * s.speed[k] - f / stiffness;
            } else {
                c.compliance = f64::INFINITY;
                c.gap_m = s.start_gap[k];
            }
            c.load_n = s.loads[k];
        }
        contact_loads::solve_linear(
            pairs,
            force_n,
            mobility,
            dt,
            speed_tolerance,
            &mut s.tree,
            &mut s.trial,
        );
        s.trial_speed.clear();
        s.trial_speed
            .extend(pairs.iter().map(|c| relative(c, &s.trial)));
        // Line search along p = trial - v on Phi; with w = v - v_hat = mu G^T lambda,
        // Phi(alpha) - Phi(0) = gamma dt (alpha w.p + alpha^2 |p|^2 / 2) + sum_b dU_b.
        let (mut w_dot_p, mut p2) = (0.0, 0.0);
        for ((v, t), f) in velocity.iter().zip(&s.trial).zip(force_n) {
            let p = *t - *v;
            w_dot_p += (*v - *f * mobility).dot(p);
            p2 += p.length_squared();
        }
        let mut slope = friction * dt * w_dot_p;
        for k in 0..m {
            let g = s.start_gap[k] + dt * s.speed[k];
            slope -= dt * law.force_n(g) * (s.trial_speed[k] - s.speed[k]);
        }
        let change = |alpha: f64| {
            let mut d = friction * dt * (alpha * w_dot_p + 0.5 * alpha * alpha * p2);
            for k in 0..m {
                let g0 = s.start_gap[k] + dt * s.speed[k];
                let g1 = g0 + alpha * dt * (s.trial_speed[k] - s.speed[k]);
                d += law.energy_j(g1) - law.energy_j(g0);
            }
            d
        };
        let mut alpha = 1.0;
        if slope < 0.0 {
            while alpha > MIN_STEP && change(alpha) > ARMIJO * alpha * slope {
                alpha *= 0.5;
            }
        }
        // Take the step in the loads and speeds (both are linear in the loads).
        let mut mismatch = 0.0f64;
        for (k, c) in pairs.iter().enumerate() {
            s.loads[k] += alpha * (c.load_n - s.loads[k]);
            s.speed[k] += alpha * (s.trial_speed[k] - s.speed[k]);
            let g = s.start_gap[k] + dt * s.speed[k];
            mismatch = mismatch.max((s.loads[k] - law.force_n(g)).abs());
        }
        if alpha == 1.0 {
            std::mem::swap(velocity, &mut s.trial);
        } else {
            for (v, t) in velocity.iter_mut().zip(&s.trial) {
                *v += alpha * (*t - *v);
            }
        }
        result.load_mismatch_n = mismatch;
        if mismatch <= tolerance_n {
            break;
        }
    }
    for (k, c) in pairs.iter_mut().enumerate() {
        c.gap_m = s.start_gap[k];
        c.load_n = s.loads[k];
        c.compliance = 0.0;
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 06-C05 at 15 mC/m^2: d = 0.6 um, kappa^-1 = 3 nm.
    fn law() -> PairLaw {
        let d = 6e-7;
        let eps = 8.8541878128e-12 * 80.0;
        let kappa = 1.0 / 3e-9;
        let q = 4.0 * std::f64::consts::PI * (0.5 * d) * (0.5 * d) * 15e-3;
        let one_plus = 1.0 + kappa * 0.5 * d;
        PairLaw {
            contact_distance_m: d,
            hertz_prefactor: 4.0 / 3.0 * 3.7e10 * (1.5e-7f64).sqrt(),
            edl_prefactor: q * q / (4.0 * std::f64::consts::PI * eps * one_plus * one_plus),
            kappa_per_m: kappa,
            edl_cutoff_distance_m: d + 36e-9,
        }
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
        let gamma = 5.65e-9;
        let dt = 1e-3;
        let gap_eq = law.gap_for_load_m(pull);
        for start in [30e-9, 10e-9, 1e-9, 1e-11, -5e-9] {
            let mut pairs = vec![pair(0, 1, DVec3::Z, start)];
            let force = [DVec3::Z * pull, -DVec3::Z * pull];
            let mut v = Vec::new();
            let out = solve_stiff(
                &mut pairs,
                &force,
                1.0 / gamma,
                dt,
                &law,
                1e-9 * pull,
                &mut StiffScratch::default(),
                &mut v,
            );
            let end_gap = start + dt * (v[1] - v[0]).z;
            assert!(out.load_mismatch_n <= 1e-9 * pull, "{out:?}");
            let discrete = law.force_n(end_gap) - pull - (end_gap - start) * gamma / (2.0 * dt);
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
        let gamma = 5.65e-9;
        let pull = 6.5e-10;
        let dt = 1e-9;
        let g0 = 4e-9;
        let mut pairs = vec![pair(0, 1, DVec3::X, g0)];
        let force = [DVec3::X * pull, -DVec3::X * pull];
        let mut v = Vec::new();
        solve_stiff(
            &mut pairs,
            &force,
            1.0 / gamma,
            dt,
            &law,
            1e-12 * pull,
            &mut StiffScratch::default(),
            &mut v,
        );
        let g1 = g0 + dt * (v[1] - v[0]).x;
        let residual = g1 - g0 + 2.0 * dt / gamma * (pull - law.force_n(g1));
        assert!(residual.abs() < 1e-20, "{residual}");
    }

    /// A chain of five held by a pull on its ends: every bond carries the pull.
    #[test]
    fn a_chain_carries_its_end_pull_through_every_bond() {
        let law = law();
        let gamma = 5.65e-9;
        let pull = 3e-10;
        let n = 5;
        let mut pairs: Vec<ContactPair> =
            (0..n - 1).map(|k| pair(k, k + 1, DVec3::Z, 8e-9)).collect();
        let mut force = vec![DVec3::ZERO; n as usize];
        force[0] = DVec3::Z * pull;
        force[n as usize - 1] = -DVec3::Z * pull;
        let mut v = Vec::new();
        solve_stiff(
            &mut pairs,
            &force,
            1.0 / gamma,
            1.0,
            &law,
            1e-9 * pull,
            &mut StiffScratch::default(),
            &mut v,
        );
        // One step of 1 s leaves a force offset of (gap change) gamma / (2 dt), 1e-17 N.
        for c in &pairs {
            assert!((c.load_n - pull).abs() < 1e-6 * pull, "{c:?}");
        }
    }
}
