//! What a study's stored runs cover and what they cost: the report's opening list of the points
//! that did not reach the plan's duration, and each study's cost section.
//!
//! A point's *reached* time is the last sample time all its stored seeds reached
//! ([`super::tables::common_samples`]): the plan's duration when they all finished, less when a
//! run budget (`sweep --run-budget`) stopped one. Costs are CPU time of the runs' own threads
//! (wall time under load is not a cost; a run stored before CPU time was recorded counts its wall
//! time, and the section says how many did). The section also says how many builds of the program
//! made the stored runs, and how many come from version-1 files whose inputs cannot be checked.

use super::plan::Run;
use super::queue::human_duration;
use super::report::{Study, seconds};
use super::tables::reached;
use crate::bench::ensemble::Trajectory;
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// The report's opening: every point of every study whose stored seeds did not all reach the
/// plan's duration, with how far it got.
pub fn short_points(out: &mut String, studies: &[Study]) {
    let mut rows = Vec::new();
    for study in studies {
        let plan = &study.plan;
        for (k, got) in reached(plan, &study.runs, &study.results)
            .into_iter()
            .enumerate()
        {
            let Some(got) = got.filter(|g| g.short) else {
                continue;
            };
            let reached = got.time_s;
            let stopped = study
                .runs
                .iter()
                .zip(&study.results)
                .filter(|(r, t)| r.point == k && t.as_ref().is_some_and(|t| t.budget_s.is_some()))
                .count();
            rows.push(format!(
                "| {} | {} | {} s of {} s ({:.0} %) | {stopped} |",
                plan.name,
                plan.points[k].id(),
                seconds(reached),
                seconds(plan.duration_s),
                100.0 * reached / plan.duration_s
            ));
        }
    }
    if rows.is_empty() {
        let _ = writeln!(
            out,
            "Every point with stored runs reached its plan's duration on every stored seed.\n"
        );
        return;
    }
    let _ = writeln!(
        out,
        "**{} did not reach the plan's duration**: a run budget stopped some of their \
         runs (`sweep --run-budget`; a later sweep with a larger budget or none continues them). \
         Every value of such a point below is taken at the time all its stored seeds reached, \
         not at the end of the plan.\n\n| sweep | point | reached | seeds stopped by the budget \
         |\n|---|---|---|---|\n{}\n",
        if rows.len() == 1 {
            "1 point".to_string()
        } else {
            format!("{} points", rows.len())
        },
        rows.join("\n")
    );
}

/// A study's cost section: runs stored per series, their CPU and wall time, the builds that made
/// them, the machine, and every point that lacks seeds or time, with the estimated cost of the
/// rest.
pub fn cost_section(out: &mut String, study: &Study) {
    let (plan, runs, results) = (&study.plan, &study.runs[..], &study.results[..]);
    let done = results.iter().flatten().count();
    let _ = writeln!(
        out,
        "## The sweep `{}`\n\n{} points x {} seeds, {:e} s of simulated time per run{}, stored in \
         `{}` (`coreshell-view sweep SERIES --out DIR --seeds N [--cases ...]` adds runs to it; \
         the same command without --cases runs the rest). Values are at the end of the run (the \
         minimum surface distance of Fig. 8: the mean over its last 80 %), as the mean over \
         seeds with its standard error; for a point whose runs a budget stopped, at the last \
         sample time all its seeds reached (the gap: over the last 80 % of that time).\n",
        plan.name,
        plan.points.len(),
        plan.seeds.len(),
        plan.duration_s,
        if plan.paper_duration {
            ", the paper's 1 s".to_string()
        } else {
            format!(
                " (**not the paper's 1 s**: every statement below is about t = {:e} s)",
                plan.duration_s
            )
        },
        study.dir.display()
    );
    let _ = writeln!(
        out,
        "| series | runs stored | of them partial | CPU time (sum over runs, one thread each) \
         | wall time (sum) | steps | left: estimated CPU time |\n|---|---|---|---|---|---|---|"
    );
    let mut series: Vec<&str> = plan.points.iter().map(|p| p.series.as_str()).collect();
    series.dedup();
    let mut wall_only = 0;
    for s in series {
        let (mut n, mut total, mut partial, mut cpu, mut wall, mut steps, mut left) =
            (0, 0, 0, 0.0, 0.0, 0u64, 0.0);
        for (r, t) in runs.iter().zip(results) {
            if plan.points[r.point].series != s {
                continue;
            }
            total += 1;
            left += left_s(study, r, t.as_ref());
            if let Some(t) = t {
                n += 1;
                partial += usize::from(t.budget_s.is_some());
                wall_only += usize::from(t.cpu.is_none());
                cpu += super::cost::cost_of(t).as_secs_f64();
                wall += t.wall.as_secs_f64();
                steps += t.steps;
            }
        }
        let _ = writeln!(
            out,
            "| {s} | {n} of {total} | {partial} | {} | {} | {steps} | {} |",
            human_duration(cpu),
            human_duration(wall),
            if left == 0.0 {
                "none left".to_string()
            } else {
                human_duration(left)
            }
        );
    }
    let _ = writeln!(out, "\nMachine: {}.", machine());
    let _ = writeln!(out, "{}\n", builds(study, wall_only));
    points_table(out, study);
    if done == 0 {
        let _ = writeln!(
            out,
            "No run is stored yet: the sections below have no values.\n"
        );
    }
}

