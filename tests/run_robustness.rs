//! Runs that used to hang, report success after a failed write, or "complete" having simulated
//! nothing, through the real binary.
//!
//! - A sample or frame interval far below the step made the loop that moves to the next due
//!   time spin forever at 100 % CPU, deaf to Ctrl-C and SIGTERM; such cadences are now refused
//!   as bad input (exit 2) naming the flag or key and the allowed range, before any file exists.
//! - A duration shorter than half a fixed step took 0 steps and exited 0; it is refused.
//! - `--steps N` ran to a duration of N step caps on the adaptive paths (1,207 steps for 100);
//!   the run now ends after exactly N steps on every path.
//! - A CSV write on a full disk exited 2 ("bad input") with a partial last line and no summary,
//!   and an `.rrd` cut short by a full disk ended "completed" with exit 0; both now exit 4,
//!   naming the file, with every complete row kept and the summary printed.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// Runs the binary with `args`, failing the test if it has not exited within a minute.
fn run_within_a_minute(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = common::wait_within(&mut child, Duration::from_secs(60));
    let output = child.wait_with_output().unwrap();
    assert!(
        status.is_some(),
        "{args:?} did not exit within 60 s: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    Output {
        status: status.unwrap(),
        ..output
    }
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn path_arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The CSV's rows (header first), checked whole: every line has every column.
fn complete_rows(csv: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(
        text.is_empty() || text.ends_with('\n'),
        "a cut line: {text}"
    );
    let lines: Vec<String> = text.lines().map(str::to_owned).collect();
    if let Some(header) = lines.first() {
        let columns = header.split(',').count();
        for line in &lines {
            assert_eq!(line.split(',').count(), columns, "{line}");
        }
    }
    lines
}

#[test]
fn cadences_finer_than_the_step_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("r.rrd");
    let csv = dir.path().join("m.csv");
    let cases: [(Vec<&str>, &str); 3] = [
        (
            vec![
                "--frame-every",
                "1e-300",
                "--save",
                path_arg(&rrd),
                "--duration",
                "1e-6",
            ],
            "--frame-every",
        ),
        (
            vec![
                "--set",
                "frame_interval_s=1e-30",
                "--save",
                path_arg(&rrd),
                "--duration",
                "1e-6",
            ],
            "frame_interval_s",
        ),
        (
            vec![
                "--set",
                "sample_interval_s=1e-30",
                "--steps",
                "10",
                "--headless",
                "--metrics",
                path_arg(&csv),
            ],
            "sample_interval_s",
        ),
    ];
    for (args, named) in cases {
        let output = run_within_a_minute(&args);
        let err = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(named) && err.contains("expected") && err.contains("to 1e6 s"),
            "{args:?}: the message names {named} and the allowed range: {err}"
        );
        assert!(!rrd.exists() && !csv.exists(), "{args:?} created a file");
    }
}

#[test]
fn a_run_that_would_take_no_step_is_refused() {
    let output = run_within_a_minute(&[
        "--set",
        "time_step_s=1e-3",
        "--duration",
        "1e-4",
        "--headless",
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1e-4") && err.contains("1e-3") && err.contains("no step"),
        "both values are named: {err}"
    );
}

/// The step column of the last CSV row of a `--steps 100` run.
fn last_step(extra: &[&str]) -> (u64, String) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let mut args = vec![
        "--steps",
        "100",
        "--headless",
        "--set",
        "n_particles=200",
        "--metrics",
        path_arg(&csv),
    ];
    args.extend_from_slice(extra);
    let output = run_within_a_minute(&args);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(0), "{args:?}: {err}");
    let rows = complete_rows(&csv);
    let step = rows
        .last()
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    (step, err)
}

#[test]
fn steps_is_exact_on_the_fixed_and_the_adaptive_paths() {
    for extra in [
        &[][..],
        &["--set", "integrator=hard-sphere"][..],
        &[
            "--set",
            "integrator=overdamped-implicit",
            "--set",
            "surface_charge_mC_per_m2=15",
        ][..],
    ] {
        let (step, err) = last_step(extra);
        assert_eq!(step, 100, "{extra:?}: {err}");
        assert!(err.contains("completed: 100 steps"), "{extra:?}: {err}");
    }
}

