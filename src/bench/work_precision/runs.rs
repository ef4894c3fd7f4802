//! The benchmark's runs: every configuration on every seed, each loaded from the run store when
//! a stored run may stand in for it (same fingerprint, or another build's with
//! `--reuse-other-builds`, or a named earlier build's with `--earlier-build`) and run now
//! otherwise, in parallel over the runs and stored as each ends. A shard runs and stores only
//! its share; the report is written by the command without `--shard`.

use super::WorkPrecisionError;
use crate::bench::configs::Config;
use crate::bench::ensemble::{Trajectory, run_one};
use crate::bench::run_store::{RunKey, RunStore, Shard, Stored};
use crate::presets;
use rayon::prelude::*;

/// A run that has taken this much wall time, s, reports each checkpoint it passes.
const PROGRESS_AFTER_S: f64 = 10.0;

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
pub(super) struct Reuse<'a> {
    pub(super) other_builds: bool,
    pub(super) earlier: &'a [String],
}

/// How many runs came from the store, and how many of them another build made.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Reused {
    pub(super) same_build: usize,
    pub(super) other_builds: usize,
}

impl Reused {
    pub(super) fn total(&self) -> usize {
        self.same_build + self.other_builds
    }
}

/// What [`run_or_load`] ends with.
pub(super) enum Runs {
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
pub(super) fn run_or_load(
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
