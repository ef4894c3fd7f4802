//! A sweep's numbers: the tidy long table (one row per point, seed, sample time and metric), each
//! run's metrics CSV, and the per-point means with their standard errors over seeds.
//!
//! A point's value of a metric is its value at the end of the run (the paper reports its
//! metrics at 1 s), except the minimum surface gap of the `gap` series, which is the mean over the
//! samples in the last 80 % of the run (the paper averaged it over 0.2-1.0 s at 1e-4 s
//! intervals). The standard error is the seeds' standard deviation over sqrt(seeds); with one seed
//! it is not defined and is written empty.
//!
//! Partial runs (stopped by a run budget): a point's *reached* time is the last sample time all
//! its stored seeds reached (the smallest over its seeds), and every value of the point is taken
//! there, so its seeds are averaged at one time: "the end" is the reached time, and the gap
//! window is the last 80 % of the reached time. The tidy table holds every sample each run
//! reached; `points.csv` gives every point's `reached_s`.

use super::plan::{Plan, Point, Run};
use crate::analysis::Metrics;
use crate::bench::ensemble::Trajectory;
use crate::bench::run_store;
use std::fmt::Write as _;
use std::path::Path;

/// How a metric is read from a sample.
pub type MetricOf = fn(&Metrics) -> f64;

/// The metrics a sweep reports, by CSV name, with how to read each from a sample.
pub const METRICS: [(&str, MetricOf); 9] = [
    ("singlet_ratio", |m| m.singlet_ratio),
    ("coordination_number", |m| m.coordination_number),
    ("largest_fragment_ratio", |m| m.largest_fragment_ratio),
    ("min_surface_gap_m", |m| m.min_surface_gap_m),
    ("mean_chain_size", |m| m.mean_chain_size),
    ("aligned_singlet_ratio", |m| m.aligned_singlet_ratio),
    ("aligned_coordination_number", |m| {
        m.aligned_coordination_number
    }),
    ("aligned_largest_fragment_ratio", |m| {
        m.aligned_largest_fragment_ratio
    }),
    ("n_contacts", |m| m.n_contacts as f64),
];

/// The start of the averaging window of the gap series, as a fraction of the run.
pub const GAP_WINDOW_START: f64 = 0.2;

/// One point's mean and standard error of one metric over its seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct PointValue {
    /// Index of the point in the plan.
    pub point: usize,
    /// Metric name.
    pub metric: &'static str,
    /// Mean over seeds.
    pub mean: f64,
    /// Standard error of the mean (NaN with one seed).
    pub se: f64,
    /// Seeds stored.
    pub seeds: usize,
    /// The last sample time all of them reached, where the value is taken, s.
    pub reached_s: f64,
    /// Whether that is before the last sample time of the plan (a run budget stopped a seed).
    pub short: bool,
}

/// How far a point's stored seeds all got.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reached {
    /// The last sample time all of them reached, s.
    pub time_s: f64,
    /// Whether that is before the plan's last sample time.
    pub short: bool,
}

/// The value of `metric` for one run of `point` over its first `samples` samples: at the last of
/// them, or the gap series' mean over the last 80 % of the time they reach.
pub fn run_value(
    point: &Point,
    run: &Trajectory,
    checkpoints_s: &[f64],
    metric: usize,
    samples: usize,
) -> f64 {
    let (name, get) = METRICS[metric];
    let samples = samples.min(run.metrics.len()).min(checkpoints_s.len());
    if samples == 0 {
        return f64::NAN;
    }
    if point.series == "gap" && name == "min_surface_gap_m" {
        let end = checkpoints_s[samples - 1];
        let window: Vec<f64> = checkpoints_s[..samples]
            .iter()
            .zip(&run.metrics)
            .filter(|(t, _)| **t >= GAP_WINDOW_START * end - 1e-12)
            .map(|(_, m)| get(m))
            .collect();
        return window.iter().sum::<f64>() / window.len().max(1) as f64;
    }
    get(&run.metrics[samples - 1])
}

/// The samples all stored seeds of point `k` reached (None: no seed stored).
pub fn common_samples(k: usize, runs: &[Run], results: &[Option<Trajectory>]) -> Option<usize> {
    runs.iter()
        .zip(results)
        .filter(|(r, _)| r.point == k)
        .filter_map(|(_, t)| t.as_ref().map(|t| t.metrics.len()))
        .min()
}

