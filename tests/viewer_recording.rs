//! End-to-end checks of the viewer side against the real Rerun 0.36.3 CLI.
//!
//! A synthetic run (24 particles, two chains growing, one breaking) is logged through the public
//! API to an `.rrd`, which the `rerun` CLI must verify and describe with the expected entities,
//! timelines and events. The CLI is found through `RERUN_BIN`, then
//! `$HOME/.cache/rerun-venv/bin/rerun`, then `rerun` on `PATH`; without it these tests fail
//! (they never pass silently). Install it with `pip install rerun-sdk==0.36.3`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use coreshell_view::viewer::{
    Event, EventLevel, Frame, FrameSender, LoggerReport, MetricsSample, RunInfo, SendOutcome,
    ViewerArgs, frame_channel, spawn_logger_with_drops,
};

const N: usize = 24;
const BOX_M: f64 = 10e-6;
const RADIUS_M: f64 = 0.5e-6;
const FRAMES: u64 = 48;

fn rerun_bin() -> PathBuf {
    if let Some(bin) = std::env::var_os("RERUN_BIN") {
        return PathBuf::from(bin);
    }
    if let Some(home) = std::env::var_os("HOME") {
        let venv = Path::new(&home).join(".cache/rerun-venv/bin/rerun");
        if venv.is_file() {
            return venv;
        }
    }
    let on_path = std::env::var_os("PATH").and_then(|path| {
        std::env::split_paths(&path)
            .map(|dir| dir.join("rerun"))
            .find(|candidate| candidate.is_file())
    });
    on_path.unwrap_or_else(|| {
        panic!(
            "these tests need the Rerun 0.36.3 CLI: set RERUN_BIN, or \
             `python3 -m venv ~/.cache/rerun-venv && ~/.cache/rerun-venv/bin/pip install \
             rerun-sdk==0.36.3`"
        )
    })
}

