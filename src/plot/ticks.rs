//! Axis ranges, tick values and tick labels.
//!
//! A log axis has its ticks at 1, 2 and 5 of each decade; a linear one at multiples of 1, 2
//! or 5 times a power of ten. Layout offers the candidate sets densest first
//! ([`log_candidates`], [`linear_candidates`]) and labels the densest whose labels do not
//! collide; the rest of the densest set stay as unlabelled minor ticks. Labels are written for
//! their range ([`format_value`]): `1 000 s`, `2 ms`, `0.05`, `1e-5`, never a trailing `.0`; a
//! unit without prefixes (`mC/m^2`) is left to the axis title.

/// What an axis measures, for its title and tick labels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// A pure number.
    None,
    /// An SI unit whose values below 1 take a prefix (`s` gives `2 ms`, `m` gives `3 nm`).
    Si(&'static str),
    /// A unit written as is after the number (`mC/m^2`).
    Fixed(&'static str),
}

impl Unit {
    /// The symbol written in the axis title, if any.
    pub fn symbol(self) -> Option<&'static str> {
        match self {
            Unit::None => None,
            Unit::Si(s) | Unit::Fixed(s) => Some(s),
        }
    }
}

/// Which way an axis maps values to positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Position proportional to the value.
    Linear,
    /// Position proportional to the logarithm of the value (positive values only).
    Log,
}

/// `v` with as few decimals as represent it to 1e-9 of itself (at most 6).
fn decimals(v: f64) -> usize {
    let a = v.abs();
    (0..=6)
        .find(|&d| {
            let p = 10f64.powi(d as i32);
            ((v * p).round() / p - v).abs() <= 1e-9 * a.max(1e-300)
        })
        .unwrap_or(6)
}

/// Groups the digits of a whole number by threes with spaces: `12 500`.
fn group_thousands(int_part: &str) -> String {
    let (sign, digits) = match int_part.strip_prefix('-') {
        Some(rest) => ("-", rest),
        None => ("", int_part),
    };
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    format!("{sign}{out}")
}

/// A pure number written for its size: decimals from 1e-3 to below 1e6 (thousands grouped from
/// 1 000), `1e-5` or `2.5e7` outside, and no trailing zeros.
pub fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let d = decimals(v);
        let text = format!("{v:.d$}");
        let (int_part, frac) = match text.split_once('.') {
            Some((i, f)) => (i.to_string(), Some(f.to_string())),
            None => (text.clone(), None),
        };
        let int_part = if a >= 1000.0 {
            group_thousands(&int_part)
        } else {
            int_part
        };
        return match frac {
            Some(f) => format!("{int_part}.{f}"),
            None => int_part,
        };
    }
    let mut e = a.log10().floor() as i32;
    let mut m = v / 10f64.powi(e);
    if m.abs() >= 9.9995 {
        e += 1;
        m /= 10.0;
    }
    let d = decimals(m).min(3);
    let mantissa = format!("{m:.d$}");
    format!("{mantissa}e{e}")
}

/// A value with its unit: an SI unit takes the prefix that brings a value below 1 into
/// [1, 1000) (`0.002` s is `2 ms`); from 1 up the unit stays unprefixed (`1 000 s`).
pub fn format_value(v: f64, unit: Unit) -> String {
    match unit {
        Unit::None => format_number(v),
        Unit::Fixed(s) => format!("{} {s}", format_number(v)),
        Unit::Si(s) => {
            let a = v.abs();
            if v == 0.0 || !(1e-15..1.0).contains(&a) {
                return format!("{} {s}", format_number(v));
            }
            let prefixes = ["m", "µ", "n", "p", "f"];
            let k = ((-a.log10() / 3.0).ceil() as usize).clamp(1, prefixes.len());
            let scaled = v * 10f64.powi(3 * k as i32);
            // 0.000999999 rounds up to 1000 of the smaller prefix: step back up one.
            let (scaled, k) = if scaled.abs() >= 999.9995 && k > 1 {
                (scaled / 1000.0, k - 1)
            } else {
                (scaled, k)
            };
            format!("{} {}{s}", format_number(scaled), prefixes[k - 1])
        }
    }
}

