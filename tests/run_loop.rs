//! The simulation loop against a logger that cannot keep up: frames are dropped, but no event
//! and no row is lost, and the simulation never waits. Its cadences, its choice of integrator,
//! and a seed's run being the same whatever the loop shows or saves.

mod common;

use coreshell_view::presets;
use coreshell_view::run::{RunEnd, RunOptions, run};
use coreshell_view::simulation::Simulation;
use coreshell_view::viewer::frame_channel;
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
        RunOptions {
            schedule: preset.schedule.clone(),
            metrics_path: Some(csv.clone()),
            frames: Some(tx),
            frame_interval_s: Some(1e-8),
            ..RunOptions::default()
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
    presets::apply_duration(&mut preset, "1e-3", "--duration").unwrap();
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
        // Inertial (last-approach Stokes number >= 0.1, `docs/model.md` §11): the thin-shell 4 um
        // cores (St 0.44-1.3), 60-C40 (0.13) and 20-C20 (0.32); everything else is overdamped
        // (10-C10 and 25-C20 the closest, at 0.08-0.09), with the implicit pair law while the
        // double layer is on.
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

/// Two touching chains side by side (a ladder: a contact component with loops) and 234
/// particles on a grid away from them, in diameters.
fn ladder_and_grid() -> Vec<glam::DVec3> {
    let ladder: Vec<glam::DVec3> = (0..16)
        .map(|k| glam::DVec3::new(1.0 + (k / 8) as f64, 1.0, 5.0 + (k % 8) as f64))
        .collect();
    common::cluster_and_grid(&ladder, 250)
}

/// The CSV's rows without their last column (the wall time).
fn rows_without_wall_time(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|line| line.rsplit_once(',').unwrap().0.to_owned())
        .collect()
}

/// The same seed gives the same trajectory and the same metrics whatever the run shows or
/// saves: frames do not shorten the adaptive steps, and each analysis draws the bonds' thermal
/// states from a stream of its own with a solver state of its own. The work-precision
/// benchmark's run of the seed, which lands on the same sample times, is the same run too.
#[test]
fn frames_and_checkpoints_leave_the_trajectory_and_its_metrics_alone() {
    use coreshell_view::bench::ensemble::run_one;
    use coreshell_view::model::IntegratorKind;
    let mut preset = presets::load("06-C05").unwrap();
    presets::apply_set(&mut preset, "n_particles=250").unwrap();
    presets::apply_duration(&mut preset, "2e-3", "--duration").unwrap();
    let params = preset.params.clone();
    assert_eq!(params.integrator_in_use(), IntegratorKind::HardSphere);
    let start = ladder_and_grid();
    let dir = tempfile::tempdir().unwrap();
    let run_with = |frame_interval_s: Option<f64>, csv: &std::path::Path| {
        let mut sim = Simulation::new(params.clone(), Some(&start)).unwrap();
        let (tx, rx) = frame_channel(64);
        let drain = std::thread::spawn(move || rx.iter().count());
        let summary = run(
            &mut sim,
            RunOptions {
                metrics_path: Some(csv.to_owned()),
                frames: frame_interval_s.map(|_| tx),
                frame_interval_s,
                ..RunOptions::default()
            },
        )
        .unwrap();
        let frames = drain.join().unwrap();
        assert_eq!(summary.end, RunEnd::Completed);
        (sim, summary, frames)
    };
    let (headless, headless_summary, _) = run_with(None, &dir.path().join("headless.csv"));
    // Frames 3.7 us apart: between the samples (20 us apart), never on them.
    let (shown, shown_summary, frames) = run_with(Some(3.7e-6), &dir.path().join("shown.csv"));
    assert!(frames > 500, "{frames} frames");
    assert_eq!(shown_summary.steps, headless_summary.steps);
    assert_eq!(shown.state().position_m, headless.state().position_m);
    let rows = rows_without_wall_time(&dir.path().join("headless.csv"));
    assert_eq!(rows.len(), 102, "a header and 101 samples");
    let shown_rows = rows_without_wall_time(&dir.path().join("shown.csv"));
    assert_eq!(shown_rows.len(), rows.len());
    for (a, b) in rows.iter().zip(&shown_rows) {
        assert_eq!(a, b, "a sample row headless and with frames");
    }
    // The scene has bonds to draw: the ladder holds.
    let last = headless_summary.last_metrics.unwrap();
    assert!(last.n_contacts >= 20, "{last:?}");

    // The benchmark's run: checkpoints on sample times (to round-off, as k/4 of the duration).
    let checkpoints: Vec<f64> = (1..=4).map(|k| 2e-3 * k as f64 / 4.0).collect();
    let bench = run_one(&params, Some(&start), params.seed, &checkpoints, |_, _| ()).unwrap();
    assert_eq!(bench.steps, headless_summary.steps);
    assert_eq!(bench.final_positions_m, headless.state().position_m);
    for (t, m) in checkpoints.iter().zip(&bench.metrics) {
        let row = rows[1..]
            .iter()
            .map(|r| r.split(',').collect::<Vec<_>>())
            .find(|r| (r[0].parse::<f64>().unwrap() - t).abs() < 1e-12 * t)
            .unwrap_or_else(|| panic!("no sample at {t:e} s"));
        let value = |column: usize| row[column].parse::<f64>().unwrap();
        assert_eq!(
            [value(3), value(4), value(5), value(6), value(7)],
            [
                m.singlet_ratio,
                m.coordination_number,
                m.largest_fragment_ratio,
                m.min_surface_gap_m,
                m.n_contacts as f64
            ],
            "the metrics at {t:e} s"
        );
    }
}
