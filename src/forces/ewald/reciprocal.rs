//! The reciprocal-space part of the Ewald dipole sum by the smooth particle-mesh method (SPME,
//! Essmann et al. 1995).
//!
//! For identical moments along +z (`P = mu0 m^2 / (4 pi)`, J m^3) in a cube of volume `V`,
//!
//! `U_rec = (2 pi P / V) sum_{k != 0} (k_z^2 / k^2) exp(-k^2 / (4 a^2)) |S(k)|^2`,
//! `S(k) = sum_j exp(i k.r_j)`,
//!
//! the Coulomb reciprocal sum of unit charges differentiated twice along z (`-d_zz` brings
//! `k_z^2`). SPME spreads the unit charges on a `K^3` mesh with B-splines of order `n`
//! ([`super::bspline`]), so that `S(k) ~ b(m) F[Q](m)` with the spline moduli `b`, and
//!
//! `U_rec = 1/2 sum_g Q(g) phi(g)`, `phi = F^-1[Psi |b|^2 F[Q]]`,
//! `Psi = (4 pi P / V) (k_z^2 / k^2) exp(-k^2 / (4 a^2))`,
//!
//! (unnormalised transforms). The force `F_j = -dU_rec/dx_j = -sum_g (dQ(g)/dx_j) phi(g)` comes
//! from the analytic derivative of the splines. k = 0 is left out: all moments are parallel, so
//! the surface term is a constant energy with no force, as is the self energy. The spline
//! interpolation does not conserve momentum exactly. Units: m, 1/m, N, J.

use super::bspline;
use super::fft3d::RealFft3d;
use glam::DVec3;
use rustfft::num_complex::Complex;
use std::f64::consts::PI;

/// The mesh, its influence function and FFT plans for one box, splitting parameter, mesh size and
/// spline order.
#[derive(Clone, Debug)]
pub struct ReciprocalMesh {
    k: usize,
    order: usize,
    box_length_m: f64,
    /// `Psi |b|^2 / P` on the half spectrum ([`RealFft3d`]), 1/m^3 (zero at m = 0), counted
    /// twice where `m_z` stands for `-m_z` too (`0 < m_z < K/2`) in the energy.
    influence: Vec<f64>,
    /// 2 where a half-spectrum mode stands for two, else 1 (per `m_z`).
    multiplicity: Vec<f64>,
    /// The spread charges `Q`, then the potential `phi / P`.
    real_mesh: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    fft: RealFft3d,
    /// Particle indices ordered by mesh column, so that consecutive particles touch nearby mesh
    /// lines, and the column starts of the counting sort.
    visit_order: Vec<u32>,
    column_start: Vec<u32>,
}

/// The spline weights and slopes of one particle along one axis, in ascending mesh order from
/// the mesh line `first`, and those lines.
struct AxisStencil<const N: usize> {
    first: usize,
    line: [usize; N],
    weight: [f64; N],
    slope: [f64; N],
}

impl<const N: usize> AxisStencil<N> {
    /// The stencil of coordinate `x` (m, any image) on a side of `k` lines spanning `length_m`;
    /// slopes (per unit of mesh coordinate) only when asked.
    #[inline(always)]
    fn of(x: f64, length_m: f64, k: usize, with_slopes: bool) -> Self {
        let (base, t) = mesh_coordinate(x, length_m, k);
        let (w, s) = if with_slopes {
            bspline::weights_and_slopes::<N>(t)
        } else {
            (bspline::weights::<N>(t), [0.0; N])
        };
        // Spline index i sits on mesh line base - i: reverse into ascending order.
        let first = (base + k + 1 - N) % k;
        Self {
            first,
            line: std::array::from_fn(|i| {
                if first + i < k {
                    first + i
                } else {
                    first + i - k
                }
            }),
            weight: std::array::from_fn(|i| w[N - 1 - i]),
            slope: std::array::from_fn(|i| s[N - 1 - i]),
        }
    }

