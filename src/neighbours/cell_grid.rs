//! A cell grid over the periodic box: particles sorted into cubic cells (counting sort), pairs
//! searched in the 27 cells around each particle's cell.

use super::brute_force_pairs;
use crate::forces::magnetic::wrapped_minimum_image;
use crate::model::PeriodicBox;
use glam::DVec3;

/// Writes into `out` every pair `[i, j]`, `i < j`, closer than `distance_m` (minimum image),
/// sorted by `i` then `j`.
pub fn pairs_within(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    distance_m: f64,
    out: &mut Vec<[u32; 2]>,
) {
    out.clear();
    let cells_per_side = (bx.length_m / distance_m).floor() as usize;
    if cells_per_side < 3 {
        *out = brute_force_pairs(position_m, bx, distance_m);
        return;
    }
    let nc = cells_per_side;
    let cell_len = bx.length_m / nc as f64;
    let coord = |x: f64| ((x / cell_len) as usize).min(nc - 1);
    let cell_xyz: Vec<[usize; 3]> = position_m
        .iter()
        .map(|p| [coord(p.x), coord(p.y), coord(p.z)])
        .collect();
    let flat = |c: [usize; 3]| (c[0] * nc + c[1]) * nc + c[2];

    // Counting sort of particle indices by cell.
    let n_cells = nc * nc * nc;
    let mut start = vec![0u32; n_cells + 1];
    for c in &cell_xyz {
        start[flat(*c) + 1] += 1;
    }
    for k in 0..n_cells {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; position_m.len()];
    for (i, c) in cell_xyz.iter().enumerate() {
        let slot = &mut fill[flat(*c)];
        members[*slot as usize] = i as u32;
        *slot += 1;
    }

    let d2 = distance_m * distance_m;
    let half = 0.5 * bx.length_m;
    let wrap = |c: usize, o: isize| ((c as isize + o).rem_euclid(nc as isize)) as usize;
    let mut row: Vec<u32> = Vec::new();
    for (i, c) in cell_xyz.iter().enumerate() {
        row.clear();
        for ox in -1..=1 {
            for oy in -1..=1 {
                for oz in -1..=1 {
                    let cell = flat([wrap(c[0], ox), wrap(c[1], oy), wrap(c[2], oz)]);
                    for &j in &members[start[cell] as usize..start[cell + 1] as usize] {
                        if (j as usize) > i {
                            let r = wrapped_minimum_image(
                                position_m[j as usize] - position_m[i],
                                half,
                                bx.length_m,
                            );
                            if r.length_squared() < d2 {
                                row.push(j);
                            }
                        }
                    }
                }
            }
        }
        row.sort_unstable();
        out.extend(row.iter().map(|&j| [i as u32, j]));
    }
}
