//! `bench stress`: the program's robustness rows, run through the real binary, written as a
//! Markdown report (`docs/robustness.md`).
//!
//! Each row is one run of this executable in a fresh directory of its own, with `--headless` or
//! `--save out.rrd`, `--metrics out.csv` and the row's flags. Before the run the directory holds
//! `keep.txt` (a file the run does not name) and `out.csv` (and `out.rrd` when saved) filled
//! with sentinel bytes, so that a refused run that truncated an output would be seen. After the
//! run the row records:
//!
//! * **what happened**: *completed* (exit 0), *guard stop* (exit 3, with the guard's message),
//!   *refused* (exit 2, with the message), or a violation: any other exit or a run still going
//!   after `--row-timeout` (killed);
//! * **nothing non-finite written**: every cell of the CSV is a finite number, a word
//!   (`true`/`false`) or empty, and a completed run wrote at least one row;
//! * **no file lost**: `keep.txt` is byte-identical, and a refused run left each output's
//!   sentinel bytes byte-identical, while a run that started replaced them with a CSV (header
//!   `time_s,...`) and a recording.
//!
//! The rows (see [`rows`]): steps of 10x and 100x the stable one on every integrator; sigma =
//! 100 mC/m^2 with a 0.3 nm Debye length; volume fractions 0.1-0.4; N = 10^5; particles exactly
//! on the periodic boundary; box-spanning chains; every integrator on every preset; each EDL
//! preset soaked. The default keeps the suite to minutes: the preset rows at N = 50 for 1e-4 s
//! (a fixed-step integrator for at most [`DEFAULT_STEP_BUDGET`] steps, which on the stiff
//! double-layer and overdamped scenes is shorter), the soaks for 1e-5 s; `--long` runs every
//! preset at its own N for 1e-4 s and the soaks for 1 s. The command exits 0 when no row has a
//! violation, else 1.
//!
//! A stop by SIGINT, SIGTERM or SIGHUP stops the row's run (SIGTERM, then SIGKILL after
//! [`super::stress_stop::CHILD_GRACE`]) before the command ends, with 128 + the signal's number; the report is not
//! written.

use super::stress_stop::{stop_child, stop_flag, stop_signal};
use crate::model::IntegratorKind;
use crate::output::preflight::{self, Output, OutputKind};
use crate::presets::{self, EMBEDDED, InputError, Preset};
use crate::simulation::Simulation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Arguments of `bench stress`.
#[derive(clap::Args, Debug, Clone)]
pub struct StressArgs {
    /// The Markdown report to write (replaced only once every row has run).
    #[arg(long, default_value = "docs/robustness.md")]
    pub out: PathBuf,
    /// Also the long rows: every preset at its own N, and each EDL preset soaked for 1 s.
    #[arg(long)]
    pub long: bool,
    /// Only the rows whose name contains one of these words (comma separated).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Wall time one row may take, s; a row still running then is killed and is a violation.
    #[arg(long, default_value = "600", value_parser = parse_positive_seconds)]
    pub row_timeout: f64,
    /// List the rows (name and flags) and exit.
    #[arg(long)]
    pub list: bool,
}

/// Clap value parser: a finite number of seconds greater than zero.
fn parse_positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        Ok(_) => Err(format!("{text:?} must be a positive number of seconds")),
        Err(_) => Err(format!("{text:?} is not a number of seconds")),
    }
}

/// The integrators every row family runs (`auto` resolves to one of them per scene).
pub const INTEGRATORS: [&str; 5] = [
    "euler",
    "langevin",
    "overdamped",
    "hard-sphere",
    "overdamped-implicit",
];

/// One row: a run of the binary.
#[derive(Clone, Debug)]
pub struct Row {
    /// Unique name, e.g. `step-x10-06-C05-sigma15-euler`.
    pub name: String,
    /// What the row stresses, one short phrase.
    pub what: String,
    /// The flags after the binary's name (the output flags are added by the runner).
    pub args: Vec<String>,
    /// Files written into the row's directory first: (name, contents).
    pub files: Vec<(String, String)>,
    /// Whether the run saves a recording (`--save out.rrd`) or runs headless.
    pub save: bool,
    /// Whether the row must be refused (exit 2): a row that is not is a violation.
    pub must_refuse: bool,
}

