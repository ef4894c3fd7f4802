//! The benchmark's report: its header (what ran, the reference, what the store gave), every
//! configuration against the reference ensemble (the table and CSV of [`report_table`], the
//! figure, the reference's convergence and the permutation tests), and the deterministic mode's
//! position errors and fitted order.

use super::{WorkPrecisionArgs, WorkPrecisionError};
use crate::bench::comparison::{PERMUTATIONS, compare, ensemble_stats, permutation_p};
use crate::bench::configs::{self, Config};
use crate::bench::ensemble::Trajectory;
use crate::bench::figure;
use crate::bench::report_table::{self, Row};
use crate::bench::run_store::RunStore;
use crate::presets;
use std::fmt::Write as _;

use super::runs::Reused;

/// The report's lines of permutation p, one per configuration other than the reference.
fn permutation_lines(rows: &[Row]) -> String {
    let mut out = format!(
        "permutation p of the worst z ({PERMUTATIONS} relabellings of each configuration's and the \
         reference's runs; small p: a real difference):\n"
    );
    let mut any = false;
    for r in rows {
        if let Some(p) = r.permutation_p {
            let _ = writeln!(out, "  {:<20} p = {p:.3}", r.name);
            any = true;
        }
    }
    if any { out } else { String::new() }
}

/// The report's first lines: what ran, how many at a time, the reference, what was reused.
pub(super) fn report_header(
    args: &WorkPrecisionArgs,
    preset: &presets::Preset,
    seeds: &[u64],
    checkpoints: &[f64],
    reused: Reused,
    configurations: usize,
    store: &RunStore,
) -> String {
    let duration = preset.params.duration_s;
    let mut report = String::new();
    let _ = writeln!(
        report,
        "work-precision: preset {}, {} seed(s) ({}-{}), {duration:e} s per run, {} checkpoints",
        preset.name,
        seeds.len(),
        seeds[0],
        seeds[seeds.len() - 1],
        checkpoints.len()
    );
    let _ = writeln!(
        report,
        "runs: up to {} at a time, each on its configuration's threads (the table's column)",
        rayon::current_num_threads()
    );
    if !args.deterministic {
        let what = configs::NAMED
            .iter()
            .find(|(n, _, _)| *n == args.reference)
            .map_or("a custom configuration", |(_, _, w)| *w);
        let _ = writeln!(report, "reference: {} ({what})", args.reference);
    }
    if reused.total() > 0 {
        let others = if reused.other_builds > 0 {
            format!(
                ", {} of them by another build on the same inputs",
                reused.other_builds
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            report,
            "{} of {} runs were stored by an earlier benchmark in {} (same settings{others}; wall times as measured then)",
            reused.total(),
            configurations * seeds.len(),
            store.dir().display()
        );
    }
    report
}

/// Every configuration against the reference ensemble: the table, the convergence line, the CSV,
/// the figure and the permutation tests.
pub(super) fn compare_to_reference(
    args: &WorkPrecisionArgs,
    results: &[(String, Vec<Trajectory>)],
    prepared: &[(Config, presets::Preset)],
    n: usize,
    half_name: &str,
    caption: &figure::Caption<'_>,
    describe: &dyn Fn(&str) -> String,
) -> Result<String, WorkPrecisionError> {
    let mut report = String::new();
    let mut rows = Vec::new();
    let reference_runs = &results
        .iter()
        .find(|(n, _)| *n == args.reference)
        .expect("reference present")
        .1;
    let ref_stats = ensemble_stats(reference_runs);
    for ((name, runs), (_, p)) in results.iter().zip(prepared) {
        let threads = p.params.resolved_threads();
        let mut row = compare(name, threads, runs, &ref_stats, n);
        if *name != args.reference {
            row.permutation_p = permutation_p(runs, reference_runs, n);
        }
        rows.push(row);
    }
    report.push_str(&report_table::table(&rows));
    let half_of_reference = rows.iter().find(|r| {
        r.name == half_name
            || (args.reference == configs::REFERENCE && r.name == "reference-half-dt")
    });
    let reference_row = rows.iter().find(|r| r.name == args.reference);
    if let (Some(half), Some(full)) = (half_of_reference, reference_row) {
        report.push_str(&convergence_line(half, full));
    }
    report_table::write_csv(&args.out.join("work_precision.csv"), &rows)
        .map_err(WorkPrecisionError::Output)?;
    figure::draw(&args.out.join("work_precision"), &rows, caption, describe)
        .map_err(WorkPrecisionError::Output)?;
    let _ = writeln!(
        report,
        "wrote {}/work_precision.{{csv,png,svg}}",
        args.out.display()
    );
    report.push_str(&permutation_lines(&rows));
    Ok(report)
}

/// Whether the reference is converged, from its run at half its step. A step that did not fall
/// to near half (the sampling cadence or the checkpoints can cap an adaptive step) shows nothing.
fn convergence_line(half: &Row, reference: &Row) -> String {
    let ratio = half.mean_dt_s / reference.mean_dt_s;
    let worst = half.max_z.iter().copied().fold(0.0, f64::max);
    if ratio > 0.75 {
        return format!(
            "reference convergence NOT SHOWN: {} has a mean step of {ratio:.2} of the reference's, \
             not half (the sampling cadence or the checkpoints cap the step)\n",
            half.name
        );
    }
    format!(
        "reference converged: a mean step {ratio:.2} of its own ({}) moves no metric by more than \
         {worst:.2} standard errors ({})\n",
        half.name,
        if worst <= 2.0 {
            "yes, within 2"
        } else {
            "NO: beyond 2; use a smaller reference step"
        }
    )
}

/// Deterministic mode: rms position error of each configuration against the one with the
/// smallest mean step, and the order fitted over the configurations.
pub(super) fn deterministic_report(
    results: &[(String, Vec<Trajectory>)],
    p: &crate::model::Parameters,
) -> String {
    let finest = results
        .iter()
        .min_by(|a, b| a.1[0].mean_dt_s.total_cmp(&b.1[0].mean_dt_s))
        .expect("at least one configuration");
    let l = (std::f64::consts::PI * p.n_particles as f64 / (6.0 * p.volume_fraction)).cbrt()
        * p.particle_diameter_m;
    let bx = crate::model::PeriodicBox { length_m: l };
    let mut out = format!(
        "deterministic: noise off, same start; error = rms position difference to {} (finest step)\n",
        finest.0
    );
    let mut points = Vec::new();
    for (name, runs) in results {
        if name == &finest.0 {
            continue;
        }
        let a = &runs[0].final_positions_m;
        let b = &finest.1[0].final_positions_m;
        let rms = (a
            .iter()
            .zip(b)
            .map(|(x, y)| bx.minimum_image(*x - *y).length_squared())
            .sum::<f64>()
            / a.len() as f64)
            .sqrt();
        let _ = writeln!(
            out,
            "{name:<20} dt = {:.3e} s  rms error = {:.3e} m = {:.3e} d_p",
            runs[0].mean_dt_s,
            rms,
            rms / p.particle_diameter_m
        );
        if rms > 0.0 {
            points.push((runs[0].mean_dt_s.ln(), rms.ln()));
        }
    }
    if points.len() >= 2 {
        let _ = writeln!(
            out,
            "fitted order (log-log slope of error against dt): {:.2}",
            slope(&points)
        );
    }
    out
}

/// Least-squares slope of y against x.
pub fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1e-9f64, 2e-9, 4e-9]
            .iter()
            .map(|&dt| (dt.ln(), (3.0 * dt * dt).ln()))
            .collect();
        assert!((slope(&pts) - 2.0).abs() < 1e-12);
    }
}
