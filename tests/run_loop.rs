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
