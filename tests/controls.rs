//! End-to-end checks of the live controls through the real binary.
//!
//! Most tests feed keys through `--controls-from -` (standard input, a pipe the test writes to
//! while the run goes on) and read the binary's messages on stderr, the metrics CSV and the
//! recording, which the real Rerun 0.36.3 CLI must verify and describe (`RERUN_BIN`, else
//! `~/.cache/rerun-venv/bin/rerun`, else `rerun` on `PATH`; without it those tests fail). One
//! test drives the binary through a pseudo-terminal, as a presenter would, and checks that the
//! terminal is in raw mode during the run and restored after quit, Ctrl-C and a blow-up.
//!
//! The scene is `tests/presets/controls-pair.toml`: two 06-C05 particles head to tail that the
//! field pulls into contact, no EDL and no Brownian force, with a duration far beyond the test,
//! which ends each run with a key.

mod common;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const PAIR: &str = "tests/presets/controls-pair.toml";
/// Longest wait for anything the binary should do.
const PATIENCE: Duration = Duration::from_secs(15);

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
}

/// A running binary reading its keys from the test.
struct Run {
    child: Child,
    keys: Option<ChildStdin>,
    stderr: Arc<Mutex<String>>,
}

impl Run {
    /// Starts the binary with `--controls-from -` and `args`.
    fn start(args: &[&str]) -> Run {
        let mut child = binary()
            .args(["--controls-from", "-"])
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start coreshell-view");
        let keys = child.stdin.take();
        let stderr = Arc::new(Mutex::new(String::new()));
        let mut pipe = child.stderr.take().unwrap();
        let sink = Arc::clone(&stderr);
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = pipe.read(&mut buf) {
                if n == 0 {
                    break;
                }
                sink.lock()
                    .unwrap()
                    .push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        Run {
            child,
            keys,
            stderr,
        }
    }

    /// Types `bytes`.
    fn keys(&mut self, bytes: &[u8]) {
        let keys = self.keys.as_mut().expect("keys still open");
        keys.write_all(bytes).unwrap();
        keys.flush().unwrap();
    }

    fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }

    /// Waits until stderr contains `needle`; returns stderr from the first occurrence on.
    fn wait_for(&mut self, needle: &str) -> String {
        self.wait_until(needle, |err| {
            err.find(needle).map(|at| err[at..].to_string())
        })
    }

