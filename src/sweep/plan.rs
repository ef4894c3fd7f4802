//! What a sweep runs: its points (a preset with `--set` assignments, placed on a figure's x axis),
//! the seeds of every point, and the sample times of every run.
//!
//! A run is one point on one seed. Runs are numbered points first, seeds within each, so a shard
//! `I/N` ([`Shard`]) owns the same runs whatever machine computes the list. They are *run* in
//! another order, seed-major ([`seed_major`]): every point's first seed, then every point's
//! second, and so on, so a sweep stopped early (or still going) has its seeds spread evenly over
//! the points rather than all seeds of the first points and none of the last. A point's run of a seed
//! is the main command's run of that seed with the same preset and assignments: the sweep samples
//! at the run loop's own sample times (`sample_interval_s`), so its adaptive steps land where the
//! main command's do.

use crate::bench::ensemble::Trajectory;
use crate::bench::run_store::{RunKey, Shard};
use crate::model::Parameters;
use crate::presets::{self, InputError, Preset};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// One point of a sweep: a preset, the assignments applied to it, and where it is drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Series it belongs to (`rst`, `edl`, `gap`, or a user sweep's name).
    pub series: String,
    /// The curve it is drawn on: a core size (`C05`) for `rst`, a case (`06-C05`) for `edl` and
    /// `gap`, the base preset for a user sweep.
    pub curve: String,
    /// Preset name or path.
    pub preset: String,
    /// `key=value` assignments applied to the preset, in order.
    pub assignments: Vec<String>,
    /// Name of the x quantity (`relative_shell_thickness`, `surface_charge_mC_per_m2`, ...).
    pub x_name: String,
    /// Its value at this point.
    pub x: f64,
}

impl Point {
    /// A name unique within the sweep, used for the stored runs' file names.
    pub fn id(&self) -> String {
        let mut id = format!("{}-{}", self.series, self.preset_stem());
        for a in &self.assignments {
            id.push('-');
            id.push_str(a);
        }
        id
    }

    fn preset_stem(&self) -> String {
        std::path::Path::new(&self.preset)
            .file_stem()
            .map_or_else(|| self.preset.clone(), |s| s.to_string_lossy().into_owned())
    }

    /// The preset with the sweep's duration and sample interval and the point's assignments, on
    /// one thread (runs go in parallel instead).
    pub fn preset(&self, duration_s: f64, sample_interval_s: f64) -> Result<Preset, InputError> {
        let mut p = presets::load(&self.preset)?;
        let source = format!("sweep point {}", self.id());
        presets::apply_assignment(&mut p, "threads=1", &source)?;
        presets::apply_assignment(&mut p, &format!("duration_s={duration_s:e}"), &source)?;
        presets::apply_assignment(
            &mut p,
            &format!("sample_interval_s={sample_interval_s:e}"),
            &source,
        )?;
        for a in &self.assignments {
            presets::apply_assignment(&mut p, a, &source)?;
        }
        Ok(p)
    }
}

/// A whole sweep: what the report is made from, written to `<out>/sweep.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// What was asked for (`rst`, `edl`, `gap`, `all` or a sweep file's name).
    pub name: String,
    /// Simulated time of every run, s.
    pub duration_s: f64,
    /// Whether the duration is the paper's 1 s.
    pub paper_duration: bool,
    /// Seeds of every point.
    pub seeds: Vec<u64>,
    /// The points.
    pub points: Vec<Point>,
}

/// One run of a plan, ready to go.
#[derive(Clone, Debug)]
pub struct Run {
    /// Index in the plan's run list (points first, seeds within).
    pub index: usize,
    /// Index of its point.
    pub point: usize,
    /// The point's id (the stored run's name).
    pub name: String,
    /// The point's preset.
    pub preset: String,
    /// Seed.
    pub seed: u64,
    /// Parameters, seed included.
    pub params: Parameters,
    /// Explicit start, if the preset has one, d_p.
    pub initial_dp: Option<Vec<DVec3>>,
    /// Sample times, s (from 0 to the duration).
    pub checkpoints_s: Vec<f64>,
    /// Program, inputs fingerprint and fingerprint under which the run is stored.
    pub key: RunKey,
}

impl Run {
    /// The simulated time `t` (a result of this run) reached: its last sample's time, s (the
    /// duration for a finished run, less for one stopped by its budget).
    pub fn reached_s(&self, t: &Trajectory) -> f64 {
        self.reached_at(t.metrics.len())
    }

    /// The time of the last of `samples` samples, s (0 when there are none).
    pub fn reached_at(&self, samples: usize) -> f64 {
        samples
            .checked_sub(1)
            .and_then(|k| self.checkpoints_s.get(k).copied())
            .unwrap_or(0.0)
    }
}

