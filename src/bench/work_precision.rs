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
//! from the stored runs (running any that are still missing).

use super::configs::{self, Config};
use super::ensemble::{Trajectory, run_one};
use super::figure;
use super::run_store::{self, RunStore, Shard, Stored};
use crate::analysis::Metrics;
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
    /// Only redraw the figure from the work_precision.csv already in --out.
    #[arg(long)]
    pub replot: bool,
}

/// Per-configuration result.
#[derive(Clone, Debug)]
pub struct Row {
    /// Configuration name.
    pub name: String,
    /// Threads of each of its runs (the benchmark runs as many runs at a time as it has cores);
    /// None for a row read from a CSV written before the column.
    pub threads: Option<usize>,
    /// Total wall time over the seeds, s.
    pub wall_s: f64,
    /// Total steps over the seeds.
    pub steps: u64,
    /// Mean step, s.
    pub mean_dt_s: f64,
    /// Largest z over checkpoints, per metric (singlet, CN, fragment, gap).
    pub max_z: [f64; 4],
    /// Largest |difference of means| of the minimum surface gap over checkpoints, m.
    pub max_gap_diff_m: f64,
}

/// Names of the compared metrics, in [`Row::max_z`] order.
pub const METRICS: [&str; 4] = [
    "singlet_ratio",
    "coordination_number",
    "largest_fragment_ratio",
    "min_surface_gap_m",
];

fn metric_values(m: &Metrics) -> [f64; 4] {
    [
        m.singlet_ratio,
        m.coordination_number,
        m.largest_fragment_ratio,
        m.min_surface_gap_m,
    ]
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Mean and standard error per checkpoint and metric.
fn ensemble_stats(runs: &[Trajectory]) -> Vec<[(f64, f64); 4]> {
    stats_of(&runs.iter().collect::<Vec<_>>())
}

/// [`ensemble_stats`] of borrowed runs (a relabelled group of the permutation test).
fn stats_of(runs: &[&Trajectory]) -> Vec<[(f64, f64); 4]> {
    let k = runs.len() as f64;
    (0..runs[0].metrics.len())
        .map(|c| {
            std::array::from_fn(|m| {
                let xs: Vec<f64> = runs
                    .iter()
                    .map(|r| metric_values(&r.metrics[c])[m])
                    .collect();
                let (mean, sd) = mean_sd(&xs);
                (mean, sd / k.sqrt())
            })
        })
        .collect()
}

/// Compares a configuration's runs with the reference statistics (see the module docs for z).
pub fn compare(
    name: &str,
    threads: usize,
    runs: &[Trajectory],
    reference: &[[(f64, f64); 4]],
    n_particles: usize,
) -> Row {
    let (max_z, max_gap_diff_m) =
        largest_z(&ensemble_stats(runs), reference, runs.len(), n_particles);
    Row {
        name: name.to_string(),
        threads: Some(threads),
        wall_s: runs.iter().map(|r| r.wall.as_secs_f64()).sum(),
        steps: runs.iter().map(|r| r.steps).sum(),
        mean_dt_s: runs.iter().map(|r| r.mean_dt_s).sum::<f64>() / runs.len() as f64,
        max_z,
        max_gap_diff_m,
    }
}

/// The largest z per metric over the checkpoints of `stats` against `reference`, and the largest
/// difference of the minimum gap's means, m. The standard errors have the floors of a count
/// metric's resolution, `1/(N sqrt K)` (2 for the coordination number) and 1 pm, with K the
/// compared ensemble's runs.
fn largest_z(
    stats: &[[(f64, f64); 4]],
    reference: &[[(f64, f64); 4]],
    k: usize,
    n_particles: usize,
) -> ([f64; 4], f64) {
    let n = n_particles as f64;
    let root_k = (k as f64).sqrt();
    let floor = [
        1.0 / (n * root_k),
        2.0 / (n * root_k),
        1.0 / (n * root_k),
        1e-12,
    ];
    let mut max_z = [0.0f64; 4];
    let mut max_gap_diff_m = 0.0f64;
    for (s, r) in stats.iter().zip(reference) {
        for m in 0..4 {
            let se = (r[m].1.max(floor[m]).powi(2) + s[m].1.max(floor[m]).powi(2)).sqrt();
            let z = (s[m].0 - r[m].0).abs() / se;
            max_z[m] = max_z[m].max(z);
        }
        max_gap_diff_m = max_gap_diff_m.max((s[3].0 - r[3].0).abs());
    }
    (max_z, max_gap_diff_m)
}

/// Relabellings of the permutation test.
pub const PERMUTATIONS: usize = 1000;

/// How often a configuration no different from the reference would do as badly: the
/// permutation p of the worst z over every checkpoint and metric. The runs of both are pooled
/// and split at random into groups of the two sizes [`PERMUTATIONS`] times (a seeded generator:
/// the same runs give the same p), and p = (1 + splits whose worst z is at least the observed
/// one) / (1 + PERMUTATIONS). With 40 correlated z values the worst passes 2 for most
/// configurations equal to their reference (`assets/speed-and-accuracy-log.md`, "An
/// independent replication"), so p, not the worst z against 2, says whether a difference is
/// real. None with fewer than 2 runs a side.
pub fn permutation_p(
    runs: &[Trajectory],
    reference: &[Trajectory],
    n_particles: usize,
) -> Option<f64> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    if runs.len() < 2 || reference.len() < 2 {
        return None;
    }
    let worst = |group: &[&Trajectory], against: &[&Trajectory]| {
        let (z, _) = largest_z(
            &stats_of(group),
            &stats_of(against),
            group.len(),
            n_particles,
        );
        z.into_iter().fold(0.0f64, f64::max)
    };
    let mut pooled: Vec<&Trajectory> = runs.iter().chain(reference).collect();
    let observed = worst(&pooled[..runs.len()], &pooled[runs.len()..]);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0);
    let mut as_bad = 0usize;
    for _ in 0..PERMUTATIONS {
        pooled.shuffle(&mut rng);
        let (group, against) = pooled.split_at(runs.len());
        as_bad += usize::from(worst(group, against) >= observed);
    }
    Some((1 + as_bad) as f64 / (1 + PERMUTATIONS) as f64)
}

