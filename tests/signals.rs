//! SIGHUP, SIGINT and SIGTERM during a run: the simulation stops, the logger flushes and drops
//! the stream so the `.rrd` has its footer (verified by the real Rerun CLI), the CSV is complete,
//! the summary prints, and the exit code is 129, 130 or 143.
//!
//! SIGHUP (the terminal or the SSH session closed) used to kill the run at once: exit 129 with
//! no summary and an `.rrd` without its footer.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn interrupted_run(signal: &str, expected_code: i32, signal_number: u32) {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("run.rrd");
    let csv = dir.path().join("run.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args([
            "--preset",
            "chain-formation",
            "--set",
            "n_particles=200",
            "--set",
            "sample_interval_s=1e-7",
            // Far longer than the test waits (the preset's 4e-4 s takes 0.4 s on some machines,
            // so a signal sent 0.5 s after the first rows could arrive after a clean exit).
            "--duration",
            "1",
            "--no-controls",
        ])
        .arg("--save")
        .arg(&rrd)
        .arg("--metrics")
        .arg(&csv)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (rows are being written), then signal it.
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 5 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    // The run would last many minutes: one that ignores the signal is killed and fails here.
    let patience = Duration::from_secs(60).saturating_sub(start.elapsed());
    let Some(status) = common::wait_within(&mut child, patience) else {
        panic!("the run did not stop within 60 s of {signal}");
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(expected_code), "{err}");
    assert!(
        err.contains(&format!("stopped by signal {signal_number}: ")),
        "the summary prints: {err}"
    );

    let (ok, text) = common::rerun(&["rrd", "verify"], &rrd);
    assert!(ok, "the recording must verify with its footer: {text}");
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(table.ends_with('\n'), "the last row is complete");
    let columns = table.lines().next().unwrap().split(',').count();
    for line in table.lines() {
        assert_eq!(line.split(',').count(), columns, "{line}");
    }
    let rows = table.lines().count() - 1;
    assert!(rows >= 5, "{rows} rows");
    let last_time = common::last_row_time_s(&table);
    assert!(
        last_time < 0.1,
        "the run was stopped long before its end at 1 s: t = {last_time}"
    );
}

#[test]
fn sigint_leaves_a_verified_recording_and_a_complete_csv() {
    interrupted_run("-INT", 130, 2);
}

#[test]
fn sigterm_leaves_a_verified_recording_and_a_complete_csv() {
    interrupted_run("-TERM", 143, 15);
}

#[test]
fn sighup_finalises_like_sigterm() {
    interrupted_run("-HUP", 129, 1);
}
