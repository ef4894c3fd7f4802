//! End-to-end runs of `bench work-precision` on a small scene.
//!
//! It keeps every finished run in `--out/runs`: an interrupted benchmark resumes without
//! rerunning what it finished, the shards of a job array (`--shard I/N`) share the runs out, and
//! the report from stored runs is the report a single fresh benchmark gives. A run stored under
//! other settings is rerun, never mixed in. `--check-reference` adds the reference at half its
//! step and says whether the reference is converged.

use coreshell_view::bench::run_store::RunStore;
use std::path::Path;
use std::process::{Command, Output};

fn bench(out: &Path, extra: &[&str]) -> Output {
    bench_configs(out, "faithful,hard-sphere", "2e-6", extra)
}

fn bench_configs(out: &Path, configs: &str, duration: &str, extra: &[&str]) -> Output {
    bench_run(
        Path::new(env!("CARGO_BIN_EXE_coreshell-view")),
        out,
        configs,
        duration,
        extra,
    )
}

/// `bench work-precision` of the small scene, run by the executable `exe`.
fn bench_run(exe: &Path, out: &Path, configs: &str, duration: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "bench",
        "work-precision",
        "--preset",
        "06-C05",
        "--set",
        "n_particles=40",
        "--duration",
        duration,
        "--seeds",
        "2",
        "--checkpoints",
        "2",
        "--configs",
        configs,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    Command::new(exe)
        .args(&args)
        .output()
        .expect("run coreshell-view")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The report's table: its column names and its rows, split at whitespace (the rows end at the
/// first line with another number of words, such as the convergence line or `wrote ...`).
fn table_cells(report: &str) -> (Vec<&str>, Vec<Vec<&str>>) {
    let mut lines = report.lines().skip_while(|l| !l.starts_with("config "));
    let header: Vec<&str> = lines
        .next()
        .expect("the report's table")
        .split_whitespace()
        .collect();
    let rows = lines
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .take_while(|cells| cells.len() == header.len())
        .collect();
    (header, rows)
}

/// Where column `name` is in `header`.
fn column(header: &[&str], name: &str) -> usize {
    header
        .iter()
        .position(|&c| c == name)
        .unwrap_or_else(|| panic!("no column {name}: {header:?}"))
}

/// The table's rows without the wall-time column (config, threads, steps, mean dt, the z values
/// and the gap difference), which are the same whenever the runs are.
fn table_without_wall(report: &str) -> Vec<String> {
    let (header, rows) = table_cells(report);
    let wall = column(&header, "wall_s");
    rows.iter()
        .map(|cells| {
            let kept: Vec<&str> = (0..cells.len())
                .filter(|&k| k != wall)
                .map(|k| cells[k])
                .collect();
            kept.join(" ")
        })
        .collect()
}

/// The value of column `name` in every row of the report's table, by configuration.
fn table_column(report: &str, name: &str) -> Vec<(String, String)> {
    let (header, rows) = table_cells(report);
    let at = column(&header, name);
    rows.iter()
        .map(|cells| (cells[0].to_string(), cells[at].to_string()))
        .collect()
}

#[test]
fn the_report_and_its_csv_give_each_configurations_threads_per_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = bench_configs(
        dir.path(),
        "faithful,hard-sphere-2t:integrator=hard-sphere;threads=2",
        "2e-6",
        &[],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report = text(&out.stdout);
    // The benchmark's own default is one thread per run; a configuration may ask for more.
    let expected = [
        ("reference", "1"),
        ("faithful", "1"),
        ("hard-sphere-2t", "2"),
    ]
    .map(|(c, t)| (c.to_string(), t.to_string()));
    assert_eq!(table_column(&report, "threads"), expected, "{report}");
    assert!(report.contains("runs: up to "), "{report}");
    let mut csv = csv::Reader::from_path(dir.path().join("work_precision.csv")).unwrap();
    let at = column(
        &csv.headers().unwrap().iter().collect::<Vec<_>>(),
        "threads",
    );
    let threads: Vec<(String, String)> = csv
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[0].to_string(), r[at].to_string())
        })
        .collect();
    assert_eq!(threads, expected);
}