    /// The three axes of position `x`.
    #[inline(always)]
    fn of_position(x: DVec3, length_m: f64, k: usize, with_slopes: bool) -> [Self; 3] {
        [
            Self::of(x.x, length_m, k, with_slopes),
            Self::of(x.y, length_m, k, with_slopes),
            Self::of(x.z, length_m, k, with_slopes),
        ]
    }

    /// True when the lines run straight from `first` (no wrap at the end of the side).
    #[inline(always)]
    fn straight(&self, k: usize) -> bool {
        self.first + N <= k
    }
}

/// The mesh line at or below coordinate `x` (m, any image) on a side of `k` lines spanning
/// `length_m`, and the fraction of a spacing above it.
#[inline(always)]
fn mesh_coordinate(x: f64, length_m: f64, k: usize) -> (usize, f64) {
    let sides = k as f64;
    let mut u = x / length_m * sides;
    if !(0.0..sides).contains(&u) {
        u = u.rem_euclid(sides);
    }
    // Truncation is the floor here (u >= 0) without a library call.
    let base = (u as usize).min(k - 1);
    (base, u - base as f64)
}

impl ReciprocalMesh {
    /// A mesh of `k` points per side for a cube of edge `box_length_m`, splitting parameter
    /// `alpha` (1/m) and B-splines of order `order` (4, 6 or 8, at most `k`).
    pub fn new(box_length_m: f64, alpha: f64, k: usize, order: usize) -> Self {
        assert!(
            matches!(order, 4 | 6 | 8) && order <= k,
            "order {order}, mesh {k}"
        );
        let moduli = match order {
            4 => bspline::squared_moduli::<4>(k),
            6 => bspline::squared_moduli::<6>(k),
            _ => bspline::squared_moduli::<8>(k),
        };
        let volume = box_length_m.powi(3);
        let signed = |m: usize| {
            if m <= k / 2 {
                m as f64
            } else {
                m as f64 - k as f64
            }
        };
        let wave = 2.0 * PI / box_length_m;
        let columns = k / 2 + 1;
        let mut influence = vec![0.0; k * k * columns];
        for mx in 0..k {
            let kx = wave * signed(mx);
            for my in 0..k {
                let ky = wave * signed(my);
                for mz in 0..columns {
                    let kz = wave * mz as f64;
                    let k2 = kx * kx + ky * ky + kz * kz;
                    if k2 == 0.0 {
                        continue;
                    }
                    let psi =
                        4.0 * PI / volume * kz * kz / k2 * (-k2 / (4.0 * alpha * alpha)).exp();
                    influence[(mx * k + my) * columns + mz] =
                        psi * moduli[mx] * moduli[my] * moduli[mz];
                }
            }
        }
        let multiplicity = (0..columns)
            .map(|mz| if mz == 0 || mz == k / 2 { 1.0 } else { 2.0 })
            .collect();
        Self {
            k,
            order,
            box_length_m,
            influence,
            multiplicity,
            real_mesh: vec![0.0; k * k * k],
            spectrum: vec![Complex::default(); k * k * columns],
            fft: RealFft3d::new(k),
            visit_order: Vec::new(),
            column_start: vec![0; k * k + 1],
        }
    }

    /// Adds the reciprocal-space forces (N) of moments of prefactor `P` at `position_m` to
    /// `force_n` and returns the reciprocal energy, J.
    pub fn add_forces(
        &mut self,
        prefactor: f64,
        position_m: &[DVec3],
        force_n: &mut [DVec3],
    ) -> f64 {
        self.sort_by_column(position_m);
        self.real_mesh.fill(0.0);
        match self.order {
            4 => self.spread::<4>(position_m),
            6 => self.spread::<6>(position_m),
            _ => self.spread::<8>(position_m),
        }
        self.fft.forward(&self.real_mesh, &mut self.spectrum);
        let mut twice_energy = 0.0;
        let columns = self.multiplicity.len();
        for (line, gains) in self
            .spectrum
            .chunks_exact_mut(columns)
            .zip(self.influence.chunks_exact(columns))
        {
            for ((v, g), times) in line.iter_mut().zip(gains).zip(&self.multiplicity) {
                twice_energy += times * g * v.norm_sqr();
                *v *= *g;
            }
        }
        self.fft.inverse(&mut self.spectrum, &mut self.real_mesh);
        let scale = -prefactor * self.k as f64 / self.box_length_m;
        match self.order {
            4 => self.gather::<4>(scale, position_m, force_n),
            6 => self.gather::<6>(scale, position_m, force_n),
            _ => self.gather::<8>(scale, position_m, force_n),
        }
        0.5 * prefactor * twice_energy
    }