    /// Waits until `found` returns something for stderr.
    fn wait_until<T>(&mut self, what: &str, found: impl Fn(&str) -> Option<T>) -> T {
        let start = Instant::now();
        loop {
            if let Some(t) = found(&self.stderr()) {
                return t;
            }
            if start.elapsed() > PATIENCE || self.child.try_wait().unwrap().is_some() {
                let _ = self.child.kill();
                panic!("waited for {what:?}; stderr:\n{}", self.stderr());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Closes the keys and waits for the exit; returns the exit code and stderr.
    fn finish(mut self) -> (Option<i32>, String) {
        drop(self.keys.take());
        let Some(status) = common::wait_within(&mut self.child, PATIENCE) else {
            panic!("the run did not end; stderr:\n{}", self.stderr());
        };
        // Let the reader take the last bytes.
        std::thread::sleep(Duration::from_millis(100));
        (status.code(), self.stderr())
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The metrics CSV as (header, rows of cells); an incomplete last line is left out.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let complete = match text.rfind('\n') {
        Some(end) => &text[..=end],
        None => "",
    };
    let mut lines = complete.lines();
    let header: Vec<String> = lines
        .next()
        .map(|l| l.split(',').map(String::from).collect())
        .unwrap_or_default();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// Column `name` of `row`.
fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}: {header:?}"));
    &row[k]
}

fn number(header: &[String], row: &[String], name: &str) -> f64 {
    cell(header, row, name)
        .parse()
        .unwrap_or_else(|e| panic!("{name}: {e}: {row:?}"))
}

/// Waits until the last CSV row satisfies `done`; returns that row.
fn wait_for_row(
    run: &mut Run,
    path: &Path,
    what: &str,
    done: impl Fn(&[String], &[String]) -> bool,
) -> (Vec<String>, Vec<String>) {
    run.wait_until(what, |_| {
        let (header, rows) = csv(path);
        let last = rows.last()?;
        done(&header, last).then(|| (header.clone(), last.clone()))
    })
}

/// The step number after `prefix` in `text`.
fn step_after(text: &str, prefix: &str) -> u64 {
    let at = text
        .find(prefix)
        .unwrap_or_else(|| panic!("no {prefix:?} in {text}"))
        + prefix.len();
    text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

/// `rerun rrd <args> FILE`: (success, stdout + stderr).
fn rrd(args: &[&str], file: &Path) -> (bool, String) {
    let mut all = vec!["rrd"];
    all.extend_from_slice(args);
    common::rerun(&all, file)
}

fn assert_verifies(file: &Path) {
    let (ok, text) = rrd(&["verify"], file);
    assert!(
        ok && text.contains("verified without error"),
        "rerun rrd verify failed:\n{text}"
    );
}

/// The full table of one entity.
fn entity(file: &Path, path: &str) -> String {
    let (ok, text) = rrd(&["print", "-vvv", "--entity", path], file);
    assert!(ok, "rerun rrd print failed:\n{text}");
    text
}

fn in_contact(h: &[String], r: &[String]) -> bool {
    cell(h, r, "n_contacts") == "1" && number(h, r, "min_surface_gap_m") < 0.0
}

/// A temporary directory with the metrics CSV and recording paths of a run.
fn recording_paths() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("m.csv");
    let rec = dir.path().join("run.rrd");
    (dir, metrics, rec)
}

/// The two-particle scene, recorded to `rec` with its metrics in `metrics`.
fn start_recorded_pair(metrics: &Path, rec: &Path) -> Run {
    Run::start(&[
        "--preset",
        PAIR,
        "--save",
        rec.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
    ])
}

#[test]
fn pause_stops_the_steps_and_resume_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("m.csv");
    let mut run = Run::start(&[
        "--preset",
        PAIR,
        "--headless",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    run.wait_for("controls: keys: space/p pause");
    wait_for_row(&mut run, &metrics, "a few rows", |_, r| {
        r[1].parse::<u64>().unwrap() > 20_000
    });

    run.keys(b"p");
    let paused_at = step_after(&run.wait_for("paused at step "), "paused at step ");
    std::thread::sleep(Duration::from_millis(300));
    let before = std::fs::read_to_string(&metrics).unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    let after = std::fs::read_to_string(&metrics).unwrap();
    assert_eq!(
        before, after,
        "a CSV row every ~4000 steps, none in a second of pause"
    );
    let (h, rows) = csv(&metrics);
    assert!(number(&h, rows.last().unwrap(), "step") as u64 <= paused_at);

    // Still responsive while paused: the status shows the same step.
    run.keys(b"?");
    let status = run.wait_for("now: step ");
    assert_eq!(step_after(&status, "now: step "), paused_at, "{status}");
    assert!(
        status.lines().next().unwrap().contains("paused"),
        "{status}"
    );

    run.keys(b" ");
    let resumed = run.wait_for("resumed at step ");
    assert_eq!(step_after(&resumed, "resumed at step "), paused_at);
    wait_for_row(&mut run, &metrics, "steps after the pause", |h, r| {
        number(h, r, "step") as u64 > paused_at + 10_000
    });

    run.keys(b"q");
    let (code, err) = run.finish();
    assert_eq!(code, Some(130), "{err}");
    assert!(
        err.contains("quit at step ") && err.contains("stopped by the quit key"),
        "{err}"
    );
    // The CSV is complete: every line has every column.
    let text = std::fs::read_to_string(&metrics).unwrap();
    assert!(text.ends_with('\n'));
    let columns = h.len();
    assert!(
        text.lines().all(|l| l.split(',').count() == columns),
        "{text}"
    );
}

#[test]
fn edl_on_opens_the_contact_and_the_recording_shows_it() {
    let (_dir, metrics, rec) = recording_paths();
    let mut run = start_recorded_pair(&metrics, &rec);
    wait_for_row(&mut run, &metrics, "the pair in contact", in_contact);

    run.keys(b"e");
    run.wait_for("controls: surface_charge_mC_per_m2 = 25 mC/m^2 (was 0)");
    // At 25 mC/m^2 the double layer holds the pair about 6 nm apart.
    let (h, row) = wait_for_row(&mut run, &metrics, "the contact open", |h, r| {
        cell(h, r, "n_contacts") == "0" && number(h, r, "min_surface_gap_m") > 5.5e-9
    });
    let gap_nm = number(&h, &row, "min_surface_gap_m") * 1e9;
    assert!(gap_nm < 7.0, "gap {gap_nm} nm");
    assert_eq!(number(&h, &row, "surface_charge_mC_per_m2"), 25.0);
    std::thread::sleep(Duration::from_millis(200));

    run.keys(b"q");
    let (code, err) = run.finish();
    assert_eq!(code, Some(130), "{err}");

    assert_verifies(&rec);
    let events = entity(&rec, "/events");
    assert!(
        events.contains("live control: surface_charge_mC_per_m2 = 25 mC/m^2 (was 0)"),
        "{events}"
    );
    assert!(
        events.contains("the EDL opened contacts: 1 -> 0"),
        "{events}"
    );
    assert!(events.contains("live control: quit"), "{events}");
    let sigma = entity(&rec, "/controls/surface_charge_mC_per_m2");
    assert!(
        sigma.contains("[0.0]") && sigma.contains("[25.0]"),
        "{sigma}"
    );
    let (_, listing) = rrd(&["print"], &rec);
    for series in [
        "/controls/debye_length_nm",
        "/controls/field_on",
        "/controls/paused",
        "/controls/frame_interval_s",
    ] {
        assert!(listing.contains(series), "{series} missing:\n{listing}");
    }
}

#[test]
fn refused_values_leave_the_run_going_and_the_csv_follows_every_change() {
    let (_dir, metrics, rec) = recording_paths();
    let mut run = start_recorded_pair(&metrics, &rec);
    run.wait_for("controls: keys:");

    run.keys(b"s2000\n");
    run.wait_for(
        "controls: refused: key 'surface_charge_mC_per_m2' = 2000: expected a number with 0 <= value <= 1000 mC/m^2 \
         (the run goes on)",
    );
    run.keys(b"sabc\n");
    run.wait_for("refused: key 'surface_charge_mC_per_m2' = \"abc\": expected a number");
    let (h, rows) = csv(&metrics);
    let step_at_refusal = number(&h, rows.last().unwrap(), "step");
    let (h, row) = wait_for_row(&mut run, &metrics, "the run going on", |h, r| {
        number(h, r, "step") > step_at_refusal + 10_000.0
    });
    assert_eq!(
        number(&h, &row, "surface_charge_mC_per_m2"),
        0.0,
        "nothing changed"
    );

    run.keys(b"s12.5\n+df]");
    run.wait_for("controls: surface_charge_mC_per_m2 = 12.5 mC/m^2 (was 0)");
    run.wait_for("controls: surface_charge_mC_per_m2 = 17.6777 mC/m^2 (was 12.5)");
    run.wait_for("controls: debye_length_nm = 2.12132 nm (was 3)");
    run.wait_for("controls: field_on = false (was true)");
    run.wait_for("controls: a frame every 1e-5 s of simulated time (was 2e-5 s)");
    let (h, row) = wait_for_row(&mut run, &metrics, "the CSV showing the changes", |h, r| {
        cell(h, r, "field_on") == "false"
    });
    assert_eq!(number(&h, &row, "surface_charge_mC_per_m2"), 17.6777);
    assert!((number(&h, &row, "debye_length_m") - 2.12132e-9).abs() < 1e-18);

    // Ctrl-C as a byte quits like SIGINT.
    run.keys(b"\x03");
    let (code, err) = run.finish();
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("stopped by signal 2"), "{err}");

    assert_verifies(&rec);
    let events = entity(&rec, "/events");
    assert!(
        events.contains("live control refused: key 'surface_charge_mC_per_m2' = 2000"),
        "{events}"
    );
    assert!(events.contains("WARN"), "a refusal is a warning: {events}");
    assert!(
        events.contains("live control: debye_length_nm = 2.12132 nm (was 3)"),
        "{events}"
    );
    let debye = entity(&rec, "/controls/debye_length_nm");
    assert!(
        debye.contains("[3.0]") && debye.contains("[2.12132]"),
        "{debye}"
    );
    let field = entity(&rec, "/controls/field_on");
    assert!(
        field.contains("[1.0]") && field.contains("[0.0]"),
        "{field}"
    );
    let sigma = entity(&rec, "/controls/surface_charge_mC_per_m2");
    assert!(
        sigma.contains("[12.5]") && sigma.contains("[17.6777]") && !sigma.contains("[2000.0]"),
        "{sigma}"
    );
    let frames = entity(&rec, "/controls/frame_interval_s");
    assert!(
        frames.contains("[0.00002]") && frames.contains("[0.00001]"),
        "{frames}"
    );
}

#[test]
fn a_snapshot_writes_a_loadable_checkpoint_and_a_static_entity() {
    let (dir, metrics, rec) = recording_paths();
    let mut run = start_recorded_pair(&metrics, &rec);
    wait_for_row(&mut run, &metrics, "the pair in contact", in_contact);

    run.keys(b"c");
    let line = run.wait_for("controls: snapshot at step ");
    let step = step_after(&line, "snapshot at step ");
    let checkpoint = dir.path().join(format!("run-snapshot-step{step}.toml"));
    assert!(
        line.lines()
            .next()
            .unwrap()
            .ends_with(&format!("checkpoint {}", checkpoint.display())),
        "{line}"
    );
    run.keys(b"q");
    let (code, err) = run.finish();
    assert_eq!(code, Some(130), "{err}");

    let text = std::fs::read_to_string(&checkpoint).unwrap();
    assert!(
        text.contains(&format!("# taken at step {step}, t = ")),
        "{text}"
    );
    assert!(
        text.contains("1 contacts overlapping by up to"),
        "the contact is opened to touching: {text}"
    );
    assert!(
        text.contains("case = \"06-C05\"") && text.contains("[initial]\npositions_dp = ["),
        "{text}"
    );
    let loaded = binary()
        .args([
            "--preset",
            checkpoint.to_str().unwrap(),
            "--headless",
            "--steps",
            "20",
            "-q",
            "--no-controls",
        ])
        .output()
        .unwrap();
    assert!(
        loaded.status.success(),
        "the checkpoint loads: {}",
        String::from_utf8_lossy(&loaded.stderr)
    );

    assert_verifies(&rec);
    let snapshot = entity(&rec, &format!("/snapshots/step_{step}"));
    assert!(snapshot.contains("Points3D:positions"), "{snapshot}");
    let events = entity(&rec, "/events");
    assert!(
        events.contains("snapshot; checkpoint written to"),
        "{events}"
    );
}

#[test]
fn without_a_terminal_the_controls_are_off_and_nothing_changes() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rrd");
    let mut child = binary()
        .args([
            "--preset",
            PAIR,
            "--steps",
            "3000",
            "--save",
            rec.to_str().unwrap(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Keys on a pipe that is not a terminal are not read.
    child.stdin.take().unwrap().write_all(b"pq\x03").unwrap();
    let output = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{err}");
    assert!(!err.contains("controls:"), "{err}");
    assert!(err.contains("completed: 3000 steps"), "{err}");
    assert_verifies(&rec);
    let (_, listing) = rrd(&["print"], &rec);
    assert!(!listing.contains("- /controls/"), "{listing}");
    assert!(listing.contains("/world/particles/cores"), "{listing}");
}

#[test]
fn a_missing_controls_file_is_bad_input() {
    let output = binary()
        .args([
            "--controls-from",
            "/nonexistent/keys",
            "--headless",
            "--steps",
            "2",
        ])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&output.stderr).trim_end(),
        "error: /nonexistent/keys: --controls-from: no such file or FIFO"
    );
}

#[cfg(target_os = "linux")]
mod terminal {
    //! The binary on a pseudo-terminal, as a presenter runs it.

    use super::*;
    use libc::c_char;
    use std::ffi::CStr;
    use std::fs::{File, OpenOptions};
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::OpenOptionsExt;

    /// Opening the pty must not make it the test's controlling terminal.
    const O_NOCTTY: i32 = libc::O_NOCTTY;

    /// A pseudo-terminal: the master side the test types into and reads from, and the slave
    /// side that becomes the binary's standard input and error.
    struct Pty {
        master: File,
        slave: File,
        slave_path: PathBuf,
        output: Arc<Mutex<Vec<u8>>>,
    }

    impl Pty {
        fn open() -> Pty {
            let master = OpenOptions::new()
                .read(true)
                .write(true)
                .custom_flags(O_NOCTTY)
                .open("/dev/ptmx")
                .unwrap();
            let fd = master.as_raw_fd();
            // SAFETY: `fd` is an open pty master; `buf` outlives the call and its length is passed.
            let mut buf = [0 as c_char; 128];
            let name = unsafe {
                assert_eq!(libc::unlockpt(fd), 0, "unlockpt");
                assert_eq!(
                    libc::ptsname_r(fd, buf.as_mut_ptr(), buf.len()),
                    0,
                    "ptsname_r"
                );
                CStr::from_ptr(buf.as_ptr()).to_str().unwrap().to_owned()
            };
            let slave_path = PathBuf::from(name);
            let slave = OpenOptions::new()
                .read(true)
                .write(true)
                .custom_flags(O_NOCTTY)
                .open(&slave_path)
                .unwrap();
            let output = Arc::new(Mutex::new(Vec::new()));
            let mut reader = master.try_clone().unwrap();
            let sink = Arc::clone(&output);
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                // Ends with EIO once no one holds the slave side.
                while let Ok(n) = reader.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    sink.lock().unwrap().extend_from_slice(&buf[..n]);
                }
            });
            Pty {
                master,
                slave,
                slave_path,
                output,
            }
        }

        fn output(&self) -> String {
            String::from_utf8_lossy(&self.output.lock().unwrap()).into_owned()
        }

        fn wait_for(&self, needle: &str) -> String {
            let start = Instant::now();
            loop {
                let out = self.output();
                if out.contains(needle) {
                    return out;
                }
                assert!(
                    start.elapsed() < PATIENCE,
                    "waited for {needle:?}; terminal:\n{out}"
                );
                std::thread::sleep(Duration::from_millis(20));
            }
        }

        fn type_keys(&mut self, bytes: &[u8]) {
            self.master.write_all(bytes).unwrap();
            self.master.flush().unwrap();
        }

        /// Whether the terminal is in canonical mode with echo (`stty -a`).
        fn is_cooked(&self) -> bool {
            let out = Command::new("stty")
                .arg("-F")
                .arg(&self.slave_path)
                .arg("-a")
                .output()
                .expect("stty runs");
            let text = String::from_utf8_lossy(&out.stdout).into_owned();
            let words: Vec<&str> = text.split_whitespace().collect();
            let on = |flag: &str| words.contains(&flag);
            let off = |flag: &str| words.contains(&format!("-{flag}").as_str());
            assert!(
                (on("icanon") || off("icanon")) && (on("echo") || off("echo")),
                "{text}"
            );
            on("icanon") && on("echo") && on("opost")
        }

        fn spawn(&self, args: &[&str]) -> Child {
            binary()
                .args(args)
                .stdin(self.slave.try_clone().unwrap())
                .stdout(Stdio::null())
                .stderr(self.slave.try_clone().unwrap())
                .spawn()
                .unwrap()
        }
    }