/// `m * 10^e`, rounded once (dividing by an exact power of ten gives 0.005, not
/// 0.005000000000000001).
fn scaled(m: f64, e: i32) -> f64 {
    if e < 0 {
        m / 10f64.powi(-e)
    } else {
        m * 10f64.powi(e)
    }
}

/// The values 1, 2 and 5 times a power of ten within `[low, high]` (`0 < low < high`).
pub fn one_two_five(low: f64, high: f64) -> Vec<f64> {
    decade_values(low, high, &[1.0, 2.0, 5.0], 1)
}

/// `mantissas` times every `every`-th power of ten, within `[low, high]`.
fn decade_values(low: f64, high: f64, mantissas: &[f64], every: i32) -> Vec<f64> {
    let first = low.log10().floor() as i32 - 1;
    let last = high.log10().ceil() as i32 + 1;
    let tolerance = 1e-9;
    (first..=last)
        .filter(|e| e.rem_euclid(every) == 0)
        .flat_map(|e| mantissas.iter().map(move |&m| scaled(m, e)))
        .filter(|x| *x >= low * (1.0 - tolerance) && *x <= high * (1.0 + tolerance))
        .collect()
}

/// Tick sets of a log axis over `[low, high]`, densest first: 1-2-5 of each decade, then
/// every decade, every 2nd, 3rd, 5th and 10th.
pub fn log_candidates(low: f64, high: f64) -> Vec<Vec<f64>> {
    let mut sets = vec![one_two_five(low, high)];
    for every in [1, 2, 3, 5, 10] {
        sets.push(decade_values(low, high, &[1.0], every));
    }
    sets.retain(|s| !s.is_empty());
    sets.dedup();
    sets
}

/// Tick sets of a linear axis over `[low, high]`, densest first: multiples of 1, 2 and 5 times
/// powers of ten, from the step giving at most 40 ticks to the one giving a single tick.
pub fn linear_candidates(low: f64, high: f64) -> Vec<Vec<f64>> {
    let span = (high - low).abs().max(f64::MIN_POSITIVE);
    let mut e = (span / 40.0).log10().floor() as i32;
    let mut sets = Vec::new();
    while sets.len() < 30 {
        for m in [1.0, 2.0, 5.0] {
            let step = scaled(m, e);
            if span / step > 40.0 {
                continue;
            }
            let first = (low / step - 1e-9).ceil() as i64;
            let last = (high / step + 1e-9).floor() as i64;
            let set: Vec<f64> = (first..=last)
                .map(|k| {
                    let v = k as f64 * step;
                    // 0.30000000000000004 is 0.3.
                    let d = (-e).max(0) as usize + 1;
                    format!("{v:.d$}").parse().unwrap_or(v)
                })
                .collect();
            if set.len() <= 1 {
                if !set.is_empty() {
                    sets.push(set);
                }
                return sets;
            }
            sets.push(set);
        }
        e += 1;
    }
    sets
}

