//! Faults from outside the program: a `kill -9` mid-run, and a live viewer that dies mid-run.
//!
//! `kill -9` gives the program no chance to finish anything, so the promise is the CSV's: rows
//! are flushed one by one, so at most the last row (the one being written) is lost or partial
//! and every row before it parses, with every column and finite values. A viewer that goes away
//! (here a gRPC listener that accepts the connection, reads a little and closes it) must not stop
//! the run: it ends with exit 0 after its full duration, with every CSV row.

mod common;

use std::io::Read;
use std::net::TcpListener;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A long run of a small scene writing many rows.
fn long_run_args() -> Vec<&'static str> {
    vec![
        "--preset",
        "chain-formation",
        "--set",
        "n_particles=200",
        "--set",
        "sample_interval_s=1e-7",
        "--quiet",
        "--no-controls",
    ]
}

/// Waits until `csv` has at least `rows` lines, at most 60 s.
fn wait_for_rows(csv: &std::path::Path, rows: usize) {
    let start = Instant::now();
    while std::fs::read_to_string(csv).map_or(0, |t| t.lines().count()) < rows {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Checks that every line of `table` but possibly the last is a complete row of finite numbers
/// (or words, or empty cells); returns the complete rows.
fn complete_rows(table: &str) -> usize {
    let lines: Vec<&str> = table.split_inclusive('\n').collect();
    let columns = lines[0].trim_end().split(',').count();
    let mut complete = 0;
    for (n, line) in lines.iter().enumerate().skip(1) {
        let is_last = n + 1 == lines.len();
        if is_last && !line.ends_with('\n') {
            // The one row being written when the process died may be partial.
            assert!(line.split(',').count() <= columns, "{line}");
            break;
        }
        let cells: Vec<&str> = line.trim_end().split(',').collect();
        assert_eq!(cells.len(), columns, "row {n}: {line}");
        for cell in cells {
            let word = cell.is_empty() || cell == "true" || cell == "false";
            assert!(
                word || cell.parse::<f64>().is_ok_and(f64::is_finite),
                "row {n}: {cell}"
            );
        }
        complete += 1;
    }
    complete
}

#[test]
fn kill_9_mid_run_loses_at_most_the_last_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let mut args = long_run_args();
    args.extend(["--duration", "1", "--headless"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(&args)
        .arg("--metrics")
        .arg(&csv)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_rows(&csv, 20);
    // Count the rows flushed just before the kill: none of them may be lost.
    let before = std::fs::read_to_string(&csv).unwrap();
    let flushed = before.matches('\n').count() - 1;
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(table.starts_with(&before[..before.rfind('\n').unwrap()]));
    let rows = complete_rows(&table);
    assert!(
        rows >= flushed,
        "{rows} complete rows, {flushed} flushed before the kill"
    );
}

#[test]
fn a_viewer_that_dies_mid_run_does_not_stop_the_run() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    // The "viewer": accepts the stream, reads a little of it, then dies (closes everything).
    let viewer = std::thread::spawn(move || {
        let (mut stream, _) = listener.accept().unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut buf = [0u8; 4096];
        let _ = stream.read(&mut buf);
        drop(stream);
        drop(listener);
    });
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let mut args = long_run_args();
    args.extend(["--duration", "2e-5", "--connect", &url]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(&args)
        .arg("--metrics")
        .arg(&csv)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let Some(status) = common::wait_within(&mut child, Duration::from_secs(120)) else {
        panic!("the run did not end within 120 s");
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    viewer.join().unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    let table = std::fs::read_to_string(&csv).unwrap();
    assert!(table.ends_with('\n'), "the last row is complete");
    // 2e-5 s sampled every 1e-7 s: t = 0 and 200 more rows, the last at the full duration.
    assert_eq!(complete_rows(&table), 201, "{err}");
    let last_time = common::last_row_time_s(&table);
    assert!((last_time - 2e-5).abs() < 1e-12, "{last_time}");
}
