//! The simulation loop against a logger that cannot keep up: frames are dropped, but no event
//! and no row is lost, and the simulation never waits.

use coreshell_view::presets;
use coreshell_view::run::{RunConfig, RunEnd, run};
use coreshell_view::simulation::Simulation;
use coreshell_view::viewer::frame_channel;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::Duration;

#[test]
fn events_survive_dropped_frames_and_every_row_is_written() {
    let mut preset = presets::load("tests/presets/two-touching.toml").unwrap();
    presets::apply_set(&mut preset, "sample_interval_s=1e-8").unwrap();
    presets::apply_set(&mut preset, "duration_s=2e-6").unwrap();
    // A schedule change in the middle of the run, while the logger is asleep.
    let text = "format_version = 1\ncase = \"06-C05\"\n[[schedule]]\ntime_s = 1e-6\nsurface_charge_mC_per_m2 = 25.0\n";
    preset.schedule = presets::parse(text, "inline", "inline").unwrap().schedule;
    let sim = Simulation::new(
        preset.params.clone(),
        preset.initial_positions_dp.as_deref(),
    )
    .unwrap();
    let mut sim = sim;
    let (tx, rx) = frame_channel(1);
    let slow_logger = std::thread::spawn(move || {
        let mut texts = Vec::new();
        let mut frames = 0;
        for frame in rx.iter() {
            frames += 1;
            texts.extend(frame.events.into_iter().map(|e| e.text));
            std::thread::sleep(Duration::from_millis(20));
        }
        (frames, texts)
    });
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let summary = run(
        &mut sim,
        RunConfig {
            schedule: preset.schedule.clone(),
            metrics_path: Some(csv.clone()),
            frames: Some(tx),
            frame_interval_s: 1e-8,
            progress: false,
            stop_signal: Arc::new(AtomicUsize::new(0)),
        },
    )
    .unwrap();
    let (received, texts) = slow_logger.join().unwrap();
    assert_eq!(summary.end, RunEnd::Completed);
    assert!(
        summary.frames_dropped > 50,
        "the logger must fall behind: {} dropped",
        summary.frames_dropped
    );
    assert_eq!(
        received as u64 + summary.frames_dropped,
        summary.frames_sent
    );
    assert!(
        texts
            .iter()
            .any(|t| t.contains("schedule sets surface_charge_mC_per_m2 = 25")),
        "the schedule event reached the logger despite the drops: {texts:?}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert_eq!(rows as u64, summary.rows);
    assert!(rows >= 200, "one row per sample interval: {rows}");
}

/// A shipped preset samples 100 times per run whatever `--duration` says, and an explicit
/// `sample_interval_s` wins.
#[test]
fn a_preset_samples_a_hundred_times_per_run_unless_the_interval_is_set() {
    let mut preset = presets::load("06-C05").unwrap();
    assert_eq!(preset.params.sample_interval_s, 0.0);
    assert!((preset.params.sample_interval() - 1e-5).abs() < 1e-18);
    presets::apply_duration(&mut preset, "1", "--duration").unwrap();
    assert!((preset.params.sample_interval() - 1e-2).abs() < 1e-15);
    presets::apply_assignment(&mut preset, "sample_interval_s=1e-3", "--set").unwrap();
    assert_eq!(preset.params.sample_interval(), 1e-3);
    // Never longer than the run.
    presets::apply_duration(&mut preset, "1e-4", "--duration").unwrap();
    assert_eq!(preset.params.sample_interval(), 1e-4);
}

#[test]
fn the_scene_default_is_the_fast_path_where_inertia_is_negligible() {
    use coreshell_view::model::IntegratorKind;
    let mut by_choice = [0usize; 3];
    for p in presets::shipped() {
        let q = &p.params;
        assert_eq!(q.integrator, IntegratorKind::Auto, "{}", p.name);
        // Inertial (last-approach Stokes number >= 0.1): the thin-shell 4 um cores (St 0.44-1.3,
        // notes §2), 60-C40 (0.13) and 20-C20 (0.32); everything else is overdamped (10-C10 and
        // 25-C20 the closest, at 0.08-0.09), with the implicit pair law while the double layer
        // is on.
        let case = p.case.clone().unwrap_or_default();
        let inertial = ["20-C20", "40-C40", "41-C40", "48-C40", "60-C40"];
        let expected = if inertial.contains(&case.as_str()) {
            IntegratorKind::Langevin
        } else if q.edl_on() {
            IntegratorKind::OverdampedImplicit
        } else {
            IntegratorKind::HardSphere
        };
        let got = q.integrator_in_use();
        assert_eq!(got, expected, "{} ({case})", p.name);
        by_choice[match got {
            IntegratorKind::Langevin => 0,
            IntegratorKind::OverdampedImplicit => 1,
            _ => 2,
        }] += 1;
    }
    assert!(by_choice.iter().all(|&n| n > 0), "{by_choice:?}");
    // A fixed step, or a force the fast paths need switched off, keeps the faithful path.
    let base = presets::load("06-C05").unwrap().params;
    assert_eq!(base.integrator_in_use(), IntegratorKind::HardSphere);
    for (what, q) in [
        ("a fixed step", {
            let mut q = base.clone();
            q.time_step_s = 1e-9;
            q
        }),
        ("no drag", {
            let mut q = base.clone();
            q.drag_force = false;
            q
        }),
        ("no contact force", {
            let mut q = base.clone();
            q.contact_force = false;
            q
        }),
    ] {
        assert_eq!(q.integrator_in_use(), IntegratorKind::Langevin, "{what}");
    }
    // An explicit choice is kept.
    let mut q = base.clone();
    q.integrator = IntegratorKind::Euler;
    assert_eq!(q.integrator_in_use(), IntegratorKind::Euler);
    // --list-params says what auto resolves to.
    let listing = presets::keys::describe(&base);
    let line = listing
        .lines()
        .find(|l| l.starts_with("integrator = "))
        .expect("the integrator key is listed");
    assert!(
        line.starts_with("integrator = \"auto\"") && line.ends_with("; here hard-sphere"),
        "{line}"
    );
}
