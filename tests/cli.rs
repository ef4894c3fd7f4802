//! End-to-end runs of the binary: every shipped preset runs, bad input gives its exact message,
//! exit code 2 and writes nothing, and the metrics CSV has the promised columns.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
}

fn run(args: &[&str]) -> Output {
    binary().args(args).output().expect("run coreshell-view")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_shipped_preset_runs_a_few_steps() {
    let list = run(&["--list-presets"]);
    assert!(list.status.success());
    let text = String::from_utf8(list.stdout).unwrap();
    let names: Vec<&str> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(names.len() >= 38, "{names:?}");
    for must in [
        "05-C05", "20-C05", "10-C10", "40-C10", "20-C20", "120-C20", "40-C40", "210-C40", "06-C05",
        "41-C40", "48-C40", "15-C05", "120-C40",
    ] {
        assert!(names.contains(&must), "missing preset {must}");
    }
    let dir = tempfile::tempdir().unwrap();
    for name in names {
        let csv = dir.path().join(format!("{name}.csv"));
        let o = run(&[
            "--preset",
            name,
            "--headless",
            "--steps",
            "3",
            "-q",
            "--set",
            "n_particles=50",
            "--metrics",
            csv.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let rows = std::fs::read_to_string(&csv).unwrap();
        assert!(rows.lines().count() >= 2, "{name}: {rows}");
    }
}

#[test]
fn list_presets_shows_the_table_2_correction_for_210_c40() {
    let text = String::from_utf8(run(&["--list-presets"]).stdout).unwrap();
    let line = text.lines().find(|l| l.starts_with("210-C40")).unwrap();
    let cols: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(&cols[1..4], &["21.00", "4.00", "0.810"], "{line}");
}

#[test]
fn metrics_csv_has_the_promised_columns_and_finite_values() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let o = run(&[
        "--preset",
        "06-C05",
        "--headless",
        "--steps",
        "200",
        "--set",
        "sample_interval_s=2e-8",
        "--metrics",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    for col in [
        "time_s",
        "step",
        "singlet_ratio",
        "coordination_number",
        "largest_fragment_ratio",
        "min_surface_gap_m",
        "n_chains",
        "wall_s",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "missing column {col}: {header}"
        );
    }
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows.len() >= 4, "{text}");
    for r in rows {
        for cell in r.split(',') {
            assert!(!cell.contains("NaN") && !cell.contains("inf"), "{r}");
        }
    }
    // The summary reports steps, steps/s and the stage times.
    let err = stderr(&o);
    for word in [
        "200 steps",
        "steps/s",
        "neighbours",
        "forces",
        "integrate",
        "analysis",
    ] {
        assert!(err.contains(word), "summary lacks {word}: {err}");
    }
}

fn bad_corpus() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("tests/presets/bad")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

fn assert_rejected(args: &[&str], expected: &str, dir: &Path) {
    let csv = dir.join("out.csv");
    let rrd = dir.join("out.rrd");
    let mut all: Vec<&str> = args.to_vec();
    all.extend([
        "--steps",
        "2",
        "--metrics",
        csv.to_str().unwrap(),
        "--save",
        rrd.to_str().unwrap(),
    ]);
    let o = run(&all);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert_eq!(stderr(&o).trim_end(), expected.trim_end(), "{args:?}");
    assert_eq!(stderr(&o).lines().count(), 1, "one line: {}", stderr(&o));
    assert!(
        !csv.exists() && !rrd.exists(),
        "{args:?} left output behind"
    );
}

#[test]
fn bad_preset_corpus_gives_exact_messages_and_exit_code_2() {
    let corpus = bad_corpus();
    assert!(corpus.len() >= 20, "{}", corpus.len());
    let dir = tempfile::tempdir().unwrap();
    for path in corpus {
        let expected = std::fs::read_to_string(path.with_extension("expected")).unwrap();
        assert_rejected(&["--preset", path.to_str().unwrap()], &expected, dir.path());
    }
}

#[test]
fn bad_flags_and_paths_are_rejected_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &["--preset", "no-such-case"],
            "error: preset no-such-case: no shipped preset has this name (see --list-presets, or give a path to a .toml file)",
        ),
        (
            &["--set", "surface_charge_mC_per_m2=-1"],
            "error: --set: key 'surface_charge_mC_per_m2' = -1: expected a number with 0 <= value <= 1000 mC/m^2",
        ),
        (
            &["--set", "debye_length=3"],
            "error: --set: key 'debye_length' is not a parameter; did you mean 'debye_length_nm'? (--list-params shows them all)",
        ),
        (
            &["--set", "seed"],
            "error: --set: 'seed': expected key=value, e.g. surface_charge_mC_per_m2=15",
        ),
        (
            &["--duration=-1"],
            "error: --duration: key 'duration_s' = -1: expected a number with 0 < value <= 1000000 s",
        ),
        (
            &["--preset", "tests/presets/bad/does-not-exist.toml"],
            "error: tests/presets/bad/does-not-exist.toml: cannot read the preset file: No such file or directory (os error 2)",
        ),
    ];
    for (args, expected) in cases {
        assert_rejected(args, expected, dir.path());
    }
    // A short --duration shortens a longer sample interval instead of being refused.
    let csv = dir.path().join("short.csv");
    let o = run(&[
        "--headless",
        "-q",
        "--duration",
        "2e-9",
        "--metrics",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&csv).unwrap().lines().count() >= 2);
    std::fs::remove_file(&csv).unwrap();
    // An output directory that does not exist.
    let o = run(&[
        "--headless",
        "--steps",
        "2",
        "--metrics",
        "/nonexistent-dir/m.csv",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: /nonexistent-dir/m.csv: the directory /nonexistent-dir does not exist"
    );
    // clap's own usage errors also exit with 2.
    assert_eq!(run(&["--no-such-flag"]).status.code(), Some(2));
    assert_eq!(run(&["--steps", "0"]).status.code(), Some(2));
}