/// Runs `rerun <args>` and returns (success, stdout + stderr).
fn rerun(args: &[&str], file: &Path) -> (bool, String) {
    let output = Command::new(rerun_bin())
        .args(args)
        .arg(file)
        .env("RERUN_ANALYTICS", "false")
        .output()
        .expect("the rerun CLI runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.success(), text)
}

fn assert_verifies(file: &Path) {
    let (ok, text) = rerun(&["rrd", "verify"], file);
    assert!(ok, "rerun rrd verify failed:\n{text}");
    assert!(text.contains("verified without error"), "{text}");
}

fn run_info() -> RunInfo {
    RunInfo {
        label: "synthetic-chains".to_owned(),
        n_particles: N,
        box_length_m: BOX_M,
        particle_radius_m: RADIUS_M,
        core_radius_m: 0.3e-6,
        field_direction: [0.0, 0.0, 1.0],
        parameters_text: "n_particles = 24\nbox_length_m = 1e-5  # m\n".to_owned(),
        dt_s: 1e-6,
    }
}

/// Frame `k`: chain A (particles 0..12) grows by one particle every 3 frames from frame 3,
/// chain B (12..20) from frame 13; from frame 40 chain B is broken in two halves. Cluster
/// labels change every frame, as the engine's would.
fn frame(k: u64) -> Frame {
    let l = BOX_M as f32;
    let d = 2.0 * RADIUS_M as f32;
    let mut positions = Vec::with_capacity(N);
    let mut cluster_of = vec![None; N];
    let joined_a = (k / 3).min(12) as usize;
    let joined_b = (k.saturating_sub(10) / 3).min(8) as usize;
    let broken = k >= 40;
    let relabel = (k % 5) as u32 * 10;
    for i in 0..N {
        // A scattered position for free particles (a fixed pseudo-random walk per particle).
        let h = (i as u64 * 2_654_435_761 + k * 40_503) % 1_000_003;
        let free = [
            (i as f32 * 0.37 + 0.05).fract() * l,
            ((h as f32 / 1_000_003.0) * 0.2 + i as f32 * 0.61).fract() * l,
            (i as f32 * 0.73 + 0.11).fract() * l,
        ];
        let p = if i < joined_a {
            cluster_of[i] = Some(relabel + 1);
            [0.3 * l, 0.5 * l, 0.1 * l + i as f32 * d]
        } else if (12..12 + joined_b).contains(&i) {
            let j = i - 12;
            let second_half = broken && j >= 4;
            cluster_of[i] = Some(relabel + if second_half { 3 } else { 2 });
            let gap = if second_half { d } else { 0.0 };
            [0.7 * l, 0.5 * l, 0.1 * l + j as f32 * d + gap]
        } else {
            free
        };
        positions.push(p);
    }
    // A "chain" of one particle (frames 3 to 5) is a singlet to the tracker.
    let in_chains = joined_a + joined_b;
    let metrics = (k % 2 == 0).then(|| MetricsSample {
        singlet_ratio: (N - in_chains) as f64 / N as f64,
        coordination_number: 2.0 * in_chains as f64 / N as f64,
        largest_fragment_ratio: joined_a.max(1) as f64 / N as f64,
        min_surface_gap_m: if in_chains > 0 { -1e-9 } else { 50e-9 },
        n_chains: usize::from(joined_a >= 2) + usize::from(joined_b >= 2),
        mean_chain_size: 0.0,
        aligned_singlet_ratio: (N - in_chains) as f64 / N as f64,
        aligned_largest_fragment_ratio: joined_a.max(1) as f64 / N as f64,
        aligned_n_chains: usize::from(joined_a >= 2) + usize::from(joined_b >= 2),
        dt_s: 1e-6,
        steps_per_s: 5_000.0,
    });
    let mut events = Vec::new();
    if k == 0 {
        events.push(Event {
            level: EventLevel::Info,
            text: "field on".to_owned(),
        });
    }
    if k == 40 {
        events.push(Event {
            level: EventLevel::Warn,
            text: "EDL on: surface charge 10 mC/m2".to_owned(),
        });
    }
    Frame {
        step: k * 1000,
        time_s: k as f64 * 1e-3,
        positions_m: positions,
        cluster_of,
        metrics,
        events,
    }
}

/// Sends every frame; the channel holds them all, so none may be dropped.
fn send_all(tx: &FrameSender) {
    for k in 0..FRAMES {
        assert_eq!(tx.try_send(frame(k)), SendOutcome::Queued, "frame {k}");
    }
}

/// Logs the synthetic run with `args` and returns the report and how long it took.
fn record(args: &ViewerArgs) -> (LoggerReport, Duration) {
    let started = Instant::now();
    let plan = args.sink_plan().expect("valid flags");
    let (tx, rx) = frame_channel(FRAMES as usize);
    let logger = spawn_logger_with_drops(plan, run_info(), rx, tx.dropped_counter())
        .expect("logger starts");
    send_all(&tx);
    drop(tx);
    let report = logger.join().expect("logger thread does not panic");
    (report, started.elapsed())
}

fn save_args(file: &Path) -> ViewerArgs {
    ViewerArgs {
        save: Some(file.to_owned()),
        ..ViewerArgs::default()
    }
}

#[test]
fn save_writes_a_recording_the_rerun_cli_verifies_with_all_entities_and_timelines() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.rrd");
    let (report, _) = record(&save_args(&file));
    assert_eq!(report.frames_received, FRAMES);
    assert_eq!(report.frames_logged, FRAMES);
    assert!(report.errors.is_empty(), "{:?}", report.errors);

    assert_verifies(&file);

    let (ok, stats) = rerun(&["rrd", "stats"], &file);
    assert!(ok, "rerun rrd stats failed:\n{stats}");
    for entity in [
        "/world",
        "/world/box",
        "/world/field",
        "/world/particles/shells",
        "/world/particles/cores",
        "/run/parameters",
        "/events",
        "/metrics/singlet_ratio",
        "/metrics/coordination_number",
        "/metrics/largest_fragment_ratio",
        "/metrics/min_surface_gap_nm",
        "/metrics/n_chains",
        "/metrics/mean_chain_size",
        "/metrics/dt_s",
        "/metrics/steps_per_s",
        "/metrics/frames_dropped",
    ] {
        assert!(
            stats.lines().any(|line| line.trim_start().starts_with(&format!("{entity}:"))),
            "entity {entity} missing from rrd stats:\n{stats}"
        );
    }
    for timeline in ["step", "sim_time"] {
        assert!(
            stats.lines().any(|line| line.trim_start().starts_with(&format!("{timeline}:"))),
            "timeline {timeline} missing from rrd stats:\n{stats}"
        );
    }
    // The blueprint travels in the file and is activated.
    let (ok, print) = rerun(&["rrd", "print"], &file);
    assert!(ok, "rerun rrd print failed:\n{print}");
    assert!(print.contains("BlueprintActivationCommand"), "{print}");
    assert!(print.contains("/viewport"), "{print}");
    assert!(print.contains("Ellipsoids3D:centers"), "{print}");
    assert!(print.contains("Points3D:positions"), "{print}");

    // Particle data is on both timelines and on no wall clock (log_time is off).
    let (_, cores) = rerun(&["rrd", "print", "-vvv", "--entity", "/world/particles/cores"], &file);
    assert!(cores.contains("index_name: step"), "{cores}");
    assert!(cores.contains("index_name: sim_time"), "{cores}");
    assert!(!cores.contains("index_name: log_time"), "{cores}");

    // The event log holds the chain story and the engine's events, each at its step.
    let (ok, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(ok, "{events}");
    let expected = [
        (0, "field on"),
        (6_000, "chain #1 formed (2 particles)"),
        (16_000, "chain #2 formed (2 particles)"),
        (40_000, "chain #2 broke into #2 (4) + #3 (4)"),
        (40_000, "EDL on: surface charge 10 mC/m2"),
        (47_000, "run ended: 48 frames logged, none dropped"),
    ];
    for (step, text) in expected {
        let step_cell = format!("┆ {step} ");
        assert!(
            events.lines().any(|l| l.contains(text) && l.contains(&step_cell)),
            "event {text:?} at step {step} missing from:\n{events}"
        );
    }
    let chain_events = events.matches("chain #").count();
    assert_eq!(chain_events, 3, "exactly the three chain events:\n{events}");
}

#[test]
fn a_dead_connect_address_neither_stalls_nor_breaks_save() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("dead-viewer.rrd");
    let args = ViewerArgs {
        save: Some(file.clone()),
        connect: Some("rerun+http://127.0.0.1:1/proxy".to_owned()),
        ..ViewerArgs::default()
    };
    let (report, took) = record(&args);
    assert!(
        took < Duration::from_secs(30),
        "shutting down with a dead viewer took {took:?}"
    );
    assert_eq!(report.frames_logged, FRAMES);
    assert!(
        report.errors.iter().any(|e| e.contains("flushing")),
        "the dead viewer should show up as a flush error: {:?}",
        report.errors
    );
    assert_verifies(&file);
    let (_, stats) = rerun(&["rrd", "stats"], &file);
    assert!(stats.contains("/world/particles/cores:"), "{stats}");
}

