//! The dipole pair forces four pairs at a time: the near pass over the Verlet list when it
//! carries no contact or double-layer force (the hard-sphere path: its contacts are in the load
//! solve), and the rows of the all-pairs far field of the multiple-time-step split.
//!
//! A pair `r = x_j - x_i` adds `w F(r)` to particle `j` and subtracts it from `i`, with `F` the
//! force on `j` of two identical moments along +z ([`super::magnetic::parallel_dipole_force_on_j`])
//! and `w` the near weight `S(r)` or the far weight `1 - S(r)` of the split
//! ([`super::dipole_switch::Switch`]). The four pairs' separations, weights and forces are
//! computed in the lanes of 256-bit vectors (AVX2, chosen at run time; other machines take the
//! scalar passes) with the same IEEE operations in the same order as the scalar passes: no fused
//! multiply-adds, the same divisions and square roots, the weight's branches as lane selects.
//! Two fours are computed before either is added, so their divisions and square roots overlap.
//! The forces are then added to the particles lane by lane in pair order, so the result equals
//! the scalar pass to the bit (`tests/fast_paths.rs` checks both passes against
//! [`super::ForceField::vector_pairs`] off, on chains and random suspensions with pairs in every
//! regime of the switch). Units: SI.

use super::dipole_switch::Switch;
use glam::DVec3;

/// The constants of the passes.
#[derive(Clone, Copy, Debug)]
pub struct DipoleLanes {
    /// `mu0 m^2 / (4 pi)`, N m^4.
    pub prefactor: f64,
    /// The near/far switch.
    pub switch: Switch,
    /// Box length, m.
    pub box_length_m: f64,
}

impl DipoleLanes {
    /// Adds the near forces `S F` of the longest prefix of `pairs` (ordered by their first
    /// particle) that is a multiple of four pairs to `force_n`, and returns its length: 0 on a
    /// machine without AVX2. The scalar pass ([`super::ForceField`]'s pass over the list) does
    /// the rest.
    pub fn add_near_prefix(
        &self,
        position_m: &[DVec3],
        pairs: &[[u32; 2]],
        force_n: &mut [DVec3],
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            let whole = pairs.len() / 4 * 4;
            simd.vectorize(Pass {
                lanes: self,
                simd,
                position_m,
                force_n,
                work: Work::Near(&pairs[..whole]),
            });
            return whole;
        }
        0
    }

    /// Adds the far forces `(1 - S) F` of the pair rows `rows` (every `j > i`) to `force_n`, as
    /// [`super::pair_sum`]'s scalar rows do, and returns true; false, adding nothing, on a
    /// machine without AVX2.
    pub fn add_far_rows(
        &self,
        position_m: &[DVec3],
        rows: std::ops::Range<usize>,
        force_n: &mut [DVec3],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            simd.vectorize(Pass {
                lanes: self,
                simd,
                position_m,
                force_n,
                work: Work::FarRows(rows),
            });
            return true;
        }
        false
    }

    /// Four pairs at a time (`pairs.len()` a multiple of four).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn near_x4(
        &self,
        simd: pulp::x86::V3,
        position_m: &[DVec3],
        pairs: &[[u32; 2]],
        force_n: &mut [DVec3],
    ) {
        let k = Kernel::new(simd, self);
        let outer2 = self.switch.outer_m * self.switch.outer_m;
        let mut run = super::pair_sum::RunSum::new();
        // Two fours computed before either is added: their divisions and square roots overlap
        // (the sums still take the pairs in order).
        let mut eights = pairs.chunks_exact(8);
        for eight in &mut eights {
            let (a, b) = eight.split_at(4);
            let (fa, fb) = (k.near_four(position_m, a), k.near_four(position_m, b));
            add_near_four(a, fa, outer2, &mut run, force_n);
            add_near_four(b, fb, outer2, &mut run, force_n);
        }
        for four in eights.remainder().chunks_exact(4) {
            let f = k.near_four(position_m, four);
            add_near_four(four, f, outer2, &mut run, force_n);
        }
        run.store(force_n);
    }

    /// The far rows, eight partners `j` at a time (two fours), then four, and the last few one
    /// at a time.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn far_rows_x4(
        &self,
        simd: pulp::x86::V3,
        position_m: &[DVec3],
        rows: std::ops::Range<usize>,
        force_n: &mut [DVec3],
    ) {
        let k = Kernel::new(simd, self);
        let n = position_m.len();
        // The last few partners of a row, one at a time as the scalar rows take them.
        let outer2 = self.switch.outer_m * self.switch.outer_m;
        let tail = |r: DVec3| {
            super::dipole_switch::far_force_on_j(self.prefactor, &self.switch, outer2, r)
        };
        for i in rows {
            let xi = position_m[i];
            let mut fi = DVec3::ZERO;
            let mut j = i + 1;
            // Two fours computed before either is added: their divisions and square roots
            // overlap (the sums still take the pairs in order).
            while j + 8 <= n {
                let a = k.far_four(xi, &position_m[j..j + 4]);
                let b = k.far_four(xi, &position_m[j + 4..j + 8]);
                for (q, f) in a.into_iter().chain(b).enumerate() {
                    fi -= f;
                    force_n[j + q] += f;
                }
                j += 8;
            }
            while j + 4 <= n {
                for (q, f) in k
                    .far_four(xi, &position_m[j..j + 4])
                    .into_iter()
                    .enumerate()
                {
                    fi -= f;
                    force_n[j + q] += f;
                }
                j += 4;
            }
            let l = self.box_length_m;
            super::pair_sum::accumulate_partners(position_m, l, i, j..n, &tail, &mut fi, force_n);
            force_n[i] += fi;
        }
    }
}

