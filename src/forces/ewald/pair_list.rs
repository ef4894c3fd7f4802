//! The pairs of the real-space Ewald sum: a Verlet list of every pair closer than the cut-off
//! plus a skin (m), kept until some particle has moved half the skin, with the particles in
//! cell order so that a pair's two particles sit close in memory.
//!
//! A build sorts the particles into cubic cells of side at least `(cutoff + skin) / s` (counting
//! sort, `s = 2` when the box holds five cells per side, else 1), z the fastest cell index, so
//! that a column of cells along z is one contiguous run of sorted particles ("slots"). Each cell
//! is paired with itself, with the cells above it in its own column, and with the columns of the
//! lexicographically positive half of its `(2 s + 1)^2` xy-stencil that can hold a pair within
//! reach, each over `2 s + 1` cells along z; runs across the boundary carry their image shift. Candidates are
//! kept without branches (most are out of reach, unpredictably). Boxes under three cells per
//! side test all pairs. Between builds, a pass gathers the positions into slot order, sums the
//! pairs within the cut-off with the minimum image, and scatters the forces back. The order of
//! every sum is fixed, so results are reproducible.

use crate::checkpoint::SavedState;
use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::neighbours::Skin;
use glam::DVec3;

/// A pair force law, odd in the separation: `force_on_j(-r) = -force_on_j(r)` (which particle of
/// a pair is j depends on the cells).
pub trait PairForce {
    /// The force on j, N, for `r = x_j - x_i`.
    fn force_on_j(&self, r: DVec3) -> DVec3;
}

/// The list and its scratch.
#[derive(Clone, Debug)]
pub struct PairList {
    cutoff_m: f64,
    /// The skin and the positions at the last build (particle order).
    skin: Skin,
    /// Box edge at the last build, m.
    built_for_box_m: f64,
    /// Particle of each slot.
    particle_of_slot: Vec<u32>,
    /// Slot pairs `[a, b]` closer than cutoff + skin at the last build.
    pairs: Vec<[u32; 2]>,
    position_of_slot: Vec<DVec3>,
    force_of_slot: Vec<DVec3>,
    cell_start: Vec<u32>,
    cell_of_particle: Vec<u32>,
    /// The slots of one candidate run within reach.
    hits: Vec<u32>,
    builds: u64,
}