#[test]
fn the_channel_drops_frames_under_a_slow_logger_without_blocking_the_simulation() {
    let (tx, rx) = frame_channel(4);
    let slow_logger = std::thread::spawn(move || {
        let mut received = 0u64;
        for _frame in rx.iter() {
            std::thread::sleep(Duration::from_millis(20));
            received += 1;
        }
        received
    });
    let template = frame(20);
    let sends = 400u64;
    let started = Instant::now();
    let mut slowest = Duration::ZERO;
    for _ in 0..sends {
        let one = Instant::now();
        let _ = tx.try_send(template.clone());
        slowest = slowest.max(one.elapsed());
    }
    let producer_time = started.elapsed();
    let dropped = tx.dropped();
    drop(tx);
    let received = slow_logger.join().unwrap();

    // Blocking on the 20 ms consumer would take 400 x 20 ms = 8 s.
    assert!(producer_time < Duration::from_secs(1), "{producer_time:?}");
    assert!(slowest < Duration::from_millis(50), "one send took {slowest:?}");
    assert!(dropped > 300, "only {dropped} of {sends} dropped");
    assert_eq!(received + dropped, sends, "every frame is either delivered or counted");
}

#[test]
fn dropped_frames_are_recorded_in_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("drops.rrd");
    let plan = save_args(&file).sink_plan().unwrap();
    let (tx, rx) = frame_channel(2);
    // Fill the channel before the logger runs: frames 0 and 1 queue, the next three drop.
    for k in 0..5 {
        let _ = tx.try_send(frame(k));
    }
    assert_eq!(tx.dropped(), 3);
    let logger = spawn_logger_with_drops(plan, run_info(), rx, tx.dropped_counter()).unwrap();
    drop(tx);
    let report = logger.join().unwrap();
    assert_eq!(report.frames_logged, 2);

    assert_verifies(&file);
    let (_, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(events.contains("2 frames logged, 3 dropped"), "{events}");
    let (_, drops) = rerun(&["rrd", "print", "-vvv", "--entity", "/metrics/frames_dropped"], &file);
    assert!(drops.contains("[3.0]"), "{drops}");
}

