//! Round values for parameters a person reads or steps through: six significant digits, snapped to
//! three when those are within 2e-5 (relative), so a value stepped up and down by a live control
//! comes back to where it started and a derived charge prints as `15`, not `15.000000000000002`.

/// Rounds to six significant digits, or to three when those are within 2e-5 (relative) of `x`.
pub fn tidy(x: f64) -> f64 {
    let three = round_significant(x, 3);
    if ((x - three) / x).abs() < 2e-5 {
        three
    } else {
        round_significant(x, 6)
    }
}

/// Rounds to `digits` significant digits (0 and non-finite values unchanged).
fn round_significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

#[cfg(test)]
#[allow(clippy::approx_constant)]
mod tests {
    use super::*;

    #[test]
    fn tidy_keeps_six_significant_digits_and_snaps_to_round_values() {
        let step = std::f64::consts::SQRT_2;
        assert_eq!(tidy(std::f64::consts::SQRT_2), 1.41421);
        assert_eq!(tidy(1234567.0), 1234570.0);
        assert_eq!(tidy(0.0), 0.0);
        assert_eq!(tidy(1.41421 * step), 2.0);
        assert_eq!(tidy(2.82843 * step), 4.0);
        assert_eq!(tidy(2.12132e-3), 2.12132e-3);
        // Up and down again, many times, stays on the same values.
        let mut x = 25.0;
        for _ in 0..10 {
            x = tidy(x * step);
        }
        for _ in 0..10 {
            x = tidy(x / step);
        }
        assert_eq!(x, 25.0);
    }
}
