//! End-to-end checks of the viewer side against the real Rerun 0.36.3 CLI.
//!
//! A synthetic run (24 particles, two chains growing, one breaking) is logged through the public
//! API to an `.rrd`, which the `rerun` CLI must verify and describe with the expected entities,
//! timelines and events. The CLI is found through `RERUN_BIN`, then
//! `$HOME/.cache/rerun-venv/bin/rerun`, then `rerun` on `PATH`; without it these tests fail
//! (they never pass silently). Install it with `pip install rerun-sdk==0.36.3`.
//!
//! The last test runs `bench save-cost` itself, the recording's cost against headless runs.

mod common;

use common::{rerun, rerun_bin};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use coreshell_view::analysis::Metrics;
use coreshell_view::viewer::{
    ChainId, Event, EventLevel, Frame, LoggerOptions, LoggerReport, MetricsSample, RunInfo,
    SendOutcome, ViewerArgs, chain_color, frame_channel, spawn_logger,
};

const N: usize = 24;
const BOX_M: f64 = 16e-6;
const RADIUS_M: f64 = 0.5e-6;
const FRAMES: u64 = 48;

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
        parameters_text: "n_particles = 24\nbox_length_m = 1.6e-5  # m\n".to_owned(),
        dt_s: 1e-6,
    }
}

/// Frame `k`: chain A (particles 0..12) grows by one particle every 3 frames from frame 3,
/// chain B (12..20) from frame 13; from frame 40 chain B is broken in two halves. Cluster
/// labels change every frame, as the engine's would.
fn frame(k: u64) -> Frame {
    let joined_a = (k / 3).min(12) as usize;
    let joined_b = (k.saturating_sub(10) / 3).min(8) as usize;
    let (positions, cluster_of): (Vec<_>, Vec<_>) =
        (0..N).map(|i| particle(i, k, joined_a, joined_b)).unzip();
    // A "chain" of one particle (frames 3 to 5) is a singlet to the tracker.
    let in_chains = joined_a + joined_b;
    let metrics = k.is_multiple_of(2).then(|| MetricsSample {
        metrics: Metrics {
            singlet_ratio: (N - in_chains) as f64 / N as f64,
            coordination_number: 2.0 * in_chains as f64 / N as f64,
            largest_fragment_ratio: joined_a.max(1) as f64 / N as f64,
            min_surface_gap_m: if in_chains > 0 { -1e-9 } else { 50e-9 },
            n_chains: usize::from(joined_a >= 2) + usize::from(joined_b >= 2),
            mean_chain_size: 0.0,
            aligned_singlet_ratio: (N - in_chains) as f64 / N as f64,
            aligned_largest_fragment_ratio: joined_a.max(1) as f64 / N as f64,
            aligned_n_chains: usize::from(joined_a >= 2) + usize::from(joined_b >= 2),
            ..Metrics::default()
        },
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
        aligned_cluster_of: cluster_of.clone(),
        cluster_of,
        metrics,
        events,
        control_values: Vec::new(),
    }
}

/// Position (m) and cluster label of particle `i` in frame `k`, with `joined_a` and `joined_b`
/// particles in the two chains.
fn particle(i: usize, k: u64, joined_a: usize, joined_b: usize) -> ([f32; 3], Option<u32>) {
    let l = BOX_M as f32;
    let d = 2.0 * RADIUS_M as f32;
    let relabel = (k % 5) as u32 * 10;
    if i < joined_a {
        return (
            [0.3 * l, 0.5 * l, 0.1 * l + i as f32 * d],
            Some(relabel + 1),
        );
    }
    if (12..12 + joined_b).contains(&i) {
        let j = i - 12;
        let second_half = k >= 40 && j >= 4;
        let gap = if second_half { d } else { 0.0 };
        let label = relabel + if second_half { 3 } else { 2 };
        return (
            [0.7 * l, 0.5 * l, 0.1 * l + j as f32 * d + gap],
            Some(label),
        );
    }
    // A free particle jitters around a fixed spot.
    let h = (i as u64 * 2_654_435_761 + k * 40_503) % 1_000_003;
    let free = [
        (i as f32 * 0.37 + 0.05).fract() * l,
        ((h as f32 / 1_000_003.0) * 0.02 + i as f32 * 0.61).fract() * l,
        (i as f32 * 0.73 + 0.11).fract() * l,
    ];
    (free, None)
}

/// Logs the synthetic run of [`FRAMES`] frames with `args`, sent at once.
fn record(args: &ViewerArgs) -> (LoggerReport, Duration) {
    record_with(args, FRAMES, Duration::ZERO, |_| {})
}

/// Logs `frames` synthetic frames with `args`, `pace` apart, calling `before_frame(k)` before
/// frame `k` is sent; returns the report and the wall time from start to the logger's end.
///
/// The channel holds every frame, so none may be dropped. Fails, rather than hangs, when the
/// logger has not finished 60 s after the last frame.
fn record_with(
    args: &ViewerArgs,
    frames: u64,
    pace: Duration,
    mut before_frame: impl FnMut(u64),
) -> (LoggerReport, Duration) {
    let started = Instant::now();
    let plan = args.sink_plan().expect("valid flags");
    let (tx, rx) = frame_channel(frames as usize);
    let logger =
        spawn_logger(LoggerOptions::new(plan, run_info(), rx).with_drops(tx.dropped_counter()))
            .expect("logger starts");
    for k in 0..frames {
        before_frame(k);
        assert_eq!(tx.try_send(frame(k)), SendOutcome::Queued, "frame {k}");
        std::thread::sleep(pace);
    }
    drop(tx);
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || done_tx.send(logger.join()));
    let report = done_rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the logger did not finish within 60 s of the last frame")
        .expect("logger thread does not panic");
    (report, started.elapsed())
}

