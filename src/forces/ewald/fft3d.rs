//! The 3D discrete Fourier transform of a real cubic `K^3` mesh (K even) and its inverse, as 1D
//! transforms (rustfft) along each axis. Layouts: the real mesh `(x K + y) K + z`, the spectrum
//! `(m_x K + m_y) (K/2 + 1) + m_z` for `m_z = 0..=K/2` (the rest follows from
//! `F(-m) = conj F(m)`). Both directions are unnormalised: forward
//! `F(m) = sum_g a(g) exp(-2 pi i m.g / K)`, inverse `sum_m F(m) exp(+2 pi i m.g / K)` over all
//! `K^3` modes, so inverse after forward multiplies by `K^3`.
//!
//! Along z each real row is transformed as a complex row of half the length, `c_j = a_2j +
//! i a_2j+1`, and untangled: with `C = F[c]`, `E_k = (C_k + conj C_{K/2-k}) / 2` and
//! `O_k = (C_k - conj C_{K/2-k}) / 2i` are the transforms of the even and odd samples, and
//! `A_k = E_k + exp(-2 pi i k / K) O_k`. The other two axes are complex transforms of the
//! `K/2 + 1` columns, gathered a plane at a time.

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// The plans, twiddles and scratch of one mesh size.
#[derive(Clone)]
pub struct RealFft3d {
    k: usize,
    /// `K/2 + 1`, the z-columns of the spectrum.
    columns: usize,
    row_forward: Arc<dyn Fft<f64>>,
    row_inverse: Arc<dyn Fft<f64>>,
    line_forward: Arc<dyn Fft<f64>>,
    line_inverse: Arc<dyn Fft<f64>>,
    /// `exp(-2 pi i k / K)`, `k = 0..=K/2`.
    twiddle: Vec<Complex<f64>>,
    /// A plane of lines gathered from a strided axis.
    lines: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl std::fmt::Debug for RealFft3d {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RealFft3d({}^3)", self.k)
    }
}