/// The report's lines of permutation p, one per configuration other than the reference.
fn permutation_lines(
    results: &[(String, Vec<Trajectory>)],
    reference: &str,
    n_particles: usize,
) -> String {
    let Some((_, reference_runs)) = results.iter().find(|(n, _)| n == reference) else {
        return String::new();
    };
    let mut out = format!(
        "permutation p of the worst z ({PERMUTATIONS} relabellings of each configuration's and the \
         reference's runs; small p: a real difference):\n"
    );
    let mut any = false;
    for (name, runs) in results.iter().filter(|(n, _)| n != reference) {
        if let Some(p) = permutation_p(runs, reference_runs, n_particles) {
            let _ = writeln!(out, "  {name:<20} p = {p:.3}");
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
    let mut preset = presets::load(&args.preset)?;
    if args.replot {
        let rows = read_csv(&args.out.join("work_precision.csv"))?;
        figure::draw(&args.out, &preset.name, &args.reference, &rows)
            .map_err(WorkPrecisionError::Output)?;
        return Ok(format!(
            "redrew {}/work_precision.{{png,svg}} from {} rows\n",
            args.out.display(),
            rows.len()
        ));
    }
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
    let out = crate::output::preflight::Output {
        flag: "--out",
        path: &args.out,
        kind: crate::output::preflight::OutputKind::Directory,
    };
    crate::output::preflight::check(&[out], &[]).map_err(InputError::from)?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| WorkPrecisionError::Output(format!("{}: {e}", args.out.display())))?;

    let duration = preset.params.duration_s;
    let checkpoints: Vec<f64> = (1..=args.checkpoints.max(1))
        .map(|k| duration * k as f64 / args.checkpoints.max(1) as f64)
        .collect();
    let seeds: Vec<u64> = if args.deterministic {
        vec![preset.params.seed]
    } else {
        (args.first_seed..args.first_seed.saturating_add(args.seeds.max(2))).collect()
    };
    let store = RunStore::open(args.out.join("runs"))
        .map_err(|e| WorkPrecisionError::Output(format!("{}/runs: {e}", args.out.display())))?;
    let program = run_store::program_identity().map_err(|e| {
        WorkPrecisionError::Output(format!("reading the program's own executable: {e}"))
    })?;
    let (results, reused) = match run_or_load(
        &prepared,
        &seeds,
        &checkpoints,
        &store,
        &program,
        args.shard,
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
    if reused > 0 {
        let _ = writeln!(
            report,
            "{reused} of {} runs were stored by an earlier benchmark in {} (same program and settings; wall times as measured then)",
            prepared.len() * seeds.len(),
            store.dir().display()
        );
    }
    let mut rows = Vec::new();
    if args.deterministic {
        report.push_str(&deterministic_report(&results, &preset.params));
    } else {
        let reference_runs = &results
            .iter()
            .find(|(n, _)| *n == args.reference)
            .expect("reference present")
            .1;
        let ref_stats = ensemble_stats(reference_runs);
        for ((name, runs), (_, p)) in results.iter().zip(&prepared) {
            let threads = p.params.resolved_threads();
            rows.push(compare(name, threads, runs, &ref_stats, n));
        }
        report.push_str(&table(&rows));
        let half_of_reference = rows.iter().find(|r| {
            r.name == half_name
                || (args.reference == configs::REFERENCE && r.name == "reference-half-dt")
        });
        let reference_row = rows.iter().find(|r| r.name == args.reference);
        if let (Some(half), Some(full)) = (half_of_reference, reference_row) {
            report.push_str(&convergence_line(half, full));
        }
        write_csv(&args.out.join("work_precision.csv"), &rows)?;
        figure::draw(&args.out, &preset.name, &args.reference, &rows)
            .map_err(WorkPrecisionError::Output)?;
        let _ = writeln!(
            report,
            "wrote {}/work_precision.{{csv,png,svg}}",
            args.out.display()
        );
        report.push_str(&permutation_lines(&results, &args.reference, n));
    }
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

fn job_fingerprint(
    job: Job,
    prepared: &[(Config, presets::Preset)],
    checkpoints: &[f64],
    program: &str,
) -> String {
    let p = &prepared[job.config].1;
    let params = crate::model::Parameters {
        seed: job.seed,
        ..p.params.clone()
    };
    run_store::fingerprint(
        program,
        &params,
        p.initial_positions_dp.as_deref(),
        checkpoints,
    )
}

/// What [`run_or_load`] ends with.
enum Runs {
    /// Every configuration's runs, and how many of them were loaded from the store.
    All {
        by_config: Vec<(String, Vec<Trajectory>)>,
        reused: usize,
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
) -> Result<Runs, WorkPrecisionError> {
    let all = jobs(prepared.len(), seeds);
    let mut done: Vec<Option<Trajectory>> = vec![None; all.len()];
    let mut to_run = Vec::new();
    for (k, &job) in all.iter().enumerate() {
        let name = &prepared[job.config].0.name;
        let fp = job_fingerprint(job, prepared, checkpoints, program);
        match store.load(name, job.seed, &fp) {
            Stored::Reusable(t) => done[k] = Some(t),
            Stored::Missing => to_run.push((k, fp)),
            Stored::Stale(why) => {
                eprintln!("rerunning {name} seed {}: {why}", job.seed);
                to_run.push((k, fp));
            }
        }
    }
    let loaded = done.iter().flatten().count();
    let mine: Vec<(usize, String)> = to_run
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
        .map(|(k, fp)| {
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
                .save(&c.name, fp, checkpoints, &run)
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
    Ok(Runs::All {
        by_config,
        reused: loaded,
    })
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

fn table(rows: &[Row]) -> String {
    // Wide enough for the longest name (`default-half-drift-half-step` is 28 characters).
    let width = rows.iter().map(|r| r.name.len()).fold(20, usize::max);
    let mut out = format!(
        "{:<width$} {:>7} {:>10} {:>12} {:>11} {:>8} {:>8} {:>8} {:>8} {:>12}\n",
        "config",
        "threads",
        "wall_s",
        "steps",
        "mean_dt_s",
        "z_single",
        "z_cn",
        "z_frag",
        "z_gap",
        "gap_diff_nm"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:<width$} {:>7} {:>10.2} {:>12} {:>11.3e} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>12.4}",
            r.name,
            r.threads.map_or_else(|| "-".to_string(), |t| t.to_string()),
            r.wall_s,
            r.steps,
            r.mean_dt_s,
            r.max_z[0],
            r.max_z[1],
            r.max_z[2],
            r.max_z[3],
            r.max_gap_diff_m * 1e9
        );
    }
    out
}

fn write_csv(path: &std::path::Path, rows: &[Row]) -> Result<(), WorkPrecisionError> {
    let io = |e: std::io::Error| WorkPrecisionError::Output(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path)
        .map_err(|e| WorkPrecisionError::Output(format!("{}: {e}", path.display())))?;
    let mut header = vec![
        "config".to_string(),
        "wall_s".into(),
        "steps".into(),
        "mean_dt_s".into(),
    ];
    header.extend(METRICS.iter().map(|m| format!("max_z_{m}")));
    header.push("max_gap_diff_m".into());
    header.push("threads".into());
    w.write_record(&header).map_err(|e| io(e.into()))?;
    for r in rows {
        let mut rec = vec![
            r.name.clone(),
            format!("{}", r.wall_s),
            r.steps.to_string(),
            format!("{:e}", r.mean_dt_s),
        ];
        rec.extend(r.max_z.iter().map(|z| format!("{z}")));
        rec.push(format!("{:e}", r.max_gap_diff_m));
        rec.push(r.threads.map_or_else(String::new, |t| t.to_string()));
        w.write_record(&rec).map_err(|e| io(e.into()))?;
    }
    w.flush().map_err(io)
}

fn read_csv(path: &std::path::Path) -> Result<Vec<Row>, WorkPrecisionError> {
    let bad = |m: String| WorkPrecisionError::Output(format!("{}: {m}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let mut rows = Vec::new();
    for record in reader.records() {
        let r = record.map_err(|e| bad(e.to_string()))?;
        let num = |k: usize| {
            r.get(k)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or_else(|| bad(format!("column {k} is not a number")))
        };
        rows.push(Row {
            name: r.get(0).unwrap_or_default().to_string(),
            // The last column, absent from CSVs written before it.
            threads: r.get(9).and_then(|v| v.parse().ok()),
            wall_s: num(1)?,
            steps: num(2)? as u64,
            mean_dt_s: num(3)?,
            max_z: [num(4)?, num(5)?, num(6)?, num(7)?],
            max_gap_diff_m: num(8)?,
        });
    }
    Ok(rows)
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
    use std::time::Duration;

    fn traj(seed: u64, singlet: &[f64]) -> Trajectory {
        Trajectory {
            seed,
            metrics: singlet
                .iter()
                .map(|&s| Metrics {
                    singlet_ratio: s,
                    min_surface_gap_m: 1e-9,
                    ..Metrics::default()
                })
                .collect(),
            final_positions_m: vec![],
            wall: Duration::from_secs(1),
            steps: 10,
            mean_dt_s: 1e-9,
        }
    }

    #[test]
    fn identical_ensembles_have_zero_error_and_shifted_ones_the_shift() {
        let reference: Vec<Trajectory> = [0.4, 0.5, 0.6, 0.5]
            .iter()
            .enumerate()
            .map(|(k, &s)| traj(k as u64, &[1.0, s]))
            .collect();
        let stats = ensemble_stats(&reference);
        let same = compare("same", 1, &reference, &stats, 1_000_000);
        assert_eq!(same.max_z, [0.0; 4]);
        // Shift every run by 0.1: sd = 0.0816, SE = 0.0408 for both, z = 0.1 / (0.0408 sqrt 2) = 1.73.
        let shifted: Vec<Trajectory> = reference
            .iter()
            .map(|t| traj(t.seed, &[1.0, t.metrics[1].singlet_ratio + 0.1]))
            .collect();
        let row = compare("shifted", 1, &shifted, &stats, 1_000_000);
        let se = (0.02f64 / 3.0).sqrt() / 2.0;
        assert!(
            (row.max_z[0] - 0.1 / (se * 2f64.sqrt())).abs() < 1e-9,
            "{:?}",
            row.max_z
        );
        assert_eq!(row.steps, 40);
    }

    #[test]
    fn the_permutation_p_is_large_for_the_same_law_and_smallest_for_a_clear_shift() {
        // Two ensembles from the same spread of values, and one shifted far beyond it.
        let values = [0.40, 0.47, 0.52, 0.55, 0.45, 0.60, 0.50, 0.43];
        let ensemble = |offset: f64, values: &[f64]| -> Vec<Trajectory> {
            values
                .iter()
                .enumerate()
                .map(|(k, &s)| traj(k as u64, &[1.0, s + offset]))
                .collect()
        };
        let reference = ensemble(0.0, &values[..4]);
        let same_law = ensemble(0.0, &values[4..]);
        let p = permutation_p(&same_law, &reference, 1_000_000).unwrap();
        assert!(p > 0.2, "p = {p} for runs of the same law");
        let shifted = ensemble(1.0, &values[4..]);
        let p = permutation_p(&shifted, &reference, 1_000_000).unwrap();
        // Only the observed split (and its mirror) is as bad: 2 of C(8, 4) = 70 splits.
        assert!(p < 0.06, "p = {p} for a shift of ten spreads");
        // The same runs give the same p.
        assert_eq!(permutation_p(&shifted, &reference, 1_000_000), Some(p));
        assert_eq!(permutation_p(&shifted[..1], &reference, 1_000_000), None);
    }

    #[test]
    fn the_table_columns_line_up_under_a_long_configuration_name() {
        let row = |name: &str| Row {
            name: name.to_string(),
            threads: Some(1),
            wall_s: 12.5,
            steps: 1_000,
            mean_dt_s: 1e-9,
            max_z: [0.5; 4],
            max_gap_diff_m: 1e-12,
        };
        let text = table(&[row("a"), row("default-half-drift-half-step")]);
        let lengths: Vec<usize> = text.lines().map(str::len).collect();
        assert_eq!(lengths.len(), 3, "{text}");
        assert!(lengths.iter().all(|&l| l == lengths[0]), "{text}");
        // Every column starts where the header's does.
        let header_threads = text.lines().next().unwrap().find(" threads").unwrap();
        assert!(
            text.lines().all(|l| l.as_bytes()[header_threads] == b' '),
            "{text}"
        );
    }

    #[test]
    fn slope_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [1e-9f64, 2e-9, 4e-9]
            .iter()
            .map(|&dt| (dt.ln(), (3.0 * dt * dt).ln()))
            .collect();
        assert!((slope(&pts) - 2.0).abs() < 1e-12);
    }
}
