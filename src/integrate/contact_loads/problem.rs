//! The contact-load problem: the pairs, their velocities under given loads, and what one solve is
//! made for.

use glam::DVec3;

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

/// What every round of one active-set solve ([`solve_exact_pivoting`]) and every linear solve
/// ([`solve_trees`]) is made for: the forces on the particles (N), the mobility (m/s per N), the
/// step (s) and the speed tolerance (m/s).
#[derive(Clone, Copy, Debug)]
pub(super) struct RoundInputs<'a> {
    pub(super) force_n: &'a [DVec3],
    pub(super) mobility: f64,
    pub(super) dt: f64,
    pub(super) tolerance_m_per_s: f64,
}