/// The step values of the rows logged to `entity` (parsed from `rerun rrd print -vvv`).
fn logged_steps(file: &Path, entity: &str) -> Vec<u64> {
    let (ok, table) = rerun(&["rrd", "print", "-vvv", "--entity", entity], file);
    assert!(ok, "rerun rrd print failed:\n{table}");
    // Rows look like `│ │ row_… ┆ PT0.001S ┆ 1000 ┆ …` (sim_time, then step).
    let mut steps: Vec<u64> = table
        .lines()
        .filter(|line| line.contains("row_"))
        .filter_map(|line| line.split('┆').nth(2)?.trim().parse().ok())
        .collect();
    steps.sort_unstable();
    steps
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
            stats
                .lines()
                .any(|line| line.trim_start().starts_with(&format!("{entity}:"))),
            "entity {entity} missing from rrd stats:\n{stats}"
        );
    }
    for timeline in ["step", "sim_time"] {
        assert!(
            stats
                .lines()
                .any(|line| line.trim_start().starts_with(&format!("{timeline}:"))),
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
    let (_, cores) = rerun(
        &["rrd", "print", "-vvv", "--entity", "/world/particles/cores"],
        &file,
    );
    assert!(cores.contains("index_name: step"), "{cores}");
    assert!(cores.contains("index_name: sim_time"), "{cores}");
    assert!(!cores.contains("index_name: log_time"), "{cores}");

    // The event log holds the chain story and the engine's events, each at its step: a chain
    // is reported once it has had ten particles, its change held for five frames (so it is
    // logged at the step four frames after its time); the smaller and transient changes are
    // summarised every 40 frames and at the end (`src/viewer/chain_log.rs`).
    let (ok, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(ok, "{events}");
    let expected = [
        (0, "field on"),
        (36_000, "t = 3.2000e-2 s: chain #1 formed (11 particles)"),
        (39_000, "2 chains formed, 0 broke, 0 merged, 0 dissolved"),
        (40_000, "EDL on: surface charge 10 mC/m2"),
        (47_000, "0 chains formed, 1 broke, 0 merged, 0 dissolved"),
        (47_000, "run ended: 48 frames logged, none dropped"),
    ];
    for (step, text) in expected {
        let step_cell = format!("┆ {step} ");
        assert!(
            events
                .lines()
                .any(|l| l.contains(text) && l.contains(&step_cell)),
            "event {text:?} at step {step} missing from:\n{events}"
        );
    }
    let chain_events = events.matches("chain #").count();
    assert_eq!(
        chain_events, 1,
        "exactly the one big chain's event:\n{events}"
    );
}

/// Regression: Rerun's gRPC client blocks its sender once 100 messages wait for a viewer that
/// never answers, which stalled the file sink beside it (the `.rrd` got no data past the first
/// second) and made dropping the stream hang. A 3 s run produces well over 100 messages.
#[test]
fn a_dead_connect_address_neither_stalls_nor_breaks_save() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("dead-viewer.rrd");
    let args = ViewerArgs {
        save: Some(file.clone()),
        connect: Some("rerun+http://127.0.0.1:1/proxy".to_owned()),
        ..ViewerArgs::default()
    };
    let frames = 150;
    let (report, took) = record_with(&args, frames, Duration::from_millis(20), |_| {});
    eprintln!("dead viewer: {took:?}, reported {:?}", report.errors);
    assert!(
        took < Duration::from_secs(30),
        "a run with a dead viewer took {took:?}"
    );
    assert_eq!(report.frames_logged, frames);
    assert!(
        report.errors.iter().any(|e| e.contains("flushing")),
        "the dead viewer should show up as a flush error: {:?}",
        report.errors
    );
    assert_verifies(&file);
    let steps = logged_steps(&file, "/world/particles/cores");
    let expected: Vec<u64> = (0..frames).map(|k| k * 1000).collect();
    assert_eq!(steps, expected, "every frame reaches the file");
}

/// A `rerun --port P --save FILE` server (what a viewer receives, written to a file), in its
/// own process group because the pip `rerun` is a Python wrapper around the real binary; the
/// whole group is signalled, and killed when dropped.
#[cfg(unix)]
struct GrpcServer {
    child: std::process::Child,
}

#[cfg(unix)]
impl GrpcServer {
    /// Starts the server on `port` and waits until it listens.
    fn start(port: u16, save: &Path) -> Self {
        use std::os::unix::process::CommandExt as _;
        let child = Command::new(rerun_bin())
            .args(["--port", &port.to_string(), "--save"])
            .arg(save)
            .env("RERUN_ANALYTICS", "false")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .process_group(0)
            .spawn()
            .expect("rerun --save starts");
        let server = Self { child };
        let deadline = Instant::now() + Duration::from_secs(20);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                Instant::now() < deadline,
                "rerun --port {port} --save never listened"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        server
    }

    /// Sends `signal` (e.g. `TERM`, `KILL`) to the server's process group and waits for it.
    fn stop(&mut self, signal: &str) {
        let group = format!("-{}", self.child.id());
        let _ = Command::new("kill")
            .args([&format!("-{signal}"), "--", &group])
            .status();
        let _ = self.child.wait();
    }
}

#[cfg(unix)]
impl Drop for GrpcServer {
    fn drop(&mut self) {
        self.stop("KILL");
    }
}

/// A port nothing listens on (yet).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|listener| listener.local_addr())
        .expect("a free port")
        .port()
}

