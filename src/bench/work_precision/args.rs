//! The arguments of `bench work-precision`, and the preset with the benchmark's settings and
//! every configuration applied to it (the reference added when `--configs` leaves it out, and its
//! half step with `--check-reference`), each with what it is for the figure's legend.

use super::WorkPrecisionError;
use crate::bench::configs::{self, Config};
use crate::bench::run_store_args::RunStoreArgs;
use crate::model::IntegratorKind;
use crate::presets;
use std::path::PathBuf;

/// Arguments of `bench work-precision`.
#[derive(clap::Args, Debug, Clone)]
pub struct WorkPrecisionArgs {
    /// Preset name or path.
    #[arg(long, default_value = "06-C05")]
    pub preset: String,
    /// Simulated time per run, s [default: the preset's duration].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Seeds per configuration, at least 2 (the comparison needs a standard error).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(2..))]
    pub seeds: u64,
    /// The first seed: the runs take seeds `first-seed` to `first-seed + seeds - 1`, so a
    /// benchmark on fresh seeds replicates an earlier one independently.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=u64::from(u32::MAX)))]
    pub first_seed: u64,
    /// Checkpoints per run, at least 1.
    #[arg(long, default_value_t = 10, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub checkpoints: usize,
    /// Configurations, comma separated: names (see --list-configs) or name:key=value;key=value.
    #[arg(long, value_delimiter = ',')]
    pub configs: Vec<String>,
    /// The configuration the others are compared with (one of --configs, or a shipped name). For
    /// long windows, `faithful` (BAOAB with the far field every 100 steps, shown
    /// within 1 SE of `reference`) is 15x cheaper than the full-sum `reference`.
    #[arg(long, default_value = configs::REFERENCE)]
    pub reference: String,
    /// List the shipped configurations and exit.
    #[arg(long)]
    pub list_configs: bool,
    /// Parameter changes applied to the preset before every configuration.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also run the reference at half its step (every step control halved, named
    /// `<reference>-half-step`) and report whether the reference is converged.
    #[arg(long)]
    pub check_reference: bool,
    /// Noise off, same start: position error against step size and the fitted order.
    #[arg(long)]
    pub deterministic: bool,
    /// Directory for work_precision.csv, .png and .svg, and for the finished runs (`runs/`),
    /// which a later benchmark with the same program and settings reuses instead of rerunning.
    #[arg(long, default_value = "work-precision")]
    pub out: PathBuf,
    /// Which task's share of the runs this is, and whether another build's runs are reused.
    #[command(flatten)]
    pub store: RunStoreArgs,
    /// An earlier build's executable whose runs in --out/runs without an inputs fingerprint are
    /// reused when that build on these inputs gives their fingerprint (repeatable).
    #[arg(long, value_name = "EXECUTABLE")]
    pub earlier_build: Vec<PathBuf>,
    /// Only redraw the figure from the work_precision.csv already in --out (the caption's
    /// preset, seeds, duration, checkpoints and reference are this command's flags: give the
    /// benchmark's).
    #[arg(long)]
    pub replot: bool,
    /// Only redraw the figure of a work-precision CSV, as FILE.png and FILE.svg beside it (the
    /// caption from this command's flags, as for --replot).
    #[arg(long, value_name = "FILE.csv", conflicts_with = "replot")]
    pub replot_from: Option<PathBuf>,
    /// What a configuration is, for the figure's legend (default: a shipped configuration's
    /// description, a custom one's assignments).
    #[arg(long = "describe", value_name = "NAME=TEXT")]
    pub describe: Vec<String>,
}

/// What a shipped configuration is, by name; empty for any other name.
pub(super) fn named_description(name: &str) -> String {
    configs::NAMED
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or_else(String::new, |(_, _, what)| (*what).to_string())
}

/// What each prepared configuration is: `--describe NAME=TEXT` first, then a shipped
/// configuration's description when its assignments are the shipped ones, else its
/// assignments.
pub(super) fn describe_configs(
    prepared: &[(Config, presets::Preset)],
    flags: &[String],
) -> Result<Vec<(String, String)>, WorkPrecisionError> {
    let mut out: Vec<(String, String)> = Vec::new();
    for f in flags {
        let (name, text) = f.split_once('=').ok_or_else(|| {
            WorkPrecisionError::Output(format!("--describe {f}: expected NAME=TEXT"))
        })?;
        out.push((name.trim().to_string(), text.trim().to_string()));
    }
    for (c, _) in prepared {
        if out.iter().any(|(n, _)| *n == c.name) {
            continue;
        }
        let shipped = configs::NAMED.iter().find(|(n, a, _)| {
            *n == c.name
                && a.iter()
                    .copied()
                    .eq(c.assignments.iter().map(String::as_str))
        });
        let what = match shipped {
            Some((_, _, what)) => (*what).to_string(),
            None => c.assignments.join("; "),
        };
        out.push((c.name.clone(), what));
    }
    Ok(out)
}

/// The preset with the benchmark's settings and every configuration applied to it (the
/// reference first if `--configs` leaves it out, and its half step with `--check-reference`).
pub(super) fn prepare(
    args: &WorkPrecisionArgs,
) -> Result<(presets::Preset, Vec<(Config, presets::Preset)>), WorkPrecisionError> {
    let mut preset = presets::load(&args.preset)?;
    for a in &args.set {
        presets::apply_set(&mut preset, a)?;
    }
    if let Some(d) = args.duration {
        presets::apply_duration(&mut preset, &d.to_string(), "--duration")?;
    }
    if args.deterministic {
        presets::apply_set(&mut preset, "brownian_force=false")?;
    }
    if preset.params.threads == 0 {
        // The seeds run in parallel, one per core: a run of its own threads would only have its
        // workers spin against the other runs.
        presets::apply_set(&mut preset, "threads=1")?;
    }
    if preset.params.integrator == IntegratorKind::Auto {
        // The configurations are defined against the faithful path (`default` asks for auto).
        presets::apply_set(&mut preset, "integrator=langevin")?;
    }
    let specs: Vec<String> = if args.configs.is_empty() {
        configs::DEFAULT_SET.iter().map(|s| s.to_string()).collect()
    } else {
        args.configs.clone()
    };
    let mut list: Vec<Config> = specs
        .iter()
        .map(|s| configs::parse(s))
        .collect::<Result<_, _>>()?;
    // The stochastic comparison needs the reference ensemble; the deterministic mode compares
    // against its own finest step.
    if !args.deterministic && !list.iter().any(|c| c.name == args.reference) {
        list.insert(0, configs::parse(&args.reference)?);
    }
    let mut prepared: Vec<(Config, presets::Preset)> = list
        .into_iter()
        .map(|c| configs::apply(&preset, &c).map(|p| (c, p)))
        .collect::<Result<_, _>>()?;
    let half_name = configs::half_step_name(&args.reference);
    if args.check_reference
        && !args.deterministic
        && !prepared.iter().any(|(c, _)| c.name == half_name)
    {
        let (reference, applied) = prepared
            .iter()
            .find(|(c, _)| c.name == args.reference)
            .expect("the reference was added");
        let half = configs::half_step(reference, applied);
        let p = configs::apply(&preset, &half)?;
        prepared.push((half, p));
    }
    Ok((preset, prepared))
}
