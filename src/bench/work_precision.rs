//! The work-precision benchmark: run time against error for configurations of one preset.
//!
//! Every configuration runs on the same K seeds. At each checkpoint the ensemble mean of each
//! metric (singlet ratio, coordination number, largest fragment ratio, minimum surface gap) is
//! compared with the reference ensemble mean in units of the standard error of that difference,
//! `z = |mean - mean_ref| / sqrt(SE_ref^2 + SE^2)` with `SE = sd / sqrt(K)`. (Many-body runs
//! decorrelate from their reference within a short time even on the same seeds, so the two means
//! are independent estimates and both errors count; each SE is floored at the metric's resolution:
//! 1/(N sqrt K) for ratios, 2/(N sqrt K) for the coordination number, 1 pm for the gap, so that
//! exact agreement is not divided by 0.) The table reports the largest z over the checkpoints:
//! z <= 2 means "within two standard errors at every checkpoint". With few seeds, and the maximum
//! taken over checkpoints and metrics, values near 2-3 arise by chance. `reference-half-dt`, or
//! for any reference `--check-reference` (the reference with every step control halved), shows
//! whether the reference is converged.
//!
//! `--deterministic` switches the noise off and starts every run from the same arrangement; it
//! reports the rms position error against the smallest step and the fitted order of convergence.
//!
//! Every finished run is stored in `<out>/runs` ([`run_store`](super::run_store)) as soon as it
//! ends, and a later benchmark with the same program, preset, flags and configurations reuses
//! it: an interrupted benchmark resumes where it stopped, and `--shard I/N` runs only its share
//! of the runs, so the tasks of a job array can share them out. A shard only stores its runs and
//! says how many of all the runs are stored; the same command without `--shard` then reports
//! from the stored runs (running any that are still missing). A run another build of the program
//! made on the same inputs is reused only with `--reuse-other-builds` (the sweep's rule, through
//! the same store); run files without an inputs fingerprint, only for the earlier executable
//! named by `--earlier-build`, whose fingerprint on these inputs must match.

use super::comparison::{PERMUTATIONS, compare, ensemble_stats, permutation_p};
use super::configs::{self, Config};
use super::ensemble::{Trajectory, run_one};
use super::figure;
use super::report_table::{self, Row};
use super::run_store::{self, RunKey, RunStore, Shard, Stored};
use crate::model::IntegratorKind;
use crate::presets::{self, InputError};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

/// A run that has taken this much wall time, s, reports each checkpoint it passes.
const PROGRESS_AFTER_S: f64 = 10.0;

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
    /// Run only this task's share I/N of the runs (0 <= I < N; run j is this task's when
    /// j % N = I). Each task stores its runs in --out/runs; the same command without --shard
    /// then reports from them.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Reuse stored runs made by another build of the program when their inputs (parameters,
    /// start, checkpoint times) are the same; without it such runs are run again.
    #[arg(long)]
    pub reuse_other_builds: bool,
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
fn named_description(name: &str) -> String {
    configs::NAMED
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or_else(String::new, |(_, _, what)| (*what).to_string())
}