/// A pass run inside [`pulp::x86::V3::vectorize`], where AVX2 is enabled. Its `call` is inlined
/// there by force: a closure is inlined only at the compiler's discretion, and one that is not
/// runs every lane operation as a call, an order of magnitude slower.
#[cfg(target_arch = "x86_64")]
struct Pass<'a> {
    lanes: &'a DipoleLanes,
    simd: pulp::x86::V3,
    position_m: &'a [DVec3],
    force_n: &'a mut [DVec3],
    work: Work<'a>,
}

/// The pairs of a [`Pass`].
#[cfg(target_arch = "x86_64")]
enum Work<'a> {
    /// Listed pairs, a multiple of four.
    Near(&'a [[u32; 2]]),
    /// Rows of the pair triangle.
    FarRows(std::ops::Range<usize>),
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for Pass<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let Pass {
            lanes,
            simd,
            position_m,
            force_n,
            work,
        } = self;
        match work {
            Work::Near(pairs) => lanes.near_x4(simd, position_m, pairs, force_n),
            Work::FarRows(rows) => lanes.far_rows_x4(simd, position_m, rows, force_n),
        }
    }
}

/// Adds the near forces `f` of four listed pairs (squared separations `r2`) in pair order: to
/// the second particle, and from the first through the run sum; pairs beyond `outer2` add
/// nothing.
#[inline(always)]
fn add_near_four(
    four: &[[u32; 2]],
    (f, r2): ([DVec3; 4], [f64; 4]),
    outer2: f64,
    run: &mut super::pair_sum::RunSum,
    force_n: &mut [DVec3],
) {
    for (q, &[i, j]) in four.iter().enumerate() {
        run.enter(i as usize, force_n);
        if r2[q] < outer2 {
            force_n[j as usize] += f[q];
            run.subtract(f[q]);
        }
    }
}

/// The four lanes of a vector, in order.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn lanes(v: pulp::f64x4) -> [f64; 4] {
    [v.0, v.1, v.2, v.3]
}

/// The splatted constants of the lane kernels.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Kernel {
    simd: pulp::x86::V3,
    zero: pulp::f64x4,
    one: pulp::f64x4,
    two: pulp::f64x4,
    three: pulp::f64x4,
    five: pulp::f64x4,
    half: pulp::f64x4,
    minus_half: pulp::f64x4,
    length: pulp::f64x4,
    inner: pulp::f64x4,
    outer: pulp::f64x4,
    width: pulp::f64x4,
    inner2: pulp::f64x4,
    outer2: pulp::f64x4,
    three_prefactor: pulp::f64x4,
}

#[cfg(target_arch = "x86_64")]
impl Kernel {
    #[inline(always)]
    fn new(simd: pulp::x86::V3, c: &DipoleLanes) -> Self {
        let splat = |v: f64| simd.splat_f64x4(v);
        let (l, s) = (c.box_length_m, c.switch);
        Self {
            simd,
            zero: splat(0.0),
            one: splat(1.0),
            two: splat(2.0),
            three: splat(3.0),
            five: splat(5.0),
            half: splat(0.5 * l),
            minus_half: splat(-(0.5 * l)),
            length: splat(l),
            inner: splat(s.inner_m),
            outer: splat(s.outer_m),
            width: splat(s.outer_m - s.inner_m),
            inner2: splat(s.inner_m * s.inner_m),
            outer2: splat(s.outer_m * s.outer_m),
            three_prefactor: splat(3.0 * c.prefactor),
        }
    }

    /// The minimum images of four separations (the scalar fold `c - up + down`, `up = l` above
    /// `half`, `down = l` below `-half`) and their squared lengths `(x x + y y) + z z`.
    #[inline(always)]
    fn separation(&self, d: [DVec3; 4]) -> (pulp::f64x4, pulp::f64x4, pulp::f64x4, pulp::f64x4) {
        let simd = self.simd;
        let fold = |c: pulp::f64x4| {
            let up = simd.select_f64x4(simd.cmp_gt_f64x4(c, self.half), self.length, self.zero);
            let down = simd.select_f64x4(
                simd.cmp_lt_f64x4(c, self.minus_half),
                self.length,
                self.zero,
            );
            simd.add_f64x4(simd.sub_f64x4(c, up), down)
        };
        let x = fold(pulp::f64x4(d[0].x, d[1].x, d[2].x, d[3].x));
        let y = fold(pulp::f64x4(d[0].y, d[1].y, d[2].y, d[3].y));
        let z = fold(pulp::f64x4(d[0].z, d[1].z, d[2].z, d[3].z));
        let r2 = simd.add_f64x4(
            simd.add_f64x4(simd.mul_f64x4(x, x), simd.mul_f64x4(y, y)),
            simd.mul_f64x4(z, z),
        );
        (x, y, z, r2)
    }

