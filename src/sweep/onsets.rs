//! The report's thresholds: where a curve of seed means crosses a level (the onset of hindered
//! aggregation, a singlet ratio of [`ONSET_SINGLETS`]), and which points may set it.
//!
//! A point whose seeds a run budget stopped short of the plan's duration holds early-time
//! values (a singlet ratio at a few per cent of the run is mid-aggregation), so a threshold is
//! taken from the points that reached the duration only, and names the short points it left
//! out with the time they reached. A value read at a short point says so. Curves are
//! `(x, mean, standard error)` sorted by x; short points are `(x, reached time in s)`.

use super::plan::Plan;
use super::report::{ONSET_SINGLETS, pm, seconds};
use super::tables::PointValue;

/// The smallest x where the mean of `c` reaches `level` (linear between points, in ln x if `log`).
pub fn crossing(c: &[(f64, f64, f64)], level: f64, log: bool) -> Option<f64> {
    let t = |x: f64| if log { x.ln() } else { x };
    if let Some(first) = c.first()
        && first.1 >= level
    {
        return Some(first.0);
    }
    c.windows(2).find_map(|w| {
        let ((x0, y0, _), (x1, y1, _)) = (w[0], w[1]);
        (y0 < level && y1 >= level).then(|| {
            let f = (level - y0) / (y1 - y0);
            let x = t(x0) + f * (t(x1) - t(x0));
            if log { x.exp() } else { x }
        })
    })
}

/// The points of a curve whose seeds did not all reach the plan's duration: (x, reached time).
/// Every metric of a point is taken at the same reached time, so the singlet ratio's stand for all.
pub fn short_of(plan: &Plan, values: &[PointValue], series: &str, curve: &str) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = values
        .iter()
        .filter(|v| v.metric == "singlet_ratio" && v.short)
        .filter(|v| plan.points[v.point].series == series && plan.points[v.point].curve == curve)
        .map(|v| (plan.points[v.point].x, v.reached_s))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// The points of `c` that reached the plan's duration (those not in `short`).
pub fn full_only(c: &[(f64, f64, f64)], short: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    c.iter()
        .filter(|p| !short.iter().any(|s| s.0 == p.0))
        .copied()
        .collect()
}

/// The onset x of a curve, from its points that reached the duration only (a value at a few
/// per cent of the run is an early-time singlet ratio, not the curve's), and whether it is only
/// an upper bound (the curve is above the level at its first such point and thinner points were
/// planned).
pub fn onset_x(full: &[(f64, f64, f64)], log: bool, first_planned: f64) -> Option<(f64, bool)> {
    let x = crossing(full, ONSET_SINGLETS, log)?;
    Some((x, full[0].0 > first_planned && full[0].1 >= ONSET_SINGLETS))
}

/// The onset (where the mean singlet ratio reaches [`ONSET_SINGLETS`]) of a curve whose plan
/// starts at `first_planned`, from its points that reached the duration; the points left out
/// as short (`short`: x and reached time) are named with how far they got.
pub fn onset(
    c: &[(f64, f64, f64)],
    short: &[(f64, f64)],
    log: bool,
    first_planned: f64,
    x_name: &str,
) -> String {
    let full = full_only(c, short);
    let text = match onset_x(&full, log, first_planned) {
        Some((x, true)) => format!(
            "≤ {x:.3} (reached at the first point that ran the full duration; thinner points \
             not run or short)"
        ),
        Some((x, false)) => format!("{x:.3}"),
        None if full.is_empty() && short.is_empty() => "not run".into(),
        None if full.is_empty() => "no point reached the duration".into(),
        None => format!(
            "not reached (up to {:.3})",
            full.last().map_or(0.0, |p| p.0)
        ),
    };
    if short.is_empty() {
        return text;
    }
    let left_out: Vec<String> = short
        .iter()
        .map(|(x, t)| format!("{x_name} {x:.3} at {} s", seconds(*t)))
        .collect();
    format!("{text}; left out as short: {}", left_out.join(", "))
}

/// The smallest x planned on a curve.
pub fn first_planned(plan: &Plan, series: &str, curve: &str) -> f64 {
    plan.points
        .iter()
        .filter(|p| p.series == series && p.curve == curve)
        .map(|p| p.x)
        .fold(f64::INFINITY, f64::min)
}

/// `pm` of the first stored point, saying where it is when it is not the first planned one and
/// when its seeds stopped short of the duration (`short`: x and reached time of such points).
pub fn at_first(
    c: &[(f64, f64, f64)],
    short: &[(f64, f64)],
    digits: usize,
    first_planned: f64,
    x_name: &str,
) -> String {
    let value = match c.first() {
        Some(v) if v.0 > first_planned => {
            format!("{} (at {x_name} {:.3})", pm(Some(v), digits), v.0)
        }
        v => pm(v, digits),
    };
    match c.first().and_then(|v| short.iter().find(|s| s.0 == v.0)) {
        Some((_, t)) => format!("{value} (at t = {} s, short)", seconds(*t)),
        None => value,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crossing_interpolates_in_the_axis_of_the_figure() {
        let c = [(0.1, 0.0, 0.0), (0.3, 0.05, 0.0), (0.5, 0.15, 0.0)];
        assert!((crossing(&c, 0.1, false).unwrap() - 0.4).abs() < 1e-12);
        let c = [(1.0, 0.0, 0.0), (100.0, 0.2, 0.0)];
        assert!((crossing(&c, 0.1, true).unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(crossing(&c, 0.5, true), None);
        assert_eq!(crossing(&[(2.0, 0.9, 0.0)], 0.1, false), Some(2.0));
    }

    #[test]
    fn a_point_short_of_the_duration_does_not_set_the_onset() {
        // RST 0 stopped at 0.02 s, mid-aggregation, with half its particles still single.
        let c = [
            (0.0, 0.5, 0.01),
            (0.5, 0.02, 0.01),
            (0.6, 0.06, 0.01),
            (0.7, 0.14, 0.01),
        ];
        let short = [(0.0, 0.02)];
        assert_eq!(onset(&c, &[], false, 0.0, "RST"), "0.000");
        let text = onset(&c, &short, false, 0.0, "RST");
        assert!(
            text.starts_with("0.650; left out as short: RST 0.000 at 0.02 s"),
            "{text}"
        );
        let (x, bounded) = onset_x(&full_only(&c, &short), false, 0.0).unwrap();
        assert!((x - 0.65).abs() < 1e-12 && !bounded);
        // A curve above the level at its first full point, with a short point before it, is
        // only bounded.
        let c = [(0.0, 0.5, 0.01), (0.5, 0.2, 0.01)];
        assert_eq!(
            onset_x(&full_only(&c, &short), false, 0.0),
            Some((0.5, true))
        );
        assert!(onset(&c, &short, false, 0.0, "RST").starts_with("≤ 0.500"));
        assert_eq!(
            onset(&c[..1], &short, false, 0.0, "RST"),
            "no point reached the duration; left out as short: RST 0.000 at 0.02 s"
        );
        assert_eq!(
            at_first(&c, &short, 2, 0.0, "RST"),
            "0.50 ± 0.01 (at t = 0.02 s, short)"
        );
    }
}