#[test]
fn blow_up_is_reported_with_step_particle_and_quantity_and_exit_code_3() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let rrd = dir.path().join("blow-up.rrd");
    let mut args = common::BLOW_UP_SCENE.to_vec();
    args.extend([
        "--save",
        rrd.to_str().unwrap(),
        "--metrics",
        csv.to_str().unwrap(),
    ]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    let line = err
        .lines()
        .find(|l| l.starts_with("error: numerical blow-up"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains("at step ") && line.contains("particle ") && line.contains("(t = "),
        "{line}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.lines().count() >= 2,
        "rows written before the blow-up are kept: {text}"
    );
    assert!(
        !text.contains("NaN") && !text.to_lowercase().contains("inf"),
        "{text}"
    );
    // The recording is finalised and its event log says where the run stopped.
    let (ok, report) = common::rerun(&["rrd", "verify"], &rrd);
    assert!(ok, "{report}");
    let (_, printed) = common::rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &rrd);
    assert!(printed.contains("numerical blow-up at step"), "{printed}");

    // Half the step: the overlap first crosses half the guard's limit, which is a warning in the
    // event log, before the run stops.
    let rrd = dir.path().join("warned.rrd");
    let o = run(&[
        "--preset",
        "tests/presets/two-touching.toml",
        "--save",
        rrd.to_str().unwrap(),
        "--set",
        "time_step_s=1e-7",
        "--set",
        "integrator=euler",
        "--set",
        "duration_s=2e-5",
        "--set",
        "sample_interval_s=1e-7",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let (_, printed) = common::rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &rrd);
    assert!(printed.contains("guard: Hertz overlap"), "{printed}");
}

#[test]
fn stress_oversized_steps_stop_cleanly_or_stay_finite() {
    // Paper cases at 5x and 10x their automatic step (1/4 and 1/2 of the contact period; the
    // Verlet limit is 1/pi) with each inertial integrator: the run either
    // completes with finite metrics or the guard stops it with exit code 3 and a located message;
    // a non-finite value is never written.
    let dir = tempfile::tempdir().unwrap();
    let mut stopped = 0;
    let mut completed = 0;
    for name in [
        "05-C05",
        "06-C05",
        "20-C05",
        "40-C40",
        "210-C40",
        "06-C05-sigma15",
    ] {
        for integrator in ["euler", "langevin"] {
            for factor in ["0.25", "0.5"] {
                let csv = dir.path().join(format!("{name}-{integrator}-{factor}.csv"));
                let o = run(&[
                    "--preset",
                    name,
                    "--headless",
                    "-q",
                    "--steps",
                    "4000",
                    "--set",
                    "n_particles=80",
                    "--set",
                    "volume_fraction=0.05",
                    "--set",
                    &format!("integrator={integrator}"),
                    "--set",
                    &format!("dt_fraction_of_contact_period={factor}"),
                    "--set",
                    "dt_fraction_of_momentum_time=10",
                    "--metrics",
                    csv.to_str().unwrap(),
                ]);
                let table = std::fs::read_to_string(&csv)
                    .unwrap_or_else(|e| panic!("{name}: {e}: {}", stderr(&o)));
                assert!(
                    !table.contains("NaN") && !table.to_lowercase().contains("inf"),
                    "{name}: {table}"
                );
                match o.status.code() {
                    Some(0) => completed += 1,
                    Some(3) => {
                        let err = stderr(&o);
                        assert!(
                            err.contains("numerical blow-up at step") && err.contains("particle "),
                            "{err}"
                        );
                        stopped += 1;
                    }
                    other => panic!(
                        "{name} {integrator} x{factor}: exit {other:?}: {}",
                        stderr(&o)
                    ),
                }
            }
        }
    }
    assert!(completed > 0, "some runs must be stable");
    eprintln!("{completed} completed, {stopped} stopped by the guard");
}

/// The smaller input mistakes of issue 35 item 7, each through the binary: the range message
/// for a negative --duration (clap took `-1` for a flag), the real placement limit named with
/// `--set` as its source, a line break in `--set` refused instead of silently cut, and long bad
/// values cut in the echo.
#[test]
fn small_input_mistakes_get_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let long_value = "x".repeat(100 * 1024);
    let long_set = format!("integrator={long_value}");
    let cases: [(&[&str], &str); 5] = [
        (
            &["--duration", "-1"],
            "error: --duration: key 'duration_s' = -1: expected a number with 0 < value <= 1000000 s",
        ),
        (
            &["--set", "duration_s=-1"],
            "error: --set: key 'duration_s' = -1: expected a number with 0 < value <= 1000000 s",
        ),
        (
            &["--set", "volume_fraction=0.5"],
            "error: --set: key 'volume_fraction' = 0.5: the random initial arrangement places at \
             most 0.35 without overlaps (random sequential insertion jams near 0.38); give \
             [initial] positions_dp in a preset file for a denser start",
        ),
        (
            &["--set", "seed=7\nn_particles=3"],
            "error: --set: 'seed=7\\nn_particles=3': a value cannot hold a line break or other \
             control character (U+000A at character 7); give each assignment its own --set",
        ),
        (
            &["--set", &long_set],
            &format!(
                "error: --set: key 'integrator' = \"{}... (102400 characters in all)\": expected \
                 one of auto, euler, langevin, overdamped, hard-sphere, overdamped-implicit, \
                 inertial-hard-sphere, inertial-implicit",
                &long_value[..80]
            ),
        ),
    ];
    for (args, expected) in cases {
        assert_rejected(args, expected, dir.path());
    }
    // --set duration_s is accepted where --duration is: a longer sample interval is shortened.
    for how in [&["--duration", "2e-9"][..], &["--set", "duration_s=2e-9"]] {
        let mut args = vec!["--headless", "-q"];
        args.extend_from_slice(how);
        let o = run(&args);
        assert!(o.status.success(), "{how:?}: {}", stderr(&o));
    }
}

