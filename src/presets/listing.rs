//! `--list-presets`: every shipped preset with its geometry, charge, default duration and an
//! estimate of the wall time that duration takes at the scene default.
//!
//! **The estimate** is `N x steps x cost per particle-step` of the path the preset runs on
//! (`integrator = auto` picks it, [`crate::model::Parameters::integrator_in_use`]), on both cores:
//!
//! - steps: `duration / dt` for the fixed-step paths; for the adaptive fast paths the steps its
//!   1 s run took ([`MEASURED_STEPS_1S`], scaled to the duration) where that was measured, and
//!   never fewer than `duration / (r x dt)`, where `dt` is the path's longest step in a run of
//!   that duration (the sample interval caps it) and `r` the ratio of the mean step to it on the
//!   main command's run ([`ADAPTIVE_MEAN_STEP_RATIO`]; [`IMPLICIT_MEAN_STEP_RATIO`] on the
//!   implicit path). The drift limit, not the longest step,
//!   sets most steps of the larger particles (80-C40 takes 38,814 steps in 1 s, where its
//!   longest step alone would allow 100), so an unmeasured adaptive case is a lower bound;
//! - cost per particle-step: measured per path ([`COST_PER_PARTICLE_STEP_S`]) on 06-C05's 500
//!   particles; it grows with the neighbours and the bonds of a particle, which other cases
//!   change only modestly.
//!
//! The figures behind the constants and how to reproduce them are in `docs/speed-and-accuracy.md`
//! and the README's targets table; a new machine moves them all by the same factor.

use super::{Preset, shipped};
use crate::model::IntegratorKind;
use crate::simulation::Simulation;

/// Wall time per particle and step, s, of each path on both cores:
/// - hard spheres (the no-EDL fast path): the main command's 1 s of 06-C05, seeds 1-16, median
///   94.5 s for 671,680 steps (21,493,771 steps over 32 seeds) of 500 particles;
/// - the implicit pair law (the EDL fast path): 06-C05-sigma15 over 1 s, 319.8 s on one thread
///   for 669,045 steps, halved for two threads;
/// - the fixed-step paths (BAOAB and the others): the faithful row, 19,572-31,087 steps/s of
///   500 particles on one core, about 25,000.
pub const COST_PER_PARTICLE_STEP_S: [(PathCost, f64); 3] = [
    (PathCost::HardSphere, 94.5 / (671_680.0 * 500.0)),
    (PathCost::Implicit, 0.5 * 319.8 / (669_045.0 * 500.0)),
    (PathCost::FixedStep, 1.0 / (25_000.0 * 500.0)),
];

/// Mean adaptive step over the main command's 1 s of 06-C05 (1 s / 671,680 steps) over its
/// longest step (the noise-limited step of the hard-sphere path, 1.545e-6 s for 06-C05 at the
/// default `hard_sphere_max_noise_dp`): 0.96. The drift limit binds while chains form (the first
/// 1e-3 s averages 1.9e-7 s) and hardly at all afterwards, so runs much shorter than a second
/// cost more per simulated second than this estimate says.
pub const ADAPTIVE_MEAN_STEP_RATIO: f64 = (1.0 / 671_680.0) / 1.545e-6;

/// The same ratio for the implicit path: the main command's 1 s of 06-C05-sigma15 at the default
/// `implicit_limit_scale` (1 s / 379,755 steps) over its longest step, 6.182e-6 s. Its drift
/// limit binds for most steps, so the ratio is lower than the hard-sphere path's. The cost per
/// step ([`COST_PER_PARTICLE_STEP_S`]) is that measured at the hard-sphere path's limits.
pub const IMPLICIT_MEAN_STEP_RATIO: f64 = (1.0 / IMPLICIT_STEPS) / 6.182e-6;

/// Steps of the main command's 1 s of 06-C05-sigma15 at the default `implicit_limit_scale`.
const IMPLICIT_STEPS: f64 = 379_755.0;