impl PairList {
    /// An empty list for pairs within `cutoff_m`, kept with a skin of `skin_m`; needs
    /// `cutoff_m < L / 2` (one image per pair).
    pub fn new(cutoff_m: f64, skin_m: f64) -> Self {
        Self {
            cutoff_m,
            skin: Skin::new(skin_m),
            built_for_box_m: 0.0,
            particle_of_slot: Vec::new(),
            pairs: Vec::new(),
            position_of_slot: Vec::new(),
            force_of_slot: Vec::new(),
            cell_start: Vec::new(),
            cell_of_particle: Vec::new(),
            hits: Vec::new(),
            builds: 0,
        }
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Adds `law.force_on_j(r)` to j and its negative to i for every pair with `|r| < cutoff`
    /// (`r = x_j - x_i`, nearest image), rebuilding the list first when needed.
    pub fn add_pair_forces<P: PairForce>(
        &mut self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        law: &P,
        force_n: &mut [DVec3],
    ) {
        if !self.skin.holds(position_m, bx) || self.built_for_box_m != bx.length_m {
            self.build(position_m, bx);
        }
        for (slot, &i) in self.particle_of_slot.iter().enumerate() {
            self.position_of_slot[slot] = bx.wrap(position_m[i as usize]).0;
        }
        self.force_of_slot.fill(DVec3::ZERO);
        let (half, l) = (0.5 * bx.length_m, bx.length_m);
        let cut2 = self.cutoff_m * self.cutoff_m;
        for &[a, b] in &self.pairs {
            let (a, b) = (a as usize, b as usize);
            let r =
                wrapped_minimum_image(self.position_of_slot[b] - self.position_of_slot[a], half, l);
            if r.length_squared() < cut2 {
                let f = law.force_on_j(r);
                self.force_of_slot[b] += f;
                self.force_of_slot[a] -= f;
            }
        }
        for (slot, &i) in self.particle_of_slot.iter().enumerate() {
            force_n[i as usize] += self.force_of_slot[slot];
        }
    }

    fn build(&mut self, position_m: &[DVec3], bx: &PeriodicBox) {
        let l = bx.length_m;
        let reach_m = self.cutoff_m + self.skin.skin_m();
        let cells_at = |s: i64| (l / (reach_m / s as f64)).floor() as i64;
        let s = (1..=2).rev().find(|&s| cells_at(s) > 2 * s).unwrap_or(1);
        let nc = cells_at(s).max(1) as usize;
        self.sort_into_cells(position_m, bx, nc);
        self.pairs.clear();
        let reach2 = reach_m * reach_m;
        if nc < 3 {
            let half = 0.5 * l;
            for a in 0..self.position_of_slot.len() {
                for b in a + 1..self.position_of_slot.len() {
                    let r = self.position_of_slot[b] - self.position_of_slot[a];
                    if wrapped_minimum_image(r, half, l).length_squared() < reach2 {
                        self.pairs.push([a as u32, b as u32]);
                    }
                }
            }
        } else {
            self.pairs_from_cells(nc as i64, s, l, reach_m);
        }
        self.skin.rebase(position_m);
        self.built_for_box_m = l;
        self.builds += 1;
    }

    /// Appends the slot pairs within `reach_m` found by the cell stencil.
    fn pairs_from_cells(&mut self, n: i64, s: i64, l: f64, reach_m: f64) {
        let cell_len = l / n as f64;
        let reach2 = reach_m * reach_m;
        let columns = half_xy_stencil(s, cell_len, reach_m);
        let mut neighbours = Vec::with_capacity(columns.len() + 1);
        for cx in 0..n {
            for cy in 0..n {
                // (first cell, xy image shift, z-offsets), own column first (cells above only).
                neighbours.clear();
                neighbours.push(((cx * n + cy) * n, DVec3::ZERO, 1, s));
                for &[ox, oy] in &columns {
                    let (wx, sx) = wrap(cx + ox, n);
                    let (wy, sy) = wrap(cy + oy, n);
                    neighbours.push(((wx * n + wy) * n, DVec3::new(sx, sy, 0.0) * l, -s, s));
                }
                for cz in 0..n {
                    let here = self.cells(neighbours[0].0, cz, cz);
                    for a in here.clone() {
                        self.collect(a, a + 1..here.end, DVec3::ZERO, reach2);
                    }
                    for &(column, shift, low, high) in &neighbours {
                        let (low, high) = (cz + low, cz + high);
                        let mut runs = [(0, 0, DVec3::ZERO); 3];
                        let mut count = 0;
                        if low < 0 {
                            runs[count] = (low + n, n - 1, shift - DVec3::Z * l);
                            count += 1;
                        }
                        runs[count] = (low.max(0), high.min(n - 1), shift);
                        count += 1;
                        if high >= n {
                            runs[count] = (0, high - n, shift + DVec3::Z * l);
                            count += 1;
                        }
                        for &(z0, z1, shift) in &runs[..count] {
                            let there = self.cells(column, z0, z1);
                            for a in here.clone() {
                                self.collect(a, there.clone(), shift, reach2);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Appends the pairs of slot `a` with the slots `there` (whose image lies `shift` away)
    /// within `sqrt(reach2)`.
    #[inline(always)]
    fn collect(&mut self, a: usize, there: std::ops::Range<usize>, shift: DVec3, reach2: f64) {
        if self.hits.len() < there.len() {
            self.hits.resize(there.len(), 0);
        }
        let xa = self.position_of_slot[a] - shift;
        let mut count = 0;
        for (b, x) in there.clone().zip(&self.position_of_slot[there]) {
            self.hits[count] = b as u32;
            count += usize::from((*x - xa).length_squared() < reach2);
        }
        self.pairs
            .extend(self.hits[..count].iter().map(|&b| [a as u32, b]));
    }

    /// The slots of the cells `z0..=z1` of the column starting at cell `column`.
    #[inline(always)]
    fn cells(&self, column: i64, z0: i64, z1: i64) -> std::ops::Range<usize> {
        let (start, end) = (column + z0, column + z1 + 1);
        if end <= start {
            return 0..0;
        }
        self.cell_start[start as usize] as usize..self.cell_start[end as usize] as usize
    }

    fn sort_into_cells(&mut self, position_m: &[DVec3], bx: &PeriodicBox, nc: usize) {
        let n = position_m.len();
        let scale = nc as f64 / bx.length_m;
        let coord = |x: f64| ((x * scale) as usize).min(nc - 1);
        self.cell_of_particle.clear();
        self.cell_of_particle.extend(position_m.iter().map(|p| {
            let w = bx.wrap(*p).0;
            ((coord(w.x) * nc + coord(w.y)) * nc + coord(w.z)) as u32
        }));
        self.cell_start.clear();
        self.cell_start.resize(nc * nc * nc + 1, 0);
        for &c in &self.cell_of_particle {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..nc * nc * nc {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.particle_of_slot.resize(n, 0);
        self.position_of_slot.resize(n, DVec3::ZERO);
        self.force_of_slot.resize(n, DVec3::ZERO);
        let mut next = self.cell_start.clone();
        for (i, &c) in self.cell_of_particle.iter().enumerate() {
            let slot = next[c as usize] as usize;
            next[c as usize] += 1;
            self.particle_of_slot[slot] = i as u32;
            self.position_of_slot[slot] = bx.wrap(position_m[i]).0;
        }
    }
}

/// The wrapped cell coordinate and the image shift (in box lengths) of `c` on a side of `n`.
#[inline(always)]
fn wrap(c: i64, n: i64) -> (i64, f64) {
    if c < 0 {
        (c + n, -1.0)
    } else if c >= n {
        (c - n, 1.0)
    } else {
        (c, 0.0)
    }
}

/// The lexicographically positive xy-offsets of the `(2 s + 1)^2` stencil whose columns can
/// hold a pair closer than `reach_m`.
fn half_xy_stencil(s: i64, cell_len: f64, reach_m: f64) -> Vec<[i64; 2]> {
    let gap = |o: i64| (o.abs() - 1).max(0) as f64 * cell_len;
    let mut out = Vec::new();
    for ox in -s..=s {
        for oy in -s..=s {
            if [ox, oy] > [0, 0] && gap(ox).powi(2) + gap(oy).powi(2) < reach_m * reach_m {
                out.push([ox, oy]);
            }
        }
    }
    out
}

// Checkpoints: the list fixes which pairs the real-space sum visits and in what order, and when
// it is next rebuilt; a list rebuilt at a resumed run's positions would sum the same forces in
// another order. Saved: the slots, the pairs, the reference positions and the box; the rest is
// scratch of one pass, sized to the slots.
impl SavedState for PairList {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.f64(self.built_for_box_m);
        w.u32s(&self.particle_of_slot);
        w.pairs(&self.pairs);
        self.skin.save_state(w)?;
        w.u64(self.builds);
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.built_for_box_m = r.f64()?;
        self.particle_of_slot = r.u32s()?;
        self.pairs = r.pairs()?;
        self.skin.load_state(r)?;
        self.builds = r.u64()?;
        let slots = self.particle_of_slot.len();
        let n = self.skin.particles();
        let in_range = |v: u32| (v as usize) < slots;
        if slots != n
            || self.particle_of_slot.iter().any(|&i| i as usize >= n)
            || self
                .pairs
                .iter()
                .any(|&[a, b]| !in_range(a) || !in_range(b))
        {
            return Err(crate::checkpoint::StateError::Corrupt(
                "the Ewald pair list".into(),
            ));
        }
        self.position_of_slot = vec![DVec3::ZERO; slots];
        self.force_of_slot = vec![DVec3::ZERO; slots];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::pair_sum;

    /// An odd, anisotropic test law with a cut-off.
    struct Law {
        cut2: f64,
    }

    impl PairForce for Law {
        fn force_on_j(&self, r: DVec3) -> DVec3 {
            if r.length_squared() < self.cut2 {
                r * (1.0 + r.z * r.z) / r.length_squared()
            } else {
                DVec3::ZERO
            }
        }
    }

    #[test]
    fn sums_the_same_pairs_as_the_all_pairs_sum_while_particles_move() {
        let bx = PeriodicBox { length_m: 20.0 };
        let mut noise = crate::forces::brownian::NoiseSource::new(9, 0);
        let mut pos: Vec<DVec3> = (0..400)
            .map(|_| bx.wrap(noise.standard_normal() * 7.0).0)
            .collect();
        // Two and one cells per reach, and the all-pairs fallback.
        for cutoff in [3.5, 4.5, 7.9] {
            let law = Law {
                cut2: cutoff * cutoff,
            };
            let mut list = PairList::new(cutoff, 0.4);
            for _ in 0..6 {
                let mut reference = vec![DVec3::ZERO; pos.len()];
                pair_sum::add_pair_forces(
                    &pos,
                    &bx,
                    &crate::workers::Workers::serial(),
                    |r| law.force_on_j(r),
                    &mut reference,
                );
                let mut listed = vec![DVec3::ZERO; pos.len()];
                list.add_pair_forces(&pos, &bx, &law, &mut listed);
                for (a, b) in listed.iter().zip(&reference) {
                    assert!((*a - *b).length() < 1e-12 * (1.0 + b.length()), "{cutoff}");
                }
                for p in &mut pos {
                    *p = bx.wrap(*p + noise.standard_normal() * 0.05).0;
                }
            }
            assert!((2..6).contains(&list.builds()), "{}", list.builds());
        }
    }

    /// A list saved and restored sums as the kept one does; a list built afresh at the same
    /// positions (some particles in other cells since the kept one was built) sums the same
    /// pairs in another order, with other last bits: what a checkpoint without the list would
    /// change.
    #[test]
    fn a_restored_list_sums_as_the_kept_one_and_a_fresh_one_does_not() {
        use crate::checkpoint::{SavedState, StateReader, StateWriter};
        let bx = PeriodicBox { length_m: 20.0 };
        let law = Law { cut2: 3.5 * 3.5 };
        let mut noise = crate::forces::brownian::NoiseSource::new(3, 0);
        let mut pos: Vec<DVec3> = (0..400)
            .map(|_| bx.wrap(noise.standard_normal() * 7.0).0)
            .collect();
        let mut kept = PairList::new(3.5, 1.0);
        kept.add_pair_forces(&pos, &bx, &law, &mut vec![DVec3::ZERO; pos.len()]);
        // Less than half the skin: the kept list is not rebuilt.
        for p in &mut pos {
            *p = bx
                .wrap(*p + (noise.standard_normal() * 0.2).clamp_length_max(0.45))
                .0;
        }
        let sum = |list: &mut PairList| {
            let mut f = vec![DVec3::ZERO; pos.len()];
            list.add_pair_forces(&pos, &bx, &law, &mut f);
            f.iter()
                .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
                .collect::<Vec<_>>()
        };
        let mut w = StateWriter::new();
        kept.save_state(&mut w).unwrap();
        let bytes = w.into_bytes();
        let mut restored = PairList::new(3.5, 1.0);
        restored.load_state(&mut StateReader::new(&bytes)).unwrap();
        let expected = sum(&mut kept);
        assert_eq!(kept.builds(), 1);
        assert_eq!(sum(&mut restored), expected);
        assert_eq!(restored.builds(), 1, "the restored list was rebuilt");
        assert_ne!(sum(&mut PairList::new(3.5, 1.0)), expected);
    }
}