/// How a row's run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Exit 0.
    Completed,
    /// Exit 3: the stability guard stopped the run.
    GuardStop,
    /// Exit 2: bad input, nothing simulated.
    Refused,
    /// Any other exit code or a signal.
    Other(String),
    /// Still running after the row timeout; killed.
    TimedOut,
}

impl Outcome {
    fn label(&self) -> String {
        match self {
            Outcome::Completed => "completed".into(),
            Outcome::GuardStop => "guard stop".into(),
            Outcome::Refused => "refused".into(),
            Outcome::Other(s) => format!("VIOLATION: {s}"),
            Outcome::TimedOut => "VIOLATION: timed out, killed".into(),
        }
    }
}

/// What one row did.
#[derive(Clone, Debug)]
pub struct RowResult {
    /// The row.
    pub row: Row,
    /// How it ended.
    pub outcome: Outcome,
    /// The run's `error:` line (cut), if any.
    pub message: String,
    /// CSV rows written.
    pub csv_rows: usize,
    /// Every CSV cell finite (or a word, or empty).
    pub finite: bool,
    /// `keep.txt` and, for a refused run, the outputs' sentinels byte-identical; for a run that
    /// started, the outputs replaced by a CSV and a recording.
    pub files_kept: bool,
    /// Wall time, s.
    pub wall_s: f64,
    /// Every broken promise, empty when the row is clean.
    pub violations: Vec<String>,
}

/// The automatic step of `preset` with `integrator` (at N = 50, which does not change it).
fn automatic_dt_s(preset: &Preset, integrator: &str) -> Result<f64, InputError> {
    let mut p = preset.clone();
    presets::apply_assignment(&mut p, &format!("integrator={integrator}"), "bench stress")?;
    presets::apply_assignment(&mut p, "n_particles=50", "bench stress")?;
    let sim = Simulation::new(p.params.clone(), None)
        .map_err(|e| InputError::new("bench stress", e.to_string()))?;
    Ok(sim.dt_s())
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn set(assignment: String) -> [String; 2] {
    ["--set".to_string(), assignment]
}

/// The scene a step row runs an integrator on: hard spheres cannot take the double layer.
fn step_scene(edl_preset: &str, integrator: &str) -> &'static str {
    match (edl_preset, integrator) {
        ("06-C05-sigma15", "hard-sphere") => "06-C05",
        ("06-C05-sigma15", _) => "06-C05-sigma15",
        _ => "40-C40",
    }
}

/// The most steps a fixed-step integrator takes in a default preset row (about a second each).
pub const DEFAULT_STEP_BUDGET: f64 = 1e5;

