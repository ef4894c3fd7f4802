//! Rounding of the values a user reads and steps: six significant digits, or three when those
//! are within 2e-5 (relative) of the value, so that a value multiplied and divided by the live
//! controls' step factor comes back to the round number it started from, and a derived quantity
//! prints without a tail of round-off digits. Pure functions on `f64`, no units.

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
mod tests {
    use super::*;

    #[test]
    fn tidy_keeps_six_significant_digits_or_three_when_they_are_as_good() {
        assert_eq!(tidy(std::f64::consts::SQRT_2), 1.41421);
        assert_eq!(tidy(1234567.0), 1234570.0);
        assert_eq!(tidy(0.0), 0.0);
        assert_eq!(tidy(2.0000001), 2.0);
        assert_eq!(tidy(-35.35533906), -35.3553);
        assert!(tidy(f64::NAN).is_nan());
        assert_eq!(tidy(f64::INFINITY), f64::INFINITY);
    }
}