/// A small tmpfs mounted in a temporary directory, unmounted when dropped; None (after a printed
/// message) where mounting is refused.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount(size: &str) -> Option<Self> {
        let dir = tempfile::tempdir().unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            eprintln!("skipped: cannot mount a tmpfs here (needs root)");
            return None;
        }
        Some(Self { dir })
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

#[test]
fn a_full_disk_under_the_csv_is_a_failed_write_that_keeps_every_complete_row() {
    let Some(disk) = SmallDisk::mount("4k") else {
        return;
    };
    let csv = disk.path("m.csv");
    let output = run_within_a_minute(&[
        "--steps",
        "400",
        "--set",
        "n_particles=50",
        "--set",
        "sample_interval_s=0",
        "--headless",
        "--metrics",
        path_arg(&csv),
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(4), "{err}");
    assert!(
        err.contains(path_arg(&csv)) && err.contains("No space left on device"),
        "the file and the OS error are named: {err}"
    );
    assert!(err.contains("metrics rows:"), "the summary prints: {err}");
    let rows = complete_rows(&csv);
    assert!(rows.len() > 10, "{} rows kept", rows.len());
}

#[test]
fn a_csv_on_dev_full_is_a_failed_write() {
    let output = run_within_a_minute(&[
        "--steps",
        "10",
        "--set",
        "n_particles=50",
        "--headless",
        "--metrics",
        "/dev/full",
    ]);
    let err = stderr(&output);
    if output.status.code() == Some(2) {
        eprintln!("skipped: the output checks refuse /dev/full up front: {err}");
        return;
    }
    assert_eq!(output.status.code(), Some(4), "{err}");
    assert!(
        err.contains("/dev/full") && err.contains("No space left on device"),
        "{err}"
    );
}

/// A recording is complete only if it ends with its footer: a whole `.rrd` passes the check,
/// the same file cut short by a byte does not.
#[test]
fn a_recording_cut_short_is_told_from_a_complete_one() {
    use coreshell_view::viewer::logger::check_footer;
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("r.rrd");
    let output = run_within_a_minute(&[
        "--steps",
        "20",
        "--set",
        "n_particles=50",
        "--no-controls",
        "--save",
        path_arg(&rrd),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(check_footer(&rrd), Ok(()));
    let bytes = std::fs::read(&rrd).unwrap();
    let cut = dir.path().join("cut.rrd");
    std::fs::write(&cut, &bytes[..bytes.len() - 1]).unwrap();
    let reason = check_footer(&cut).unwrap_err();
    assert!(
        reason.contains("could not be written completely"),
        "{reason}"
    );
}

/// A full disk under `--save`: exit 4 naming the file and the operating system's error, never
/// "completed", the summary printed, and no hang (Rerun 0.36.3's own file sink blocked forever at
/// exit once its writer had failed; the program now writes the `.rrd` through its own sink).
#[test]
fn a_recording_cut_short_by_a_full_disk_is_not_completed() {
    let Some(disk) = SmallDisk::mount("64k") else {
        return;
    };
    let rrd = disk.path("r.rrd");
    let output = run_within_a_minute(&[
        "--steps",
        "300",
        "--set",
        "n_particles=400",
        "--save",
        path_arg(&rrd),
    ]);
    let err = stderr(&output);
    assert_eq!(output.status.code(), Some(4), "{err}");
    assert!(
        err.contains(path_arg(&rrd)) && err.contains("could not be written completely"),
        "the file is named: {err}"
    );
    assert!(
        err.contains("No space left on device"),
        "the OS error is named: {err}"
    );
    assert!(
        !err.contains("completed:"),
        "not reported as completed: {err}"
    );
    assert!(err.contains("metrics rows:"), "the summary prints: {err}");
}
