//! The buffer rule of a pair list with a skin (HOOMD-blue's): a list built at some positions
//! holds every pair within its reach (its distance plus the skin) there, and stays valid until
//! some particle has moved more than half the skin from where it was at the build (minimum
//! image), since two particles that close in on each other by the skin need both to move half
//! of it. [`Skin`] keeps the positions of the last build for [`NeighbourList`](super::NeighbourList),
//! [`SubList`](super::SubList) and the Ewald real-space pair list. In a checkpoint it is those
//! positions alone (the skin comes from the parameters). Distances in m.

use super::any_moved_beyond;
use crate::checkpoint::{SavedState, StateError, StateReader, StateWriter};
use crate::model::PeriodicBox;
use glam::DVec3;

/// A skin and the positions of the last build of the list it keeps valid.
#[derive(Clone, Debug)]
pub struct Skin {
    skin_m: f64,
    reference_position_m: Vec<DVec3>,
}

impl Skin {
    /// A skin of `skin_m` around a list not yet built.
    pub fn new(skin_m: f64) -> Self {
        Self {
            skin_m,
            reference_position_m: Vec::new(),
        }
    }

    /// The skin, m.
    pub fn skin_m(&self) -> f64 {
        self.skin_m
    }

    /// Whether a list built at the last build's positions still holds every pair within its
    /// distance at `position_m`: as many particles, none moved more than half the skin.
    pub fn holds(&self, position_m: &[DVec3], bx: &PeriodicBox) -> bool {
        self.reference_position_m.len() == position_m.len()
            && !any_moved_beyond(
                position_m,
                &self.reference_position_m,
                bx,
                0.5 * self.skin_m,
            )
    }

    /// Takes `position_m` as the positions of a build.
    pub fn rebase(&mut self, position_m: &[DVec3]) {
        self.reference_position_m.clear();
        self.reference_position_m.extend_from_slice(position_m);
    }

    /// Particles at the last build (0 before the first).
    pub fn particles(&self) -> usize {
        self.reference_position_m.len()
    }
}

// Checkpoints: the positions of the last build, which decide when the list is next rebuilt.
impl SavedState for Skin {
    fn save_state(&self, w: &mut StateWriter) -> Result<(), StateError> {
        w.vec3s(&self.reference_position_m);
        Ok(())
    }
    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        self.reference_position_m = r.vec3s()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skin_holds_until_a_particle_moves_half_of_it_or_the_count_changes() {
        let bx = PeriodicBox { length_m: 10.0 };
        let mut skin = Skin::new(1.0);
        let start = [DVec3::ZERO, DVec3::new(9.9, 0.0, 0.0)];
        assert!(
            !skin.holds(&start, &bx),
            "a list not yet built holds nothing"
        );
        skin.rebase(&start);
        assert!(skin.holds(&start, &bx));
        // 0.45 across the periodic boundary: within half the skin by the minimum image.
        let moved = [DVec3::ZERO, DVec3::new(0.35, 0.0, 0.0)];
        assert!(skin.holds(&moved, &bx));
        let beyond = [DVec3::new(0.0, 0.51, 0.0), start[1]];
        assert!(!skin.holds(&beyond, &bx));
        assert!(!skin.holds(&start[..1], &bx));
        let mut w = StateWriter::new();
        skin.save_state(&mut w).unwrap();
        let bytes = w.into_bytes();
        let mut back = Skin::new(1.0);
        back.load_state(&mut StateReader::new(&bytes)).unwrap();
        assert_eq!(
            (
                back.particles(),
                back.holds(&moved, &bx),
                back.holds(&beyond, &bx)
            ),
            (2, true, false)
        );
    }
}