/// The estimated CPU time left for a run: all of it when not stored, the rest of a partial run.
fn left_s(study: &Study, run: &Run, t: Option<&Trajectory>) -> f64 {
    match t {
        None => study.costs.estimate_s(run),
        Some(t) if t.budget_s.is_some() => {
            study.costs.per_simulated_s(run).0 * (run.params.duration_s - run.reached_s(t))
        }
        Some(_) => 0.0,
    }
}

/// Which builds made the stored runs.
fn builds(study: &Study, wall_only: usize) -> String {
    let mut programs = BTreeSet::new();
    let (mut current, mut old) = (0, 0);
    for made in study.made.iter().flatten() {
        match &made.program {
            Some(p) => {
                current += 1;
                programs.insert(p.as_str());
            }
            None => old += 1,
        }
    }
    let mut text = format!(
        "The {} stored runs come from {} build{} of the program (by the SHA-256 of the executable)",
        current + old,
        programs.len(),
        if programs.len() == 1 { "" } else { "s" }
    );
    if old > 0 {
        let _ = write!(
            text,
            "; {old} of them from version-1 run files, which name no build and whose inputs \
             cannot be checked (a sweep never reuses them)"
        );
    }
    text.push('.');
    if wall_only > 0 {
        let _ = write!(
            text,
            " {wall_only} stored runs have no CPU time recorded: their wall time is counted."
        );
    }
    text
}

/// Every point that lacks seeds or did not reach the duration: seeds stored, the runs left and
/// their estimated cost, and how far it got.
fn points_table(out: &mut String, study: &Study) {
    let (plan, runs, results) = (&study.plan, &study.runs[..], &study.results[..]);
    let reached = reached(plan, runs, results);
    let mut rows = Vec::new();
    for (k, p) in plan.points.iter().enumerate() {
        let mine: Vec<(&Run, Option<&Trajectory>)> = runs
            .iter()
            .zip(results)
            .filter(|(r, _)| r.point == k)
            .map(|(r, t)| (r, t.as_ref()))
            .collect();
        let got = mine.iter().filter(|(_, t)| t.is_some()).count();
        let short = reached[k].is_some_and(|r| r.short);
        if got == plan.seeds.len() && !short {
            continue;
        }
        let left: Vec<&Run> = mine
            .iter()
            .filter(|(_, t)| t.is_none_or(|t| t.budget_s.is_some()))
            .map(|(r, _)| *r)
            .collect();
        let cost: f64 = mine.iter().map(|(r, t)| left_s(study, r, *t)).sum();
        let (_, source) = study.costs.per_simulated_s(left[0]);
        let what = if got < plan.seeds.len() {
            "not run"
        } else {
            "partial"
        };
        rows.push(format!(
            "| {} | {got} of {} | {what} (estimated cost {}, {}) | {} |",
            p.id(),
            plan.seeds.len(),
            human_duration(cost),
            match source {
                "measured" => "measured on its stored runs",
                "probe" => "from a probe of its first 1e-4 s",
                "unknown" => "no estimate: run `sweep --dry-run` on this --out",
                _ => "mean of the measured kinds",
            },
            reached[k].map_or("none".to_string(), |r| format!("{} s", seconds(r.time_s)))
        ));
    }
    if rows.is_empty() {
        let _ = writeln!(
            out,
            "Every point reached {:e} s on every seed.\n",
            plan.duration_s
        );
    } else {
        let _ = writeln!(
            out,
            "{} of {} points lack runs or time; their values below are over the seeds stored, at \
             the time they all reached, and the figures leave out the points with none:\n\n\
             | point | seeds stored | runs left | reached |\n|---|---|---|---|\n{}\n",
            rows.len(),
            plan.points.len(),
            rows.join("\n")
        );
    }
}

fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{cores} cores, {cpu}")
}