/// The rows of the suite; `long` adds the presets at their own N and the 1 s soaks.
pub fn rows(long: bool) -> Result<Vec<Row>, InputError> {
    let mut out = Vec::new();
    // Steps of 10x and 100x the stable one, on an overdamped scene with the double layer and on
    // an inertial one (40-C40), for every integrator.
    for scene in ["06-C05-sigma15", "40-C40"] {
        for integrator in INTEGRATORS {
            let name = step_scene(scene, integrator);
            let preset = presets::load(name)?;
            let dt = automatic_dt_s(&preset, integrator)?;
            let adaptive = IntegratorKind::from_name(integrator).is_some_and(|k| k.is_adaptive());
            for factor in [10.0f64, 100.0] {
                let mut args = strings(&["--preset", name, "--set", "n_particles=200"]);
                args.extend(set(format!("integrator={integrator}")));
                let what = if adaptive {
                    // The adaptive steppers choose their step under a cap and two limits: all
                    // three raised (the limits to at most their largest allowed value, 0.1 d_p).
                    let drift = (0.01 * factor).min(0.1);
                    let noise = (0.0025 * factor).min(0.1);
                    args.extend(set(format!("hard_sphere_max_step_s={:e}", dt * factor)));
                    args.extend(set(format!("hard_sphere_max_drift_dp={drift}")));
                    args.extend(set(format!("hard_sphere_max_noise_dp={noise}")));
                    args.extend(strings(&["--duration", "1e-5"]));
                    format!("{factor}x the step cap and limits, 1e-5 s")
                } else {
                    args.extend(set(format!("time_step_s={:e}", dt * factor)));
                    args.extend(strings(&[
                        "--duration",
                        &format!("{:e}", 200.0 * dt * factor),
                    ]));
                    format!("{factor}x the stable step ({dt:.3e} s), 200 steps")
                };
                out.push(Row {
                    name: format!("step-x{factor}-{name}-{integrator}"),
                    what,
                    args,
                    files: Vec::new(),
                    save: true,
                    must_refuse: false,
                });
            }
        }
    }
    // A strong, short-ranged double layer.
    for integrator in ["auto", "langevin", "overdamped-implicit"] {
        let mut args = strings(&["--preset", "06-C05-sigma15", "--set", "n_particles=200"]);
        args.extend(set("surface_charge_mC_per_m2=100".into()));
        args.extend(set("debye_length_nm=0.3".into()));
        args.extend(set(format!("integrator={integrator}")));
        args.extend(strings(&["--duration", "2e-6"]));
        out.push(Row {
            name: format!("edl-sigma100-debye0.3-{integrator}"),
            what: "sigma = 100 mC/m^2, Debye length 0.3 nm, 2e-6 s".into(),
            args,
            files: Vec::new(),
            save: true,
            must_refuse: false,
        });
    }
    // Dense suspensions: 0.4 is above what random placement reaches and must be refused.
    for phi in [0.1, 0.2, 0.3, 0.4] {
        let mut args = strings(&["--preset", "06-C05", "--set", "n_particles=500"]);
        args.extend(set(format!("volume_fraction={phi}")));
        args.extend(strings(&["--duration", "1e-6"]));
        out.push(Row {
            name: format!("volume-fraction-{phi:.2}"),
            what: format!("phi = {phi}, N = 500, 1e-6 s"),
            args,
            files: Vec::new(),
            save: true,
            must_refuse: phi > presets::MAX_RANDOM_VOLUME_FRACTION,
        });
    }
    // Many particles, a few steps.
    let mut args = strings(&["--preset", "06-C05", "--set", "n_particles=100000"]);
    args.extend(strings(&["--duration", "1e-7"]));
    out.push(Row {
        name: "n-100000".into(),
        what: "N = 10^5, 1e-7 s, headless".into(),
        args,
        files: Vec::new(),
        save: false,
        must_refuse: false,
    });
    // Particles exactly on the periodic boundary (at 0 and at the box edge L, which is 0 again).
    let (boundary, boundary_n) = boundary_preset();
    let (chains, chains_n) = spanning_chains_preset();
    for (name, text, n, what) in [
        (
            "boundary",
            boundary,
            boundary_n,
            "centres exactly on the faces, edges and corners of the box",
        ),
        (
            "spanning-chains",
            chains,
            chains_n,
            "two touching chains through the periodic boundary, field on",
        ),
    ] {
        for integrator in ["auto", "langevin", "hard-sphere"] {
            let mut args = strings(&["--preset", &format!("{name}.toml")]);
            args.extend(set(format!("integrator={integrator}")));
            args.extend(strings(&["--duration", "1e-6"]));
            out.push(Row {
                name: format!("{name}-{integrator}"),
                what: format!("{what} (N = {n}), 1e-6 s"),
                args,
                files: vec![(format!("{name}.toml"), text.clone())],
                save: true,
                must_refuse: false,
            });
        }
    }
    // Every integrator on every preset for 1e-4 s; each EDL preset soaked. The default runs the
    // presets at N = 50, a fixed-step integrator for at most DEFAULT_STEP_BUDGET of its steps
    // (the overdamped step of a double-layer scene is a few ps: 1e-4 s would be 1e7 steps), and
    // soaks for 1e-5 s; --long runs them at the preset's own N, for 1e-4 s and 1 s.
    let sweep_n = (!long).then_some("n_particles=50");
    for (name, _, _) in EMBEDDED {
        let preset = presets::load(name)?;
        for integrator in INTEGRATORS {
            let adaptive = IntegratorKind::from_name(integrator).is_some_and(|k| k.is_adaptive());
            let (sweep_s, length) = if long || adaptive {
                ("1e-4".to_string(), "1e-4 s".to_string())
            } else {
                let budget_s = DEFAULT_STEP_BUDGET * automatic_dt_s(&preset, integrator)?;
                if budget_s >= 1e-4 {
                    ("1e-4".to_string(), "1e-4 s".to_string())
                } else {
                    (
                        format!("{budget_s:.1e}"),
                        format!(
                            "{budget_s:.1e} s ({DEFAULT_STEP_BUDGET:.0e} steps; 1e-4 s with --long)"
                        ),
                    )
                }
            };
            let mut args = strings(&["--preset", name]);
            if let Some(n) = sweep_n {
                args.extend(set(n.into()));
            }
            args.extend(set(format!("integrator={integrator}")));
            args.extend(strings(&["--duration", &sweep_s]));
            out.push(Row {
                name: format!("preset-{name}-{integrator}"),
                what: format!(
                    "every integrator on every preset, {length}{}",
                    if long { "" } else { ", N = 50" }
                ),
                args,
                files: Vec::new(),
                save: false,
                must_refuse: false,
            });
        }
        if presets::fast_integrator(&preset) == IntegratorKind::OverdampedImplicit {
            let duration = if long { "1" } else { "1e-5" };
            let mut args = strings(&["--preset", name]);
            if let Some(n) = sweep_n {
                args.extend(set(n.into()));
            }
            args.extend(strings(&["--duration", duration]));
            out.push(Row {
                name: format!("soak-{name}"),
                what: format!("EDL preset soaked for {duration} s at integrator = auto"),
                args,
                files: Vec::new(),
                save: false,
                must_refuse: false,
            });
        }
    }
    Ok(out)
}