impl RealFft3d {
    /// Plans for a mesh of `k` (even) points per side.
    pub fn new(k: usize) -> Self {
        assert!(k >= 2 && k.is_multiple_of(2), "an even mesh, not {k}");
        let mut planner = FftPlanner::new();
        let plans = [
            planner.plan_fft_forward(k / 2),
            planner.plan_fft_inverse(k / 2),
            planner.plan_fft_forward(k),
            planner.plan_fft_inverse(k),
        ];
        let scratch_len = plans
            .iter()
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        let [row_forward, row_inverse, line_forward, line_inverse] = plans;
        let columns = k / 2 + 1;
        Self {
            k,
            columns,
            row_forward,
            row_inverse,
            line_forward,
            line_inverse,
            twiddle: (0..columns)
                .map(|j| {
                    Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * j as f64 / k as f64)
                })
                .collect(),
            lines: vec![Complex::default(); k * columns],
            scratch: vec![Complex::default(); scratch_len],
        }
    }

    /// Length of the spectrum, `K^2 (K/2 + 1)`.
    pub fn spectrum_len(&self) -> usize {
        self.k * self.k * self.columns
    }

    /// `spectrum = F[real]`.
    pub fn forward(&mut self, real: &[f64], spectrum: &mut [Complex<f64>]) {
        let (k, half) = (self.k, self.k / 2);
        assert!(real.len() == k * k * k && spectrum.len() == self.spectrum_len());
        for (row, out) in real
            .chunks_exact(k)
            .zip(spectrum.chunks_exact_mut(self.columns))
        {
            for (j, c) in out[..half].iter_mut().enumerate() {
                *c = Complex::new(row[2 * j], row[2 * j + 1]);
            }
            self.row_forward
                .process_with_scratch(&mut out[..half], &mut self.scratch);
            self.untangle(out);
        }
        let line = Arc::clone(&self.line_forward);
        self.transform_x_and_y(spectrum, &*line);
    }

    /// `real = F^-1[spectrum]` (unnormalised); the spectrum is overwritten.
    pub fn inverse(&mut self, spectrum: &mut [Complex<f64>], real: &mut [f64]) {
        let (k, half) = (self.k, self.k / 2);
        assert!(real.len() == k * k * k && spectrum.len() == self.spectrum_len());
        let line = Arc::clone(&self.line_inverse);
        self.transform_x_and_y(spectrum, &*line);
        for (row, out) in spectrum
            .chunks_exact_mut(self.columns)
            .zip(real.chunks_exact_mut(k))
        {
            self.tangle(row);
            self.row_inverse
                .process_with_scratch(&mut row[..half], &mut self.scratch);
            for (j, c) in row[..half].iter().enumerate() {
                out[2 * j] = c.re;
                out[2 * j + 1] = c.im;
            }
        }
    }

    /// The half-length transform `C` of a row (first K/2 entries) into its real transform `A`
    /// (all K/2 + 1 entries), in place.
    fn untangle(&self, row: &mut [Complex<f64>]) {
        let half = self.k / 2;
        let c0 = row[0];
        row[0] = Complex::new(c0.re + c0.im, 0.0);
        row[half] = Complex::new(c0.re - c0.im, 0.0);
        for j in 1..=half / 2 {
            let (a, b) = (row[j], row[half - j]);
            let even = 0.5 * (a + b.conj());
            let odd = Complex::new(0.0, -0.5) * (a - b.conj());
            row[j] = even + self.twiddle[j] * odd;
            row[half - j] = even.conj() + self.twiddle[half - j] * odd.conj();
        }
    }

    /// The inverse of [`Self::untangle`] (times 2): the half-length spectrum whose inverse
    /// transform interleaves the even and odd samples.
    fn tangle(&self, row: &mut [Complex<f64>]) {
        let half = self.k / 2;
        let i = Complex::new(0.0, 1.0);
        for j in 0..=half / 2 {
            let (a, b) = (row[j], row[half - j]);
            let even = a + b.conj();
            let odd = (a - b.conj()) * self.twiddle[j].conj();
            row[j] = even + i * odd;
            // At K/2 - j the even part is conj(even) and, as exp(-2 pi i (K/2) / K) = -1, the odd
            // part conj(odd).
            if j > 0 {
                row[half - j] = even.conj() + i * odd.conj();
            }
        }
    }

    /// Transforms the K/2 + 1 z-columns along y, then along x.
    fn transform_x_and_y(&mut self, spectrum: &mut [Complex<f64>], fft: &dyn Fft<f64>) {
        let (k, m) = (self.k, self.columns);
        // y: transpose each x-plane (y, m_z) -> (m_z, y), transform its rows, transpose back.
        for plane in spectrum.chunks_exact_mut(k * m) {
            transpose(plane, &mut self.lines, k, m);
            fft.process_with_scratch(&mut self.lines, &mut self.scratch);
            transpose(&self.lines, plane, m, k);
        }
        // x: for each y, gather the (x, m_z) slab as rows along x, transform, scatter back.
        for y in 0..k {
            for x in 0..k {
                let row = &spectrum[(x * k + y) * m..(x * k + y + 1) * m];
                for (z, v) in row.iter().enumerate() {
                    self.lines[z * k + x] = *v;
                }
            }
            fft.process_with_scratch(&mut self.lines, &mut self.scratch);
            for x in 0..k {
                let row = &mut spectrum[(x * k + y) * m..(x * k + y + 1) * m];
                for (z, v) in row.iter_mut().enumerate() {
                    *v = self.lines[z * k + x];
                }
            }
        }
    }
}

/// `to[c rows + r] = from[r cols + c]` for a `rows x cols` block.
fn transpose(from: &[Complex<f64>], to: &mut [Complex<f64>], rows: usize, cols: usize) {
    const TILE: usize = 16;
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            for r in r0..(r0 + TILE).min(rows) {
                for c in c0..(c0 + TILE).min(cols) {
                    to[c * rows + r] = from[r * cols + c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_sum_and_inverts() {
        for k in [4, 6, 10] {
            let original: Vec<f64> = (0..k * k * k)
                .map(|g| (g as f64 * 0.37).sin() + 0.2)
                .collect();
            let mut fft = RealFft3d::new(k);
            let mut spectrum = vec![Complex::default(); fft.spectrum_len()];
            fft.forward(&original, &mut spectrum);
            let index = |x: usize, y: usize, z: usize| (x * k + y) * k + z;
            for mx in 0..k {
                for my in [0, 1, k - 1] {
                    for mz in 0..=k / 2 {
                        let mut direct = Complex::default();
                        for x in 0..k {
                            for y in 0..k {
                                for z in 0..k {
                                    let phase = -2.0
                                        * std::f64::consts::PI
                                        * (mx * x + my * y + mz * z) as f64
                                        / k as f64;
                                    direct +=
                                        original[index(x, y, z)] * Complex::from_polar(1.0, phase);
                                }
                            }
                        }
                        let got = spectrum[(mx * k + my) * (k / 2 + 1) + mz];
                        assert!((got - direct).norm() < 1e-10, "k {k} m ({mx}, {my}, {mz})");
                    }
                }
            }
            let mut back = vec![0.0; k * k * k];
            fft.inverse(&mut spectrum, &mut back);
            for (a, b) in back.iter().zip(&original) {
                assert!((a / (k * k * k) as f64 - b).abs() < 1e-12, "k {k}");
            }
        }
    }
}