#[test]
fn shards_share_the_runs_and_the_stored_report_equals_a_fresh_one() {
    let dir = tempfile::tempdir().unwrap();
    let fresh = bench(&dir.path().join("fresh"), &[]);
    assert!(fresh.status.success(), "{}", text(&fresh.stderr));
    let fresh_table = table_without_wall(&text(&fresh.stdout));
    assert_eq!(fresh_table.len(), 3, "{}", text(&fresh.stdout));

    let shared = dir.path().join("shared");
    // Each shard stores its runs and says how many of them are there.
    let run_shard = |shard: &str, there: &str| {
        let out = bench(&shared, &["--shard", shard]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let stdout = text(&out.stdout);
        assert!(stdout.contains(there), "{stdout}");
    };
    run_shard("0/2", "3 of 6 runs are there");
    assert!(!shared.join("work_precision.csv").exists());
    run_shard("1/2", "6 of 6 runs are there");
    let mut stored: Vec<String> = std::fs::read_dir(shared.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    stored.sort();
    assert_eq!(
        stored,
        [
            "faithful-seed1.toml",
            "faithful-seed2.toml",
            "hard-sphere-seed1.toml",
            "hard-sphere-seed2.toml",
            "reference-seed1.toml",
            "reference-seed2.toml"
        ]
    );

    let report = bench(&shared, &[]);
    assert!(report.status.success(), "{}", text(&report.stderr));
    assert!(
        text(&report.stderr).contains("6 stored in") && text(&report.stderr).contains("0 to run"),
        "{}",
        text(&report.stderr)
    );
    let stdout = text(&report.stdout);
    assert!(stdout.contains("6 of 6 runs were stored"), "{stdout}");
    assert_eq!(table_without_wall(&stdout), fresh_table);
    assert!(shared.join("work_precision.csv").exists());
    // The permutation p of each configuration, from the runs alone: the same from stored runs.
    let p_lines = |report: &str| -> Vec<String> {
        report
            .lines()
            .skip_while(|l| !l.starts_with("permutation p of the worst z"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .map(str::to_string)
            .collect()
    };
    let fresh_p = p_lines(&text(&fresh.stdout));
    assert_eq!(fresh_p.len(), 2, "{}", text(&fresh.stdout));
    for (line, name) in fresh_p.iter().zip(["faithful", "hard-sphere"]) {
        let p: f64 = line
            .trim()
            .strip_prefix(name)
            .and_then(|rest| rest.trim().strip_prefix("p = "))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{line}"));
        assert!((1.0 / 1001.0..=1.0).contains(&p), "{line}");
    }
    assert_eq!(p_lines(&stdout), fresh_p);
}

#[test]
fn a_run_stored_under_other_settings_is_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wp");
    assert!(bench(&out, &[]).status.success());
    let before = std::fs::read_to_string(out.join("runs/faithful-seed1.toml")).unwrap();
    // Another parameter: every run's fingerprint changes.
    let other = bench(&out, &["--set", "temperature_K=310"]);
    assert!(other.status.success(), "{}", text(&other.stderr));
    let log = text(&other.stderr);
    assert!(
        log.contains("0 stored in") && log.contains("6 to run now"),
        "{log}"
    );
    assert_eq!(log.matches("rerunning ").count(), 6, "{log}");
    assert!(log.contains("with other parameters"), "{log}");
    let after = std::fs::read_to_string(out.join("runs/faithful-seed1.toml")).unwrap();
    assert_ne!(before, after);
    assert!(!text(&other.stdout).contains("were stored by an earlier"));
}

/// Runs `bench` with the executable `exe` instead of the test's binary.
fn bench_with(exe: &Path, out: &Path, extra: &[&str]) -> Output {
    bench_run(exe, out, "faithful,hard-sphere", "2e-6", extra)
}

#[test]
fn runs_of_another_build_on_the_same_inputs_are_reused_only_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wp");
    let this = Path::new(env!("CARGO_BIN_EXE_coreshell-view"));
    let fresh = bench_with(this, &out, &[]);
    assert!(fresh.status.success(), "{}", text(&fresh.stderr));
    let fresh_table = table_without_wall(&text(&fresh.stdout));
    // Another build: the same program with one byte more, so its SHA-256 differs.
    let other = dir.path().join("other-build");
    let mut bytes = std::fs::read(this).unwrap();
    bytes.push(0);
    std::fs::write(&other, bytes).unwrap();
    std::fs::set_permissions(&other, std::fs::metadata(this).unwrap().permissions()).unwrap();

    let reused = bench_with(&other, &out, &["--reuse-other-builds"]);
    assert!(reused.status.success(), "{}", text(&reused.stderr));
    let log = text(&reused.stderr);
    assert!(
        log.contains("6 stored in") && log.contains("0 to run"),
        "{log}"
    );
    let report = text(&reused.stdout);
    assert!(
        report.contains("6 of 6 runs were stored")
            && report.contains("6 of them by another build on the same inputs"),
        "{report}"
    );
    assert_eq!(table_without_wall(&report), fresh_table);

    // Run files without program and inputs: another build reuses them only for the earlier
    // executable that made them.
    for entry in std::fs::read_dir(out.join("runs")).unwrap() {
        let path = entry.unwrap().path();
        let kept: Vec<String> = std::fs::read_to_string(&path)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("program =") && !l.starts_with("inputs ="))
            .map(str::to_string)
            .collect();
        std::fs::write(&path, kept.join("\n")).unwrap();
    }
    let named = bench_with(&other, &out, &["--earlier-build", this.to_str().unwrap()]);
    assert!(named.status.success(), "{}", text(&named.stderr));
    let log = text(&named.stderr);
    assert!(
        log.contains("6 stored in") && log.contains("0 to run"),
        "{log}"
    );
    assert_eq!(table_without_wall(&text(&named.stdout)), fresh_table);
    // Another earlier build (here the other build itself) did not make them: all rerun.
    let wrong = bench_with(
        &other,
        &out,
        &[
            "--reuse-other-builds",
            "--earlier-build",
            other.to_str().unwrap(),
        ],
    );
    assert!(wrong.status.success(), "{}", text(&wrong.stderr));
    let log = text(&wrong.stderr);
    assert!(
        log.contains("0 stored in") && log.contains("6 to run now"),
        "{log}"
    );
    // Now stored by the other build with their inputs: this build reruns them unless asked.
    let asked_not = bench_with(this, &out, &[]);
    assert!(asked_not.status.success(), "{}", text(&asked_not.stderr));
    let log = text(&asked_not.stderr);
    assert!(log.contains("6 to run now"), "{log}");
    assert!(log.contains("(--reuse-other-builds reuses it)"), "{log}");
    assert!(!text(&asked_not.stdout).contains("were stored by an earlier"));
    let missing = bench_with(this, &out, &["--earlier-build", "/nonexistent/build"]);
    assert_eq!(missing.status.code(), Some(2), "{}", text(&missing.stderr));
    assert!(text(&missing.stderr).contains("--earlier-build"));
}

#[test]
fn first_seed_runs_fresh_seeds_whose_runs_a_longer_ensemble_reuses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wp");
    let fresh = bench(&out, &["--first-seed", "3"]);
    assert!(fresh.status.success(), "{}", text(&fresh.stderr));
    assert!(
        text(&fresh.stdout).contains("2 seed(s) (3-4)"),
        "{}",
        text(&fresh.stdout)
    );
    for config in ["reference", "faithful", "hard-sphere"] {
        assert!(!out.join(format!("runs/{config}-seed1.toml")).exists());
        assert!(!out.join(format!("runs/{config}-seed2.toml")).exists());
        assert!(out.join(format!("runs/{config}-seed3.toml")).exists());
        assert!(out.join(format!("runs/{config}-seed4.toml")).exists());
    }
    // A run is its seed's, whatever seed the ensemble starts from: seeds 2-3 run only seed 2.
    let shifted = bench(&out, &["--first-seed", "2"]);
    assert!(shifted.status.success(), "{}", text(&shifted.stderr));
    let report = text(&shifted.stdout);
    assert!(report.contains("2 seed(s) (2-3)"), "{report}");
    assert!(
        report.contains("3 of 6 runs were stored by an earlier"),
        "{report}"
    );
    assert!(out.join("runs/hard-sphere-seed2.toml").exists());
    // Seed 0 and a seed past u32 are refused by the argument parser (exit code 2).
    for bad in ["0", "4294967296"] {
        let refused = bench(&dir.path().join("bad"), &["--first-seed", bad]);
        assert_eq!(refused.status.code(), Some(2), "{}", text(&refused.stderr));
        assert!(text(&refused.stderr).contains("--first-seed"));
        assert!(!dir.path().join("bad").exists());
    }
}