/// How far every point got ([`common_samples`]); None: no seed stored.
pub fn reached(plan: &Plan, runs: &[Run], results: &[Option<Trajectory>]) -> Vec<Option<Reached>> {
    (0..plan.points.len())
        .map(|k| {
            let samples = common_samples(k, runs, results)?;
            let run = runs.iter().find(|r| r.point == k)?;
            Some(Reached {
                time_s: run.reached_at(samples),
                short: samples < run.checkpoints_s.len(),
            })
        })
        .collect()
}

/// Mean and standard error of `xs`.
pub fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Every point's mean and standard error of every metric.
pub fn point_values(plan: &Plan, runs: &[Run], results: &[Option<Trajectory>]) -> Vec<PointValue> {
    let mut out = Vec::new();
    for (k, point) in plan.points.iter().enumerate() {
        let Some(samples) = common_samples(k, runs, results).filter(|&n| n > 0) else {
            continue;
        };
        let (mut reached, mut short) = (0.0, false);
        for (m, (name, _)) in METRICS.iter().enumerate() {
            let xs: Vec<f64> = runs
                .iter()
                .zip(results)
                .filter(|(r, _)| r.point == k)
                .filter_map(|(r, t)| {
                    reached = r.reached_at(samples);
                    short = samples < r.checkpoints_s.len();
                    t.as_ref()
                        .map(|t| run_value(point, t, &r.checkpoints_s, m, samples))
                })
                .collect();
            if xs.is_empty() {
                continue;
            }
            let (mean, se) = mean_se(&xs);
            out.push(PointValue {
                point: k,
                metric: name,
                mean,
                se,
                seeds: xs.len(),
                reached_s: reached,
                short,
            });
        }
    }
    out
}

fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x:e}")
    }
}

