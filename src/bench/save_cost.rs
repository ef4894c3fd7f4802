//! What recording costs: the same run headless and with `--save`, alternated so that machine
//! noise hits both alike, compared as the ratio of median wall times measured in one process.
//! The report also gives the frame rate the recording saw and the extra wall time per frame: the
//! default cadence is about 200 frames per run whatever its length, so a short run records many
//! frames per wall second and shows the recording's cost at its largest.

use crate::presets::{self, InputError};
use crate::session::{SessionOptions, run_session};
use crate::simulation::Simulation;
use crate::viewer::SinkPlan;
use std::fmt::Write as _;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::Instant;

/// Arguments of `bench save-cost`.
#[derive(clap::Args, Debug, Clone)]
pub struct SaveCostArgs {
    /// Preset name or path.
    #[arg(long, default_value = "06-C05")]
    pub preset: String,
    /// Simulated time per run, s [default: 2e-4].
    #[arg(long, default_value_t = 2e-4)]
    pub duration: f64,
    /// Runs of each kind.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
}

/// Runs the comparison; returns the printed report.
pub fn run(args: &SaveCostArgs) -> Result<String, InputError> {
    let mut preset = presets::load(&args.preset)?;
    presets::apply_duration(&mut preset, &args.duration.to_string(), "--duration")?;
    presets::apply_assignment(
        &mut preset,
        &format!("sample_interval_s={}", args.duration / 100.0),
        "--duration",
    )?;
    let dir = tempfile_dir()?;
    let path = dir.join("save-cost.rrd");
    let mut headless = Vec::new();
    let mut saving = Vec::new();
    let mut frames_saved = 0;
    let mut report = String::new();
    for k in 0..args.repeats.max(1) {
        for save in [false, true] {
            let plan = if save {
                SinkPlan {
                    save: Some(path.clone()),
                    live: None,
                    notice: None,
                }
            } else {
                SinkPlan::headless()
            };
            let sim = Simulation::new(
                preset.params.clone(),
                preset.initial_positions_dp.as_deref(),
            )
            .map_err(|e| InputError::new(&preset.source, e.to_string()))?;
            let opts = SessionOptions {
                metrics_path: None,
                frame_every_s: None,
                progress: false,
                stop_signal: Arc::new(AtomicUsize::new(0)),
            };
            let start = Instant::now();
            let outcome = run_session(&preset, sim, &plan, opts)
                .map_err(|e| InputError::new(path.display().to_string(), e.to_string()))?;
            let wall = start.elapsed().as_secs_f64();
            let frames = outcome.summary.as_ref().map_or(0, |s| s.frames_sent);
            let _ = writeln!(
                report,
                "run {k}: {:<8} {wall:8.3} s  ({frames} frames)",
                if save { "--save" } else { "headless" }
            );
            if save {
                saving.push(wall);
                frames_saved = frames;
            } else {
                headless.push(wall)
            }
        }
    }
    let size = std::fs::metadata(&path).map_or(0, |m| m.len());
    let _ = std::fs::remove_dir_all(&dir);
    let (h, s) = (median(&mut headless), median(&mut saving));
    let _ = writeln!(
        report,
        "{}: {:e} s simulated, default frame cadence; median wall headless {h:.3} s, --save {s:.3} s: {:+.1} % ({} bytes recorded; {frames_saved} frames, {:.0} per wall second of --save, {:.2} ms of extra wall per frame)",
        preset.name,
        args.duration,
        100.0 * (s / h - 1.0),
        size,
        frames_saved as f64 / s,
        1e3 * (s - h) / (frames_saved.max(1) as f64),
    );
    Ok(report)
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
