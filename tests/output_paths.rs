//! A refused run never destroys a file: every output is checked before anything is created.
//!
//! The cases: an output that cannot be written (`--metrics /proc/m.csv`) leaves an existing
//! `--save` file byte for byte; an output equal to another output or to an input (`--metrics
//! r.rrd --save r.rrd`, `--metrics` over the preset file) is refused; a parent path that is a
//! regular file is named as such; an existing `--save` or `--metrics` file is refused without
//! `--force`, and with it is replaced only by a run that ends whole.

mod common;

use common::BLOW_UP_SCENE;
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
    // Distinct paths still run (the existing r.rrd replaced with --force), and the preset is
    // read, not written.
    let o = run_in(
        dir.path(),
        &[
            "--preset",
            "./mypreset.toml",
            "--metrics",
            "m.csv",
            "--save",
            "r.rrd",
            "--force",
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

/// `--save`, `--metrics` and `--checkpoint` onto a file that exists: refused without `--force`
/// (exit 2, one line naming the flag and the file, the directory as it was); an empty file holds
/// nothing and is written.
#[test]
fn an_existing_output_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["r.rrd", "m.csv", "m.ckpt"] {
        std::fs::write(dir.path().join(name), format!("the user's {name}")).unwrap();
    }
    let advice = "name another file, or pass --force to replace it once the run ends (a run that \
                  fails leaves it as it is)";
    assert_refused_untouched(
        dir.path(),
        &["--save", "r.rrd", "--steps", "2"],
        &format!("error: --save r.rrd: exists; {advice}"),
    );
    assert_refused_untouched(
        dir.path(),
        &["--headless", "--metrics", "m.csv", "--steps", "2"],
        &format!("error: --metrics m.csv: exists; {advice}"),
    );
    assert_refused_untouched(
        dir.path(),
        &[
            "--headless",
            "--checkpoint-every",
            "60",
            "--checkpoint",
            "m.ckpt",
            "--steps",
            "2",
        ],
        "error: --checkpoint m.ckpt: exists; continue that run with --resume, name another file \
         with --checkpoint, or pass --force to replace it at the first checkpoint",
    );
    std::fs::write(dir.path().join("empty.csv"), "").unwrap();
    let o = run_in(
        dir.path(),
        &["--headless", "--metrics", "empty.csv", "--steps", "2", "-q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("empty.csv")).unwrap();
    assert!(csv.starts_with("time_s,"), "{csv}");
}

/// The files whose names begin with `prefix` in `dir`.
fn named(dir: &Path, prefix: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect();
    v.sort();
    v
}

/// With `--force` a run that ends whole replaces the old files, and leaves nothing beside them;
/// a run stopped by the stability guard (exit 3) leaves them byte-identical and its own output in
/// `NAME.partial-PID`, which it names.
#[test]
fn with_force_only_a_run_that_ends_whole_replaces_the_old_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("r.rrd"), "the user's recording").unwrap();
    std::fs::write(dir.path().join("m.csv"), "the user's table").unwrap();
    let o = run_in(
        dir.path(),
        &[
            "--save",
            "r.rrd",
            "--metrics",
            "m.csv",
            "--force",
            "--steps",
            "3",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).unwrap();
    assert!(
        csv.starts_with("time_s,") && csv.lines().count() > 1,
        "{csv}"
    );
    let rrd = std::fs::read(dir.path().join("r.rrd")).unwrap();
    assert!(
        rrd.len() > 1000 && rrd.starts_with(b"RRF"),
        "not a recording"
    );
    assert_eq!(named(dir.path(), "m.csv."), Vec::<String>::new());
    assert_eq!(named(dir.path(), "r.rrd."), Vec::<String>::new());

    std::fs::write(dir.path().join("m.csv"), "the user's table").unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut args: Vec<String> = BLOW_UP_SCENE
        .iter()
        .map(|a| {
            a.replace(
                "tests/presets",
                &root.join("tests/presets").display().to_string(),
            )
        })
        .collect();
    args.extend(["--headless", "--metrics", "m.csv", "--force", "-q"].map(String::from));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run_in(dir.path(), &args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("m.csv")).unwrap(),
        "the user's table"
    );
    let partial = named(dir.path(), "m.csv.partial-");
    assert_eq!(partial.len(), 1, "{partial:?}");
    assert!(err.contains(&partial[0]) && err.contains("kept"), "{err}");
    let rows = std::fs::read_to_string(dir.path().join(&partial[0])).unwrap();
    assert!(
        rows.starts_with("time_s,") && rows.lines().count() > 1,
        "{rows}"
    );
}

/// A `--force` run killed by SIGKILL leaves the old file byte-identical: the new one was only
/// ever written beside it.
#[test]
fn with_force_a_killed_run_leaves_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.csv"), "the user's table").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .current_dir(dir.path())
        .args([
            "--headless",
            "--no-controls",
            "-q",
            "--metrics",
            "m.csv",
            "--force",
            "--steps",
            "100000000",
            "--set",
            "n_particles=40",
            "--set",
            "sample_interval_s=1e-7",
        ])
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let rows = || {
        named(dir.path(), "m.csv.partial-")
            .first()
            .and_then(|p| std::fs::read_to_string(dir.path().join(p)).ok())
            .map_or(0, |t| t.lines().count())
    };
    while rows() < 3 {
        assert!(start.elapsed().as_secs() < 120, "no rows");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("m.csv")).unwrap(),
        "the user's table"
    );
}
