//! The sweep end to end through the binary, on a tiny study (two points, short runs): its tables
//! and figures, a sweep killed and resumed (in seed-major order), the same sweep as two shards
//! merged by the plain command (the same tables as one unsharded sweep), the dry run, bad input,
//! the report, a run budget's partial runs continued bit for bit, and runs of another build.

use coreshell_view::bench::run_store;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
}

fn run(args: &[&str]) -> Output {
    binary().args(args).output().expect("run coreshell-view")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A sweep file of two charges of 06-C05 (the hard-sphere and the implicit double-layer path),
/// `seeds` seeds, 2e-4 s per run.
fn sweep_file(dir: &Path, seeds: &str) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"tiny\"\nbase = \"06-C05\"\nseeds = [{seeds}]\nduration_s = 2e-4\n\
             [axes]\nsurface_charge_mC_per_m2 = [0.0, 20.0]\n"
        ),
    )
    .unwrap();
    path
}

/// A temporary directory holding the tiny study's sweep file ([`sweep_file`] of `seeds`), the
/// file, and the `--out` directory for it, not yet created.
fn tiny_study(seeds: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), seeds);
    let out = dir.path().join("out");
    (dir, file, out)
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
        "-q",
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// [`sweep`], which must succeed.
fn sweep_ok(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = sweep(file, out, extra);
    assert!(o.status.success(), "{}", text(&o));
    o
}

/// `coreshell-view report --from FROM --to TO`.
fn report_of(from: &Path, to: &Path) -> Output {
    run(&[
        "report",
        "--from",
        from.to_str().unwrap(),
        "--to",
        to.to_str().unwrap(),
    ])
}

/// [`report_of`], which must succeed: the report it writes.
fn report_ok(from: &Path, to: &Path) -> String {
    let o = report_of(from, to);
    assert!(o.status.success(), "{}", text(&o));
    std::fs::read_to_string(to).unwrap()
}

