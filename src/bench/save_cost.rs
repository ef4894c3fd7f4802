//! What recording costs: the same run headless, with `--save` recording only its first and last
//! frame ("one frame" below), and with `--save` at the default cadence, alternated so that machine
//! noise hits all three alike, compared through the median wall times measured in one process.
//!
//! The difference splits in two parts, reported apart because they scale differently:
//!
//! * the **fixed cost**, `--save` with one frame against headless: opening the recording, its
//!   static entities and embedded blueprint, and flushing and closing the file at the end;
//! * the **cost per frame**, the default cadence against one frame, divided by the frames added:
//!   the analysis a frame needs on the simulation thread (its chains) and the recording threads'
//!   work competing with the simulation's for the cores.
//!
//! The default cadence is about 200 frames per run whatever its length, so a short run records
//! many frames per wall second and shows both parts at their largest; a run of the preset's own
//! length pays the same fixed cost and the same number of frames over a much longer wall time
//! (its frames cost more where its analysis does, in the bundles late in a run of 06-C05, so the
//! short run's parts do not extrapolate to it: compare the main command with and without `--save`
//! for that).

use crate::presets::{self, InputError};
use crate::session::{SessionOptions, run_session};
use crate::simulation::Simulation;
use crate::viewer::SinkPlan;
use std::fmt::Write as _;
use std::time::Instant;

/// Arguments of `bench save-cost`.
#[derive(clap::Args, Debug, Clone)]
pub struct SaveCostArgs {
    /// Preset name or path.
    #[arg(long, default_value = "06-C05")]
    pub preset: String,
    /// Simulated time per run, s.
    #[arg(long, default_value = "2e-4", value_parser = parse_positive_seconds, allow_hyphen_values = true)]
    pub duration: f64,
    /// Runs of each kind (after one round that warms up and is not counted), at least 1.
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub repeats: usize,
}

/// Clap value parser for `--duration`: a finite number of seconds greater than zero.
fn parse_positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        Ok(_) => Err(format!("{text:?} must be a positive number of seconds")),
        Err(_) => Err(format!("{text:?} is not a number of seconds")),
    }
}

/// The three kinds of run the comparison alternates.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Headless,
    /// `--save` with one frame (frames at the start and the end only).
    SaveOneFrame,
    /// `--save` at the default cadence.
    Save,
}

impl Kind {
    const ALL: [Kind; 3] = [Kind::Headless, Kind::SaveOneFrame, Kind::Save];

    fn label(self) -> &'static str {
        match self {
            Kind::Headless => "headless",
            Kind::SaveOneFrame => "--save, one frame",
            Kind::Save => "--save",
        }
    }
}

/// Median wall time and frames of each kind, and the parts of the difference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaveCost {
    /// Median wall time headless, s.
    pub headless_s: f64,
    /// Median wall time with `--save` and one frame, s.
    pub one_frame_s: f64,
    /// Median wall time with `--save` at the default cadence, s.
    pub save_s: f64,
    /// Frames sent by the one-frame run.
    pub one_frame_frames: u64,
    /// Frames sent by the run at the default cadence.
    pub save_frames: u64,
}

impl SaveCost {
    /// Opening and closing the recording, s.
    pub fn fixed_s(&self) -> f64 {
        self.one_frame_s - self.headless_s
    }

    /// Extra wall time per frame beyond the one-frame run's, s.
    pub fn per_frame_s(&self) -> f64 {
        (self.save_s - self.one_frame_s)
            / (self
                .save_frames
                .saturating_sub(self.one_frame_frames)
                .max(1) as f64)
    }
}

/// What [`measure`] found: the medians and their parts, and the report to print.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// The medians and the parts of the difference.
    pub cost: SaveCost,
    /// Every run's wall time and frames, then the medians and the parts.
    pub report: String,
}

/// Runs the comparison; returns the printed report.
pub fn run(args: &SaveCostArgs) -> Result<String, InputError> {
    measure(args).map(|m| m.report)
}