/// A preset of particles whose centres lie exactly on the box faces, edges and corners, at
/// coordinates 0 and L (the same plane once wrapped), spaced so that none overlap.
fn boundary_preset() -> (String, usize) {
    // N = 8 at phi = 0.004: L = (pi 8 / (6 0.004))^(1/3) = 10.15 d_p.
    let n = 8usize;
    let phi = 0.004;
    let l = (std::f64::consts::PI * n as f64 / (6.0 * phi)).cbrt();
    let h = l / 2.0;
    let centres = [
        [0.0, 0.0, 0.0],
        [l, h, 0.0],
        [h, l, 0.0],
        [0.0, 0.0, h],
        [h, h, l],
        [l, 0.0, h + 2.0],
        [0.0, h + 2.0, l],
        [h + 2.0, l, l],
    ];
    (
        initial_preset(
            "particles on the periodic boundary",
            n,
            phi,
            &centres,
            false,
        ),
        n,
    )
}

/// Two straight chains along z, each of touching particles (1.0001 d_p apart) that close on
/// themselves through the periodic boundary, with the field on.
fn spanning_chains_preset() -> (String, usize) {
    let per_chain = 10usize;
    let spacing = 1.0001;
    let l = per_chain as f64 * spacing;
    let n = 2 * per_chain;
    let phi = std::f64::consts::PI * n as f64 / (6.0 * l * l * l);
    let centres: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let x = if i < per_chain { 0.25 * l } else { 0.75 * l };
            [x, 0.5 * l, (i % per_chain) as f64 * spacing]
        })
        .collect();
    (
        initial_preset("box-spanning chains", n, phi, &centres, true),
        n,
    )
}

fn initial_preset(what: &str, n: usize, phi: f64, centres: &[[f64; 3]], field: bool) -> String {
    let rows: Vec<String> = centres
        .iter()
        .map(|c| format!("[{:?}, {:?}, {:?}]", c[0], c[1], c[2]))
        .collect();
    format!(
        "format_version = 1\ndescription = \"{what}\"\ncase = \"06-C05\"\n\n[parameters]\n\
         n_particles = {n}\nvolume_fraction = {phi:?}\nfield_on = {field}\n\n[initial]\n\
         positions_dp = [{}]\n",
        rows.join(", ")
    )
}

