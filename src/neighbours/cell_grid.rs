//! A cell grid over the periodic box: particles sorted into cubic cells (counting sort), each
//! particle's pairs searched in the cells within [`REACH`] cells of its own.
//!
//! The cells are at least half the list distance, so the 5 x 5 x 5 cells around a particle's
//! hold all its pairs; a box of fewer than 5 such cells per side takes all pairs, and a dilute
//! one larger cells (at most [`CELLS_PER_PARTICLE`] cells per particle). For 06-C05 (a
//! list distance of 4.1 d_p in a box of 40.6 d_p: 19 cells per side) that searches 1.8 % of the
//! box around a particle, where cells of the whole distance (3 x 3 x 3 of 9 per side) searched
//! 3.7 %. A row of cells along z is one run of the sorted particles, split in two where it wraps,
//! and carries its periodic shift, so the search visits 25 runs instead of 27 cells and folds no
//! coordinate. The displacement of a listed pair is `(x_j - x_i) + shift` with the shift 0 or
//! `±L`, the same floating-point numbers as the minimum-image fold gives
//! ([`crate::model::periodic_box::wrapped_minimum_image`]), so the list is the one a fold would make,
//! bit for bit.
//!
//! The particles are split into as many ranges of their indices as there are threads, whose
//! rows are built concurrently on the simulation's [`Workers`] and joined in order, so the list
//! does not depend on the thread count. Units: m.

use super::brute_force_pairs;
use crate::model::PeriodicBox;
use crate::workers::Workers;
use glam::DVec3;

/// Cells searched on each side of a particle's cell along each axis.
const REACH: usize = 2;

/// The most cells per particle a grid takes (06-C05's 500 particles have 13.7).
const CELLS_PER_PARTICLE: usize = 16;

/// The grid of one build and each thread's rows, kept between builds for their buffers.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    /// Each particle's cell coordinates.
    cell_xyz: Vec<[u32; 3]>,
    /// Where each cell's particles start in `members` (one past the last cell at the end).
    start: Vec<u32>,
    /// Particle indices sorted by cell, ascending within a cell.
    members: Vec<u32>,
    /// The next free place of each cell in `members` during the sort.
    fill: Vec<u32>,
    /// The rows of each thread.
    parts: Vec<Rows>,
    /// Where each cell's offsets land along an axis, `2 REACH + 1` per cell.
    steps: Vec<Step>,
}

/// The rows of a range of particles.
#[derive(Clone, Debug, Default)]
struct Rows {
    first: usize,
    end: usize,
    pairs: Vec<[u32; 2]>,
    row: Vec<u32>,
}

/// Where a cell offset along one axis lands: the cell index and the shift of its images, m.
#[derive(Clone, Copy, Debug)]
struct Step {
    cell: usize,
    shift_m: f64,
}

impl CellGrid {
    /// Writes into `out` every pair `[i, j]`, `i < j`, closer than `distance_m` (minimum image),
    /// sorted by `i` then `j`; the rows split over `workers`.
    pub fn pairs_within(
        &mut self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        distance_m: f64,
        workers: &Workers,
        out: &mut Vec<[u32; 2]>,
    ) {
        out.clear();
        let l = bx.length_m;
        let width = 2 * REACH + 1;
        let finest = (REACH as f64 * l / distance_m).floor() as usize;
        if finest < width {
            *out = brute_force_pairs(position_m, bx, distance_m);
            return;
        }
        // Cells larger than half the distance find the same pairs; a dilute box keeps to about
        // CELLS_PER_PARTICLE cells per particle instead of a grid mostly empty.
        let sparse = ((CELLS_PER_PARTICLE * position_m.len()) as f64).cbrt() as usize;
        let nc = finest.min(sparse.max(width));
        self.sort_into_cells(position_m, l / nc as f64, nc);
        // Per axis: where each cell's offsets land, `width` entries per cell.
        let mut steps = std::mem::take(&mut self.steps);
        steps.clear();
        steps.extend((0..nc).flat_map(|c| {
            (0..width).map(move |k| {
                let to = c as isize + k as isize - REACH as isize;
                let (cell, shift_m) = if to < 0 {
                    (to + nc as isize, -l)
                } else if to >= nc as isize {
                    (to - nc as isize, l)
                } else {
                    (to, 0.0)
                };
                Step {
                    cell: cell as usize,
                    shift_m,
                }
            })
        }));
        let mut parts = std::mem::take(&mut self.parts);
        let search = Search {
            position_m,
            grid: self,
            steps: &steps,
            width,
            nc,
            distance2_m2: distance_m * distance_m,
        };
        let n = position_m.len();
        let threads = workers.threads().min(n.max(1));
        parts.resize_with(threads, Rows::default);
        for (k, part) in parts.iter_mut().enumerate() {
            part.first = n * k / threads;
            part.end = n * (k + 1) / threads;
        }
        workers.for_each(&mut parts, &|rows: &mut Rows| search.rows(rows));
        for part in &parts {
            out.extend_from_slice(&part.pairs);
        }
        self.parts = parts;
        self.steps = steps;
    }