/// `runs` in the order a sweep works through them: by the seed's place in the plan's seeds, then
/// by point (the run index breaks ties), so every point's first seed comes before any point's
/// second.
pub fn seed_major<'a>(runs: impl IntoIterator<Item = &'a Run>, seeds: &[u64]) -> Vec<&'a Run> {
    let rank = |seed: u64| seeds.iter().position(|&s| s == seed).unwrap_or(usize::MAX);
    let mut ordered: Vec<&Run> = runs.into_iter().collect();
    ordered.sort_by_key(|r| (rank(r.seed), r.point, r.index));
    ordered
}

/// The sample interval of a series: the gap series samples every 1e-4 s as the paper averaged
/// its Fig. 8 distances; the others every hundredth of the run.
pub fn sample_interval_s(series: &str, duration_s: f64) -> f64 {
    if series == "gap" {
        1e-4_f64.min(duration_s)
    } else {
        duration_s / 100.0
    }
}

/// The sample times of a run: 0, then every `interval` up to the duration (the last one on it).
pub fn sample_times_s(duration_s: f64, interval_s: f64) -> Vec<f64> {
    let n = (duration_s / interval_s - 1e-9).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| (k as f64 * interval_s).min(duration_s))
        .collect()
}

impl Plan {
    /// Every run of the plan, with its fingerprint for `program`.
    pub fn runs(&self, program: &str) -> Result<Vec<Run>, InputError> {
        let mut runs = Vec::new();
        for (k, point) in self.points.iter().enumerate() {
            let interval = sample_interval_s(&point.series, self.duration_s);
            let preset = point.preset(self.duration_s, interval)?;
            let checkpoints = sample_times_s(self.duration_s, preset.params.sample_interval());
            for &seed in &self.seeds {
                let params = Parameters {
                    seed,
                    ..preset.params.clone()
                };
                let initial = preset.initial_positions_dp.clone();
                let key = RunKey::new(program, &params, initial.as_deref(), &checkpoints);
                runs.push(Run {
                    index: runs.len(),
                    point: k,
                    name: point.id(),
                    preset: point.preset.clone(),
                    seed,
                    params,
                    initial_dp: initial,
                    checkpoints_s: checkpoints.clone(),
                    key,
                });
            }
        }
        Ok(runs)
    }

    /// The runs a shard owns (all of them without a shard).
    pub fn owned(runs: Vec<Run>, shard: Option<Shard>) -> Vec<Run> {
        runs.into_iter()
            .filter(|r| shard.is_none_or(|s| s.owns(r.index)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_start_at_zero_and_end_on_the_duration() {
        assert_eq!(sample_times_s(1.0, 0.25), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        let t = sample_times_s(1e-3, 3e-4);
        assert_eq!(t.len(), 5);
        assert_eq!(*t.last().unwrap(), 1e-3);
        assert_eq!(sample_times_s(1.0, 0.01).len(), 101);
    }

    #[test]
    fn runs_go_seed_major_and_keep_their_point_major_indices() {
        let plan = Plan {
            name: "t".into(),
            duration_s: 1e-4,
            paper_duration: false,
            seeds: vec![1, 2, 3],
            points: ["0.0", "20.0"]
                .iter()
                .map(|q| Point {
                    series: "t".into(),
                    curve: "06-C05".into(),
                    preset: "06-C05".into(),
                    assignments: vec![format!("surface_charge_mC_per_m2={q}")],
                    x_name: "surface_charge_mC_per_m2".into(),
                    x: q.parse().unwrap(),
                })
                .collect(),
        };
        let runs = plan.runs("prog").unwrap();
        let order: Vec<(usize, u64, usize)> = seed_major(&runs, &plan.seeds)
            .iter()
            .map(|r| (r.point, r.seed, r.index))
            .collect();
        assert_eq!(
            order,
            [
                (0, 1, 0),
                (1, 1, 3),
                (0, 2, 1),
                (1, 2, 4),
                (0, 3, 2),
                (1, 3, 5)
            ]
        );
        // The same inputs under another program: the same inputs fingerprint, another key.
        let other = plan.runs("prog2").unwrap();
        assert_eq!(other[4].key.inputs, runs[4].key.inputs);
        assert_ne!(other[4].key.fingerprint, runs[4].key.fingerprint);
        assert_ne!(runs[3].key.inputs, runs[4].key.inputs);
    }

    #[test]
    fn a_point_id_names_its_series_preset_and_assignments() {
        let p = Point {
            series: "edl".into(),
            curve: "06-C05".into(),
            preset: "06-C05".into(),
            assignments: vec!["surface_charge_mC_per_m2=10".into()],
            x_name: "surface_charge_mC_per_m2".into(),
            x: 10.0,
        };
        assert_eq!(p.id(), "edl-06-C05-surface_charge_mC_per_m2=10");
        let q = Point {
            preset: "dir/my.toml".into(),
            ..p
        };
        assert!(q.id().starts_with("edl-my-"));
    }
}
