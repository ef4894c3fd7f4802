//! The near dipole forces of the listed pairs, four pairs at a time, for the passes over the
//! Verlet list that carry no contact or double-layer force (the hard-sphere path: its contacts are
//! in the load solve).
//!
//! Each pair `[i, j]` adds `S(r) F(r)` to particle `j` and subtracts it from `i`, with `F` the
//! force on `j` of two identical moments along +z ([`super::magnetic::parallel_dipole_force_on_j`])
//! and `S` the near weight of the multiple-time-step split ([`super::dipole_split::Switch`]).
//! The four pairs' separations, weights and forces are computed in the lanes of 256-bit vectors
//! (AVX2, chosen at run time; other machines take the scalar pass) with the same IEEE operations
//! in the same order as the scalar pass: no fused multiply-adds, the same divisions and square
//! roots, the weight's branches as lane selects. The forces are then added to the particles
//! lane by lane in pair order, so the result equals the scalar pass to the bit
//! (`tests/forces_analytic.rs` checks it against [`super::ForceField::vector_pairs`] off, on
//! chains and random suspensions with pairs in every regime of the switch). Units: SI.

use super::dipole_split::Switch;
use glam::DVec3;

/// The constants of the pass.
#[derive(Clone, Copy, Debug)]
pub struct NearDipolePass {
    /// `mu0 m^2 / (4 pi)`, N m^4.
    pub prefactor: f64,
    /// The near/far switch.
    pub switch: Switch,
    /// Box length, m.
    pub box_length_m: f64,
}

impl NearDipolePass {
    /// Adds the near dipole forces of the longest prefix of `pairs` that is a multiple of four
    /// pairs to `force_n`, four at a time, and returns its length: 0 on a machine without AVX2.
    /// The scalar pass ([`super::ForceField`]'s pass over the list) does the rest.
    pub fn add_prefix(
        &self,
        position_m: &[DVec3],
        pairs: &[[u32; 2]],
        force_n: &mut [DVec3],
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            let whole = pairs.len() / 4 * 4;
            simd.vectorize(|| self.add_x4(simd, position_m, &pairs[..whole], force_n));
            return whole;
        }
        0
    }

    /// Four pairs at a time (`pairs.len()` a multiple of four).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn add_x4(
        &self,
        simd: pulp::x86::V3,
        position_m: &[DVec3],
        pairs: &[[u32; 2]],
        force_n: &mut [DVec3],
    ) {
        use pulp::f64x4;
        let splat = |v: f64| simd.splat_f64x4(v);
        let s = self.switch;
        let (half, l) = (splat(0.5 * self.box_length_m), splat(self.box_length_m));
        let minus_half = splat(-(0.5 * self.box_length_m));
        let zero = splat(0.0);
        let one = splat(1.0);
        let (inner, outer) = (splat(s.inner_m), splat(s.outer_m));
        let width = splat(s.outer_m - s.inner_m);
        let inner2 = splat(s.inner_m * s.inner_m);
        let outer2_scalar = s.outer_m * s.outer_m;
        let outer2 = splat(outer2_scalar);
        let three_prefactor = splat(3.0 * self.prefactor);
        let (two, three, five) = (splat(2.0), splat(3.0), splat(5.0));
        // The scalar fold `c - up + down`, `up = l` above `half`, `down = l` below `-half`.
        let fold = |c: f64x4| {
            let up = simd.select_f64x4(simd.cmp_gt_f64x4(c, half), l, zero);
            let down = simd.select_f64x4(simd.cmp_lt_f64x4(c, minus_half), l, zero);
            simd.add_f64x4(simd.sub_f64x4(c, up), down)
        };
        let mut current = usize::MAX;
        let mut force_on_current = DVec3::ZERO;
        for four in pairs.chunks_exact(4) {
            let d = |k: usize| position_m[four[k][1] as usize] - position_m[four[k][0] as usize];
            let (d0, d1, d2, d3) = (d(0), d(1), d(2), d(3));
            let x = fold(f64x4(d0.x, d1.x, d2.x, d3.x));
            let y = fold(f64x4(d0.y, d1.y, d2.y, d3.y));
            let z = fold(f64x4(d0.z, d1.z, d2.z, d3.z));
            let (mul, add, sub) = (
                |a, b| simd.mul_f64x4(a, b),
                |a, b| simd.add_f64x4(a, b),
                |a, b| simd.sub_f64x4(a, b),
            );
            let r2 = add(add(mul(x, x), mul(y, y)), mul(z, z));
            // The switch: 1 within the inner radius (by r^2, then by r), 0 from the outer one.
            let r = simd.sqrt_f64x4(r2);
            let t = simd.div_f64x4(sub(r, inner), width);
            let smooth = sub(one, mul(mul(t, t), sub(three, mul(two, t))));
            let weight = simd.select_f64x4(simd.cmp_ge_f64x4(r, outer), zero, smooth);
            let weight = simd.select_f64x4(simd.cmp_le_f64x4(r, inner), one, weight);
            let weight = simd.select_f64x4(simd.cmp_le_f64x4(r2, inner2), one, weight);
            // The dipole force on j, as in `parallel_dipole_force_on_j`.
            let inv_r2 = simd.div_f64x4(one, r2);
            let inv_r5 = mul(mul(inv_r2, inv_r2), simd.sqrt_f64x4(inv_r2));
            let radial = sub(one, mul(mul(mul(five, z), z), inv_r2));
            let scale = mul(three_prefactor, inv_r5);
            let scale_radial = mul(scale, radial);
            let fx = mul(scale_radial, x);
            let fy = mul(scale_radial, y);
            let fz = mul(scale, add(mul(radial, z), mul(two, z)));
            // `DVec3::ZERO + weight * F` where the scalar pass adds a force, zero elsewhere.
            let near = simd.cmp_lt_f64x4(r2, outer2);
            let on = |f: f64x4| {
                let f = add(zero, mul(weight, f));
                let f = simd.select_f64x4(near, f, zero);
                [f.0, f.1, f.2, f.3]
            };
            let (fx, fy, fz) = (on(fx), on(fy), on(fz));
            let r2 = [r2.0, r2.1, r2.2, r2.3];
            for (k, &[i, j]) in four.iter().enumerate() {
                let (i, j) = (i as usize, j as usize);
                if i != current {
                    if current != usize::MAX {
                        force_n[current] = force_on_current;
                    }
                    current = i;
                    force_on_current = force_n[i];
                }
                if r2[k] >= outer2_scalar {
                    continue;
                }
                let fv = DVec3::new(fx[k], fy[k], fz[k]);
                force_n[j] += fv;
                force_on_current -= fv;
            }
        }
        if current != usize::MAX {
            force_n[current] = force_on_current;
        }
    }
}