    fn wait(child: &mut Child) -> Option<i32> {
        let Some(status) = common::wait_within(child, PATIENCE) else {
            panic!("the run did not end");
        };
        status.code()
    }

    #[test]
    fn the_terminal_is_raw_during_the_run_and_restored_after_quit_ctrl_c_and_a_blow_up() {
        // Quit key.
        let mut pty = Pty::open();
        assert!(pty.is_cooked(), "a new pty starts cooked");
        let mut child = pty.spawn(&["--preset", PAIR, "--headless"]);
        pty.wait_for("controls: keys: space/p pause");
        assert!(!pty.is_cooked(), "raw mode during the run");
        pty.type_keys(b"p?");
        let out = pty.wait_for("now: step ");
        // Every line starts at the left edge and ends with CR LF: nothing staircases in raw mode.
        assert!(out.contains("\r\n\r\x1b[Kcontrols: now: step "), "{out:?}");
        // Typing echoes on the last line, and the value is applied on Enter.
        pty.type_keys(b"s3");
        pty.wait_for("sigma (mC/m^2) = 3");
        pty.type_keys(b"0\r");
        pty.wait_for("controls: surface_charge_mC_per_m2 = 30 mC/m^2 (was 0)");
        pty.type_keys(b"q");
        assert_eq!(wait(&mut child), Some(130), "{}", pty.output());
        assert!(pty.is_cooked(), "restored after quit");
        let out = pty.wait_for("stopped by the quit key");
        assert!(
            !out.contains("simulated, eta"),
            "no progress bar with the controls on: {out:?}"
        );

        // Standard error captured: no presenter, the terminal is left alone.
        let pty = Pty::open();
        let output = binary()
            .args(["--preset", PAIR, "--headless", "--steps", "200000"])
            .stdin(pty.slave.try_clone().unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(0), "{err}");
        assert!(!err.contains("controls:"), "{err}");
        assert!(pty.is_cooked());

        // Ctrl-C (no SIGINT in raw mode: the byte 0x03).
        let mut pty = Pty::open();
        let mut child = pty.spawn(&["--preset", PAIR, "--headless"]);
        pty.wait_for("controls: keys:");
        assert!(!pty.is_cooked());
        pty.type_keys(b"\x03");
        assert_eq!(wait(&mut child), Some(130), "{}", pty.output());
        assert!(pty.is_cooked(), "restored after Ctrl-C");
        pty.wait_for("stopped by signal 2");

        // A numerical blow-up (the case of tests/cli.rs): exit code 3, terminal restored.
        let pty = Pty::open();
        let mut args = common::BLOW_UP_SCENE.to_vec();
        args.push("--headless");
        let mut child = pty.spawn(&args);
        assert_eq!(wait(&mut child), Some(3), "{}", pty.output());
        assert!(pty.is_cooked(), "restored after a blow-up");
        pty.wait_for("error: numerical blow-up");
    }
}