/// A preset's description is echoed cut when it is long and not at all (no "()") when absent.
#[test]
fn the_banner_shows_a_description_cut_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.toml");
    std::fs::write(
        &plain,
        "format_version = 1\ncase = \"06-C05\"\n[parameters]\nn_particles = 20\n",
    )
    .unwrap();
    let long = dir.path().join("long.toml");
    let description = "d".repeat(5 << 20);
    std::fs::write(
        &long,
        format!(
            "format_version = 1\ndescription = \"{description}\"\ncase = \"06-C05\"\n\
             [parameters]\nn_particles = 20\n"
        ),
    )
    .unwrap();
    for (path, starts) in [
        (&plain, "plain: N = 20".to_string()),
        (
            &long,
            format!(
                "long ({}... (5242880 characters in all)): N = 20",
                &description[..200]
            ),
        ),
    ] {
        let o = run(&[
            "--preset",
            path.to_str().unwrap(),
            "--headless",
            "--no-controls",
            "--steps",
            "1",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(err.len() < 10_000, "{} bytes of stderr", err.len());
        let banner = err.lines().find(|l| l.contains(": N = ")).unwrap();
        assert!(banner.starts_with(&starts), "{banner}");
        assert!(!banner.contains("()"), "{banner}");
    }
}

/// Counts of 0 are refused by the benchmarks instead of running 1 or 2, and save-cost's help
/// shows its default duration once.
#[test]
fn benchmark_counts_of_zero_are_refused() {
    for args in [
        &["bench", "work-precision", "--seeds", "0"][..],
        &["bench", "work-precision", "--seeds", "1"],
        &["bench", "work-precision", "--checkpoints", "0"],
        &["bench", "save-cost", "--repeats", "0"],
        &["bench", "save-cost", "--duration", "-1"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("invalid value"), "{args:?}: {err}");
    }
    let help = String::from_utf8(run(&["bench", "save-cost", "--help"]).stdout).unwrap();
    let line = help.lines().find(|l| l.contains("Simulated time")).unwrap();
    assert_eq!(line.matches("default").count(), 1, "{help}");
}

/// `--list-params` shows every key's allowed range, as the README promises.
#[test]
fn list_params_shows_each_range() {
    let o = run(&["--list-params"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.lines().count() > 40, "{text}");
    for line in text.lines() {
        assert!(line.contains("; allowed: "), "{line}");
    }
    let charge = text
        .lines()
        .find(|l| l.starts_with("surface_charge_mC_per_m2 = "))
        .unwrap();
    assert!(
        charge.contains("allowed: a number with 0 <= value <= 1000 mC/m^2"),
        "{charge}"
    );
}
