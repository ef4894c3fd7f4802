//! Brownian force, the paper's eq. 4: a Gaussian force, constant over a step, independent per
//! component, with variance `<dF^2> = 12 pi kT R eta / dt = 2 kT gamma / dt` (the
//! fluctuation-dissipation amplitude for a piecewise-constant force).
//!
//! The noise is drawn from one seeded xoshiro256++ stream in particle order, so a seed gives the
//! same run. Units: J, kg/s, s, N.

use glam::DVec3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Standard deviation of each component of the eq. 4 force, N.
pub fn force_std_n(thermal_energy_j: f64, friction_kg_per_s: f64, dt_s: f64) -> f64 {
    (2.0 * thermal_energy_j * friction_kg_per_s / dt_s).sqrt()
}

/// A seeded source of independent standard normal vectors.
#[derive(Clone, Debug)]
pub struct NoiseSource {
    rng: Xoshiro256PlusPlus,
}

impl NoiseSource {
    /// The noise stream of a run seed. `stream` separates independent uses of one seed.
    pub fn new(seed: u64, stream: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(
                seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            ),
        }
    }

    /// One vector of three independent N(0, 1) components.
    #[inline(always)]
    pub fn standard_normal(&mut self) -> DVec3 {
        let x: f64 = StandardNormal.sample(&mut self.rng);
        let y: f64 = StandardNormal.sample(&mut self.rng);
        let z: f64 = StandardNormal.sample(&mut self.rng);
        DVec3::new(x, y, z)
    }

    /// Fills `out` with independent standard normal vectors.
    pub fn fill(&mut self, out: &mut [DVec3]) {
        for v in out {
            *v = self.standard_normal();
        }
    }
}

// Checkpoints: the stream's state, so a resumed run draws the same numbers.
impl crate::checkpoint::SavedState for NoiseSource {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.json(&self.rng)
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.rng = r.json()?;
        Ok(())
    }
}
