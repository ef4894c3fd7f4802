//! Pairs for the short-range forces (contact, EDL) and the contact analysis.
//!
//! A Verlet list holds every pair closer than `cutoff + skin` at the time it was built; it stays
//! valid until some particle has moved half the skin, when [`NeighbourList::update`] rebuilds it
//! (HOOMD-blue's buffer rule). Builds use a cell grid (`cell_grid.rs`: cells of at least half
//! the list distance, the 5 x 5 x 5 around a particle searched; a box of fewer than 5 such cells
//! per side takes all pairs), their rows split over the simulation's threads. [`SubList`] keeps
//! the pairs of such a list within a shorter distance with a skin of its own (the hard-sphere
//! step's pairs near contact). [`Skin`] is the buffer rule every list with a skin keeps (the
//! Ewald real-space pair list too). [`brute_force_pairs`] is the test oracle.
//! Distances in m, minimum image throughout.

mod cell_grid;
mod skin;
mod sub_list;

pub use skin::Skin;
pub use sub_list::SubList;

use crate::checkpoint::SavedState;
use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::workers::Workers;
use cell_grid::CellGrid;
use glam::DVec3;

/// A Verlet neighbour list with a skin.
#[derive(Clone, Debug)]
pub struct NeighbourList {
    cutoff_m: f64,
    skin: Skin,
    pairs: Vec<[u32; 2]>,
    builds: u64,
    grid: CellGrid,
    workers: Workers,
}

impl NeighbourList {
    /// An empty list for pairs within `cutoff_m`, kept valid with a skin of `skin_m`.
    pub fn new(cutoff_m: f64, skin_m: f64) -> Self {
        Self {
            cutoff_m,
            skin: Skin::new(skin_m),
            pairs: Vec::new(),
            builds: 0,
            grid: CellGrid::default(),
            workers: Workers::serial(),
        }
    }

    /// The same list, its builds split over `workers` (the same pairs on any thread count).
    pub fn with_workers(mut self, workers: Workers) -> Self {
        self.workers = workers;
        self
    }

    /// The pairs `[i, j]`, `i < j`, closer than cutoff + skin at the last build.
    pub fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }

    /// The cut-off the list guarantees, m.
    pub fn cutoff_m(&self) -> f64 {
        self.cutoff_m
    }

    /// The skin, m.
    pub fn skin_m(&self) -> f64 {
        self.skin.skin_m()
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Rebuilds when needed (first call, particle count changed, or some particle moved more than
    /// half the skin since the last build). Returns true when it rebuilt.
    pub fn update(&mut self, position_m: &[DVec3], bx: &PeriodicBox) -> bool {
        if self.skin.holds(position_m, bx) {
            return false;
        }
        self.rebuild(position_m, bx);
        true
    }

    /// Builds the list from scratch.
    pub fn rebuild(&mut self, position_m: &[DVec3], bx: &PeriodicBox) {
        let list_distance = self.cutoff_m + self.skin.skin_m();
        self.grid.pairs_within(
            position_m,
            bx,
            list_distance,
            &self.workers,
            &mut self.pairs,
        );
        self.skin.rebase(position_m);
        self.builds += 1;
    }
}

/// True when some particle is more than `limit_m` (minimum image) from its reference position:
/// the test that invalidates a Verlet list or a held far field.
pub fn any_moved_beyond(
    position_m: &[DVec3],
    reference_m: &[DVec3],
    bx: &PeriodicBox,
    limit_m: f64,
) -> bool {
    let limit2 = limit_m * limit_m;
    let half = 0.5 * bx.length_m;
    position_m
        .iter()
        .zip(reference_m)
        .any(|(x, x0)| wrapped_minimum_image(*x - *x0, half, bx.length_m).length_squared() > limit2)
}

/// One number for the pair `[i, j]`, `i < j`, ordered as the lists are (by `i`, then `j`).
pub fn pair_key(i: u32, j: u32) -> u64 {
    (u64::from(i) << 32) | u64::from(j)
}

/// All pairs `[i, j]`, `i < j`, with minimum-image distance below `distance_m`, by testing every
/// pair: the oracle for the cell grid.
pub fn brute_force_pairs(position_m: &[DVec3], bx: &PeriodicBox, distance_m: f64) -> Vec<[u32; 2]> {
    let d2 = distance_m * distance_m;
    let mut out = Vec::new();
    for i in 0..position_m.len() {
        for j in (i + 1)..position_m.len() {
            if bx
                .minimum_image(position_m[j] - position_m[i])
                .length_squared()
                < d2
            {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}

// Checkpoints: the pairs (their order fixes the force sums), the reference positions of the
// buffer rule and the build count the sub-lists compare against; the grid is scratch.
impl SavedState for NeighbourList {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.pairs(&self.pairs);
        self.skin.save_state(w)?;
        w.u64(self.builds);
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.pairs = r.pairs()?;
        self.skin.load_state(r)?;
        self.builds = r.u64()?;
        Ok(())
    }
}
