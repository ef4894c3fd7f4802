//! `--list-presets`: every shipped preset with its geometry, charge, default duration and an
//! estimate of the wall time that duration takes at the scene default.
//!
//! **The estimate** is `N x steps x cost per particle-step` of the path the preset runs on
//! (`integrator = auto` picks it, [`crate::model::Parameters::integrator_in_use`]), on both cores:
//!
//! - steps: `duration / dt` for the fixed-step paths; for the adaptive fast paths `duration /
//!   (r x dt)`, where `dt` is the path's longest step and `r` the ratio of the mean step to it
//!   measured on the main command's run ([`ADAPTIVE_MEAN_STEP_RATIO`]): the drift limit is
//!   assumed to shorten the steps of every case as it does those of 06-C05, so the estimate of
//!   other adaptive cases is rough (a factor of a few either way);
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
    let sim = Simulation::new(
        preset.params.clone(),
        preset.initial_positions_dp.as_deref(),
    )
    .ok()?;
    let kind = sim.params().integrator_in_use();
    let path = PathCost::of(kind);
    let mean_step_s = if kind == IntegratorKind::OverdampedImplicit {
        IMPLICIT_MEAN_STEP_RATIO * sim.dt_s()
    } else if kind.is_adaptive() {
        ADAPTIVE_MEAN_STEP_RATIO * sim.dt_s()
    } else {
        sim.dt_s()
    };
    let steps = duration_s / mean_step_s;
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
