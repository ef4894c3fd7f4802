//! The live viewer as a presenter meets it: a real Rerun 0.36.3 window on an X display.
//!
//! Each test starts a private Xvfb ([`display`]), puts the real viewer's directory first on
//! `PATH` (`tests/common::rerun_bin`, the venv `.ci/run` makes) and runs the binary as a person
//! would: `--spawn` (the run starts the viewer) or `--connect` (a viewer started first with
//! `rerun --port P`). Mid-run, keyed through `--controls-from -`, the run is paused, the screen
//! is captured (`xwd -root`, [`xwd`]) and must show the viewer rendered with the chains in
//! colour; then the window is closed (the X client dropped, or the viewer killed), the run is
//! resumed, and its exit code, its summary, its metrics and its `.rrd` must be those of the
//! same run without a viewer.
//!
//! Without Xvfb, xwd or xdotool the tests say so and pass, except under `CI` (set by the CI
//! runner; `.ci/run` installs them), where that is a failure.

#[path = "../common/mod.rs"]
mod common;
mod display;
mod xwd;

use std::io::Write;
use std::net::{Ipv4Addr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use display::{Display, Unavailable};
use xwd::Screenshot;

/// The run: 06-C05 for 5 ms, long enough for chains of every colour, short enough for CI.
const RUN: &[&str] = &["--preset", "06-C05", "--duration", "5e-3", "--seed", "3"];

/// When the run is paused for the screenshot, s of simulated time: chains have formed.
const PAUSE_AT_S: f64 = 2e-3;

/// The viewer's default gRPC port, the one `--spawn` starts it on.
const SPAWN_PORT: u16 = 9876;

/// The tests share two cores with the viewer's software renderer: one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// A display, or `None` after saying why the test does not run (a failure under CI).
fn display_or_skip(test: &str) -> Option<Display> {
    match Display::start() {
        Ok(display) => Some(display),
        Err(Unavailable(why)) if std::env::var_os("CI").is_none() => {
            eprintln!("{test}: SKIPPED, no X display for the viewer: {why}");
            None
        }
        Err(Unavailable(why)) => panic!("{test}: CI must run the viewer window test: {why}"),
    }
}

/// What the run leaves that a viewer must not change.
#[derive(Debug, PartialEq)]
struct Outcome {
    exit_code: Option<i32>,
    /// The summary's `completed: ...` line (steps, final time, mean step).
    completed: String,
    /// The metrics CSV without its `wall_s` column.
    metrics: Vec<String>,
}

impl Outcome {
    fn read(exit_code: Option<i32>, stderr: &str, csv: &Path) -> Self {
        let completed = stderr
            .lines()
            .find(|l| l.starts_with("completed:"))
            .unwrap_or_else(|| panic!("no summary in:\n{stderr}"))
            .to_owned();
        let table = std::fs::read_to_string(csv).unwrap();
        let metrics = table
            .lines()
            .map(|l| {
                l.rsplit_once(',')
                    .map_or(l, |(rest, _wall)| rest)
                    .to_owned()
            })
            .collect();
        Self {
            exit_code,
            completed,
            metrics,
        }
    }
}

/// The run without a viewer, once for both tests.
fn reference() -> &'static Outcome {
    static REFERENCE: OnceLock<Outcome> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("headless.csv");
        let output = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
            .args(RUN)
            .args(["--headless", "--no-controls", "--metrics"])
            .arg(&csv)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        Outcome::read(output.status.code(), &stderr, &csv)
    })
}

/// `PATH` with the real viewer's directory first.
fn path_with_viewer() -> std::ffi::OsString {
    let viewer_dir = common::rerun_bin().parent().unwrap().to_owned();
    let rest = std::env::var_os("PATH").unwrap_or_default();
    std::env::join_paths(std::iter::once(viewer_dir).chain(std::env::split_paths(&rest))).unwrap()
}

/// A command that draws on `display`, with the viewer on `PATH` and a runtime dir of its own.
fn on_display(program: impl AsRef<std::ffi::OsStr>, display: &Display, dir: &Path) -> Command {
    let runtime = dir.join("xdg-runtime");
    std::fs::create_dir_all(&runtime).unwrap();
    let mut command = Command::new(program);
    command
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", &runtime)
        .env("RERUN_ANALYTICS", "false")
        .env("PATH", path_with_viewer());
    command
}

