//! `coreshell-view sweep SERIES`: the paper's studies (or a user's) as many runs, in parallel,
//! resumable, and shardable over a cluster scheduler's job array; then tables, figures and the
//! reproduction report ([`report`]).
//!
//! A sweep is a [`plan::Plan`]: points ([`series`]) times seeds, every run to the same duration
//! (the paper's 1 s unless `--duration` says otherwise). Each run is the main command's run of
//! that preset, assignments and seed, on one thread ([`crate::bench::ensemble::run_one`], the
//! benchmark's loop), stored atomically in `<out>/runs/` under its fingerprint (the program, the
//! parameters, the start and the sample times; [`crate::bench::run_store`]). A sweep started
//! again skips what is stored; a shard `--shard I/N` runs only run indices `j` with `j % N = I`,
//! and the same command without `--shard` then writes the tables and figures from the stored
//! runs. The plan is written to `<out>/sweep.toml`, and an `--out` that holds another plan is
//! refused, so two studies never mix their runs.
//!
//! Runs are numbered point-major (shards own `j % N`) but run seed-major: every selected point's
//! first seed before any point's second ([`plan::seed_major`]), so a sweep stopped early has its
//! seeds spread evenly over the points.
//!
//! `--run-budget SECONDS` bounds every run's CPU time (of its own thread, so a loaded machine
//! does not shorten runs): a run that spends it stops at its next sample time and is stored as a
//! partial run, which a later sweep with a larger budget or none continues from its checkpoint
//! ([`queue`]). The tables, figures and report take every value of a point at the last sample
//! time all its stored seeds reached, and say how far each point got ([`tables`]).
//!
//! A stored run is reused by the build that made it; `--reuse-other-builds` also reuses one that
//! another build made on the same inputs (the same inputs fingerprint). Version-1 run files (no
//! inputs fingerprint) are read by `report` but never reused.

pub mod cost;
pub mod coverage;
pub mod figures;
pub mod onsets;
pub mod plan;
pub mod queue;
pub mod report;
pub mod select;
pub mod series;
pub mod tables;
pub mod thermal;

use crate::bench::run_store::{RunStore, program_identity};
use crate::bench::run_store_args::RunStoreArgs;
use crate::presets::InputError;
use plan::Plan;
use select::Selection;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The paper's run length, s.
pub const PAPER_DURATION_S: f64 = 1.0;

/// `coreshell-view sweep`.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// `rst` (Figs 2-4), `edl` (Figs 5-7), `gap` (Fig. 8), `all`, or a sweep file (TOML: base,
    /// [axes], seeds, duration_s; see the module docs of `sweep::series`).
    pub series: String,
    /// Directory of the stored runs, tables and figures.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Seeds per point (seeds 1 to N) [default: the sweep file's, else 3].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub seeds: Option<u64>,
    /// Simulated time of every run, s [default: the sweep file's, else the paper's 1 s].
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Runs at a time, each on one thread [default: the cores].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// List the runs and their estimated cost (one short probe per kind of run) without running.
    #[arg(long)]
    pub dry_run: bool,
    /// Which task's share of the runs this is, and whether another build's runs are reused.
    #[command(flatten)]
    pub store: RunStoreArgs,
    /// Run only these cases: a comma list of case names (`10-C05`, every series' points of that
    /// preset), `SERIES:CASE` (`edl:15-C05`) or a point's id as --dry-run lists it. The plan stays the whole series, so the runs are
    /// the ones (same fingerprints) a later full sweep on the same --out reuses, and the tables,
    /// figures and report list what did not run.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub cases: Option<Vec<String>>,
    /// Stop every run at its first sample time after it has spent SECONDS of CPU time (the CPU
    /// time of the run's own thread, CLOCK_THREAD_CPUTIME_ID, so a loaded machine does not
    /// shorten runs) and store it as a partial run with its checkpoint. A later sweep with a
    /// larger budget, or none, continues it from there; one with the same or a smaller budget
    /// reuses it as it is. The report says how far every point got.
    #[arg(long, value_name = "SECONDS")]
    pub run_budget: Option<f64>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Why a sweep failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad input: nothing was run.
    #[error("{0}")]
    Input(#[from] InputError),
    /// A run blew up (the others are stored).
    #[error("{0}")]
    BlowUp(String),
    /// Writing a file failed.
    #[error("{0}")]
    Output(String),
}

