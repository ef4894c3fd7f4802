//! The work-precision benchmark: run time against error for configurations of one preset.
//!
//! Every configuration runs on the same K seeds. At each checkpoint the ensemble mean of each
//! metric (the paper's contact metrics: singlet ratio, coordination number, largest fragment
//! ratio; the minimum surface gap; and the aligned-chain singlet ratio, coordination number and
//! largest fragment ratio, the table's `_al` columns) is compared with the reference ensemble mean in units of the standard error of that difference,
//! `z = |mean - mean_ref| / sqrt(SE_ref^2 + SE^2)` with `SE = sd / sqrt(K)`. (Many-body runs
//! decorrelate from their reference within a short time even on the same seeds, so the two means
//! are independent estimates and both errors count; each SE is floored at the metric's resolution:
//! 1/(N sqrt K) for ratios, 2/(N sqrt K) for the coordination number, 1 pm for the gap, so that
//! exact agreement is not divided by 0.) The table reports the largest z over the checkpoints:
//! z <= 2 means "within two standard errors at every checkpoint". With few seeds, and the maximum
//! taken over checkpoints and metrics, values near 2-3 arise by chance. The permutation p
//! ([`comparison::permutation_p`](super::comparison::permutation_p)) is of the worst z over the
//! contact metrics and the gap only. `reference-half-dt`, or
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
//!
//! The code is split by job: `args` (the flags, and the preset with every configuration
//! applied), `runs` (each run loaded from the store or run now, in parallel) and `report`
//! (the header, the table against the reference, the convergence line, the permutation tests and
//! the deterministic mode's errors).

mod args;
mod report;
mod runs;

pub use args::WorkPrecisionArgs;
pub use report::slope;

use super::configs;
use super::figure;
use super::report_table;
use super::run_store::{self, RunStore};
use crate::presets::InputError;
use args::{describe_configs, named_description, prepare};
use report::{compare_to_reference, deterministic_report, report_header};
use runs::{Reuse, Runs, run_or_load};
use std::fmt::Write as _;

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
        other_builds: args.store.reuse_other_builds,
        earlier: &earlier,
    };
    let (results, reused) = match run_or_load(
        &prepared,
        &seeds,
        &checkpoints,
        &store,
        &program,
        args.store.shard,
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