/// The run streaming to a viewer (`live` is `--spawn` or `--connect URL`), keyed on stdin,
/// saving `run.rrd` and `run.csv` in `dir`, its stderr in `run.err`.
fn start_run(display: &Display, dir: &Path, live: &[&str]) -> (Child, ChildStdin) {
    let stderr = std::fs::File::create(dir.join("run.err")).unwrap();
    let mut child = on_display(env!("CARGO_BIN_EXE_coreshell-view"), display, dir)
        .args(RUN)
        .args(live)
        .arg("--save")
        .arg(dir.join("run.rrd"))
        .arg("--metrics")
        .arg(dir.join("run.csv"))
        .args(["--controls-from", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap();
    let keys = child.stdin.take().unwrap();
    (child, keys)
}

fn press(keys: &mut ChildStdin, key: &str) {
    keys.write_all(key.as_bytes()).unwrap();
    keys.flush().unwrap();
}

/// Waits until the metrics CSV has a row at or after `time_s`, failing if the run ends first.
fn wait_for_sample(run: &mut Child, csv: &Path, time_s: f64, patience: Duration) {
    let start = Instant::now();
    loop {
        let reached = std::fs::read_to_string(csv).is_ok_and(|table| {
            table
                .lines()
                .skip(1)
                .filter_map(|l| l.split(',').next()?.parse::<f64>().ok())
                .any(|t| t >= time_s)
        });
        if reached {
            return;
        }
        assert!(
            run.try_wait().unwrap().is_none(),
            "the run ended before t = {time_s} s"
        );
        assert!(
            start.elapsed() < patience,
            "the run did not reach t = {time_s} s within {patience:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// What makes a screenshot a rendered viewer showing chains: thousands of colours on screen,
/// and in the 3D view (the left 55 % below the title bars, above the event log) saturated
/// pixels in at least five hue sectors, the chains' colours.
fn viewer_with_chains(shot: &Screenshot) -> Result<(), String> {
    let distinct = shot.distinct_colours();
    let hues = shot.vivid_hues((0.0, 0.55), (0.08, 0.7));
    let coloured_sectors = hues.iter().filter(|&&n| n >= 100).count();
    if distinct >= 1_000 && coloured_sectors >= 5 {
        Ok(())
    } else {
        Err(format!(
            "{distinct} distinct colours, vivid pixels per 30-degree hue sector of the 3D view {hues:?}"
        ))
    }
}

/// Screenshots until the viewer shows the chains, at most `patience`; keeps the last one as
/// `viewer-window-<name>.png` in the cargo target's temporary directory (to look at), and fails
/// with what it saw if the chains never came.
fn wait_for_chains_on_screen(display: &Display, name: &str, patience: Duration) {
    let start = Instant::now();
    loop {
        let shot = display.screenshot();
        let verdict = viewer_with_chains(&shot);
        if verdict.is_ok() || start.elapsed() > patience {
            let png = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
                .join(format!("viewer-window-{name}.png"));
            shot.save_png(&png);
            if let Err(why) = verdict {
                let png = png.display();
                panic!("no viewer with chains on screen after {patience:?}: {why} (see {png})");
            }
            return;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// After the window is gone: resume, let the run end, and check it is the run without a viewer
/// and its recording is complete.
fn resume_and_check(mut run: Child, mut keys: ChildStdin, dir: &Path) {
    press(&mut keys, "p");
    let status = common::wait_within(&mut run, Duration::from_secs(60));
    drop(keys);
    let stderr = std::fs::read_to_string(dir.join("run.err")).unwrap();
    let status = status.unwrap_or_else(|| panic!("the run did not end within 60 s:\n{stderr}"));
    let outcome = Outcome::read(status.code(), &stderr, &dir.join("run.csv"));
    assert_eq!(outcome.exit_code, Some(0), "{stderr}");
    assert_eq!(&outcome, reference(), "{stderr}");
    let (ok, text) = common::rerun(&["rrd", "verify"], &dir.join("run.rrd"));
    assert!(ok && text.contains("verified without error"), "{text}");
}

#[test]
fn spawn_opens_a_viewer_window_that_shows_the_chains_and_closing_it_leaves_the_run_intact() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(display) = display_or_skip("spawn") else {
        return;
    };
    let loopback = (Ipv4Addr::LOCALHOST, SPAWN_PORT);
    assert!(
        TcpStream::connect_timeout(&loopback.into(), Duration::from_millis(200)).is_err(),
        "port {SPAWN_PORT} is taken: --spawn would stream to that process instead of opening a \
         window (close the viewer listening there)"
    );
    reference();
    let dir = tempfile::tempdir().unwrap();
    let (mut run, mut keys) = start_run(&display, dir.path(), &["--spawn"]);

    wait_for_sample(
        &mut run,
        &dir.path().join("run.csv"),
        PAUSE_AT_S,
        Duration::from_secs(40),
    );
    press(&mut keys, "p");
    wait_for_chains_on_screen(&display, "spawn", Duration::from_secs(30));

    let windows = display.windows("Rerun");
    assert_eq!(windows.len(), 1, "one viewer window: {windows:?}");
    display.close_window(&windows[0]);
    assert!(
        display.wait_until_gone("Rerun", Duration::from_secs(10)),
        "the window is still there"
    );
    assert!(
        run.try_wait().unwrap().is_none(),
        "the run stopped with the window"
    );
    resume_and_check(run, keys, dir.path());
}

#[test]
fn connect_streams_to_a_viewer_started_first_and_killing_it_leaves_the_run_intact() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(display) = display_or_skip("connect") else {
        return;
    };
    reference();
    let dir = tempfile::tempdir().unwrap();
    let port = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    // The pip `rerun` is a launcher that starts the viewer as its child: a process group of
    // its own lets the test end both.
    let mut viewer = on_display(common::rerun_bin(), &display, dir.path());
    viewer
        .args(["--port", &port.to_string(), "--hide-welcome-screen"])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    std::os::unix::process::CommandExt::process_group(&mut viewer, 0);
    let mut viewer = viewer.spawn().unwrap();
    let start = Instant::now();
    while TcpStream::connect((Ipv4Addr::LOCALHOST, port)).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the viewer did not listen on {port}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let (mut run, mut keys) = start_run(&display, dir.path(), &["--connect", &url]);
    wait_for_sample(
        &mut run,
        &dir.path().join("run.csv"),
        PAUSE_AT_S,
        Duration::from_secs(40),
    );
    press(&mut keys, "p");
    wait_for_chains_on_screen(&display, "connect", Duration::from_secs(30));

    let group = format!("-{}", viewer.id());
    let killed = Command::new("kill").args(["-KILL", "--", &group]).status();
    assert!(killed.unwrap().success(), "kill the viewer's group");
    let _ = viewer.wait();
    assert!(
        display.wait_until_gone("Rerun", Duration::from_secs(10)),
        "the window is still there"
    );
    assert!(
        run.try_wait().unwrap().is_none(),
        "the run stopped with the viewer"
    );
    resume_and_check(run, keys, dir.path());
}