impl From<queue::QueueError> for SweepError {
    fn from(e: queue::QueueError) -> Self {
        match e {
            queue::QueueError::BlowUp(m) => Self::BlowUp(m),
            queue::QueueError::Output(m) => Self::Output(m),
        }
    }
}

/// The plan `args` ask for.
pub fn plan_of(args: &SweepArgs) -> Result<Plan, SweepError> {
    let (name, points, file_seeds, file_duration) = match series::builtin(&args.series) {
        Some(points) => (args.series.clone(), points, None, None),
        None => {
            let path = Path::new(&args.series);
            if !path.is_file() {
                return Err(InputError::new(
                    "sweep SERIES",
                    format!(
                        "'{}' is neither a series ({}) nor a sweep file",
                        args.series,
                        series::BUILTIN.join(", ")
                    ),
                )
                .into());
            }
            let s = series::from_file(path)?;
            (s.name, s.points, s.seeds, s.duration_s)
        }
    };
    if let Some(d) = args.duration
        && !(d > 0.0 && d.is_finite())
    {
        return Err(InputError::new(
            "--duration",
            format!("{d}: must be a positive number of seconds (the paper's runs are 1 s)"),
        )
        .into());
    }
    if let Some(b) = args.run_budget
        && !(b > 0.0 && b.is_finite())
    {
        return Err(InputError::new(
            "--run-budget",
            format!("{b}: must be a positive number of CPU seconds per run"),
        )
        .into());
    }
    let duration_s = args.duration.or(file_duration).unwrap_or(PAPER_DURATION_S);
    let seeds = match (args.seeds, file_seeds) {
        (Some(n), _) => (1..=n).collect(),
        (None, Some(s)) => s,
        (None, None) => vec![1, 2, 3],
    };
    Ok(Plan {
        name,
        paper_duration: duration_s == PAPER_DURATION_S,
        duration_s,
        seeds,
        points,
    })
}

