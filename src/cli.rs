//! Command-line interface (clap derive). Viewer flags follow Rerun's own CLI (`--save`,
//! `--connect`, `--spawn`, `--headless`).

use crate::viewer::args::ViewerArgs;
use clap::Parser;
use std::path::PathBuf;

/// The exit codes, as `--help` lists them.
pub const EXIT_CODES: &str = "Exit codes: 0 done; 2 bad input (nothing written); 3 numerical \
blow-up (rows so far kept); 4 an output could not be written (the file and the error are named, \
complete CSV rows kept, summary printed); 129, 130, 143 stopped by SIGHUP, SIGINT, SIGTERM \
(130 also by the quit key), with the recording and CSV complete (and a last checkpoint with \
--checkpoint-every).";

/// Simulate magnetic core-shell colloids (iron cores, silica shells) with DEM and stream the run
/// to the Rerun viewer or save it as an .rrd recording.
#[derive(Parser, Debug)]
#[command(name = "coreshell-view", version, about, long_about = None, after_help = EXIT_CODES)]
pub struct Cli {
    /// Shipped preset name (see --list-presets) or path to a preset .toml file.
    #[arg(long, default_value = "06-C05", value_name = "NAME|PATH")]
    pub preset: String,

    /// List the shipped presets (name, d_p, d_c, RST, sigma, default duration, estimated wall
    /// time) and exit.
    #[arg(long)]
    pub list_presets: bool,

    /// List every parameter key with its unit, range and value in the chosen preset, and exit.
    #[arg(long)]
    pub list_params: bool,

    /// Set a parameter, e.g. --set surface_charge_mC_per_m2=15 (repeatable; see --list-params).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,

    /// Simulated time in seconds (same as --set duration_s=...: a longer sample interval is
    /// shortened to it).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub duration: Option<String>,

    /// Seed of the arrangement and the noise (same as --set seed=...).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub seed: Option<String>,

    /// Use the reference configuration (BAOAB at the automatic step, the full dipole sum every
    /// step) instead of the scene default (`integrator = auto`: the validated fast path where
    /// inertia is negligible, BAOAB with the far field every 100 steps where it is not); see
    /// `bench work-precision`.
    #[arg(long, conflicts_with = "fast")]
    pub accurate: bool,

    /// Use the scene's fast path (overdamped, adaptive step) for the whole run, even where the
    /// scene default keeps inertia: integrator=hard-sphere (hard-sphere contacts, bond states
    /// drawn from their Boltzmann weight) when the double layer is off for the whole run,
    /// otherwise integrator=overdamped-implicit (Hertz and double layer implicit per pair, well
    /// states drawn). Applies after --set; see README "Speed and accuracy".
    #[arg(long)]
    pub fast: bool,

    /// Run exactly this many steps (the duration becomes this many of the case's time step, the
    /// adaptive step's cap on the adaptive paths, and the run ends after the last step); with
    /// integrator = auto the step is BAOAB's fixed one.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,

    /// Write one CSV row of metrics per sample interval to this file.
    #[arg(long, value_name = "FILE.csv")]
    pub metrics: Option<PathBuf>,

    /// Write a checkpoint of the whole run (state, RNG streams, CSV position) every SECONDS of
    /// wall-clock time, and once more when a signal stops the run, to --checkpoint; --resume
    /// continues from it bit for bit (same seed and thread count).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true, value_parser = positive_seconds)]
    pub checkpoint_every: Option<f64>,

    /// The checkpoint file, replaced atomically at each checkpoint (default: beside --metrics,
    /// else beside --save, with the extension .ckpt; else coreshell.ckpt; with --resume, the
    /// file resumed from).
    #[arg(long, value_name = "FILE", requires = "checkpoint_every")]
    pub checkpoint: Option<PathBuf>,

    /// Continue the run this checkpoint holds: repeat the interrupted run's command line and add
    /// --resume FILE. --metrics continues that CSV (rows after the checkpoint are written again);
    /// --save records the resumed part to a new file.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,

    /// Replace an existing --save, --metrics or --checkpoint file (refused without it). The new
    /// recording and CSV go to NAME.partial-PID (NAME.partial-PID-K when that name is taken)
    /// beside the old file and are renamed over it when
    /// the run ends whole (exit 0, 129, 130, 143); after a blow-up or a failed write the old file
    /// is kept and the new output stays in NAME.partial-PID.
    #[arg(long)]
    pub force: bool,

    /// No progress bar and no summary.
    #[arg(long, short)]
    pub quiet: bool,

    /// Read the live-control keys from this file, FIFO or pipe ('-': standard input) instead of
    /// the terminal, e.g. for a scripted demo (the keys are those of the terminal; newlines are
    /// ignored).
    #[arg(long, value_name = "PATH", conflicts_with = "no_controls")]
    pub controls_from: Option<PathBuf>,

    /// No live controls, even on a terminal (they are on when standard input and standard error
    /// are the terminal and the run is not a background job).
    #[arg(long)]
    pub no_controls: bool,

    /// Where the recording goes.
    #[command(flatten)]
    pub viewer: ViewerArgs,

    /// A subcommand instead of a run.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Benchmarks: run time against error.
    #[command(subcommand)]
    Bench(crate::bench::BenchCommand),
    /// The paper's studies (or a sweep file's) as many runs: parallel, resumable, shardable.
    Sweep(crate::sweep::SweepArgs),
    /// The reproduction report, from a sweep's stored runs.
    Report(crate::sweep::report::ReportArgs),
}

impl Cli {
    /// All `(option, key=value)` assignments, in the order they apply (--seed first; --duration
    /// goes through [`crate::presets::apply_duration`], --fast through
    /// [`crate::presets::apply_fast`] after them).
    pub fn assignments(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        if let Some(s) = &self.seed {
            out.push(("--seed", format!("seed={s}")));
        }
        if self.accurate {
            out.push(("--accurate", "integrator=langevin".to_string()));
            out.push(("--accurate", "dipole_far_every_steps=1".to_string()));
        }
        out.extend(self.set.iter().map(|a| ("--set", a.clone())));
        out
    }
}

/// A wall-clock interval in seconds: a positive finite number.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= 1e9 => Ok(s),
        _ => Err(format!(
            "expected a number of seconds from above 0 to 1e9, got '{}'",
            crate::presets::error::cut(text)
        )),
    }
}