    /// The near forces `S F` on the second particles of four listed pairs, and the pairs'
    /// squared separations.
    #[inline(always)]
    fn near_four(&self, position_m: &[DVec3], four: &[[u32; 2]]) -> ([DVec3; 4], [f64; 4]) {
        let simd = self.simd;
        let d = |q: usize| position_m[four[q][1] as usize] - position_m[four[q][0] as usize];
        let (x, y, z, r2) = self.separation([d(0), d(1), d(2), d(3)]);
        // The near weight as the scalar pass takes it: 1 within the inner radius by r^2, else
        // `Switch::near_weight(sqrt(r^2))` (not computed when every lane is inside).
        let inner2 = self.inner2.0;
        let weight = if lanes(r2).iter().all(|&r2| r2 <= inner2) {
            self.one
        } else {
            simd.select_f64x4(
                simd.cmp_le_f64x4(r2, self.inner2),
                self.one,
                self.near_weight(simd.sqrt_f64x4(r2)),
            )
        };
        let (fx, fy, fz) = self.dipole_force(x, y, z, r2);
        // `DVec3::ZERO + weight * F`, as the scalar pass adds it.
        let weighted = |f| lanes(simd.add_f64x4(self.zero, simd.mul_f64x4(weight, f)));
        let (fx, fy, fz) = (weighted(fx), weighted(fy), weighted(fz));
        (
            [0, 1, 2, 3].map(|q| DVec3::new(fx[q], fy[q], fz[q])),
            lanes(r2),
        )
    }

    /// The far forces `(1 - S) F` on the four partners `p` of a particle at `xi`.
    #[inline(always)]
    fn far_four(&self, xi: DVec3, p: &[DVec3]) -> [DVec3; 4] {
        let simd = self.simd;
        let (x, y, z, r2) = self.separation([p[0] - xi, p[1] - xi, p[2] - xi, p[3] - xi]);
        let (fx, fy, fz) = self.dipole_force(x, y, z, r2);
        // `F * (1 - S(sqrt(r^2)))` within the outer radius, `F` beyond (times 1). Most fours
        // of a row lie wholly beyond it, and `F * 1` is `F` to the bit, so only a four with a
        // lane inside computes the weight.
        let outer2 = self.outer2.0;
        let (fx, fy, fz) = if lanes(r2).iter().any(|&r2| r2 < outer2) {
            let weight = simd.select_f64x4(
                simd.cmp_lt_f64x4(r2, self.outer2),
                simd.sub_f64x4(self.one, self.near_weight(simd.sqrt_f64x4(r2))),
                self.one,
            );
            let weighted = |f| lanes(simd.mul_f64x4(f, weight));
            (weighted(fx), weighted(fy), weighted(fz))
        } else {
            (lanes(fx), lanes(fy), lanes(fz))
        };
        [0, 1, 2, 3].map(|q| DVec3::new(fx[q], fy[q], fz[q]))
    }

    /// `Switch::near_weight(r)`: 1 to the inner radius, 0 from the outer one, the smoothstep
    /// `1 - t t (3 - 2 t)` between.
    #[inline(always)]
    fn near_weight(&self, r: pulp::f64x4) -> pulp::f64x4 {
        let simd = self.simd;
        let t = simd.div_f64x4(simd.sub_f64x4(r, self.inner), self.width);
        let cubic = simd.mul_f64x4(
            simd.mul_f64x4(t, t),
            simd.sub_f64x4(self.three, simd.mul_f64x4(self.two, t)),
        );
        let smooth = simd.sub_f64x4(self.one, cubic);
        let weight = simd.select_f64x4(simd.cmp_ge_f64x4(r, self.outer), self.zero, smooth);
        simd.select_f64x4(simd.cmp_le_f64x4(r, self.inner), self.one, weight)
    }

    /// `parallel_dipole_force_on_j` of four separations.
    #[inline(always)]
    fn dipole_force(
        &self,
        x: pulp::f64x4,
        y: pulp::f64x4,
        z: pulp::f64x4,
        r2: pulp::f64x4,
    ) -> (pulp::f64x4, pulp::f64x4, pulp::f64x4) {
        let simd = self.simd;
        let (mul, add, sub) = (
            |a, b| simd.mul_f64x4(a, b),
            |a, b| simd.add_f64x4(a, b),
            |a, b| simd.sub_f64x4(a, b),
        );
        let inv_r2 = simd.div_f64x4(self.one, r2);
        let inv_r5 = mul(mul(inv_r2, inv_r2), simd.sqrt_f64x4(inv_r2));
        let radial = sub(self.one, mul(mul(mul(self.five, z), z), inv_r2));
        let scale = mul(self.three_prefactor, inv_r5);
        let scale_radial = mul(scale, radial);
        (
            mul(scale_radial, x),
            mul(scale_radial, y),
            mul(scale, add(mul(radial, z), mul(self.two, z))),
        )
    }
}