/// Reads the plan stored in `out`, if any.
pub fn stored_plan(out: &Path) -> Result<Option<Plan>, SweepError> {
    let path = out.join("sweep.toml");
    match std::fs::read_to_string(&path) {
        Ok(text) => toml::from_str(&text).map(Some).map_err(|e| {
            InputError::new(
                path.display().to_string(),
                format!("not a sweep plan: {}", e.message()),
            )
            .into()
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(SweepError::Output(format!("{}: {e}", path.display()))),
    }
}

/// Runs `coreshell-view sweep`; returns the report printed at the end.
pub fn run(args: &SweepArgs) -> Result<String, SweepError> {
    let plan = plan_of(args)?;
    let program = program_identity()
        .map_err(|e| SweepError::Output(format!("reading the program to fingerprint runs: {e}")))?;
    let runs = plan.runs(&program)?;
    let selection = Selection::parse(args.cases.as_deref(), &plan)?;
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    if args.dry_run {
        return dry_run(&plan, &runs, &selection, jobs, &args.out, args.run_budget);
    }
    if args.out.is_file() {
        return Err(InputError::new(
            args.out.display().to_string(),
            "--out: is a file; it must be a directory (made if missing)",
        )
        .into());
    }
    if let Some(stored) = stored_plan(&args.out)?
        && stored != plan
    {
        return Err(InputError::new(
            args.out.display().to_string(),
            format!(
                "--out holds another sweep ({}, {} points, {} seeds, {:e} s); give another --out",
                stored.name,
                stored.points.len(),
                stored.seeds.len(),
                stored.duration_s
            ),
        )
        .into());
    }
    let store = RunStore::open(args.out.join("runs"))
        .map_err(|e| SweepError::Output(format!("{}: {e}", args.out.display())))?;
    let plan_text = toml::to_string(&plan).map_err(|e| SweepError::Output(e.to_string()))?;
    tables::write_atomically(&args.out.join("sweep.toml"), &plan_text)
        .map_err(|e| SweepError::Output(e.to_string()))?;
    let started = std::time::Instant::now();
    let outcome = queue::run_all(
        &runs,
        &plan.seeds,
        |r| {
            args.store.shard.is_none_or(|s| s.owns(r.index))
                && selection.selects(&plan.points[r.point])
        },
        &store,
        &queue::QueueOptions {
            jobs,
            progress: !args.quiet,
            run_budget_s: args.run_budget,
            reuse_other_builds: args.store.reuse_other_builds,
        },
        &cost::CostModel::load(&args.out).without_measured(),
    )?;
    let stored = outcome.runs.iter().flatten().count();
    store_costs(&args.out, &runs, &outcome.runs);
    let mut text = format!(
        "sweep {}: {} points x {} seeds = {} runs of {:e} s; {} run now in {} ({} at a time), {} \
         stored before\n",
        plan.name,
        plan.points.len(),
        plan.seeds.len(),
        runs.len(),
        plan.duration_s,
        outcome.ran,
        queue::human_duration(started.elapsed().as_secs_f64()),
        jobs,
        outcome.reused
    );
    if outcome.continued > 0 {
        let _ = writeln!(
            text,
            "{} of the runs run now continued a stored partial run from its checkpoint",
            outcome.continued
        );
    }
    if outcome.partial > 0 {
        let _ = writeln!(
            text,
            "{} stored runs are partial (stopped by a run budget before {:e} s); a sweep with a \
             larger --run-budget, or none, continues them",
            outcome.partial, plan.duration_s
        );
    }
    if stored < runs.len() && args.store.shard.is_none() {
        let _ = writeln!(
            text,
            "{} of {} runs are not stored (not selected by --cases, or left to a later sweep); \
             the tables and figures show the stored ones and the report lists the rest",
            runs.len() - stored,
            runs.len()
        );
    }
    if let Some(shard) = args.store.shard {
        let _ = writeln!(
            text,
            "shard {}/{}: {stored} of {} runs are stored in {}; once every shard has finished, \
             the same command without --shard writes the tables and figures",
            shard.index,
            shard.count,
            runs.len(),
            store.dir().display()
        );
        return Ok(text);
    }
    tables::write_all(&args.out, &plan, &runs, &outcome.runs)
        .map_err(|e| SweepError::Output(e.to_string()))?;
    let written =
        figures::draw_all(&args.out, &plan, &runs, &outcome.runs).map_err(SweepError::Output)?;
    let _ = writeln!(
        text,
        "wrote {0}/sweep.csv (one row per point, seed, sample and metric), {0}/points.csv (means \
         and standard errors over seeds), {0}/runs/*.csv and {1} figures; `coreshell-view report \
         --from {0}` writes the reproduction report",
        args.out.display(),
        written
    );
    Ok(text)
}

/// Keeps the cost of every stored run in `<out>/costs.toml` (beside the probes kept there), for
/// the next ETA and for the report's prices of the points not run. A failure to write it is
/// reported, not fatal: costs are estimates.
fn store_costs(
    out: &Path,
    runs: &[plan::Run],
    results: &[Option<crate::bench::ensemble::Trajectory>],
) {
    let mut model = cost::CostModel::load(out).without_measured();
    for (r, t) in runs.iter().zip(results) {
        if let Some(t) = t {
            model.record(r, t);
        }
    }
    if let Err(e) = model.save(out) {
        eprintln!("warning: keeping the runs' costs in {}: {e}", out.display());
    }
}

/// The runs of a plan and their estimated cost, by kind of run: measured where `out` holds runs
/// of that kind or a kept figure, else a probe (kept in `<out>/costs.toml` when `out` is a
/// directory). With a selection, the listing and the total are the selected runs'.
fn dry_run(
    plan: &Plan,
    runs: &[plan::Run],
    selection: &Selection,
    jobs: usize,
    out: &Path,
    run_budget_s: Option<f64>,
) -> Result<String, SweepError> {
    let mut model = cost::CostModel::load(out).without_measured();
    let mut stored = vec![false; runs.len()];
    if out.join("runs").is_dir()
        && let Ok(store) = RunStore::open(out.join("runs"))
    {
        for r in runs {
            if let Some(t) = store.load_any(&r.name, r.seed) {
                model.record(r, &t);
                stored[r.index] = !queue::goes_further(&t, run_budget_s);
            }
        }
    }
    let selected: Vec<plan::Run> = runs
        .iter()
        .filter(|r| selection.selects(&plan.points[r.point]) && !stored[r.index])
        .cloned()
        .collect();
    let n_stored = stored.iter().filter(|s| **s).count();
    eprintln!(
        "probing every kind of run not yet measured for {:e} s of simulated time to estimate its \
         cost ...",
        cost::PROBE_S
    );
    model.probe(&selected);
    if out.is_dir()
        && let Err(e) = model.save(out)
    {
        eprintln!("warning: keeping the probes in {}: {e}", out.display());
    }
    let runs = &selected[..];
    let mut by_kind: BTreeMap<String, (usize, f64, f64, &'static str)> = BTreeMap::new();
    for r in runs {
        let (per_s, source) = model.per_simulated_s(r);
        let e = by_kind
            .entry(cost::kind(r))
            .or_insert((0, per_s, 0.0, source));
        e.0 += 1;
        // A budget caps what a run can cost (NaN, unknown, gives way to the cap).
        e.2 += (per_s * r.params.duration_s).min(run_budget_s.unwrap_or(f64::INFINITY));
    }
    let mut out = format!(
        "sweep {}: {} points x {} seeds = {} runs of {:e} s{}; {n_stored} stored, {} to run{}\n\n",
        plan.name,
        plan.points.len(),
        plan.seeds.len(),
        stored.len(),
        plan.duration_s,
        if plan.paper_duration {
            " (the paper's duration)"
        } else {
            " (not the paper's 1 s)"
        },
        runs.len(),
        if selection.is_all() {
            ""
        } else {
            " (selected by --cases)"
        }
    );
    let width = by_kind.keys().map(|k| k.len()).max().unwrap_or(4).max(4);
    let _ = writeln!(
        out,
        "{:<width$}  {:>5}  {:>16}  {:>12}  estimate from",
        "kind", "runs", "CPU per sim. s", "CPU, total"
    );
    let mut total = 0.0;
    for (kind, (n, per_s, all, source)) in &by_kind {
        total += all;
        let _ = writeln!(
            out,
            "{kind:<width$}  {n:>5}  {:>16}  {:>12}  {source}",
            queue::human_duration(*per_s),
            queue::human_duration(*all)
        );
    }
    let _ = writeln!(
        out,
        "\ntotal: {} of one-thread runs, about {} on {jobs} cores. A probe sees only the first \
         {:e} s, before chains form; the adaptive paths slow down as bundles grow, so their \
         figures are lower bounds.",
        queue::human_duration(total),
        queue::human_duration(total / jobs as f64),
        cost::PROBE_S
    );
    let _ = writeln!(out, "\nruns (index, point, seed):");
    for r in runs {
        let _ = writeln!(out, "{:>5}  {}  seed {}", r.index, r.name, r.seed);
    }
    Ok(out)
}