#[test]
fn a_shard_outside_its_range_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wp");
    for bad in ["2/2", "1", "x/3"] {
        let o = bench(&out, &["--shard", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let e = text(&o.stderr);
        assert!(e.contains("--shard") && e.contains("0 <= I < N"), "{e}");
    }
    assert!(!out.exists());
}

#[test]
fn check_reference_runs_the_reference_at_half_its_step_and_says_if_it_is_converged() {
    let dir = tempfile::tempdir().unwrap();
    // 2e-4 s: long enough that the sampling cadence does not cap the adaptive step.
    let o = bench_configs(
        &dir.path().join("wp"),
        "hard-sphere",
        "2e-4",
        &["--reference", "hard-sphere", "--check-reference"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let report = text(&o.stdout);
    let steps_by_config = table_column(&report, "steps");
    let steps = |name: &str| -> f64 {
        let (_, steps) = steps_by_config
            .iter()
            .find(|(config, _)| config == name)
            .unwrap_or_else(|| panic!("no row {name}: {report}"));
        steps.parse().unwrap()
    };
    let ratio = steps("hard-sphere-half-step") / steps("hard-sphere");
    assert!((1.8..=2.5).contains(&ratio), "{ratio}: {report}");
    assert!(
        report.contains("reference converged: a mean step 0.4")
            && report.contains("(hard-sphere-half-step) moves no metric by more than"),
        "{report}"
    );
    // Where the sampling cadence caps the step, halving the controls shows nothing, and the
    // report says so instead of calling the reference converged.
    let capped = bench_configs(
        &dir.path().join("capped"),
        "hard-sphere",
        "2e-6",
        &["--reference", "hard-sphere", "--check-reference"],
    );
    let capped_report = text(&capped.stdout);
    assert!(
        capped_report.contains("reference convergence NOT SHOWN")
            && !capped_report.contains("reference converged"),
        "{capped_report}"
    );
}

/// The figure draws the configuration the others are compared with, whatever its name, as a
/// labelled line instead of points, names it in its caption, prints each other configuration's
/// permutation p beside its points and passes the figure check; `--replot` redraws the same
/// figure from the CSV alone, which keeps p.
#[test]
fn the_figure_draws_the_reference_it_names_as_a_line_and_replot_redraws_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("wp");
    let configs =
        "tight:integrator=hard-sphere;hard_sphere_max_drift_dp=0.005,loose:integrator=hard-sphere";
    let first = bench_configs(&out, configs, "2e-6", &["--reference", "tight"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let svg = std::fs::read_to_string(out.join("work_precision.svg")).unwrap();
    assert_eq!(
        coreshell_view::plot::check::problems(&svg),
        Vec::<String>::new()
    );
    let elements = coreshell_view::plot::check::parse(&svg);
    let annotations: Vec<&str> = elements
        .iter()
        .filter(|e| e.group == "annotations")
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(annotations.len(), 2, "{annotations:?}");
    assert_eq!(annotations[0], "reference: tight");
    assert!(annotations[1].starts_with("loose: p = "), "{annotations:?}");
    let texts: Vec<&str> = elements.iter().map(|e| e.text.as_str()).collect();
    assert!(
        texts.iter().any(|t| t.contains("reference: tight"))
            && texts.iter().any(|t| t.contains(
                "tight (reference): integrator=hard-sphere; hard_sphere_max_drift_dp=0.005"
            )),
        "{texts:?}"
    );
    assert!(
        std::fs::read_to_string(out.join("work_precision.csv"))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .ends_with(
                ",threads,permutation_p,max_z_aligned_singlet_ratio,\
                 max_z_aligned_coordination_number,max_z_aligned_largest_fragment_ratio"
            )
    );
    assert!(
        std::fs::metadata(out.join("work_precision.png"))
            .unwrap()
            .len()
            > 10_000
    );

    std::fs::remove_file(out.join("work_precision.svg")).unwrap();
    std::fs::remove_file(out.join("work_precision.png")).unwrap();
    let replot = bench_configs(&out, configs, "2e-6", &["--reference", "tight", "--replot"]);
    assert!(replot.status.success(), "{}", text(&replot.stderr));
    assert!(
        text(&replot.stdout).contains("from 2 rows of"),
        "{}",
        text(&replot.stdout)
    );
    let again = std::fs::read_to_string(out.join("work_precision.svg")).unwrap();
    assert_eq!(again, svg, "the replot draws the same figure");
    assert!(out.join("work_precision.png").exists());
}

/// The largest z over the checkpoints of the aligned-chain metrics (singlet ratio, coordination
/// number, largest fragment ratio) of `runs` against `reference`, computed here from the stored
/// metrics as the benchmark defines it: both standard errors count, each floored at the
/// metric's resolution 1/(N sqrt K) (2/(N sqrt K) for the coordination number).
fn aligned_z(
    runs: &[coreshell_view::bench::ensemble::Trajectory],
    reference: &[coreshell_view::bench::ensemble::Trajectory],
    n: f64,
) -> [f64; 3] {
    let value = |m: &coreshell_view::analysis::Metrics, k: usize| {
        [
            m.aligned_singlet_ratio,
            m.aligned_coordination_number,
            m.aligned_largest_fragment_ratio,
        ][k]
    };
    let mean_se = |ts: &[coreshell_view::bench::ensemble::Trajectory], c: usize, k: usize| {
        let xs: Vec<f64> = ts.iter().map(|t| value(&t.metrics[c], k)).collect();
        let len = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / len;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (len - 1.0);
        (mean, (var / len).sqrt())
    };
    let floor = |k: usize| if k == 1 { 2.0 } else { 1.0 } / (n * (runs.len() as f64).sqrt());
    std::array::from_fn(|k| {
        (0..runs[0].metrics.len())
            .map(|c| {
                let (a, sa) = mean_se(runs, c, k);
                let (b, sb) = mean_se(reference, c, k);
                (a - b).abs() / (sa.max(floor(k)).powi(2) + sb.max(floor(k)).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    })
}

/// The table and the CSV carry the aligned-chain metrics' z beside the contact metrics', marked
/// `_al`, with the values the stored runs give, and the table says that the permutation p takes
/// the contact metrics only.
#[test]
fn the_table_and_its_csv_carry_the_aligned_chain_metrics_z_from_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    // A dense start (volume fraction 0.2) has aligned bonds from the first checkpoint.
    let o = bench_configs(
        dir.path(),
        "faithful,hard-sphere",
        "2e-5",
        &["--set", "volume_fraction=0.2"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let report = text(&o.stdout);
    assert!(
        report.contains("z_*_al: the same of the aligned-chain graph")
            && report.contains("the permutation p takes the contact metrics and z_gap only"),
        "{report}"
    );
    let store = RunStore::open(dir.path().join("runs")).unwrap();
    let runs_of = |config: &str| -> Vec<_> {
        (1..=2)
            .map(|seed| store.load_any(config, seed).expect("a stored run"))
            .collect()
    };
    let reference = runs_of("reference");
    // The aligned-chain graph is not empty in these runs, so the z are not 0 by construction.
    assert!(
        reference.iter().any(|t| t
            .metrics
            .iter()
            .any(|m| m.aligned_coordination_number > 0.0)),
        "no aligned bond in the runs"
    );
    let mut csv = csv::Reader::from_path(dir.path().join("work_precision.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(str::to_string).collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let csv_columns = [
        "max_z_aligned_singlet_ratio",
        "max_z_aligned_coordination_number",
        "max_z_aligned_largest_fragment_ratio",
    ]
    .map(|name| column(&header, name));
    let records: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    let table_columns =
        ["z_single_al", "z_cn_al", "z_frag_al"].map(|name| table_column(&report, name));
    let mut any_nonzero = false;
    for (row, config) in ["reference", "faithful", "hard-sphere"].iter().enumerate() {
        let expected = aligned_z(&runs_of(config), &reference, 40.0);
        let record = &records[row];
        assert_eq!(&record[0], *config);
        for k in 0..3 {
            let in_csv: f64 = record[csv_columns[k]].parse().unwrap();
            assert!(
                (in_csv - expected[k]).abs() <= 1e-9 * expected[k].max(1.0),
                "{config} {}: {in_csv} in the CSV, {} from the runs",
                csv_columns[k],
                expected[k]
            );
            assert_eq!(
                table_columns[k][row],
                (config.to_string(), format!("{:.2}", expected[k])),
                "{report}"
            );
            any_nonzero |= expected[k] > 0.0;
        }
    }
    assert!(any_nonzero, "every aligned z is 0: {report}");
}