/// What each prepared configuration is: `--describe NAME=TEXT` first, then a shipped
/// configuration's description when its assignments are the shipped ones, else its
/// assignments.
fn describe_configs(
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

/// Runs the benchmark; returns the printed report.
pub fn run(args: &WorkPrecisionArgs) -> Result<String, WorkPrecisionError> {
    if args.list_configs {
        let mut out = String::new();
        for (n, a, what) in configs::NAMED {
            let _ = writeln!(out, "{n:<20} {what}  [{}]", a.join("; "));
        }
        return Ok(out);
    }
    let (preset, prepared) = prepare(args)?;
    let half_name = configs::half_step_name(&args.reference);
    let out = crate::output::preflight::Output {
        flag: "--out",
        path: &args.out,
        kind: crate::output::preflight::OutputKind::Directory,
    };
    crate::output::preflight::check(&[out], &[]).map_err(InputError::from)?;
    let duration = preset.params.duration_s;
    let checkpoints: Vec<f64> = (1..=args.checkpoints.max(1))
        .map(|k| duration * k as f64 / args.checkpoints.max(1) as f64)
        .collect();
    let seeds: Vec<u64> = if args.deterministic {
        vec![preset.params.seed]
    } else {
        (args.first_seed..args.first_seed.saturating_add(args.seeds.max(2))).collect()
    };
    let descriptions = describe_configs(&prepared, &args.describe)?;
    let describe = |name: &str| {
        descriptions
            .iter()
            .find(|(n, _)| n == name)
            .map_or_else(|| named_description(name), |(_, d)| d.clone())
    };
    let caption = figure::Caption {
        preset: &preset.name,
        sets: &args.set,
        seeds: &seeds,
        duration_s: duration,
        checkpoints: checkpoints.len(),
        reference: &args.reference,
        table: None,
    };
    let replot_from = args
        .replot_from
        .clone()
        .or_else(|| args.replot.then(|| args.out.join("work_precision.csv")));
    if let Some(table) = replot_from {
        let rows = report_table::read_csv(&table).map_err(WorkPrecisionError::Output)?;
        let stem = table.with_extension("");
        figure::draw(
            &stem,
            &rows,
            &figure::Caption {
                table: Some(&table),
                ..caption.clone()
            },
            &describe,
        )
        .map_err(WorkPrecisionError::Output)?;
        return Ok(format!(
            "redrew {}.{{png,svg}} from {} rows of {}\n",
            stem.display(),
            rows.len(),
            table.display()
        ));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| WorkPrecisionError::Output(format!("{}: {e}", args.out.display())))?;
    let store = RunStore::open(args.out.join("runs"))
        .map_err(|e| WorkPrecisionError::Output(format!("{}/runs: {e}", args.out.display())))?;
    let program = run_store::program_identity().map_err(|e| {
        WorkPrecisionError::Output(format!("reading the program's own executable: {e}"))
    })?;
    let earlier = args
        .earlier_build
        .iter()
        .map(|p| {
            run_store::program_identity_of(p).map_err(|e| {
                WorkPrecisionError::Input(InputError::new(
                    "--earlier-build",
                    format!("cannot read {}: {e}", p.display()),
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let reuse = Reuse {
        other_builds: args.reuse_other_builds,
        earlier: &earlier,
    };
    let (results, reused) = match run_or_load(
        &prepared,
        &seeds,
        &checkpoints,
        &store,
        &program,
        args.shard,
        reuse,
    )? {
        Runs::All { by_config, reused } => (by_config, reused),
        Runs::ShardDone {
            shard,
            stored,
            total,
        } => {
            return Ok(format!(
                "shard {}/{}: its runs are stored in {}; {stored} of {total} runs are there. \
                 Once every shard has finished, the same command without --shard writes the \
                 report from them.\n",
                shard.index,
                shard.count,
                store.dir().display(),
            ));
        }
    };
    let n = preset.params.n_particles;

    let mut report = report_header(
        args,
        &preset,
        &seeds,
        &checkpoints,
        reused,
        prepared.len(),
        &store,
    );
    if args.deterministic {
        report.push_str(&deterministic_report(&results, &preset.params));
    } else {
        report.push_str(&compare_to_reference(
            args, &results, &prepared, n, &half_name, &caption, &describe,
        )?);
    }
    Ok(report)
}

/// The preset with the benchmark's settings and every configuration applied to it (the
/// reference first if `--configs` leaves it out, and its half step with `--check-reference`).
fn prepare(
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

/// The report's first lines: what ran, how many at a time, the reference, what was reused.
fn report_header(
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
fn compare_to_reference(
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

/// One run of the benchmark: a configuration (index into the prepared list) on a seed.
#[derive(Clone, Copy, Debug)]
struct Job {
    config: usize,
    seed: u64,
}

fn jobs(n_configs: usize, seeds: &[u64]) -> Vec<Job> {
    (0..n_configs)
        .flat_map(|config| seeds.iter().map(move |&seed| Job { config, seed }))
        .collect()
}

fn job_key(
    job: Job,
    prepared: &[(Config, presets::Preset)],
    checkpoints: &[f64],
    program: &str,
) -> RunKey {
    let p = &prepared[job.config].1;
    let params = crate::model::Parameters {
        seed: job.seed,
        ..p.params.clone()
    };
    RunKey::new(
        program,
        &params,
        p.initial_positions_dp.as_deref(),
        checkpoints,
    )
}

/// Which stored runs of other programs may stand in for a run: any with the same inputs
/// (`--reuse-other-builds`), and those of the `earlier` programs' SHA-256 (`--earlier-build`).
#[derive(Clone, Copy, Debug)]
struct Reuse<'a> {
    other_builds: bool,
    earlier: &'a [String],
}

/// How many runs came from the store, and how many of them another build made.
#[derive(Clone, Copy, Debug, Default)]
struct Reused {
    same_build: usize,
    other_builds: usize,
}

impl Reused {
    fn total(&self) -> usize {
        self.same_build + self.other_builds
    }
}

/// What [`run_or_load`] ends with.
enum Runs {
    /// Every configuration's runs, and how many of them were loaded from the store.
    All {
        by_config: Vec<(String, Vec<Trajectory>)>,
        reused: Reused,
    },
    /// A shard has stored its runs; `stored` of all `total` runs are in the store.
    ShardDone {
        shard: Shard,
        stored: usize,
        total: usize,
    },
}

/// Every configuration's runs, each loaded from the store or run now (in parallel over the runs,
/// each stored as it ends). A shard only runs and stores its share.
fn run_or_load(
    prepared: &[(Config, presets::Preset)],
    seeds: &[u64],
    checkpoints: &[f64],
    store: &RunStore,
    program: &str,
    shard: Option<Shard>,
    reuse: Reuse<'_>,
) -> Result<Runs, WorkPrecisionError> {
    let all = jobs(prepared.len(), seeds);
    let mut done: Vec<Option<Trajectory>> = vec![None; all.len()];
    let mut to_run = Vec::new();
    let mut reused = Reused::default();
    for (k, &job) in all.iter().enumerate() {
        let name = &prepared[job.config].0.name;
        let key = job_key(job, prepared, checkpoints, program);
        let stored = match store.load(name, job.seed, &key.fingerprint) {
            Stored::Reusable(t) => {
                reused.same_build += 1;
                Stored::Reusable(t)
            }
            _ => {
                let s = store.load_reusing_earlier(
                    name,
                    job.seed,
                    &key,
                    reuse.other_builds,
                    reuse.earlier,
                );
                if matches!(s, Stored::Reusable(_)) {
                    reused.other_builds += 1;
                }
                s
            }
        };
        match stored {
            Stored::Reusable(t) => done[k] = Some(t),
            Stored::Missing => to_run.push((k, key)),
            Stored::Stale(why) => {
                eprintln!("rerunning {name} seed {}: {why}", job.seed);
                to_run.push((k, key));
            }
        }
    }
    let loaded = done.iter().flatten().count();
    let mine: Vec<(usize, RunKey)> = to_run
        .into_iter()
        .filter(|(k, _)| shard.is_none_or(|s| s.owns(*k)))
        .collect();
    let left_to_others = all.len() - loaded - mine.len();
    let duration = checkpoints.last().copied().unwrap_or(0.0);
    eprintln!(
        "{} runs of {duration:e} s: {loaded} stored in {}, {} to run now{}",
        all.len(),
        store.dir().display(),
        mine.len(),
        if left_to_others > 0 {
            format!(", {left_to_others} left to other shards")
        } else {
            String::new()
        }
    );
    let finished: Vec<(usize, Trajectory)> = mine
        .par_iter()
        .map(|(k, key)| {
            let job = all[*k];
            let (c, p) = &prepared[job.config];
            // Long runs say how far they are at each checkpoint; short ones only when they end.
            let progress = |checkpoint: usize, wall: std::time::Duration| {
                if wall.as_secs_f64() >= PROGRESS_AFTER_S && checkpoint + 1 < checkpoints.len() {
                    eprintln!(
                        "  {} seed {}: checkpoint {} of {} (t = {:e} s) after {:.0} s",
                        c.name,
                        job.seed,
                        checkpoint + 1,
                        checkpoints.len(),
                        checkpoints[checkpoint],
                        wall.as_secs_f64()
                    );
                }
            };
            let run = run_one(
                &p.params,
                p.initial_positions_dp.as_deref(),
                job.seed,
                checkpoints,
                progress,
            )
            .map_err(|b| {
                WorkPrecisionError::BlowUp(format!(
                    "configuration {} seed {}: {b}",
                    c.name, job.seed
                ))
            })?;
            let path = store
                .save_keyed(&c.name, key, checkpoints, &run)
                .map_err(|e| WorkPrecisionError::Output(format!("storing a run: {e}")))?;
            eprintln!(
                "finished {} seed {}: {:.1} s wall, {} steps; stored in {}",
                c.name,
                job.seed,
                run.wall.as_secs_f64(),
                run.steps,
                path.display()
            );
            Ok((*k, run))
        })
        .collect::<Result<_, WorkPrecisionError>>()?;
    for (k, run) in finished {
        done[k] = Some(run);
    }
    if let Some(shard) = shard {
        // The report is written once, by the command without --shard: shards of a job array
        // that end together would otherwise write it at the same time.
        return Ok(Runs::ShardDone {
            shard,
            stored: done.iter().flatten().count(),
            total: all.len(),
        });
    }
    let mut runs = done
        .into_iter()
        .map(|t| t.expect("every run loaded or run"));
    let by_config = prepared
        .iter()
        .map(|(c, _)| (c.name.clone(), runs.by_ref().take(seeds.len()).collect()))
        .collect();
    Ok(Runs::All { by_config, reused })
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
fn deterministic_report(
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

/// Why the benchmark could not finish.
#[derive(Debug, thiserror::Error)]
pub enum WorkPrecisionError {
    /// Bad preset, configuration or flag (exit code 2).
    #[error("{0}")]
    Input(#[from] InputError),
    /// A configuration blew up (exit code 3).
    #[error("{0}")]
    BlowUp(String),
    /// Output could not be written (exit code 2).
    #[error("{0}")]
    Output(String),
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