/// A range covering `[low, high]` that ends on ticks: on a log axis the nearest 1-2-5 values
/// outside it, on a linear one the nearest multiples of the step giving about five ticks.
/// A single value or an empty range is widened first (by a factor of 2 or by 1).
pub fn nice_range(low: f64, high: f64, scale: Scale) -> (f64, f64) {
    match scale {
        Scale::Log => {
            let (mut low, mut high) = (low, high);
            if !(low > 0.0 && low.is_finite()) {
                low = 1.0;
            }
            if !(high.is_finite() && high > low) {
                high = low.max(high) * 2.0;
                low /= 2.0;
            }
            let below = one_two_five(low / 10.0, low);
            let above = one_two_five(high, high * 10.0);
            (
                below.last().copied().unwrap_or(low),
                above.first().copied().unwrap_or(high),
            )
        }
        Scale::Linear => {
            let (mut low, mut high) = (low, high);
            // Also when either is NaN.
            if high.partial_cmp(&low) != Some(std::cmp::Ordering::Greater) {
                low -= 1.0;
                high += 1.0;
            }
            let raw = (high - low) / 5.0;
            let e = raw.log10().floor() as i32;
            let step = [1.0, 2.0, 5.0, 10.0]
                .iter()
                .map(|&m| scaled(m, e))
                .find(|&s| s >= raw)
                .unwrap_or(scaled(10.0, e));
            // 0.6000000000000001 is 0.6.
            let clean = |k: f64| {
                let d = (-e).max(0) as usize + 1;
                format!("{:.d$}", k * step).parse().unwrap_or(k * step)
            };
            (
                clean((low / step + 1e-9).floor()),
                clean((high / step - 1e-9).ceil()),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_for_their_range_without_a_trailing_point_zero() {
        assert_eq!(format_number(2_000.0), "2 000");
        assert_eq!(format_number(10_000.0), "10 000");
        assert_eq!(format_number(12_500.5), "12 500.5");
        assert_eq!(format_number(500.0), "500");
        assert_eq!(format_number(0.05), "0.05");
        assert_eq!(format_number(0.005000000000000001), "0.005");
        assert_eq!(format_number(2.5), "2.5");
        assert_eq!(format_number(1e-5), "1e-5");
        assert_eq!(format_number(2.5e-7), "2.5e-7");
        assert_eq!(format_number(3e7), "3e7");
        assert_eq!(format_number(-1.5), "-1.5");
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_value(1_000.0, Unit::Si("s")), "1 000 s");
        assert_eq!(format_value(0.002, Unit::Si("s")), "2 ms");
        assert_eq!(format_value(5e-7, Unit::Si("s")), "500 ns");
        assert_eq!(format_value(3e-9, Unit::Si("m")), "3 nm");
        assert_eq!(format_value(1.0, Unit::Si("s")), "1 s");
        assert_eq!(format_value(2.0, Unit::Fixed("mC/m^2")), "2 mC/m^2");
    }

    #[test]
    fn log_axes_tick_at_one_two_and_five_and_thin_to_decades() {
        assert_eq!(
            one_two_five(1_000.0, 13_200.0),
            [1_000.0, 2_000.0, 5_000.0, 10_000.0]
        );
        assert_eq!(one_two_five(1.1, 4.0), [2.0]);
        assert_eq!(
            one_two_five(0.003, 0.3),
            [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
        );
        let sets = log_candidates(1e-3, 1e3);
        assert_eq!(sets[0].len(), 19);
        assert_eq!(sets[1], [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0, 1e3]);
        assert_eq!(sets[2], [1e-2, 1.0, 100.0]);
        assert_eq!(nice_range(1_516.4, 3_230.8, Scale::Log), (1_000.0, 5_000.0));
        assert_eq!(nice_range(2.0, 2.0, Scale::Log), (1.0, 5.0));
    }

    #[test]
    fn linear_axes_tick_at_round_steps_densest_first() {
        let sets = linear_candidates(0.0, 3.0);
        assert!(sets.windows(2).all(|w| w[0].len() >= w[1].len()));
        assert!(
            sets.iter()
                .any(|s| s == &[0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
        );
        assert!(sets.iter().any(|s| s == &[0.0, 1.0, 2.0, 3.0]));
        assert!(sets.iter().flatten().all(|v| format_number(*v).len() <= 5));
        assert_eq!(nice_range(0.0, 2.7, Scale::Linear), (0.0, 3.0));
        assert_eq!(nice_range(0.2, 0.83, Scale::Linear), (0.2, 1.0));
        assert_eq!(nice_range(0.0, 3.16, Scale::Linear), (0.0, 4.0));
    }
}