/// Steps of the 1 s run of each adaptive preset at its scene default and the default seed
/// (`coreshell-view --preset NAME --duration 1 --headless`, the `completed:` line of its
/// summary): the count does not depend on the machine, only its cost does. Measured for every
/// paper preset whose estimate from the longest step alone was under two minutes, and 06-C05;
/// for 10-C10 a lower bound (its run was stopped after 265 s of CPU, at most 2.1e-4 s a step).
/// The two implicit-path presets at the default `implicit_limit_scale`: 120-C40-sigma5's 6,485
/// steps are 20x what its longest step alone gives.
pub const MEASURED_STEPS_1S: [(&str, u64); 28] = [
    ("15-C05-sigma3", 11_633),
    ("120-C40-sigma5", 6_485),
    ("06-C05", 671_680),
    ("07-C05", 422_329),
    ("08-C05", 284_455),
    ("10-C05", 146_511),
    ("12-C05", 84_223),
    ("15-C05", 42_134),
    ("20-C05", 17_500),
    ("10-C10", 1_260_000),
    ("12-C10", 539_710),
    ("15-C10", 152_379),
    ("20-C10", 38_159),
    ("25-C10", 23_311),
    ("30-C10", 13_667),
    ("40-C10", 4_336),
    ("25-C20", 443_398),
    ("30-C20", 137_441),
    ("40-C20", 38_061),
    ("60-C20", 13_067),
    ("80-C20", 4_054),
    ("100-C20", 1_423),
    ("120-C20", 591),
    ("80-C40", 38_814),
    ("100-C40", 20_985),
    ("120-C40", 13_271),
    ("150-C40", 5_520),
    ("210-C40", 1_135),
];

/// The measured steps of `name`'s 1 s run, if any ([`MEASURED_STEPS_1S`]).
pub fn measured_steps_1s(name: &str) -> Option<u64> {
    MEASURED_STEPS_1S
        .iter()
        .find(|(preset, _)| *preset == name)
        .map(|&(_, steps)| steps)
}

/// Which measured cost applies to a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathCost {
    /// Overdamped, hard-sphere contacts, adaptive step.
    HardSphere,
    /// Overdamped, Hertz and double layer implicit per pair, adaptive step.
    Implicit,
    /// Any fixed-step integrator.
    FixedStep,
}

impl PathCost {
    /// The cost class of `kind`.
    pub fn of(kind: IntegratorKind) -> Self {
        match kind {
            k if k.solves_stiff_pairs() => Self::Implicit,
            k if k.is_adaptive() => Self::HardSphere,
            _ => Self::FixedStep,
        }
    }

    /// Wall time per particle and step, s.
    pub fn per_particle_step_s(self) -> f64 {
        COST_PER_PARTICLE_STEP_S
            .iter()
            .find(|(path, _)| *path == self)
            .map(|(_, cost)| *cost)
            .expect("every path has a cost")
    }
}

/// The estimated wall time of `preset` for `duration_s` of simulated time, s, or `None` when
/// its simulation cannot be set up.
pub fn estimated_wall_s(preset: &Preset, duration_s: f64) -> Option<f64> {
    // The run of that duration: its sample interval (a hundredth of it unless the preset sets
    // one) caps the adaptive step, so the preset's own duration would give another step.
    let mut params = preset.params.clone();
    params.duration_s = duration_s;
    let sim = Simulation::new(params, preset.initial_positions_dp.as_deref()).ok()?;
    let kind = sim.params().integrator_in_use();
    let path = PathCost::of(kind);
    let mean_step_s = if kind == IntegratorKind::OverdampedImplicit {
        IMPLICIT_MEAN_STEP_RATIO * sim.dt_s()
    } else if kind.is_adaptive() {
        ADAPTIVE_MEAN_STEP_RATIO * sim.dt_s()
    } else {
        sim.dt_s()
    };
    let mut steps = duration_s / mean_step_s;
    if kind.is_adaptive()
        && let Some(measured) = measured_steps_1s(&preset.name)
    {
        steps = steps.max(measured as f64 * duration_s);
    }
    Some(sim.state().len() as f64 * steps * path.per_particle_step_s())
}

/// A wall time for the table: seconds under two minutes (tenths under ten), then minutes,
/// hours, days.
pub fn wall_text(wall_s: f64) -> String {
    if wall_s < 10.0 {
        format!("{wall_s:.1} s")
    } else if wall_s < 120.0 {
        format!("{wall_s:.0} s")
    } else if wall_s < 7_200.0 {
        format!("{:.0} min", wall_s / 60.0)
    } else if wall_s < 172_800.0 {
        format!("{:.0} h", wall_s / 3_600.0)
    } else {
        format!("{:.0} d", wall_s / 86_400.0)
    }
}

