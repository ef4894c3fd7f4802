//! Particle state as a struct of arrays. Positions are wrapped into the box; `image` counts the
//! box lengths removed so unwrapped trajectories (mean-square displacement) can be recovered.

use glam::DVec3;

/// The dynamic state of all particles (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Centre positions, m, wrapped into `[0, L)`.
    pub position_m: Vec<DVec3>,
    /// Velocities, m/s (for overdamped dynamics: the last displacement divided by the step).
    pub velocity_m_per_s: Vec<DVec3>,
    /// Periodic image counters: `unwrapped = position + image * L`.
    pub image: Vec<[i32; 3]>,
}

impl Particles {
    /// Particles at rest at the given (wrapped) positions.
    pub fn at_rest(position_m: Vec<DVec3>) -> Self {
        let n = position_m.len();
        Self {
            position_m,
            velocity_m_per_s: vec![DVec3::ZERO; n],
            image: vec![[0; 3]; n],
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position_m.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position_m.is_empty()
    }

    /// Unwrapped position of particle `i` in a box of edge `length_m`.
    pub fn unwrapped_m(&self, i: usize, length_m: f64) -> DVec3 {
        let [a, b, c] = self.image[i];
        self.position_m[i] + DVec3::new(a as f64, b as f64, c as f64) * length_m
    }
}
