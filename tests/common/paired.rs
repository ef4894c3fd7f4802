//! Paired comparison of two paths' metrics: runs of the same seeds (same starts), the mean paired
//! difference of each metric at each checkpoint against its bar.

use coreshell_view::analysis::Metrics;

/// What a metric's mean paired difference must stay within.
#[derive(Clone, Copy, Debug)]
pub enum Bar {
    /// 3 standard errors of the paired difference plus a floor (the metric's unit).
    StandardErrors {
        /// Added to 3 SE (a resolution of the metric).
        floor: f64,
    },
    /// An absolute bar (the metric's unit), e.g. the 0.3 nm for the minimum gap.
    Absolute(f64),
}

/// A metric: its name with the unit, how to read it and its bar.
pub type Metric = (&'static str, fn(&Metrics) -> f64, Bar);

/// The paper's four metrics: the three contact metrics within 3 SE (plus a floor of one
/// particle's worth), and the minimum gap as given (its unit and bar differ by path).
pub fn paper_metrics(min_gap: Metric) -> [Metric; 4] {
    [
        (
            "singlet ratio",
            |m| m.singlet_ratio,
            Bar::StandardErrors { floor: 0.01 },
        ),
        (
            "coordination number",
            |m| m.coordination_number,
            Bar::StandardErrors { floor: 0.02 },
        ),
        (
            "largest fragment ratio",
            |m| m.largest_fragment_ratio,
            Bar::StandardErrors { floor: 0.01 },
        ),
        min_gap,
    ]
}

/// Prints and checks, for every checkpoint `t` and metric, the mean of `fast - reference` over the
/// paired runs (`fast[k][c]` is seed k's metrics at checkpoint c).
pub fn assert_paired(
    label: &str,
    checkpoints: &[f64],
    fast: &[Vec<Metrics>],
    reference: &[Vec<Metrics>],
    metrics: &[Metric],
) {
    let k = fast.len() as f64;
    for (c, t) in checkpoints.iter().enumerate() {
        for &(name, get, bar) in metrics {
            let diffs: Vec<f64> = fast
                .iter()
                .zip(reference)
                .map(|(f, r)| get(&f[c]) - get(&r[c]))
                .collect();
            let mean = diffs.iter().sum::<f64>() / k;
            let var = diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (k - 1.0);
            let se = (var / k).sqrt();
            let reference_mean = reference.iter().map(|r| get(&r[c])).sum::<f64>() / k;
            eprintln!(
                "{label}, t {t:.1e} {name}: reference {reference_mean:.4}, fast - reference {mean:+.4} (SE {se:.4})"
            );
            let limit = match bar {
                Bar::StandardErrors { floor } => 3.0 * se + floor,
                Bar::Absolute(limit) => limit,
            };
            assert!(
                mean.abs() <= limit,
                "{label}, t = {t:e} s, {name}: mean paired difference {mean} (SE {se}) exceeds {bar:?}"
            );
        }
    }
}