const SENTINEL: &[u8] = b"sentinel: a refused run must leave this file byte-identical\n";

/// Runs one row in `dir` (created empty).
pub fn run_row(exe: &Path, row: &Row, dir: &Path, timeout: Duration) -> RowResult {
    let mut violations = Vec::new();
    let setup = || -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("keep.txt"), SENTINEL)?;
        std::fs::write(dir.join("out.csv"), SENTINEL)?;
        if row.save {
            std::fs::write(dir.join("out.rrd"), SENTINEL)?;
        }
        for (name, text) in &row.files {
            std::fs::write(dir.join(name), text)?;
        }
        Ok(())
    };
    let mut args = row.args.clone();
    args.extend(strings(&["--no-controls", "-q", "--metrics", "out.csv"]));
    args.extend(if row.save {
        strings(&["--save", "out.rrd"])
    } else {
        strings(&["--headless"])
    });
    let start = Instant::now();
    let spawned = setup().and_then(|()| {
        let stderr = std::fs::File::create(dir.join("stderr.txt"))?;
        Command::new(exe)
            .args(&args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(stderr)
            .spawn()
    });
    let outcome = match spawned {
        Err(e) => Outcome::Other(format!("cannot start: {e}")),
        Ok(mut child) => loop {
            match child.try_wait() {
                Ok(Some(status)) => {
                    break match status.code() {
                        Some(0) => Outcome::Completed,
                        Some(2) => Outcome::Refused,
                        Some(3) => Outcome::GuardStop,
                        Some(c) => Outcome::Other(format!("exit {c}")),
                        None => Outcome::Other(format!("{status}")),
                    };
                }
                Ok(None) if stop_signal() != 0 => {
                    stop_child(&mut child);
                    break Outcome::Other(format!("stopped by signal {}", stop_signal()));
                }
                Ok(None) if start.elapsed() > timeout => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break Outcome::TimedOut;
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => break Outcome::Other(format!("wait: {e}")),
            }
        },
    };
    let wall_s = start.elapsed().as_secs_f64();
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default();
    let message = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .map(|l| presets::error::cut_to(l.trim_start_matches("error: "), 160))
        .unwrap_or_default();
    if matches!(outcome, Outcome::Other(_) | Outcome::TimedOut) {
        violations.push(outcome.label());
    }
    if row.must_refuse && outcome != Outcome::Refused {
        violations.push("must be refused".into());
    }
    let (csv_rows, finite) = match read_csv(&dir.join("out.csv")) {
        Ok(Some((rows, finite))) => (rows, finite),
        Ok(None) => (0, true),
        Err(e) => {
            violations.push(format!("out.csv: {e}"));
            (0, false)
        }
    };
    if !finite {
        violations.push("a non-finite value in out.csv".into());
    }
    if outcome == Outcome::Completed && csv_rows == 0 {
        violations.push("completed without a CSV row".into());
    }
    let mut files_kept = std::fs::read(dir.join("keep.txt")).is_ok_and(|b| b == SENTINEL);
    if !files_kept {
        violations.push("keep.txt changed".into());
    }
    let mut outputs = vec!["out.csv"];
    if row.save {
        outputs.push("out.rrd");
    }
    for name in outputs {
        let bytes = std::fs::read(dir.join(name)).unwrap_or_default();
        let ok = match outcome {
            Outcome::Refused => bytes == SENTINEL,
            Outcome::Completed | Outcome::GuardStop => !bytes.is_empty() && bytes != SENTINEL,
            _ => true,
        };
        if !ok {
            violations.push(format!("{name} lost or not replaced"));
            files_kept = false;
        }
    }
    RowResult {
        row: row.clone(),
        outcome,
        message,
        csv_rows,
        finite,
        files_kept,
        wall_s,
        violations,
    }
}

