//! A tiny subset of `bench stress` (the suite behind docs/robustness.md), run as CI runs it:
//! particles exactly on the periodic boundary and box-spanning chains complete, a volume fraction
//! above the placement limit is refused with the outputs' sentinel bytes kept, and the report
//! says so row by row.

use std::process::Command;

#[test]
fn a_subset_of_the_stress_rows_runs_clean_and_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("robustness.md");
    std::fs::write(&report, "an older report").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args([
            "bench",
            "stress",
            "--only",
            "boundary-auto,spanning-chains-langevin,volume-fraction-0.40",
            "--row-timeout",
            "300",
            "--out",
        ])
        .arg(&report)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(
        text.contains("3 rows: 2 completed, 0 guard stops, 1 refused, 0 violations."),
        "{text}"
    );
    let row = |name: &str| {
        text.lines()
            .find(|l| l.starts_with(&format!("| `{name}` |")))
            .unwrap_or_else(|| panic!("no row {name}: {text}"))
            .to_string()
    };
    for name in ["boundary-auto", "spanning-chains-langevin"] {
        let line = row(name);
        assert!(line.contains("| completed |"), "{line}");
        assert!(line.contains("| yes | yes |"), "{line}");
    }
    let refused = row("volume-fraction-0.40");
    assert!(refused.contains("| refused |"), "{refused}");
    assert!(refused.contains("places at most 0.35"), "{refused}");
    assert!(refused.contains("| yes | yes |"), "{refused}");

    // An unknown row name is bad input, and the old report is not touched by it.
    std::fs::write(&report, "an older report").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(["bench", "stress", "--only", "no-such-row", "--out"])
        .arg(&report)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&report).unwrap(), "an older report");
}

/// `bench stress` stopped by SIGTERM (or SIGINT, SIGHUP) stops the row's run before it exits
/// with 128 + the signal (no run is left going), and leaves the report it had not finished
/// alone.
#[test]
fn a_stopped_stress_suite_stops_its_running_row() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("robustness.md");
    std::fs::write(&report, "an older report").unwrap();
    let suite = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(["bench", "stress", "--only", "n-100000", "--out"])
        .arg(&report)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let children = format!("/proc/{0}/task/{0}/children", suite.id());
    let start = std::time::Instant::now();
    let row = loop {
        let listed = std::fs::read_to_string(&children).unwrap_or_default();
        if let Some(pid) = listed.split_whitespace().next() {
            break pid.to_string();
        }
        assert!(start.elapsed().as_secs() < 60, "no row started");
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    unsafe { libc::kill(suite.id() as i32, libc::SIGTERM) };
    let out = suite.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(err.contains("stopped by signal 15"), "{err}");
    assert!(
        !std::path::Path::new(&format!("/proc/{row}")).exists(),
        "the row's run {row} outlived the suite"
    );
    assert_eq!(std::fs::read_to_string(&report).unwrap(), "an older report");
}
