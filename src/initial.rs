//! The initial arrangement: random, non-overlapping, at rest (the paper's "Simulation Details").
//!
//! Positions are drawn in units of the particle diameter, in a cube of edge `L / d_p`, by random
//! sequential insertion with a minimum centre distance of one diameter, so the same seed and N give
//! the same arrangement in units of d_p for every case and cases compare one to one.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::collections::HashMap;

/// Why no arrangement could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "could not place {n} non-overlapping particles in a box of {box_dp:.3} diameters after {attempts} attempts"
)]
pub struct PlacementError {
    /// Particles requested.
    pub n: usize,
    /// Box edge in diameters.
    pub box_dp: f64,
    /// Attempts made.
    pub attempts: u64,
}

/// `n` random non-overlapping centres in `[0, box_dp)^3`, in units of d_p.
pub fn random_positions_dp(n: usize, box_dp: f64, seed: u64) -> Result<Vec<DVec3>, PlacementError> {
    // A dedicated stream so that the arrangement does not depend on how noise is drawn later.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5EED_1A17_0000_0001);
    let cells = (box_dp.floor() as i64).max(1);
    let cell_of = |p: DVec3| {
        let c = |x: f64| ((x / box_dp * cells as f64) as i64).clamp(0, cells - 1);
        (c(p.x), c(p.y), c(p.z))
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    let mut out: Vec<DVec3> = Vec::with_capacity(n);
    let max_attempts = 1000 * n as u64 + 1000;
    let mut attempts = 0u64;
    while out.len() < n {
        attempts += 1;
        if attempts > max_attempts {
            return Err(PlacementError {
                n,
                box_dp,
                attempts,
            });
        }
        let p = DVec3::new(
            rng.random::<f64>() * box_dp,
            rng.random::<f64>() * box_dp,
            rng.random::<f64>() * box_dp,
        );
        let (cx, cy, cz) = cell_of(p);
        let mut clear = true;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = (
                        (cx + dx).rem_euclid(cells),
                        (cy + dy).rem_euclid(cells),
                        (cz + dz).rem_euclid(cells),
                    );
                    for &k in grid.get(&key).into_iter().flatten() {
                        let mut d = out[k] - p;
                        d -= box_dp * (d / box_dp).round();
                        if d.length_squared() < 1.0 {
                            clear = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if clear {
            grid.entry((cx, cy, cz)).or_default().push(out.len());
            out.push(p);
        }
    }
    Ok(out)
}