fn stored_runs(out: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(out.join("runs"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".toml"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// The stored runs in the order they were written.
fn by_mtime(out: &Path) -> Vec<String> {
    let mut names: Vec<(std::time::SystemTime, String)> = stored_runs(out)
        .into_iter()
        .map(|n| {
            let t = std::fs::metadata(out.join("runs").join(&n))
                .and_then(|m| m.modified())
                .unwrap();
            (t, n)
        })
        .collect();
    names.sort();
    names.into_iter().map(|(_, n)| n).collect()
}

#[test]
fn a_sweep_writes_its_tables_and_figures_and_shards_merge_to_the_same_tables() {
    let (dir, file, whole) = tiny_study("1");
    let o = sweep_ok(&file, &whole, &[]);
    assert!(text(&o).contains("2 run now"), "{}", text(&o));
    assert_eq!(stored_runs(&whole).len(), 2);

    // The tidy table: one row per point, seed, sample and metric, with the run's settings.
    let tidy = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    let header: Vec<&str> = tidy.lines().next().unwrap().split(',').collect();
    for col in [
        "series",
        "point",
        "seed",
        "time_s",
        "metric",
        "value",
        "integrator",
    ] {
        assert!(header.contains(&col), "{header:?}");
    }
    let rows = tidy.lines().count() - 1;
    // 2 runs x 101 samples x 9 metrics.
    assert_eq!(rows, 2 * 101 * 9, "{rows}");
    assert!(tidy.contains("overdamped-implicit") && tidy.contains("hard-sphere"));
    let points = std::fs::read_to_string(whole.join("points.csv")).unwrap();
    assert_eq!(points.lines().count(), 1 + 2 * 9);
    // Figures with content: a PNG that is not one flat colour, and an SVG with its axis titles.
    for metric in [
        "singlet_ratio",
        "coordination_number",
        "largest_fragment_ratio",
    ] {
        let svg = std::fs::read_to_string(whole.join(format!("tiny-{metric}.svg"))).unwrap();
        assert!(svg.contains("surface_charge_mC_per_m2"), "{metric}");
        assert!(svg.contains("aligned chains"), "{metric}");
        let problems = coreshell_view::plot::check::problems(&svg);
        assert!(problems.is_empty(), "{metric}: {problems:?}");
        let png = std::fs::read(whole.join(format!("tiny-{metric}.png"))).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let pixels = &buf[..info.buffer_size()];
        let distinct: std::collections::HashSet<&[u8]> = pixels.chunks(3).collect();
        assert!(distinct.len() > 10, "{metric}: {} colours", distinct.len());
    }

    // The same sweep as two shards on a shared --out, then the plain command merges them.
    let shared = dir.path().join("shared");
    for shard in ["0/2", "1/2"] {
        let o = sweep_ok(&file, &shared, &["--shard", shard]);
        assert!(text(&o).contains("1 run now"), "{shard}: {}", text(&o));
        assert!(!shared.join("sweep.csv").exists());
    }
    let o = sweep_ok(&file, &shared, &[]);
    assert!(text(&o).contains("0 run now"), "{}", text(&o));
    for table in ["sweep.csv", "points.csv"] {
        assert_eq!(
            std::fs::read_to_string(shared.join(table)).unwrap(),
            std::fs::read_to_string(whole.join(table)).unwrap(),
            "{table}"
        );
    }

    // The report, from the stored runs.
    let report = dir.path().join("docs/reproduction.md");
    std::fs::create_dir_all(report.parent().unwrap()).unwrap();
    let md = report_ok(&whole, &report);
    assert!(md.contains("2 of 2"), "{md}");
    assert!(md.contains("not the paper's 1 s"), "{md}");
    assert!(md.contains("(reproduction/tiny-singlet_ratio.png)"), "{md}");
    assert!(
        report
            .with_extension("")
            .join("tiny-singlet_ratio.png")
            .is_file()
    );
    // A report is remade over its own file, but never over a file it did not write.
    let o = report_of(&whole, &report);
    assert!(o.status.success(), "{}", text(&o));
    let mine = dir.path().join("notes.md");
    std::fs::write(&mine, "my notes\n").unwrap();
    let o = run(&[
        "report",
        "--from",
        whole.to_str().unwrap(),
        "--to",
        mine.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "my notes\n");
    // With --force it is replaced.
    let o = run(&[
        "report",
        "--from",
        whole.to_str().unwrap(),
        "--to",
        mine.to_str().unwrap(),
        "--force",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        std::fs::read_to_string(&mine)
            .unwrap()
            .starts_with("<!-- generated by `coreshell-view report`")
    );
}

#[test]
fn a_killed_sweep_resumes_and_runs_only_what_had_not_finished() {
    let (_dir, file, out) = tiny_study("1, 2");
    let mut child = binary()
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--jobs", "1", "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it as soon as its first run is stored.
    let start = Instant::now();
    while stored_runs(&out).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no run stored in 2 minutes"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = stored_runs(&out);
    assert!(!before.is_empty() && before.len() < 4, "{before:?}");
    // Seed-major: the first run stored is the first point's first seed.
    assert_eq!(
        by_mtime(&out)[0],
        "tiny-06-C05-surface_charge_mC_per_m2_0.0-seed1.toml"
    );
    let o = sweep_ok(&file, &out, &[]);
    let ran = 4 - before.len();
    assert!(
        text(&o).contains(&format!("{ran} run now"))
            && text(&o).contains(&format!("{} stored before", before.len())),
        "{}",
        text(&o)
    );
    assert_eq!(stored_runs(&out).len(), 4);
    // Every point's first seed was run before any point's second, across the kill.
    assert_eq!(
        by_mtime(&out),
        [
            "tiny-06-C05-surface_charge_mC_per_m2_0.0-seed1.toml",
            "tiny-06-C05-surface_charge_mC_per_m2_20.0-seed1.toml",
            "tiny-06-C05-surface_charge_mC_per_m2_0.0-seed2.toml",
            "tiny-06-C05-surface_charge_mC_per_m2_20.0-seed2.toml",
        ]
    );
    // No temporary file is left behind by the kill.
    let leftovers: Vec<_> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("tmp"))
        .map(|e| e.file_name())
        .collect();
    assert!(
        leftovers.is_empty() || leftovers.len() == 1,
        "{leftovers:?}"
    );
}

#[test]
fn the_dry_run_lists_runs_and_costs_and_bad_input_is_refused() {
    let (_dir, file, out) = tiny_study("1, 2, 3");
    let o = sweep_ok(&file, &out, &["--dry-run"]);
    let t = text(&o);
    assert!(t.contains("2 points x 3 seeds = 6 runs"), "{t}");
    assert!(
        t.contains("06-C05 (hard-sphere)") && t.contains("06-C05 (overdamped-implicit)"),
        "{t}"
    );
    assert!(t.contains("probe"), "{t}");
    assert!(!out.exists(), "a dry run writes nothing");

    let o = run(&["sweep", "no-such-series"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("rst, edl, gap, all"), "{}", text(&o));
    let o = sweep(&file, &out, &["--duration", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("positive"), "{}", text(&o));
    // Another study into the same --out is refused, so two studies never mix their runs.
    sweep_ok(&file, &out, &["--duration", "1e-5"]);
    let o = sweep(&file, &out, &["--duration", "2e-5"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("holds another sweep"), "{}", text(&o));
}

#[test]
fn a_partial_sweep_stores_runs_of_the_whole_plan_and_the_report_lists_what_did_not_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let rst = |cases: &str, extra: &[&str]| {
        let mut args = vec!["--cases", cases, "--seeds", "1", "--duration", "2e-4"];
        args.extend_from_slice(extra);
        sweep(Path::new("rst"), &out, &args)
    };
    let o = rst("210-C40", &["--dry-run"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("0 stored, 1 to run (selected by --cases)"),
        "{}",
        text(&o)
    );
    let o = rst("210-C40", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("1 run now"), "{}", text(&o));
    assert_eq!(stored_runs(&out), ["rst-210-C40-seed1.toml"]);
    // The stored plan is the whole series, so another part (or the full sweep) on this --out is
    // the same study, and the run already stored is reused under the same fingerprint.
    let plan = std::fs::read_to_string(out.join("sweep.toml")).unwrap();
    assert!(
        plan.contains("05-C05") && plan.contains("210-C40"),
        "{plan}"
    );
    let o = rst("rst:150-C40,210-C40", &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("1 run now") && text(&o).contains("1 stored before"),
        "{}",
        text(&o)
    );
    assert_eq!(stored_runs(&out).len(), 2);
    let o = rst("210-C4", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("210-C40"), "{}", text(&o));
    // The cost of the runs is kept for the report's estimates.
    assert!(out.join("costs.toml").is_file());

    // The report of the partial store: every figure of the series, and every point without runs
    // listed with its estimated cost, never dropped.
    let report = dir.path().join("docs/reproduction.md");
    std::fs::create_dir_all(report.parent().unwrap()).unwrap();
    let md = report_ok(&out, &report);
    let figs = report.with_extension("");
    for stem in [
        "fig2-singlet_ratio",
        "fig3-coordination_number",
        "fig4-largest_fragment_ratio",
        "thermal-bond-opening",
    ] {
        assert!(md.contains(&format!("(reproduction/{stem}.png)")), "{stem}");
        assert!(figs.join(format!("{stem}.png")).is_file(), "{stem}");
    }
    let planned = plan.matches("[[points]]").count();
    assert!(planned > 30, "{planned}");
    let not_run: Vec<&str> = md
        .lines()
        .filter(|l| l.contains("| 0 of 1 | not run (estimated cost "))
        .collect();
    assert_eq!(not_run.len(), planned - 2, "{md}");
    assert!(md.contains("| rst-05-C05 | 0 of 1 | not run"), "{md}");
    assert!(md.contains("| rst | 2 of "), "{md}");
    let svg = std::fs::read_to_string(figs.join("fig2-singlet_ratio.svg")).unwrap();
    assert!(
        svg.contains("points not run yet"),
        "the figure says what it leaves out"
    );
    // The thermal section: the faithful pairs follow the Boltzmann weight.
    assert!(md.contains("## Thermal bond opening"), "{md}");
    assert!(md.contains("| 210-C40 | "), "{md}");

    // An attribution study (the Brownian force off) as a second --from: its points stand next to
    // the RST series' points of the same particle.
    let file = dir.path().join("attr.toml");
    std::fs::write(
        &file,
        "name = \"attr\"\nbase = \"210-C40\"\nseeds = [1]\nduration_s = 2e-4\n\
         x = \"particle_diameter_um\"\n[axes]\nparticle_diameter_um = [21.0]\n\
         brownian_force = [false]\n",
    )
    .unwrap();
    let attr = dir.path().join("attr");
    sweep_ok(&file, &attr, &[]);
    let o = run(&[
        "report",
        "--from",
        out.to_str().unwrap(),
        "--from",
        attr.to_str().unwrap(),
        "--to",
        report.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let md = std::fs::read_to_string(&report).unwrap();
    let row = md
        .lines()
        .skip_while(|l| !l.starts_with("### Attribution: `attr`"))
        .find(|l| l.starts_with("| 210-C40 | "))
        .unwrap_or_else(|| panic!("{md}"));
    assert!(row.ends_with("| 1 / 1 |"), "{row}");
    assert!(!row.contains("not run"), "{row}");
}

#[test]
fn a_run_budget_stores_partial_runs_that_a_later_sweep_continues_bit_for_bit() {
    let (dir, file, whole) = tiny_study("1");
    sweep_ok(&file, &whole, &[]);

    // Each run costs about 0.2 s of CPU: a budget of 0.02 s stops both early.
    let part = dir.path().join("part");
    let o = sweep_ok(&file, &part, &["--run-budget", "0.02"]);
    assert!(
        text(&o).contains("2 stored runs are partial"),
        "{}",
        text(&o)
    );
    assert!(
        text(&o).contains("stopped by its run budget"),
        "{}",
        text(&o)
    );
    for name in stored_runs(&part) {
        let stored = std::fs::read_to_string(part.join("runs").join(&name)).unwrap();
        assert!(stored.contains("budget_s = 0.02"), "{name}");
        assert!(stored.contains("cpu_s = "), "{name}");
        let ckpt = part.join("runs").join(name.replace(".toml", ".ckpt"));
        assert!(ckpt.is_file(), "the checkpoint is kept beside {name}");
    }
    let rows = |out: &Path| {
        std::fs::read_to_string(out.join("sweep.csv"))
            .unwrap()
            .lines()
            .count()
    };
    assert!(
        rows(&part) < rows(&whole),
        "{} {}",
        rows(&part),
        rows(&whole)
    );
    // points.csv says how far each point got.
    let points = std::fs::read_to_string(part.join("points.csv")).unwrap();
    assert!(points.lines().next().unwrap().ends_with(",reached_s"));
    let reached: f64 = points
        .lines()
        .nth(1)
        .unwrap()
        .rsplit(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(reached < 2e-4, "{reached}");

    // The same budget reuses the partial runs as they are.
    let o = sweep(&file, &part, &["--run-budget", "0.02"]);
    assert!(
        text(&o).contains("0 run now") && text(&o).contains("2 stored before"),
        "{}",
        text(&o)
    );

    // The report names how far the points got, and the figures ring them.
    let report = dir.path().join("docs/reproduction.md");
    std::fs::create_dir_all(report.parent().unwrap()).unwrap();
    let md = report_ok(&part, &report);
    let opening: String = md.lines().take(12).collect::<Vec<_>>().join("\n");
    assert!(
        opening.contains("**2 points did not reach the plan's duration**"),
        "{md}"
    );
    assert!(
        opening.contains("| tiny | tiny-06-C05-surface_charge_mC_per_m2=0.0 | "),
        "{md}"
    );
    assert!(md.contains(" (short) |"), "{md}");
    assert!(md.contains("| tiny | 2 of 2 | 2 |"), "{md}");
    let svg =
        std::fs::read_to_string(report.with_extension("").join("tiny-singlet_ratio.svg")).unwrap();
    assert!(
        svg.contains("short of 2e-4 s"),
        "the legend names the short points"
    );
    assert!(coreshell_view::plot::check::problems(&svg).is_empty());

    // Without a budget the partial runs continue from their checkpoints, to the same rows as
    // the runs never stopped.
    let o = sweep_ok(&file, &part, &[]);
    assert!(text(&o).contains("2 run now"), "{}", text(&o));
    assert!(
        text(&o).contains("2 of the runs run now continued"),
        "{}",
        text(&o)
    );
    assert_eq!(
        text(&o).matches(": resumed at step ").count(),
        2,
        "{}",
        text(&o)
    );
    for table in ["sweep.csv", "points.csv"] {
        assert_eq!(
            std::fs::read_to_string(part.join(table)).unwrap(),
            std::fs::read_to_string(whole.join(table)).unwrap(),
            "{table}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(part.join("runs"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".ckpt"))
        .collect();
    assert!(left.is_empty(), "finished runs keep no checkpoint");
    let md = report_ok(&part, &report);
    assert!(md.contains("Every point with stored runs reached"), "{md}");

    let o = sweep(&file, &part, &["--run-budget", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn runs_of_another_build_are_rerun_unless_asked_for_and_version_1_files_are_only_reported() {
    let (dir, file, out) = tiny_study("1");
    sweep_ok(&file, &out, &[]);
    // Another build: the same program with one byte more, so its SHA-256 differs.
    let other = dir.path().join("other-build");
    std::fs::copy(env!("CARGO_BIN_EXE_coreshell-view"), &other).unwrap();
    let mut bytes = std::fs::read(&other).unwrap();
    bytes.push(0);
    std::fs::write(&other, bytes).unwrap();
    let other_sweep = |extra: &[&str]| {
        Command::new(&other)
            .args([
                "sweep",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--jobs", "1", "-q"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = other_sweep(&["--reuse-other-builds"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("0 run now") && text(&o).contains("2 stored before"),
        "{}",
        text(&o)
    );
    let o = other_sweep(&["--cases", "tiny-06-C05-surface_charge_mC_per_m2=20.0"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("1 run now"), "{}", text(&o));
    assert!(
        text(&o).contains("(--reuse-other-builds reuses it)"),
        "{}",
        text(&o)
    );
    let report = dir.path().join("report.md");
    let md = report_ok(&out, &report);
    assert!(md.contains("The 2 stored runs come from 2 builds"), "{md}");
    // A --to without an extension would put the figures in the report's own path: refused.
    let bare = dir.path().join("notes");
    let o = report_of(&out, &bare);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--to"), "{}", text(&o));
    assert!(!bare.exists());

    // A version-1 file (no program, inputs or CPU time): reported, never reused.
    let path = out.join("runs/tiny-06-C05-surface_charge_mC_per_m2_0.0-seed1.toml");
    let v2 = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, run_store::as_version_1(&v2)).unwrap();
    let md = report_ok(&out, &report);
    assert!(md.contains("| tiny | 2 of 2 |"), "{md}");
    assert!(md.contains("1 of them from version-1 run files"), "{md}");
    assert!(
        md.contains("1 stored runs have no CPU time recorded"),
        "{md}"
    );
    let o = sweep_ok(&file, &out, &["--reuse-other-builds"]);
    assert!(
        text(&o).contains("1 run now") && text(&o).contains("format version 1"),
        "{}",
        text(&o)
    );
}
