//! The periodic cube `[0, L)^3` of the paper's "cubic space".
//!
//! The edge follows the paper's eq. 9, `L = (pi N / 6 phi)^(1/3) d_p`, so the volume fraction is
//! `phi` exactly. All distances use the minimum-image convention.

use glam::DVec3;

/// A cube of edge `length_m` with periodic boundaries on all three axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    /// Edge length, m.
    pub length_m: f64,
}

impl PeriodicBox {
    /// The cube holding `n` spheres of diameter `diameter_m` at volume fraction `phi` (eq. 9).
    pub fn for_volume_fraction(n: usize, diameter_m: f64, phi: f64) -> Self {
        let length_dp = (std::f64::consts::PI * n as f64 / (6.0 * phi)).cbrt();
        Self {
            length_m: length_dp * diameter_m,
        }
    }

    /// The minimum-image version of a separation vector.
    #[inline(always)]
    pub fn minimum_image(&self, d: DVec3) -> DVec3 {
        let l = self.length_m;
        d - l * (d / l).round()
    }

    /// Wraps a position into `[0, L)` and returns the wrapped position and the number of box
    /// lengths removed on each axis (for unwrapped trajectories).
    #[inline(always)]
    pub fn wrap(&self, x: DVec3) -> (DVec3, [i32; 3]) {
        let l = self.length_m;
        let shift = (x / l).floor();
        let mut wrapped = x - l * shift;
        // Round-off can leave a coordinate at exactly L; fold it back to 0.
        for k in 0..3 {
            if wrapped[k] >= l {
                wrapped[k] -= l;
            }
        }
        (wrapped, [shift.x as i32, shift.y as i32, shift.z as i32])
    }

    /// Volume of the box, m^3.
    pub fn volume_m3(&self) -> f64 {
        self.length_m.powi(3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_box_is_40_64_diameters() {
        let b = PeriodicBox::for_volume_fraction(500, 1.0, 0.0039);
        assert!((b.length_m - 40.6413).abs() < 1e-3, "{}", b.length_m);
    }

    #[test]
    fn minimum_image_picks_the_nearest_copy() {
        let b = PeriodicBox { length_m: 10.0 };
        let d = b.minimum_image(DVec3::new(9.0, -6.0, 4.0));
        assert_eq!(d, DVec3::new(-1.0, 4.0, 4.0));
    }

    #[test]
    fn wrap_counts_images() {
        let b = PeriodicBox { length_m: 10.0 };
        let (x, img) = b.wrap(DVec3::new(-1.0, 25.0, 3.0));
        assert_eq!(x, DVec3::new(9.0, 5.0, 3.0));
        assert_eq!(img, [-1, 2, 0]);
    }
}