fn connect_url(port: u16) -> String {
    format!("rerun+http://127.0.0.1:{port}/proxy")
}

#[cfg(unix)]
#[test]
fn a_viewer_killed_mid_run_neither_stops_the_run_nor_harms_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ours.rrd");
    let received = dir.path().join("viewer.rrd");
    let port = free_port();
    let mut server = GrpcServer::start(port, &received);
    let args = ViewerArgs {
        save: Some(file.clone()),
        connect: Some(connect_url(port)),
        ..ViewerArgs::default()
    };
    let frames = 2 * FRAMES;
    let (report, took) = record_with(&args, frames, Duration::from_millis(10), |k| {
        if k == FRAMES {
            server.stop("KILL");
        }
    });
    eprintln!("killed viewer: {took:?}, reported {:?}", report.errors);

    assert!(took < Duration::from_secs(30), "the run took {took:?}");
    assert_eq!(report.frames_logged, frames, "{:?}", report.errors);
    assert_verifies(&file);
    let steps = logged_steps(&file, "/world/particles/cores");
    assert_eq!(steps.len() as u64, frames, "every frame reaches our file");
    // The viewer was live before it died: it got the first frames.
    let (ok, text) = rerun(&["rrd", "verify", "--check-footers", "false"], &received);
    assert!(ok, "{text}");
    let seen = logged_steps(&received, "/world/particles/cores");
    assert!(
        !seen.is_empty() && seen.len() < frames as usize,
        "the viewer saw {} of {frames} frames",
        seen.len()
    );
}

