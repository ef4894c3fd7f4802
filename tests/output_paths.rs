//! A refused run never destroys a file: every output is checked before anything is created.
//!
//! These broke before: `--save good.rrd --metrics /proc/m.csv` exited 2 after the logger had
//! already truncated `good.rrd` (2.71 MB to 164 KB); `--metrics r.rrd --save r.rrd` wrote CSV into
//! the recording and exited 0; `--preset ./mypreset.toml --metrics mypreset.toml` overwrote the
//! preset; a parent path that is a regular file was reported as a missing directory.

use std::path::Path;
use std::process::{Command, Output};

fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run coreshell-view")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file in `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let bytes = if e.path().is_file() {
                std::fs::read(e.path()).unwrap()
            } else {
                Vec::new()
            };
            (e.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}

/// Runs `args` in `dir` and checks: exit 2, one line on stderr equal to `expected`, and every
/// file in `dir` byte-identical afterwards (none added, none changed).
fn assert_refused_untouched(dir: &Path, args: &[&str], expected: &str) {
    let before = snapshot(dir);
    let o = run_in(dir, args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert_eq!(stderr(&o).trim_end(), expected, "{args:?}");
    assert_eq!(snapshot(dir), before, "{args:?} changed the directory");
}

const PRESET: &str = "format_version = 1\ncase = \"06-C05\"\n\n[parameters]\nn_particles = 20\n";

#[test]
fn an_unwritable_metrics_path_leaves_an_existing_recording_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let good: Vec<u8> = (0..200_000u32).map(|i| (i % 251) as u8).collect();
    std::fs::write(dir.path().join("good.rrd"), &good).unwrap();
    assert_refused_untouched(
        dir.path(),
        &[
            "--save",
            "good.rrd",
            "--metrics",
            "/proc/m.csv",
            "--duration",
            "1e-4",
        ],
        "error: /proc/m.csv: --metrics: cannot create a file in /proc: No such file or directory (os error 2)",
    );
    assert_eq!(std::fs::read(dir.path().join("good.rrd")).unwrap(), good);
}

#[test]
fn a_parent_that_is_a_regular_file_is_reported_as_one() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("plain"), "x").unwrap();
    std::fs::write(dir.path().join("good.rrd"), "recording").unwrap();
    assert_refused_untouched(
        dir.path(),
        &[
            "--save",
            "good.rrd",
            "--metrics",
            "plain/m.csv",
            "--steps",
            "2",
        ],
        "error: plain/m.csv: plain is a regular file, not a directory",
    );
    assert_refused_untouched(
        dir.path(),
        &["--save", "plain/r.rrd", "--steps", "2"],
        "error: plain/r.rrd: plain is a regular file, not a directory",
    );
}

#[test]
fn an_output_equal_to_another_output_or_to_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mypreset.toml"), PRESET).unwrap();
    std::fs::write(dir.path().join("r.rrd"), "recording").unwrap();
    assert_refused_untouched(
        dir.path(),
        &["--metrics", "r.rrd", "--save", "r.rrd", "--steps", "2"],
        "error: --metrics r.rrd: the same file as --save r.rrd; one output would overwrite the \
         other: give each its own path",
    );
    // The same through ./ and an absolute path, and before the file exists.
    let absolute = dir.path().join("new.rrd");
    assert_refused_untouched(
        dir.path(),
        &[
            "--save",
            "./new.rrd",
            "--metrics",
            absolute.to_str().unwrap(),
            "--steps",
            "2",
        ],
        &format!(
            "error: --metrics {}: the same file as --save ./new.rrd; one output would overwrite \
             the other: give each its own path",
            absolute.display()
        ),
    );
    assert_refused_untouched(
        dir.path(),
        &[
            "--preset",
            "./mypreset.toml",
            "--metrics",
            "mypreset.toml",
            "--steps",
            "2",
        ],
        "error: --metrics mypreset.toml: the same file as --preset ./mypreset.toml; the output \
         would overwrite the input: give each its own path",
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("mypreset.toml", dir.path().join("link.csv")).unwrap();
        assert_refused_untouched(
            dir.path(),
            &[
                "--preset",
                "mypreset.toml",
                "--metrics",
                "link.csv",
                "--steps",
                "2",
            ],
            "error: --metrics link.csv: the same file as --preset mypreset.toml; the output \
             would overwrite the input: give each its own path",
        );
    }
    // Distinct paths still run, and the preset is read, not written.
    let o = run_in(
        dir.path(),
        &[
            "--preset",
            "./mypreset.toml",
            "--metrics",
            "m.csv",
            "--save",
            "r.rrd",
            "--steps",
            "2",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("mypreset.toml")).unwrap(),
        PRESET
    );
    assert!(
        std::fs::read_to_string(dir.path().join("m.csv"))
            .unwrap()
            .starts_with("time_s,")
    );
}