/// Runs the comparison.
pub fn measure(args: &SaveCostArgs) -> Result<Measurement, InputError> {
    let mut preset = presets::load(&args.preset)?;
    presets::apply_duration(&mut preset, &args.duration.to_string(), "--duration")?;
    presets::apply_assignment(
        &mut preset,
        &format!("sample_interval_s={}", args.duration / 100.0),
        "--duration",
    )?;
    let dir = tempfile_dir()?;
    let path = dir.join("save-cost.rrd");
    let mut walls: [Vec<f64>; 3] = Default::default();
    let mut frames = [0u64; 3];
    let mut report = String::new();
    // Round 0 warms the caches, the allocator and the page tables and is not counted: on 2e-6 s
    // of 06-C05 a process's first run, headless, took 0.079 s, and the `--save` after it 0.018 s.
    for k in 0..=args.repeats.max(1) {
        for (slot, kind) in Kind::ALL.into_iter().enumerate() {
            let plan = if kind == Kind::Headless {
                SinkPlan::headless()
            } else {
                SinkPlan {
                    save: Some(path.clone()),
                    ..SinkPlan::headless()
                }
            };
            let sim = Simulation::new(
                preset.params.clone(),
                preset.initial_positions_dp.as_deref(),
            )
            .map_err(|e| InputError::new(&preset.source, e.to_string()))?;
            let opts = SessionOptions {
                // A frame interval past the end: the first and the last frame only.
                frame_every_s: (kind == Kind::SaveOneFrame).then_some(2.0 * args.duration),
                ..SessionOptions::default()
            };
            let start = Instant::now();
            let outcome = run_session(&preset, sim, &plan, opts)
                .map_err(|e| InputError::new(path.display().to_string(), e.to_string()))?;
            let wall = start.elapsed().as_secs_f64();
            let sent = outcome.summary.as_ref().map_or(0, |s| s.frames_sent);
            if k == 0 {
                continue;
            }
            let _ = writeln!(
                report,
                "run {k}: {:<17} {wall:8.3} s  ({sent} frames)",
                kind.label()
            );
            walls[slot].push(wall);
            frames[slot] = sent;
        }
    }
    let size = std::fs::metadata(&path).map_or(0, |m| m.len());
    let _ = std::fs::remove_dir_all(&dir);
    let [h, s1, s] = walls.map(|mut w| median(&mut w));
    let [_, one_frame_frames, save_frames] = frames;
    let cost = SaveCost {
        headless_s: h,
        one_frame_s: s1,
        save_s: s,
        one_frame_frames,
        save_frames,
    };
    let _ = writeln!(
        report,
        "{}: {:e} s simulated; median wall headless {h:.3} s, --save with one frame {s1:.3} s, --save at the default cadence {s:.3} s: {:+.1} % ({size} bytes recorded; {} frames, {:.0} per wall second)",
        preset.name,
        args.duration,
        100.0 * (s / h - 1.0),
        cost.save_frames,
        cost.save_frames as f64 / s,
    );
    let _ = writeln!(
        report,
        "  fixed (opening and closing the recording): {:+.1} ms; per frame: {:+.3} ms",
        1e3 * cost.fixed_s(),
        1e3 * cost.per_frame_s(),
    );
    Ok(Measurement { cost, report })
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn tempfile_dir() -> Result<std::path::PathBuf, InputError> {
    let dir = std::env::temp_dir().join(format!("coreshell-save-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| InputError::new(dir.display().to_string(), e.to_string()))?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parts_add_up_to_the_difference() {
        let cost = SaveCost {
            headless_s: 1.0,
            one_frame_s: 1.25,
            save_s: 2.25,
            one_frame_frames: 2,
            save_frames: 202,
        };
        assert_eq!(cost.fixed_s(), 0.25);
        assert_eq!(cost.per_frame_s(), 1.0 / 200.0);
        let parts = cost.fixed_s() + cost.per_frame_s() * 200.0;
        assert!((parts - (cost.save_s - cost.headless_s)).abs() < 1e-12);
    }
}
