//! Cardinal B-splines, the charge-assignment functions of the smooth particle-mesh Ewald sum
//! (Essmann et al., J. Chem. Phys. 103, 8577 (1995), §3).
//!
//! `M_n(u)` is the cardinal B-spline of order `n`: `M_1` is the indicator of `[0, 1)` and
//! `M_n = M_{n-1} * M_1` (convolution), supported on `[0, n)` with `sum_k M_n(u - k) = 1`. A
//! particle at mesh coordinate `u` (position / mesh spacing, dimensionless) touches the `n` mesh
//! points `floor(u) - i`, `i = 0..n`, with weights `M_n(t + i)`, `t = u - floor(u)`. The order is
//! a compile-time constant so that the recursions unroll.

/// The weights `M_N(t + i)` and their derivatives `M_N'(t + i)` (per unit of `u`), `i = 0..N`,
/// for `t` in `[0, 1)`.
#[inline(always)]
pub fn weights_and_slopes<const N: usize>(t: f64) -> ([f64; N], [f64; N]) {
    let mut w = [0.0; N];
    w[0] = 1.0;
    for m in 2..N {
        raise_order(m, t, &mut w);
    }
    // M_N' = M_{N-1}(x) - M_{N-1}(x - 1).
    let slope = std::array::from_fn(|i| if i == 0 { w[0] } else { w[i] - w[i - 1] });
    raise_order(N, t, &mut w);
    (w, slope)
}

/// The weights `M_N(t + i)`, `i = 0..N`, alone.
#[inline(always)]
pub fn weights<const N: usize>(t: f64) -> [f64; N] {
    let mut w = [0.0; N];
    w[0] = 1.0;
    for m in 2..=N {
        raise_order(m, t, &mut w);
    }
    w
}

/// Turns the order `m - 1` weights (zero beyond index `m - 2`) into those of order `m` with
/// `M_m(x) = [x M_{m-1}(x) + (m - x) M_{m-1}(x - 1)] / (m - 1)` at `x = t + i`.
#[inline(always)]
fn raise_order<const N: usize>(m: usize, t: f64, w: &mut [f64; N]) {
    let inv = 1.0 / (m - 1) as f64;
    for i in (1..N).rev() {
        let x = t + i as f64;
        w[i] = (x * w[i] + (m as f64 - x) * w[i - 1]) * inv;
    }
    w[0] *= t * inv;
}

/// `|b(m)|^2` of Essmann's eq. 4.4 for every mesh index `m = 0..k`: the squared modulus that
/// turns the spline-interpolated structure factor into the exact one,
/// `1 / |sum_{j=0}^{N-2} M_N(j + 1) exp(2 pi i m j / K)|^2`. Even orders only: odd ones vanish
/// at `m = K/2`.
pub fn squared_moduli<const N: usize>(k: usize) -> Vec<f64> {
    assert!(N.is_multiple_of(2), "even spline orders only");
    let at_integers = weights::<N>(0.0); // M_N(i), i = 0..N: M_N(0) = 0.
    (0..k)
        .map(|m| {
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..N - 1 {
                let phase = 2.0 * std::f64::consts::PI * (m * j) as f64 / k as f64;
                re += at_integers[j + 1] * phase.cos();
                im += at_integers[j + 1] * phase.sin();
            }
            1.0 / (re * re + im * im)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order 4 in closed form on [0, 4).
    fn cubic(x: f64) -> f64 {
        match x {
            x if (0.0..1.0).contains(&x) => x.powi(3) / 6.0,
            x if (1.0..2.0).contains(&x) => {
                (-3.0 * x.powi(3) + 12.0 * x * x - 12.0 * x + 4.0) / 6.0
            }
            x if (2.0..3.0).contains(&x) => {
                (3.0 * x.powi(3) - 24.0 * x * x + 60.0 * x - 44.0) / 6.0
            }
            x if (3.0..4.0).contains(&x) => (4.0 - x).powi(3) / 6.0,
            _ => 0.0,
        }
    }

    #[test]
    fn order_four_matches_the_closed_form_and_orders_sum_to_one() {
        for t in [0.0, 0.13, 0.5, 0.91] {
            let w = weights::<4>(t);
            for (i, wi) in w.iter().enumerate() {
                assert!((wi - cubic(t + i as f64)).abs() < 1e-14, "t {t} i {i}");
            }
            let sums = [
                weights::<4>(t).iter().sum::<f64>(),
                weights::<6>(t).iter().sum(),
                weights::<8>(t).iter().sum(),
            ];
            for s in sums {
                assert!((s - 1.0).abs() < 1e-14);
            }
        }
    }

    fn check_slopes<const N: usize>() {
        let h = 1e-6;
        for t in [0.2, 0.5, 0.77] {
            let (w, s) = weights_and_slopes::<N>(t);
            let (up, down) = (weights::<N>(t + h), weights::<N>(t - h));
            for i in 0..N {
                assert!((w[i] - weights::<N>(t)[i]).abs() < 1e-15);
                let fd = (up[i] - down[i]) / (2.0 * h);
                assert!((s[i] - fd).abs() < 1e-8, "order {N} t {t} i {i}");
            }
        }
    }

    #[test]
    fn slopes_are_derivatives_of_the_weights() {
        check_slopes::<4>();
        check_slopes::<6>();
        check_slopes::<8>();
    }
}