#[cfg(unix)]
#[test]
fn a_viewer_started_late_gets_the_scene_and_the_rest_of_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let received = dir.path().join("viewer.rrd");
    let port = free_port();
    let args = ViewerArgs {
        connect: Some(connect_url(port)),
        ..ViewerArgs::default()
    };
    let frames = 100;
    let mut server = None;
    let (report, _) = record_with(&args, frames, Duration::from_millis(20), |k| {
        if k == 30 {
            server = Some(GrpcServer::start(port, &received));
        }
    });
    assert_eq!(report.frames_logged, frames);
    std::thread::sleep(Duration::from_millis(500)); // let the server write what it got
    server.expect("the server was started").stop("TERM");

    let (ok, text) = rerun(&["rrd", "verify", "--check-footers", "false"], &received);
    assert!(ok, "{text}");
    let (_, print) = rerun(&["rrd", "print"], &received);
    assert!(print.contains("BlueprintActivationCommand"), "{print}");
    assert!(print.contains("/world/box"), "{print}");
    assert!(print.contains("/world/particles/shells"), "{print}");
    let seen = logged_steps(&received, "/world/particles/cores");
    let last = (frames - 1) * 1000;
    assert!(
        seen.contains(&last),
        "the viewer missed the end of the run: {seen:?}"
    );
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
    assert!(
        slowest < Duration::from_millis(50),
        "one send took {slowest:?}"
    );
    assert!(dropped > 300, "only {dropped} of {sends} dropped");
    assert_eq!(
        received + dropped,
        sends,
        "every frame is either delivered or counted"
    );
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
    let logger =
        spawn_logger(LoggerOptions::new(plan, run_info(), rx).with_drops(tx.dropped_counter()))
            .unwrap();
    drop(tx);
    let report = logger.join().unwrap();
    assert_eq!(report.frames_logged, 2);

    assert_verifies(&file);
    let (_, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(events.contains("2 frames logged, 3 dropped"), "{events}");
    let (_, drops) = rerun(
        &[
            "rrd",
            "print",
            "-vvv",
            "--entity",
            "/metrics/frames_dropped",
        ],
        &file,
    );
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

    let image = decode_rgb(&png_path);
    let mut counts = std::collections::HashMap::new();
    for px in &image.pixels {
        *counts.entry(*px).or_insert(0usize) += 1;
    }
    let total = image.pixels.len();
    let most_common = counts.values().copied().max().unwrap_or(0);
    assert!(
        counts.len() > 500,
        "only {} distinct colours in a {}x{} screenshot",
        counts.len(),
        image.width,
        image.height
    );
    assert!(
        most_common * 10 < total * 9,
        "one colour covers {most_common} of {total} pixels"
    );

    // The particles themselves: chain #1 (12 shaded spheres) in its colour inside the 3D view,
    // which the default blueprint puts in the left 55 % of the window, below the top bar.
    let target = hue(chain_color(Some(ChainId(1))));
    let in_scene = image.count_in(0.0..0.55, 0.08..0.70, |px| {
        let (h, s, v) = hsv(px);
        s > 0.5 && v > 0.4 && (h - target).abs() < 0.03
    });
    let scene_area = image.width as usize * image.height as usize / 3;
    assert!(
        in_scene > scene_area / 400,
        "chain #1's colour covers only {in_scene} pixels of the 3D view: were the particles drawn?"
    );
}