/// The `--list-presets` table, one line per preset after the header (no footnote: scripts take
/// the first word of every line as a name): paper cases by core, then particle diameter, then
/// charge; demos last. `est_wall` and `est_1s` are the estimates of the default duration and of
/// the paper's 1 s ([`estimated_wall_s`]).
pub fn list_presets() -> String {
    let mut out = format!(
        "{:<16} {:>8} {:>8} {:>6} {:>14} {:>10} {:>9} {:>9}  {}\n",
        "name",
        "d_p_um",
        "d_c_um",
        "RST",
        "sigma_mC_m2",
        "duration_s",
        "est_wall",
        "est_1s",
        "description"
    );
    let mut presets = shipped();
    presets.sort_by(|a, b| {
        let key = |p: &Preset| {
            (
                p.case.is_none(),
                p.params.core_diameter_m,
                p.params.particle_diameter_m,
                p.params.surface_charge_c_per_m2,
            )
        };
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
            .then_with(|| a.name.cmp(&b.name))
    });
    for p in presets {
        let q = &p.params;
        let estimate = |duration_s: f64| {
            estimated_wall_s(&p, duration_s).map_or_else(|| "?".to_owned(), wall_text)
        };
        let (wall, wall_1s) = (estimate(q.duration_s), estimate(1.0));
        out.push_str(&format!(
            "{:<16} {:>8.2} {:>8.2} {:>6.3} {:>14.2} {:>10} {:>9} {:>9}  {}\n",
            p.name,
            q.particle_diameter_m * 1e6,
            q.core_diameter_m * 1e6,
            q.relative_shell_thickness(),
            q.surface_charge_c_per_m2 * 1e3,
            format!("{:e}", q.duration_s),
            wall,
            wall_1s,
            p.description
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_times_read_in_the_unit_that_suits_them() {
        assert_eq!(wall_text(0.74), "0.7 s");
        assert_eq!(wall_text(95.0), "95 s");
        assert_eq!(wall_text(600.0), "10 min");
        assert_eq!(wall_text(3.0 * 3_600.0), "3 h");
        assert_eq!(wall_text(5.0 * 86_400.0), "5 d");
    }

    #[test]
    fn the_main_commands_estimate_is_its_measured_time() {
        let preset = super::super::load("06-C05").unwrap();
        let wall = estimated_wall_s(&preset, 1.0).unwrap();
        // 06-C05 is the calibration case: the estimate is its measured 94.5 s as long as its
        // longest step is the 1.545e-6 s the ratio was taken against.
        assert!((60.0..150.0).contains(&wall), "{wall} s");
    }

    #[test]
    fn the_implicit_estimate_is_its_measured_step_count_at_the_measured_cost() {
        let preset = super::super::load("06-C05-sigma15").unwrap();
        let wall = estimated_wall_s(&preset, 1.0).unwrap();
        // Its steps at the implicit path's cost per particle-step (both cores): the estimate
        // holds as long as its longest step is the 6.182e-6 s the ratio was taken against.
        let expected = IMPLICIT_STEPS * 500.0 * PathCost::Implicit.per_particle_step_s();
        assert!(
            (wall / expected - 1.0).abs() < 1e-3,
            "{wall} s against {expected} s"
        );
    }

    #[test]
    fn the_measured_steps_name_shipped_adaptive_presets_at_their_defaults() {
        for (name, _) in MEASURED_STEPS_1S {
            let preset = super::super::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            let kind = preset.params.integrator_in_use();
            assert!(kind.is_adaptive(), "{name}: {kind:?}");
        }
    }

    #[test]
    fn a_paper_preset_runs_1_s_by_default_exactly_when_its_1_s_is_estimated_at_a_minute_or_less() {
        // 06-C05 is the main command: it runs 1 s at its 94 s.
        let paper = |p: &Preset| !p.description.starts_with("Demo") && p.name != "06-C05";
        for preset in shipped().into_iter().filter(paper) {
            let wall_1s = estimated_wall_s(&preset, 1.0).unwrap();
            let runs_1s = preset.params.duration_s == 1.0;
            assert_eq!(
                runs_1s,
                wall_1s <= 60.0,
                "{}: default {} s, 1 s estimated at {wall_1s:.0} s",
                preset.name,
                preset.params.duration_s
            );
        }
    }

    #[test]
    fn the_table_lists_every_preset_with_its_duration_and_estimate() {
        let table = list_presets();
        let header = table.lines().next().unwrap();
        assert!(
            header.contains("duration_s") && header.contains("est_wall"),
            "{header}"
        );
        let line = table.lines().find(|l| l.starts_with("06-C05 ")).unwrap();
        let cols: Vec<&str> = line.split_whitespace().collect();
        let duration: f64 = cols[5].parse().unwrap();
        assert_eq!(
            duration,
            super::super::load("06-C05").unwrap().params.duration_s
        );
        assert_eq!(cols[7], "s", "{line}");
        let one_second: f64 = cols[8].parse().unwrap();
        assert!((60.0..150.0).contains(&one_second), "{line}");
        assert_eq!(cols[9], "s", "{line}");
        assert_eq!(table.lines().count(), shipped().len() + 1);
    }
}