    /// Orders the particles by the mesh column `(x, y)` they fall in (counting sort).
    fn sort_by_column(&mut self, position_m: &[DVec3]) {
        let k = self.k;
        let line = |c: f64| mesh_coordinate(c, self.box_length_m, k).0;
        let column = |x: &DVec3| line(x.x) * k + line(x.y);
        self.column_start.fill(0);
        for x in position_m {
            self.column_start[column(x) + 1] += 1;
        }
        for c in 0..k * k {
            self.column_start[c + 1] += self.column_start[c];
        }
        self.visit_order.resize(position_m.len(), 0);
        for (i, x) in position_m.iter().enumerate() {
            let slot = &mut self.column_start[column(x)];
            self.visit_order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Adds the spline weights of unit charges at `position_m` to the mesh (order `N`).
    fn spread<const N: usize>(&mut self, position_m: &[DVec3]) {
        let k = self.k;
        let mesh = &mut self.real_mesh;
        for &particle in &self.visit_order {
            let [sx, sy, sz] = AxisStencil::<N>::of_position(
                position_m[particle as usize],
                self.box_length_m,
                k,
                false,
            );
            for i in 0..N {
                for j in 0..N {
                    let row = (sx.line[i] * k + sy.line[j]) * k;
                    let wxy = sx.weight[i] * sy.weight[j];
                    if sz.straight(k) {
                        let start = row + sz.first;
                        let run: &mut [f64; N] =
                            (&mut mesh[start..start + N]).try_into().expect("N points");
                        for (q, w) in run.iter_mut().zip(&sz.weight) {
                            *q += wxy * w;
                        }
                    } else {
                        for l in 0..N {
                            mesh[row + sz.line[l]] += wxy * sz.weight[l];
                        }
                    }
                }
            }
        }
    }

    /// Adds `scale` times the potential gradient (mesh units) at each particle, the force for
    /// `scale = -P K / L`, to `force_n` (order `N`).
    fn gather<const N: usize>(&self, scale: f64, position_m: &[DVec3], force_n: &mut [DVec3]) {
        let k = self.k;
        let mesh = &self.real_mesh;
        for &particle in &self.visit_order {
            let [sx, sy, sz] = AxisStencil::<N>::of_position(
                position_m[particle as usize],
                self.box_length_m,
                k,
                true,
            );
            let mut grad = DVec3::ZERO;
            for i in 0..N {
                for j in 0..N {
                    let row = (sx.line[i] * k + sy.line[j]) * k;
                    let (mut by_weight, mut by_slope) = (0.0, 0.0);
                    if sz.straight(k) {
                        let start = row + sz.first;
                        let run: &[f64; N] =
                            (&mesh[start..start + N]).try_into().expect("N points");
                        for ((phi, w), s) in run.iter().zip(&sz.weight).zip(&sz.slope) {
                            by_weight += w * phi;
                            by_slope += s * phi;
                        }
                    } else {
                        for l in 0..N {
                            let phi = mesh[row + sz.line[l]];
                            by_weight += sz.weight[l] * phi;
                            by_slope += sz.slope[l] * phi;
                        }
                    }
                    grad += DVec3::new(
                        sx.slope[i] * sy.weight[j] * by_weight,
                        sx.weight[i] * sy.slope[j] * by_weight,
                        sx.weight[i] * sy.weight[j] * by_slope,
                    );
                }
            }
            force_n[particle as usize] += scale * grad;
        }
    }
}