#[test]
fn an_invalid_save_path_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("no-such-dir/run.rrd");
    let err = save_args(&file).sink_plan().unwrap_err();
    assert!(err.to_string().contains("no-such-dir"), "{err}");
    assert!(!dir.path().join("no-such-dir").exists());
}

/// Needs software Vulkan (Debian: `apt-get install mesa-vulkan-drivers libvulkan1`).
#[test]
fn the_real_viewer_renders_the_recording_headless() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("shot.rrd");
    let png_path = dir.path().join("shot.png");
    let (report, _) = record(&save_args(&file));
    assert!(report.errors.is_empty(), "{:?}", report.errors);

    let runtime_dir = dir.path().join("xdg");
    std::fs::create_dir(&runtime_dir).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&runtime_dir, std::fs::Permissions::from_mode(0o700)).unwrap();
    }
    let output = Command::new(rerun_bin())
        .arg("--headless")
        .arg(&file)
        .arg("--screenshot-to")
        .arg(&png_path)
        .args(["--window-size", "1280x720"])
        .env("XDG_RUNTIME_DIR", &runtime_dir)
        .env("RERUN_ANALYTICS", "false")
        .output()
        .expect("the rerun viewer runs");
    assert!(
        png_path.is_file(),
        "no screenshot (is mesa-vulkan-drivers installed?):\n{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );

    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("image size fits in memory")];
    let info = reader.next_frame(&mut pixels).expect("PNG data decodes");
    let bytes_per_pixel = info.color_type.samples();
    let pixels = &pixels[..info.buffer_size()];
    let mut counts = std::collections::HashMap::new();
    for px in pixels.chunks_exact(bytes_per_pixel) {
        *counts.entry(&px[..3.min(bytes_per_pixel)]).or_insert(0usize) += 1;
    }
    let total = pixels.len() / bytes_per_pixel;
    let most_common = counts.values().copied().max().unwrap_or(0);
    assert!(
        counts.len() > 500,
        "only {} distinct colours in a {}x{} screenshot",
        counts.len(),
        info.width,
        info.height
    );
    assert!(
        most_common * 10 < total * 9,
        "one colour covers {most_common} of {total} pixels"
    );
}
