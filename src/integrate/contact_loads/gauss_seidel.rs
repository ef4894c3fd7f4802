//! Projected Gauss-Seidel on the contact loads: the sweeps that finish what the active-set rounds
//! left when they ran out.

use super::problem::{ContactPair, constrained_velocities};
use glam::DVec3;

/// Over-relaxation factor of the Gauss-Seidel sweeps.
const OVER_RELAXATION: f64 = 1.6;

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
