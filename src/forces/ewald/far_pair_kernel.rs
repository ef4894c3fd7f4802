//! The pair kernel of the Ewald far field: the real-space Ewald pair force minus the near part
//! that the force pass adds every step, tabulated in `s = r^2`.
//!
//! With the radial functions `C, D` of the screened kernel `erfc(a r)/r`
//! ([`super::real_space::ScreenedRadial`]), the real-space force is
//! `P [C (r + 2 z e_z) - D z^2 r]`, and the near part is `S(r)` times the bare force (`C_0 = 3/r^5`,
//! `D_0 = 15/r^7`). Beyond the switch (`S = 0`) the far pair force is the screened force itself;
//! inside, with the smooth parts `C_s = C_0 - C`, `D_s = D_0 - D` of `erf(a r)/r`
//! ([`super::real_space::smooth_radial`]) and `w = 1 - S(r)`,
//!
//! `F_j = P [(w C_0 - C_s)(r + 2 z e_z) - (w D_0 - D_s) z^2 r]`.
//!
//! Both pairs of functions are smooth in s on their range (`C, D` beyond the switch radius,
//! `C_s, D_s` everywhere), so each is interpolated by cubic Hermite polynomials on a uniform grid
//! with the exact slopes `dC/ds = -D/2`, `dD/ds = -E/2` (`E` the next radial function): no
//! division, square root or error function per pair beyond the switch. The steps keep the error
//! below 2e-8 of the bare pair force (tests/dipole_ewald.rs), 1e-10 of the rms force. Units: m,
//! N.

use super::pair_list::PairForce;
use super::real_space::{ScreenedRadial, smooth_radial};
use crate::forces::dipole_switch::Switch;
use glam::DVec3;

/// Two functions of `s` and their slopes on a uniform grid, interpolated by cubic Hermite
/// polynomials.
#[derive(Clone, Debug, PartialEq)]
struct HermiteTable {
    start_s: f64,
    inv_step_s: f64,
    /// Per grid point `[f, h f', g, h g']`, `h` the step.
    nodes: Vec<[f64; 4]>,
}

impl HermiteTable {
    /// Tabulates `values(s) = (f, f', g, g')` on `[start_s, end_s]` in `intervals` steps.
    fn new(start_s: f64, end_s: f64, intervals: usize, values: impl Fn(f64) -> [f64; 4]) -> Self {
        let step = (end_s - start_s) / intervals as f64;
        let nodes = (0..=intervals + 1)
            .map(|k| {
                let [f, df, g, dg] = values(start_s + k as f64 * step);
                [f, df * step, g, dg * step]
            })
            .collect();
        Self {
            start_s,
            inv_step_s: 1.0 / step,
            nodes,
        }
    }

    /// The interpolated `(f, g)` at `s` within the range.
    #[inline(always)]
    fn at(&self, s: f64) -> (f64, f64) {
        let u = (s - self.start_s) * self.inv_step_s;
        let k = (u as usize).min(self.nodes.len() - 2);
        let t = u - k as f64;
        let (a, b) = (&self.nodes[k], &self.nodes[k + 1]);
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        (
            h00 * a[0] + h10 * a[1] + h01 * b[0] + h11 * b[1],
            h00 * a[2] + h10 * a[3] + h01 * b[2] + h11 * b[3],
        )
    }
}

/// The far pair force of one splitting parameter, cut-off and switch.
#[derive(Clone, Debug, PartialEq)]
pub struct FarPairKernel {
    prefactor: f64,
    switch: Switch,
    outer2: f64,
    /// `C_s, D_s` on `[0, r_out^2]`.
    smooth: HermiteTable,
    /// `C, D` on `[r_out^2, r_c^2]`.
    screened: HermiteTable,
}

impl FarPairKernel {
    /// The kernel for moments of prefactor `P` (J m^3), splitting parameter `alpha` (1/m) and
    /// pairs up to `cutoff_m` (beyond the switch), with the near part of `switch` removed.
    pub fn new(prefactor: f64, alpha: f64, cutoff_m: f64, switch: Switch) -> Self {
        let outer2 = switch.outer_m * switch.outer_m;
        let a2 = alpha * alpha;
        // At most 0.01 of (a r)^2 per step for the smooth part.
        let smooth_steps = ((a2 * outer2 / 0.01).ceil() as usize).max(16);
        let smooth = HermiteTable::new(0.0, outer2, smooth_steps, |s| {
            let r = s.sqrt();
            let (c, d, e) = (
                smooth_radial(2, alpha, r),
                smooth_radial(3, alpha, r),
                smooth_radial(4, alpha, r),
            );
            [c, -0.5 * d, d, -0.5 * e]
        });
        // The screened functions fall like exp(-a^2 s) s^(-n/2), n up to 9 for the slope of D:
        // at most 0.05 of that rate per step.
        let end = (cutoff_m * cutoff_m).max(outer2 * (1.0 + 1e-9));
        let rate = a2 + 4.5 / outer2;
        let screened_steps = (((end - outer2) * rate / 0.05).ceil() as usize).max(16);
        let screened = HermiteTable::new(outer2, end, screened_steps, |s| {
            let f = ScreenedRadial::at(alpha, s.sqrt());
            [f.c, -0.5 * f.d, f.d, -0.5 * f.e]
        });
        Self {
            prefactor,
            switch,
            outer2,
            smooth,
            screened,
        }
    }
}

impl PairForce for FarPairKernel {
    /// The far pair force on j, N, for `r = x_j - x_i` within the cut-off.
    #[inline(always)]
    fn force_on_j(&self, r: DVec3) -> DVec3 {
        let s = r.length_squared();
        let (c, d) = if s >= self.outer2 {
            self.screened.at(s)
        } else {
            let (c_s, d_s) = self.smooth.at(s);
            let inv_s = 1.0 / s;
            let c0 = 3.0 * inv_s * inv_s * inv_s.sqrt();
            let w = 1.0 - self.switch.near_weight(s.sqrt());
            (w * c0 - c_s, w * 5.0 * c0 * inv_s - d_s)
        };
        let z = r.z;
        let radial = c - d * z * z;
        self.prefactor * DVec3::new(radial * r.x, radial * r.y, radial * z + 2.0 * c * z)
    }
}
