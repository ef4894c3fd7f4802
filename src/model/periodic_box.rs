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
        let mut wrapped = x;
        let mut shift = [0i32; 3];
        for k in 0..3 {
            let c = x[k];
            // After a step a coordinate is at most one box length outside: two compares do;
            // anything farther (set-up, tests) takes the general floor.
            let (w, s) = if (0.0..l).contains(&c) {
                (c, 0)
            } else if (-l..0.0).contains(&c) {
                (c + l, -1)
            } else if (l..2.0 * l).contains(&c) {
                (c - l, 1)
            } else {
                let n = (c / l).floor();
                (c - l * n, n as i32)
            };
            // Round-off can leave a coordinate at exactly L; fold it back to 0.
            let (w, s) = if w >= l { (w - l, s + 1) } else { (w, s) };
            wrapped[k] = w;
            shift[k] = s;
        }
        (wrapped, shift)
    }

    /// Volume of the box, m^3.
    pub fn volume_m3(&self) -> f64 {
        self.length_m.powi(3)
    }
}

/// The minimum image of the separation `d = x_j - x_i` of two positions wrapped into the box
/// (so `|d| < L` on each axis), with `half = L / 2` and `l = L`: each component folded into
/// `[-L/2, L/2]` by two compares instead of the rounding call of
/// [`PeriodicBox::minimum_image`], which it equals except at a component of exactly `L/2`.
#[inline(always)]
pub fn wrapped_minimum_image(d: DVec3, half: f64, l: f64) -> DVec3 {
    // Written as selects so the compiler emits branch-free code.
    let fold = |c: f64| {
        let up = if c > half { l } else { 0.0 };
        let down = if c < -half { l } else { 0.0 };
        c - up + down
    };
    DVec3::new(fold(d.x), fold(d.y), fold(d.z))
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
    fn wrapped_minimum_image_agrees_with_the_rounding_one() {
        let b = PeriodicBox { length_m: 10.0 };
        let (half, l) = (0.5 * b.length_m, b.length_m);
        for (k, xi) in [0.0, 0.3, 4.9, 5.1, 9.99].into_iter().enumerate() {
            for xj in [0.0, 0.7, 2.5, 7.4, 9.5, 9.999] {
                let d = DVec3::new(xj - xi, xi - xj, (xj - xi) * 0.5 + k as f64);
                assert_eq!(wrapped_minimum_image(d, half, l), b.minimum_image(d), "{d}");
            }
        }
    }

    #[test]
    fn wrap_folds_every_range_into_the_box() {
        let b = PeriodicBox { length_m: 10.0 };
        for (x, w, img) in [
            (3.0, 3.0, 0),
            (-0.5, 9.5, -1),
            (10.0, 0.0, 1),
            (19.5, 9.5, 1),
            (-23.0, 7.0, -3),
            (35.0, 5.0, 3),
        ] {
            let (p, i) = b.wrap(DVec3::new(x, 0.0, 0.0));
            assert!((p.x - w).abs() < 1e-12 && i[0] == img, "{x}: {p} {i:?}");
            assert!((0.0..10.0).contains(&p.x));
        }
        // -1e-17 + 10 rounds to 10: it must fold to 0 with the image count kept consistent.
        let (p, i) = b.wrap(DVec3::new(-1e-17, 0.0, 0.0));
        assert!((0.0..10.0).contains(&p.x), "{p}");
        assert!((p.x + i[0] as f64 * 10.0 - -1e-17).abs() < 1e-12);
    }

    #[test]
    fn wrap_counts_images() {
        let b = PeriodicBox { length_m: 10.0 };
        let (x, img) = b.wrap(DVec3::new(-1.0, 25.0, 3.0));
        assert_eq!(x, DVec3::new(9.0, 5.0, 3.0));
        assert_eq!(img, [-1, 2, 0]);
    }
}
