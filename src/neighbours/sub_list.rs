//! A shorter Verlet list inside a longer one: the pairs of a parent [`NeighbourList`] closer than
//! `distance + skin`, for a pass that needs only the pairs within `distance` every step.
//!
//! The hard-sphere step looks for the pairs near contact (within about 0.05 d_p of touching) on
//! every step, while the parent list holds every pair within the dipole near field (4.1 d_p), a
//! few thousand pairs for a few hundred candidates. The sub-list is filtered from the parent with
//! a skin of its own and kept, by the parent's buffer rule, until some particle has moved half
//! that skin (or the parent was rebuilt, the particle count or the box changed): every pair
//! within `distance` now was within `distance + skin` at the filtering, and so is in it. The
//! pairs keep the parent's order (by `i`, then `j`), so a pass over the pairs within `distance`
//! finds them in the same order either way and gives bitwise the same result.
//!
//! The filtering needs the parent to hold every pair within `distance + skin`; when that passes
//! the parent's cut-off, the sub-list is the parent itself. Distances in m, minimum image.

use super::{NeighbourList, Skin};
use crate::checkpoint::SavedState;
use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use glam::DVec3;

/// The pairs of a parent list within `distance_m + skin_m` at the last filtering.
#[derive(Clone, Debug)]
pub struct SubList {
    distance_m: f64,
    skin: Skin,
    pairs: Vec<[u32; 2]>,
    /// The parent's build count and the box length at the last filtering.
    filtered_from: Option<(u64, f64)>,
    filterings: u64,
}

impl SubList {
    /// An empty sub-list for the pairs within `distance_m`, kept valid with a skin of `skin_m`.
    pub fn new(distance_m: f64, skin_m: f64) -> Self {
        Self {
            distance_m,
            skin: Skin::new(skin_m),
            pairs: Vec::new(),
            filtered_from: None,
            filterings: 0,
        }
    }

    /// The pairs `[i, j]`, `i < j`, in the parent's order, that hold every pair of `parent`
    /// within `distance_m` at `position_m` (the positions the parent is valid for): the kept
    /// filtering while it is valid, a new one otherwise, or the parent's own pairs when its
    /// cut-off is shorter than `distance_m + skin_m`.
    pub fn pairs<'a>(
        &'a mut self,
        parent: &'a NeighbourList,
        position_m: &[DVec3],
        bx: &PeriodicBox,
    ) -> &'a [[u32; 2]] {
        let filtered = self.distance_m + self.skin.skin_m();
        if filtered > parent.cutoff_m() {
            return parent.pairs();
        }
        let valid = self.filtered_from == Some((parent.builds(), bx.length_m))
            && self.skin.holds(position_m, bx);
        if !valid {
            self.filter(parent.pairs(), position_m, bx, filtered);
            self.filtered_from = Some((parent.builds(), bx.length_m));
        }
        &self.pairs
    }

    /// How many times the sub-list has been filtered from its parent.
    pub fn filterings(&self) -> u64 {
        self.filterings
    }

    fn filter(&mut self, parent: &[[u32; 2]], position_m: &[DVec3], bx: &PeriodicBox, r_m: f64) {
        let r2 = r_m * r_m;
        let half = 0.5 * bx.length_m;
        self.pairs.clear();
        self.pairs.extend(parent.iter().copied().filter(|&[i, j]| {
            let r_vec = wrapped_minimum_image(
                position_m[j as usize] - position_m[i as usize],
                half,
                bx.length_m,
            );
            r_vec.length_squared() < r2
        }));
        self.skin.rebase(position_m);
        self.filterings += 1;
    }
}

// Checkpoints: the filtered pairs, their reference positions and what they were filtered from.
impl SavedState for SubList {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.pairs(&self.pairs);
        self.skin.save_state(w)?;
        w.bool(self.filtered_from.is_some());
        let (builds, length_m) = self.filtered_from.unwrap_or((0, 0.0));
        w.u64(builds);
        w.f64(length_m);
        w.u64(self.filterings);
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.pairs = r.pairs()?;
        self.skin.load_state(r)?;
        let some = r.bool()?;
        let from = (r.u64()?, r.f64()?);
        self.filtered_from = some.then_some(from);
        self.filterings = r.u64()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::brute_force_pairs;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Pairs of `pairs` closer than `distance_m` at `position_m`.
    fn within(
        pairs: &[[u32; 2]],
        position_m: &[DVec3],
        bx: &PeriodicBox,
        distance_m: f64,
    ) -> Vec<[u32; 2]> {
        pairs
            .iter()
            .copied()
            .filter(|&[i, j]| {
                bx.minimum_image(position_m[j as usize] - position_m[i as usize])
                    .length()
                    < distance_m
            })
            .collect()
    }

    #[test]
    fn holds_every_pair_within_its_distance_while_particles_diffuse() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let bx = PeriodicBox { length_m: 10.0 };
        let mut x: Vec<DVec3> = (0..300)
            .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * 10.0)
            .collect();
        let (distance, skin) = (1.0, 0.2);
        let mut parent = NeighbourList::new(3.0, 0.5);
        let mut sub = SubList::new(distance, skin);
        let mut steps_with_a_kept_filtering = 0;
        for _ in 0..200 {
            parent.update(&x, &bx);
            let filterings = sub.filterings();
            let pairs = sub.pairs(&parent, &x, &bx).to_vec();
            if sub.filterings() == filterings {
                steps_with_a_kept_filtering += 1;
            }
            // Every pair within the distance, in the brute-force (i, j) order.
            assert_eq!(
                within(&pairs, &x, &bx, distance),
                brute_force_pairs(&x, &bx, distance)
            );
            for p in &mut x {
                *p = bx
                    .wrap(*p + DVec3::new(rng.random(), rng.random(), rng.random()) * 0.04 - 0.02)
                    .0;
            }
        }
        assert!(
            steps_with_a_kept_filtering > 100,
            "a filtering serves several steps: {steps_with_a_kept_filtering} of 200 kept one"
        );
        assert!(parent.builds() > 1, "the parent was rebuilt meanwhile");
    }

    #[test]
    fn is_the_parent_when_its_skin_passes_the_parent_cutoff() {
        let bx = PeriodicBox { length_m: 10.0 };
        let x = vec![
            DVec3::ZERO,
            DVec3::new(2.9, 0.0, 0.0),
            DVec3::new(0.5, 0.0, 0.0),
        ];
        let mut parent = NeighbourList::new(3.0, 0.5);
        parent.update(&x, &bx);
        let mut sub = SubList::new(2.9, 0.2);
        assert_eq!(sub.pairs(&parent, &x, &bx), parent.pairs());
        assert_eq!(sub.filterings(), 0);
        let mut short = SubList::new(1.0, 0.2);
        assert_eq!(short.pairs(&parent, &x, &bx), &[[0, 2]]);
    }
}
