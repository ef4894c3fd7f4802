//! What a sweep's runs cost, in CPU seconds of their thread per simulated second, by kind of run:
//! its preset and the integrator its parameters resolve to (a charge can move a case from the
//! hard-sphere path to the implicit double-layer path, at a very different cost).
//!
//! CPU time, not wall time: on a loaded machine (more runs than cores, or other users) a run's
//! wall time grows while its cost does not. Runs stored before CPU time was recorded count their
//! wall time. A partial run (stopped by its budget) costs its CPU time over the simulated time it
//! reached.
//!
//! Costs come from runs already measured (finished now or stored earlier) and, for `--dry-run`,
//! from a probe: the first [`PROBE_S`] of a run of that kind, extrapolated linearly. A probe sees
//! only the start of a run, before chains form; on the adaptive paths the step then shrinks as
//! bundles grow, so a probe's figure is a lower bound there. The fixed-step inertial paths cost
//! the same per step throughout.
//!
//! The model is kept in `<out>/costs.toml` ([`CostModel::load`], [`CostModel::save`]): a dry run
//! adds its probes, a sweep its measured runs, and the report prices the points not yet run from
//! it (a measured figure where one exists, else a probe).

use super::plan::Run;
use crate::bench::ensemble::{Trajectory, run_one};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

/// File name of the kept cost model in a sweep's `--out`.
pub const COSTS_FILE: &str = "costs.toml";

/// Simulated time of a probe run, s.
pub const PROBE_S: f64 = 1e-4;

/// Measured and probed costs, by kind of run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CostModel {
    /// CPU seconds per simulated second, with how many runs measured it.
    measured: BTreeMap<String, (f64, usize)>,
    /// From probes.
    probed: BTreeMap<String, f64>,
}

/// The kind of a run: its preset and resolved integrator.
pub fn kind(run: &Run) -> String {
    format!("{} ({})", run.preset, run.params.integrator_in_use().name())
}

impl CostModel {
    /// The model kept in `out` (empty when there is none or it cannot be read: costs are only
    /// estimates).
    pub fn load(out: &Path) -> Self {
        std::fs::read_to_string(out.join(COSTS_FILE))
            .ok()
            .and_then(|t| toml::from_str(&t).ok())
            .unwrap_or_default()
    }

    /// Keeps the model in `out` (atomically).
    pub fn save(&self, out: &Path) -> std::io::Result<()> {
        let text = toml::to_string(self).map_err(std::io::Error::other)?;
        crate::bench::run_store::write_atomically(&out.join(COSTS_FILE), &text)
    }

    /// Forgets the measured figures (they are recomputed from the stored runs).
    pub fn without_measured(mut self) -> Self {
        self.measured.clear();
        self
    }

    /// Records a stored run's CPU time (its wall time if it has none) over the simulated time
    /// it reached.
    pub fn record(&mut self, run: &Run, t: &Trajectory) {
        let reached_s = run.reached_s(t);
        if reached_s <= 0.0 {
            return;
        }
        let per_s = cost_of(t).as_secs_f64() / reached_s;
        let e = self.measured.entry(kind(run)).or_insert((0.0, 0));
        e.0 = (e.0 * e.1 as f64 + per_s) / (e.1 + 1) as f64;
        e.1 += 1;
    }

    /// Probes every kind among `runs` not measured yet (one short run each, on one thread).
    pub fn probe(&mut self, runs: &[Run]) {
        for run in runs {
            let k = kind(run);
            if self.measured.contains_key(&k) || self.probed.contains_key(&k) {
                continue;
            }
            let probe_s = PROBE_S.min(run.params.duration_s);
            let mut params = run.params.clone();
            params.duration_s = probe_s;
            params.sample_interval_s = probe_s;
            let per_s = match run_one(
                &params,
                run.initial_dp.as_deref(),
                run.seed,
                &[probe_s],
                |_, _| {},
            ) {
                Ok(t) => cost_of(&t).as_secs_f64() / probe_s,
                Err(_) => f64::NAN,
            };
            self.probed.insert(k, per_s);
        }
    }

    /// CPU seconds per simulated second of this kind of run, and where the figure comes from.
    pub fn per_simulated_s(&self, run: &Run) -> (f64, &'static str) {
        let k = kind(run);
        if let Some(&(c, _)) = self.measured.get(&k) {
            return (c, "measured");
        }
        if let Some(&c) = self.probed.get(&k) {
            return (c, "probe");
        }
        if self.measured.is_empty() {
            return (f64::NAN, "unknown");
        }
        let mean = self.measured.values().map(|v| v.0).sum::<f64>() / self.measured.len() as f64;
        (mean, "mean of other kinds")
    }

    /// Estimated CPU time of a run, s (NaN when nothing is known yet).
    pub fn estimate_s(&self, run: &Run) -> f64 {
        self.per_simulated_s(run).0 * run.params.duration_s
    }
}

/// What a run cost: its thread's CPU time, or its wall time when that was not recorded.
pub fn cost_of(t: &Trajectory) -> Duration {
    t.cpu.unwrap_or(t.wall)
}
