//! The wider step of the implicit path (`implicit_limit_scale`): its drift and Brownian limits
//! are the hard-sphere path's times the scale, so its longest step is the scale squared times as
//! long, and at the default scale the paper's metrics stay with those of the unscaled step
//! (`implicit_limit_scale = 1`, the step the path took before) on the same starts of a small
//! 06-C05 scene at 15 mC/m^2: the aligned (well-bonded) chain metrics within 3 SE, the
//! minimum gap within the 0.3 nm bar of `docs/speed-and-accuracy.md`.

mod common;

use common::checkpoints::on_threads;
use common::paired::{Bar, Metric, assert_paired};
use coreshell_view::analysis::Metrics;
use coreshell_view::model::{IntegratorKind, Parameters};
use coreshell_view::simulation::Simulation;

/// 06-C05 at 15 mC/m^2, N = 250 (same volume fraction), one seed, the implicit path at `scale`.
fn scene(seed: u64, scale: f64) -> Parameters {
    Parameters {
        n_particles: 250,
        seed,
        integrator: IntegratorKind::OverdampedImplicit,
        surface_charge_c_per_m2: 15e-3,
        implicit_limit_scale: scale,
        threads: 1,
        duration_s: 1e-3,
        sample_interval_s: 1e-4,
        ..Parameters::default()
    }
}

/// The metrics at the checkpoints and the steps taken.
fn run(params: Parameters, checkpoints: &[f64]) -> (Vec<Metrics>, u64) {
    let mut sim = Simulation::new(params, None).expect("set up");
    let mut out = Vec::new();
    for &t in checkpoints {
        sim.set_horizon_s(t);
        while sim.time_s() < t {
            sim.step().expect("stable");
        }
        out.push(sim.analyse().metrics);
    }
    (out, sim.step_count())
}

#[test]
fn the_implicit_limits_are_the_hard_sphere_limits_times_the_scale() {
    let longest = |scale: f64| {
        let sim = Simulation::new(scene(1, scale), None).expect("set up");
        assert_eq!(sim.params().adaptive_max_drift_dp(), 0.01 * scale);
        sim.dt_s()
    };
    let (one, three) = (longest(1.0), longest(3.0));
    assert!(
        (three / one - 9.0).abs() < 1e-12,
        "longest step {three:e} at scale 3 against {one:e} at 1"
    );
    // The hard-sphere path ignores the scale.
    let hard = Parameters {
        integrator: IntegratorKind::HardSphere,
        surface_charge_c_per_m2: 0.0,
        ..scene(1, 3.0)
    };
    assert_eq!(hard.adaptive_max_noise_dp(), hard.hard_sphere_max_noise_dp);
    assert_eq!(hard.adaptive_max_drift_dp(), hard.hard_sphere_max_drift_dp);
}

#[test]
fn the_default_implicit_step_keeps_the_metrics_of_the_unscaled_step() {
    let default_scale = Parameters::default().implicit_limit_scale;
    assert!(default_scale > 1.0, "the default is the wider step");
    let checkpoints = [2.5e-4, 5e-4, 1e-3];
    let seeds: Vec<u64> = (1..=6).collect();
    let ensemble = |scale: f64| -> (Vec<Vec<Metrics>>, u64) {
        let runs: Vec<(Vec<Metrics>, u64)> =
            on_threads(&seeds, |seed| run(scene(seed, scale), &checkpoints));
        let steps = runs.iter().map(|r| r.1).sum();
        (runs.into_iter().map(|r| r.0).collect(), steps)
    };
    let (reference, reference_steps) = ensemble(1.0);
    let (wide, wide_steps) = ensemble(default_scale);
    eprintln!("steps: {wide_steps} at scale {default_scale}, {reference_steps} at 1");
    // The wider step is taken: a quarter fewer steps at least (the drift limit binds while the
    // chains form, so not the full square of the scale).
    assert!(
        4 * wide_steps <= 3 * reference_steps,
        "{wide_steps} steps against {reference_steps}"
    );
    let metrics: [Metric; 3] = [
        (
            "aligned coordination number",
            |m| m.aligned_coordination_number,
            Bar::StandardErrors { floor: 0.02 },
        ),
        (
            "aligned largest fragment ratio",
            |m| m.aligned_largest_fragment_ratio,
            Bar::StandardErrors { floor: 0.01 },
        ),
        (
            "min surface gap (nm)",
            |m| m.min_surface_gap_m * 1e9,
            Bar::Absolute(0.3),
        ),
    ];
    assert_paired(
        "implicit, default limit scale against 1",
        &checkpoints,
        &wide,
        &reference,
        &metrics,
    );
}