/// Writes the tidy long table `sweep.csv`, the per-point table `points.csv`, and one metrics CSV
/// per run under `runs/` (beside the stored run). Each file is written whole to a temporary name
/// and renamed, so a reader never sees half a table.
pub fn write_all(
    out: &Path,
    plan: &Plan,
    runs: &[Run],
    results: &[Option<Trajectory>],
) -> std::io::Result<()> {
    let mut tidy = String::from(
        "series,curve,point,preset,x_name,x,seed,time_s,metric,value,particle_diameter_m,\
         core_diameter_m,relative_shell_thickness,surface_charge_mC_per_m2,debye_length_m,\
         brownian_force,integrator,duration_s\n",
    );
    for (run, t) in runs.iter().zip(results) {
        let Some(t) = t else { continue };
        let point = &plan.points[run.point];
        let p = &run.params;
        let settings = format!(
            "{:e},{:e},{:e},{:e},{:e},{},{},{:e}",
            p.particle_diameter_m,
            p.core_diameter_m,
            p.relative_shell_thickness(),
            p.surface_charge_c_per_m2 * 1e3,
            p.debye_length_m,
            p.brownian_force,
            p.integrator_in_use().name(),
            p.duration_s
        );
        let mut per_run = String::from("time_s");
        for (name, _) in METRICS {
            per_run.push(',');
            per_run.push_str(name);
        }
        per_run.push('\n');
        for (time, m) in run.checkpoints_s.iter().zip(&t.metrics) {
            let _ = write!(per_run, "{time:e}");
            for (name, get) in METRICS {
                let v = get(m);
                let _ = write!(per_run, ",{}", num(v));
                let _ = writeln!(
                    tidy,
                    "{},{},{},{},{},{:e},{},{time:e},{name},{},{settings}",
                    point.series,
                    csv_field(&point.curve),
                    csv_field(&run.name),
                    csv_field(&point.preset),
                    point.x_name,
                    point.x,
                    run.seed,
                    num(v)
                );
            }
            per_run.push('\n');
        }
        write_atomically(
            &out.join("runs").join(format!(
                "{}-seed{}.csv",
                run_store::file_stem(&run.name),
                run.seed
            )),
            &per_run,
        )?;
    }
    write_atomically(&out.join("sweep.csv"), &tidy)?;
    let mut points = String::from("series,curve,point,x_name,x,metric,mean,se,seeds,reached_s\n");
    for v in point_values(plan, runs, results) {
        let p = &plan.points[v.point];
        let _ = writeln!(
            points,
            "{},{},{},{},{:e},{},{},{},{},{:e}",
            p.series,
            csv_field(&p.curve),
            csv_field(&p.id()),
            p.x_name,
            p.x,
            v.metric,
            num(v.mean),
            num(v.se),
            v.seeds,
            v.reached_s
        );
    }
    write_atomically(&out.join("points.csv"), &points)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `text` atomically ([`run_store::write_atomically`]), naming the file in the error.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    run_store::write_atomically(path, text)
        .map_err(|e| std::io::Error::new(e.kind(), format!("writing {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error_of_a_known_sample() {
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        // sd = sqrt(5/3), se = sd / 2.
        assert!((se - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        assert!(mean_se(&[7.0]).1.is_nan());
    }

    #[test]
    fn the_gap_series_averages_the_window_and_the_others_take_the_end() {
        let sample = |g: f64| Metrics {
            min_surface_gap_m: g,
            singlet_ratio: g,
            ..Metrics::default()
        };
        let run = Trajectory {
            seed: 1,
            metrics: vec![
                sample(100.0),
                sample(1.0),
                sample(2.0),
                sample(3.0),
                sample(6.0),
            ],
            final_positions_m: Vec::new(),
            wall: std::time::Duration::ZERO,
            cpu: None,
            budget_s: None,
            steps: 0,
            mean_dt_s: 0.0,
        };
        let times = [0.0, 0.25, 0.5, 0.75, 1.0];
        let point = |series: &str| Point {
            series: series.into(),
            curve: "c".into(),
            preset: "06-C05".into(),
            assignments: vec![],
            x_name: "x".into(),
            x: 1.0,
        };
        // The window 0.2-1.0 leaves out t = 0: (1 + 2 + 3 + 6) / 4.
        assert_eq!(run_value(&point("gap"), &run, &times, 3, 5), 3.0);
        assert_eq!(run_value(&point("edl"), &run, &times, 3, 5), 6.0);
        assert_eq!(run_value(&point("gap"), &run, &times, 0, 5), 6.0);
        // Reached 0.75 s: the end is 0.75 s and the window 0.15-0.75 s: (1 + 2 + 3) / 3.
        assert_eq!(run_value(&point("gap"), &run, &times, 3, 4), 2.0);
        assert_eq!(run_value(&point("edl"), &run, &times, 3, 4), 3.0);
    }

    #[test]
    fn a_point_is_taken_where_all_its_seeds_reached() {
        let plan = Plan {
            name: "t".into(),
            duration_s: 1e-4,
            paper_duration: false,
            seeds: vec![1, 2],
            points: vec![Point {
                series: "t".into(),
                curve: "06-C05".into(),
                preset: "06-C05".into(),
                assignments: vec![],
                x_name: "x".into(),
                x: 1.0,
            }],
        };
        let runs = plan.runs("prog").unwrap();
        let n = runs[0].checkpoints_s.len();
        assert!(n > 10, "{n}");
        let traj = |seed: u64, samples: usize, budget_s: Option<f64>| Trajectory {
            seed,
            metrics: (0..samples)
                .map(|k| Metrics {
                    singlet_ratio: k as f64 + seed as f64 * 1000.0,
                    ..Metrics::default()
                })
                .collect(),
            final_positions_m: Vec::new(),
            wall: std::time::Duration::ZERO,
            cpu: None,
            budget_s,
            steps: 0,
            mean_dt_s: 0.0,
        };
        // Seed 2 stopped by its budget after 7 samples: both seeds are read at sample 6.
        let results = vec![Some(traj(1, n, None)), Some(traj(2, 7, Some(1.0)))];
        let values = point_values(&plan, &runs, &results);
        let singlets = values.iter().find(|v| v.metric == "singlet_ratio").unwrap();
        assert_eq!(singlets.mean, (1006.0 + 2006.0) / 2.0);
        assert_eq!(singlets.reached_s, runs[0].checkpoints_s[6]);
        assert!(singlets.short);
        assert_eq!(
            reached(&plan, &runs, &results),
            [Some(Reached {
                time_s: runs[0].checkpoints_s[6],
                short: true
            })]
        );
        // Both finished: the end.
        let results = vec![Some(traj(1, n, None)), Some(traj(2, n, None))];
        let v = point_values(&plan, &runs, &results);
        // Both finished: the last sample time (the duration, to round-off).
        assert_eq!(v[0].reached_s, *runs[0].checkpoints_s.last().unwrap());
        assert!(!v[0].short);
    }
}