/// A decoded screenshot, 8-bit RGB.
struct Rgb {
    width: u32,
    height: u32,
    pixels: Vec<[u8; 3]>,
}

impl Rgb {
    /// Pixels matching `keep` in the window region given as fractions of width and height.
    fn count_in(
        &self,
        x: std::ops::Range<f64>,
        y: std::ops::Range<f64>,
        keep: impl Fn([u8; 3]) -> bool,
    ) -> usize {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let columns = (x.start * w) as usize..(x.end * w) as usize;
        let rows = (y.start * h) as usize..(y.end * h) as usize;
        rows.flat_map(|row| {
            let start = row * self.width as usize;
            self.pixels[start + columns.start..start + columns.end].iter()
        })
        .filter(|&&px| keep(px))
        .count()
    }
}

fn decode_rgb(path: &Path) -> Rgb {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut decoder = png::Decoder::new(file);
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().expect("a PNG");
    let size = reader
        .output_buffer_size()
        .expect("image size fits in memory");
    let mut buffer = vec![0; size];
    let info = reader.next_frame(&mut buffer).expect("PNG data decodes");
    let samples = info.color_type.samples();
    assert!(
        samples >= 3,
        "expected a colour screenshot, got {:?}",
        info.color_type
    );
    let pixels = buffer[..info.buffer_size()]
        .chunks_exact(samples)
        .map(|px| [px[0], px[1], px[2]])
        .collect();
    Rgb {
        width: info.width,
        height: info.height,
        pixels,
    }
}

/// Hue, saturation and value of an sRGB colour, each in [0, 1].
fn hsv([r, g, b]: [u8; 3]) -> (f64, f64, f64) {
    let [r, g, b] = [r, g, b].map(|c| f64::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let hue = if delta == 0.0 {
        0.0
    } else if max == r {
        ((g - b) / delta).rem_euclid(6.0) / 6.0
    } else if max == g {
        ((b - r) / delta + 2.0) / 6.0
    } else {
        ((r - g) / delta + 4.0) / 6.0
    };
    let saturation = if max == 0.0 { 0.0 } else { delta / max };
    (hue, saturation, max)
}

fn hue(rgb: [u8; 3]) -> f64 {
    hsv(rgb).0
}

/// `bench save-cost` runs headless, `--save` with one frame and `--save` at the default cadence,
/// and splits the difference into the fixed cost and the cost per frame: the one-frame run must
/// really record only the first and the last frame, and the default run about 200, or the split
/// measures something else.
#[test]
fn the_save_cost_bench_splits_the_fixed_cost_from_the_frames() {
    use coreshell_view::bench::save_cost::{SaveCostArgs, measure};
    let m = measure(&SaveCostArgs {
        preset: "06-C05".to_owned(),
        duration: 2e-5,
        repeats: 1,
    })
    .expect("the bench runs");
    let c = m.cost;
    assert_eq!(c.one_frame_frames, 2, "{}", m.report);
    assert!((190..=210).contains(&c.save_frames), "{}", m.report);
    for wall in [c.headless_s, c.one_frame_s, c.save_s] {
        assert!(wall.is_finite() && wall > 0.0, "{}", m.report);
    }
    let parts = c.fixed_s() + c.per_frame_s() * (c.save_frames - c.one_frame_frames) as f64;
    assert!(
        (parts - (c.save_s - c.headless_s)).abs() < 1e-9,
        "{}",
        m.report
    );
    // One counted round (round 0 warms up and is not reported).
    assert_eq!(m.report.matches("run 1:").count(), 3, "{}", m.report);
    assert!(
        !m.report.contains("run 0:") && !m.report.contains("run 2:"),
        "{}",
        m.report
    );
    assert!(
        m.report
            .contains("fixed (opening and closing the recording)"),
        "{}",
        m.report
    );
}