/// Reads a metrics CSV: `None` when it still holds the sentinel, else (data rows, every cell
/// finite or a word or empty).
fn read_csv(path: &Path) -> Result<Option<(usize, bool)>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    if bytes == SENTINEL {
        return Ok(None);
    }
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    if header.get(0) != Some("time_s") {
        return Err("no time_s header".into());
    }
    let mut rows = 0;
    let mut finite = true;
    for record in reader.records() {
        let record = record.map_err(|e| format!("row {}: {e}", rows + 1))?;
        rows += 1;
        for cell in &record {
            let word = cell.is_empty() || cell == "true" || cell == "false";
            if !word && !cell.parse::<f64>().is_ok_and(f64::is_finite) {
                finite = false;
            }
        }
    }
    Ok(Some((rows, finite)))
}

/// The report: what was run, how to run it again, and one table row per run.
pub fn report(results: &[RowResult], args: &StressArgs) -> String {
    let count = |o: Outcome| results.iter().filter(|r| r.outcome == o).count();
    let violations: usize = results.iter().map(|r| r.violations.len()).sum();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Robustness: the stress suite\n\n\
         Generated by `coreshell-view bench stress{}` (see `src/bench/stress.rs` for what each row \
         checks). Each row is one run of the program in a directory of its own, holding a file the \
         run does not name and outputs filled with sentinel bytes. **what happened**: completed \
         (exit 0), guard stop (exit 3, the stability guard's message), refused (exit 2, the \
         message). **finite**: every CSV cell a finite number. **files kept**: the unnamed file \
         byte-identical, a refused run's outputs byte-identical, a started run's replaced.\n",
        if args.long { " --long" } else { "" }
    );
    let _ = writeln!(
        out,
        "{} rows: {} completed, {} guard stops, {} refused, {} violations.\n",
        results.len(),
        count(Outcome::Completed),
        count(Outcome::GuardStop),
        count(Outcome::Refused),
        violations
    );
    let _ = writeln!(
        out,
        "| row | what | what happened | message | CSV rows | finite | files kept | wall s |\n\
         |---|---|---|---|---:|---|---|---:|"
    );
    for r in results {
        let mut happened = r.outcome.label();
        for v in &r.violations {
            if !happened.contains(v.as_str()) {
                let _ = write!(happened, "; VIOLATION: {v}");
            }
        }
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} | {} | {:.1} |",
            r.row.name,
            r.row.what,
            happened,
            r.message.replace('|', "\\|"),
            r.csv_rows,
            if r.finite { "yes" } else { "NO" },
            if r.files_kept { "yes" } else { "NO" },
            r.wall_s
        );
    }
    let _ = writeln!(out, "\nThe flags of each row (`bench stress --list`):\n");
    for r in results {
        let _ = writeln!(out, "- `{}`: `{}`", r.row.name, r.row.args.join(" "));
    }
    out
}

/// What [`run`] did: the one-line summary to print and whether every row was clean.
pub struct StressOutcome {
    /// Counts and where the report went.
    pub summary: String,
    /// No row had a violation.
    pub clean: bool,
    /// The signal that stopped the suite before its last row (the report was not written).
    pub stopped_by: Option<usize>,
}

impl StressOutcome {
    /// The exit code: 0 clean, 1 a violation, 128 + the signal's number when stopped.
    pub fn exit_code(&self) -> u8 {
        match self.stopped_by {
            Some(sig) => 128u8.saturating_add(sig as u8),
            None if self.clean => 0,
            None => 1,
        }
    }
}