    /// The counting sort of the particles into `nc^3` cells of side `cell_m`.
    fn sort_into_cells(&mut self, position_m: &[DVec3], cell_m: f64, nc: usize) {
        let coord = |x: f64| ((x / cell_m) as usize).min(nc - 1) as u32;
        self.cell_xyz.clear();
        self.cell_xyz.extend(
            position_m
                .iter()
                .map(|p| [coord(p.x), coord(p.y), coord(p.z)]),
        );
        let flat = |c: [u32; 3]| (c[0] as usize * nc + c[1] as usize) * nc + c[2] as usize;
        self.start.clear();
        self.start.resize(nc * nc * nc + 1, 0);
        for c in &self.cell_xyz {
            self.start[flat(*c) + 1] += 1;
        }
        for k in 0..nc * nc * nc {
            self.start[k + 1] += self.start[k];
        }
        self.members.clear();
        self.members.resize(position_m.len(), 0);
        self.fill.clone_from(&self.start);
        for (i, c) in self.cell_xyz.iter().enumerate() {
            let slot = &mut self.fill[flat(*c)];
            self.members[*slot as usize] = i as u32;
            *slot += 1;
        }
    }
}

/// What the threads share during a build.
struct Search<'a> {
    position_m: &'a [DVec3],
    grid: &'a CellGrid,
    steps: &'a [Step],
    width: usize,
    nc: usize,
    distance2_m2: f64,
}

impl Search<'_> {
    /// The rows of the particles `rows.first..rows.end`.
    fn rows(&self, rows: &mut Rows) {
        rows.pairs.clear();
        let Rows {
            first,
            end,
            pairs,
            row,
        } = rows;
        for i in *first..*end {
            self.row_of(i, row);
            pairs.extend(row.iter().map(|&j| [i as u32, j]));
        }
    }

    /// The partners `j > i` of particle `i`, ascending.
    fn row_of(&self, i: usize, row: &mut Vec<u32>) {
        row.clear();
        let xi = self.position_m[i];
        let [cx, cy, cz] = self.grid.cell_xyz[i].map(|c| c as usize);
        let axis = |c: usize| &self.steps[c * self.width..(c + 1) * self.width];
        let z_steps = axis(cz);
        // The z offsets form one run of cells, or two where the run wraps.
        let wraps = z_steps.iter().position(|s| s.cell == 0).filter(|&k| k > 0);
        let (run_a, run_b) = z_steps.split_at(wraps.unwrap_or(z_steps.len()));
        for sx in axis(cx) {
            for sy in axis(cy) {
                let column = (sx.cell * self.nc + sy.cell) * self.nc;
                for run in [run_a, run_b] {
                    let (Some(lo), Some(hi)) = (run.first(), run.last()) else {
                        continue;
                    };
                    let from = self.grid.start[column + lo.cell] as usize;
                    let to = self.grid.start[column + hi.cell + 1] as usize;
                    let shift = DVec3::new(sx.shift_m, sy.shift_m, lo.shift_m);
                    for &j in &self.grid.members[from..to] {
                        if j as usize > i {
                            let r = (self.position_m[j as usize] - xi) + shift;
                            if r.length_squared() < self.distance2_m2 {
                                row.push(j);
                            }
                        }
                    }
                }
            }
        }
        row.sort_unstable();
    }
}