/// Runs the rows (or lists them) and writes the report to `--out`.
pub fn run(args: &StressArgs) -> Result<StressOutcome, InputError> {
    let all = rows(args.long)?;
    let chosen: Vec<Row> = all
        .into_iter()
        .filter(|r| args.only.is_empty() || args.only.iter().any(|w| r.name.contains(w.as_str())))
        .collect();
    if chosen.is_empty() {
        return Err(InputError::new(
            "--only",
            format!(
                "no row's name contains any of {} (bench stress --list shows them)",
                args.only.join(", ")
            ),
        ));
    }
    if args.list {
        let mut summary = String::new();
        for r in &chosen {
            let _ = writeln!(summary, "{:<44} {}", r.name, r.args.join(" "));
        }
        return Ok(StressOutcome {
            summary,
            clean: true,
            stopped_by: None,
        });
    }
    let out = Output {
        flag: "--out",
        path: &args.out,
        kind: OutputKind::File,
    };
    preflight::check(&[out], &[]).map_err(InputError::from)?;
    let exe = std::env::current_exe()
        .map_err(|e| InputError::new("bench stress", format!("cannot find the program: {e}")))?;
    let root = std::env::temp_dir().join(format!("coreshell-stress-{}", std::process::id()));
    let timeout = Duration::from_secs_f64(args.row_timeout);
    // Installed before the first row, so a stop never leaves a row's run behind.
    stop_flag();
    let mut results = Vec::new();
    for (n, row) in chosen.iter().enumerate() {
        let dir = root.join(format!("{n:03}"));
        let result = run_row(&exe, row, &dir, timeout);
        if stop_signal() != 0 {
            let _ = std::fs::remove_dir_all(&root);
            return Ok(StressOutcome {
                summary: format!(
                    "bench stress: stopped by signal {} at row {} of {} ({}); its run was                      stopped, {} was not written\n",
                    stop_signal(),
                    n + 1,
                    chosen.len(),
                    row.name,
                    args.out.display()
                ),
                clean: false,
                stopped_by: Some(stop_signal()),
            });
        }
        eprintln!(
            "[{}/{}] {:<44} {} ({:.1} s){}",
            n + 1,
            chosen.len(),
            row.name,
            result.outcome.label(),
            result.wall_s,
            if result.violations.is_empty() {
                String::new()
            } else {
                format!(" VIOLATIONS: {}", result.violations.join("; "))
            }
        );
        if result.violations.is_empty() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        results.push(result);
    }
    let text = report(&results, args);
    // The report replaces the old one only now, whole: written beside it and renamed.
    let tmp = args.out.with_extension("md.tmp");
    std::fs::write(&tmp, &text)
        .and_then(|()| std::fs::rename(&tmp, &args.out))
        .map_err(|e| InputError::new(args.out.display().to_string(), e.to_string()))?;
    let bad: Vec<&RowResult> = results
        .iter()
        .filter(|r| !r.violations.is_empty())
        .collect();
    if bad.is_empty() {
        let _ = std::fs::remove_dir_all(&root);
    }
    let summary = format!(
        "bench stress: {} rows, {} with violations; report in {}{}\n",
        results.len(),
        bad.len(),
        args.out.display(),
        if bad.is_empty() {
            String::new()
        } else {
            format!(" (their directories kept under {})", root.display())
        }
    );
    Ok(StressOutcome {
        summary,
        clean: bad.is_empty(),
        stopped_by: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_family_is_there_and_names_are_unique() {
        let rows = rows(false).unwrap();
        let mut names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
        for family in [
            "step-x10-",
            "step-x100-",
            "edl-sigma100",
            "volume-fraction-0.40",
            "n-100000",
            "boundary-",
            "spanning-chains-",
            "preset-06-C05-euler",
            "soak-06-C05-sigma15",
        ] {
            assert!(names.iter().any(|n| n.starts_with(family)), "{family}");
        }
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate row names");
        for integrator in INTEGRATORS {
            assert!(
                rows.iter()
                    .any(|r| r.name.starts_with("step-x100-40-C40") && r.name.ends_with(integrator))
            );
        }
    }

    #[test]
    fn the_generated_presets_parse() {
        for (text, n) in [boundary_preset(), spanning_chains_preset()] {
            let p = presets::parse(&text, "stress", "stress").unwrap();
            assert_eq!(p.initial_positions_dp.unwrap().len(), n);
        }
    }

    #[test]
    fn a_non_finite_cell_is_found() {
        let dir =
            std::env::temp_dir().join(format!("coreshell-stress-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.csv");
        std::fs::write(&path, "time_s,step,x\n0e0,0,1\n1e-6,1,NaN\n").unwrap();
        assert_eq!(read_csv(&path).unwrap(), Some((2, false)));
        std::fs::write(&path, "time_s,step,x\n0e0,0,true\n1e-6,1,\n").unwrap();
        assert_eq!(read_csv(&path).unwrap(), Some((2, true)));
        std::fs::write(&path, SENTINEL).unwrap();
        assert_eq!(read_csv(&path).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
