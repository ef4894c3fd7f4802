//! What a presenter sees, checked on real recordings of the binary through the real Rerun 0.36.3
//! CLI (`tests/common::rerun`; the tests fail without it):
//!
//! - the `edl-breakup` demo: the schedule's sigma step is a step of the "Surface charge" series
//!   and a marker on the metric plots, and after the step the chains whose contacts opened stay
//!   coloured, pale in their hue, instead of turning grey;
//! - the `a` key cycles the chain colouring, and the legend follows;
//! - a recording of 06-C05 at the defaults has a short event log (at most one line per two
//!   frames), made of the changes of big chains (formed with 10 or more particles, split off,
//!   merged, broken up), the flicker of the fast path's sampled bonds summarised.

mod common;

use common::rerun;
use std::path::Path;
use std::process::Command;

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
}

/// Runs the binary with `args` (no live controls unless `args` ask for them) and fails with its
/// stderr unless it succeeds.
fn run_ok(args: &[&str]) {
    let output = binary()
        .args(args)
        .args(["--quiet"])
        .output()
        .expect("coreshell-view runs");
    assert!(
        output.status.success(),
        "coreshell-view {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// One logged row of an entity: its simulated time, s, its step and its data cells.
#[derive(Debug)]
struct Row {
    time_s: f64,
    step: u64,
    cells: Vec<String>,
}

/// The rows logged to `entity` (from `rerun rrd print -vvv`), in step order.
fn rows(file: &Path, entity: &str) -> Vec<Row> {
    let (ok, table) = rerun(&["rrd", "print", "-vvv", "--entity", entity], file);
    assert!(ok, "rerun rrd print failed:\n{table}");
    // Rows look like `│ │ row_… ┆ PT0.001S ┆ 1000 ┆ …` (sim_time, then step, then the data).
    let mut rows: Vec<Row> = table
        .lines()
        .filter(|line| line.contains("row_"))
        .filter_map(|line| {
            let cells: Vec<String> = line
                .split('┆')
                .map(|c| c.trim().trim_end_matches('│').trim().to_owned())
                .collect();
            let time_s = parse_duration_s(cells.get(1)?)?;
            let step = cells.get(2)?.parse().ok()?;
            Some(Row {
                time_s,
                step,
                cells: cells[3..].to_vec(),
            })
        })
        .collect();
    rows.sort_by_key(|r| r.step);
    rows
}

/// An ISO 8601 duration as Rerun prints it (`PT0.0002S`, zero as `P0D`), in seconds.
fn parse_duration_s(text: &str) -> Option<f64> {
    if text == "P0D" {
        return Some(0.0);
    }
    text.strip_prefix("PT")?.strip_suffix('S')?.parse().ok()
}

/// The numbers in a cell (`[0.0]`, `[25.0, 1.0]`, `[4283215615, ...]`).
fn numbers(cell: &str) -> Vec<f64> {
    cell.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter_map(|t| t.parse().ok())
        .collect()
}

fn assert_verifies(file: &Path) {
    let (ok, text) = rerun(&["rrd", "verify"], file);
    assert!(ok && text.contains("verified without error"), "{text}");
}

/// How a particle colour reads: saturated (contact chain), pale (aligned, contacts open) or
/// grey (singlet), from its sRGB saturation.
#[derive(Debug, PartialEq, Eq)]
enum Shade {
    Saturated,
    Pale,
    Grey,
}

fn shade(rgba: u32) -> Shade {
    let [r, g, b, _] = rgba.to_be_bytes().map(f64::from);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let saturation = if max == 0.0 { 0.0 } else { (max - min) / max };
    if saturation > 0.6 {
        Shade::Saturated
    } else if saturation > 0.2 {
        Shade::Pale
    } else {
        Shade::Grey
    }
}

/// The colour updates of `entity`, read in full by Rerun's own Python reader
/// (`tests/data/rrd_colours.py`, run by the Python beside the `rerun` CLI): `rrd print`
/// truncates long lists.
fn colour_rows(file: &Path, entity: &str) -> Vec<Row> {
    let bin = common::rerun_bin();
    let python = bin.with_file_name("python");
    let output = Command::new(&python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/rrd_colours.py"
        ))
        .arg(file)
        .arg(entity)
        .output()
        .unwrap_or_else(|e| panic!("{} runs: {e}", python.display()));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    text.lines()
        .map(|line| {
            let mut words = line.split_whitespace();
            let ns: f64 = words.next().unwrap().parse().unwrap();
            Row {
                time_s: ns * 1e-9,
                step: 0,
                cells: words.map(str::to_owned).collect(),
            }
        })
        .collect()
}

/// The shades of the particles in the last colour update at or before `time_s`.
fn shades_at(colour_rows: &[Row], time_s: f64) -> Vec<Shade> {
    let row = colour_rows
        .iter()
        .rfind(|r| r.time_s <= time_s)
        .unwrap_or_else(|| panic!("no colours logged by t = {time_s} s"));
    let colours: Vec<u32> = row
        .cells
        .iter()
        .flat_map(|c| numbers(c))
        .map(|v| v as u32)
        .collect();
    colours.into_iter().map(shade).collect()
}

fn count(shades: &[Shade], which: Shade) -> usize {
    shades.iter().filter(|s| **s == which).count()
}

/// The demo's schedule raises sigma from 0 to 25 mC/m^2 at 2e-4 s.
const STEP_S: f64 = 2e-4;

#[test]
fn the_breakup_demo_plots_the_sigma_step_and_keeps_its_open_chains_coloured() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("breakup.rrd");
    run_ok(&[
        "--preset",
        "edl-breakup",
        "--no-controls",
        "--save",
        file.to_str().unwrap(),
    ]);
    assert_verifies(&file);

    // The sigma series: 0 from the start to the step, 25 from the step to the end.
    let sigma = rows(&file, "/controls/surface_charge_mC_per_m2");
    let points: Vec<(f64, f64)> = sigma
        .iter()
        .map(|r| (r.time_s, numbers(&r.cells.join(" "))[0]))
        .collect();
    assert!(points.len() >= 4, "{points:?}");
    assert_eq!(points[0], (0.0, 0.0), "{points:?}");
    let at_step: Vec<f64> = points
        .iter()
        .filter(|(t, _)| (t - STEP_S).abs() < 1e-9)
        .map(|&(_, v)| v)
        .collect();
    assert_eq!(
        at_step,
        [0.0, 25.0],
        "the step, before and after: {points:?}"
    );
    assert_eq!(points.last().unwrap().1, 25.0, "{points:?}");
    assert!(points.last().unwrap().0 > 3.9e-4, "{points:?}");

    // Every metric plot marks the moment, once.
    for entity in [
        "/metrics/singlet_ratio/change",
        "/metrics/coordination_number/change",
        "/metrics/n_chains/change",
    ] {
        let marks = rows(&file, entity);
        assert_eq!(marks.len(), 1, "{entity}: {marks:?}");
        assert!(
            (marks[0].time_s - STEP_S).abs() < 1e-9,
            "{entity}: {marks:?}"
        );
    }

    // Before the step the chains are in contact (saturated); after it the double layer has
    // opened the contacts, and the chains, still aligned, are pale rather than grey.
    let colours = colour_rows(&file, "/world/particles/cores");
    let before = shades_at(&colours, STEP_S - 1e-9);
    let after = shades_at(&colours, 1.0);
    let n = before.len();
    assert!(n >= 100, "{n} particle colours");
    eprintln!(
        "before the step: {} saturated, {} pale, {} grey; after: {} saturated, {} pale, {} grey",
        count(&before, Shade::Saturated),
        count(&before, Shade::Pale),
        count(&before, Shade::Grey),
        count(&after, Shade::Saturated),
        count(&after, Shade::Pale),
        count(&after, Shade::Grey),
    );
    assert!(count(&before, Shade::Saturated) * 10 > n, "{before:?}");
    assert!(
        count(&after, Shade::Pale) > 2 * count(&after, Shade::Saturated),
        "after the step the open chains should be pale: {after:?}"
    );
    assert!(count(&after, Shade::Pale) * 10 > n, "{after:?}");

    // The legend says what the colours mean.
    let legend = rows(&file, "/run/legend");
    assert_eq!(legend.len(), 1, "{legend:?}");
    assert!(
        legend[0].cells.join(" ").contains("by both chains"),
        "{legend:?}"
    );
}

#[test]
fn the_colouring_key_cycles_the_modes_and_the_legend_follows() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("keys.rrd");
    let keys = dir.path().join("keys");
    std::fs::write(&keys, "aa").unwrap();
    run_ok(&[
        "--preset",
        "edl-breakup",
        "--duration",
        "2e-5",
        "--colour-by",
        "aligned",
        "--controls-from",
        keys.to_str().unwrap(),
        "--save",
        file.to_str().unwrap(),
    ]);
    assert_verifies(&file);
    let (ok, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(ok, "{events}");
    let both = events.find("live control: colouring by both chains");
    let contact = events.find("live control: colouring by contact chains");
    assert!(
        both.is_some() && contact.is_some() && both < contact,
        "aligned -> both -> contact:\n{events}"
    );
    let legend: Vec<String> = rows(&file, "/run/legend")
        .into_iter()
        .map(|r| r.cells.join(" "))
        .collect();
    // The first legend is the flag's, unless the keys reached the logger before the first
    // frame; the last is the mode the keys left.
    assert!((2..=3).contains(&legend.len()), "{legend:?}");
    assert!(
        legend.iter().any(|t| t.contains("by both chains")),
        "{legend:?}"
    );
    assert!(
        legend.last().unwrap().contains("by contact chains"),
        "{legend:?}"
    );
}

/// The recording of 06-C05's event log test: the main command at its defaults, cut to 0.1 s
/// (its 1 s costs about 95 s of wall time), which keeps the defaults' 200 frames.
const EVENT_LOG_DURATION_S: &str = "0.1";

/// The most lines the event log may have per frame on average: a presenter reads it live.
const MAX_EVENT_LINES_PER_FRAME: f64 = 0.5;

#[test]
fn the_event_log_of_06_c05_is_short_and_made_of_big_chain_changes() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("06-C05.rrd");
    run_ok(&[
        "--preset",
        "06-C05",
        "--duration",
        EVENT_LOG_DURATION_S,
        "--no-controls",
        "--save",
        file.to_str().unwrap(),
    ]);
    let (ok, events) = rerun(&["rrd", "print", "-vvv", "--entity", "/events"], &file);
    assert!(ok, "{events}");
    let lines: Vec<&str> = events.lines().filter(|l| l.contains("row_")).collect();
    let chain_lines: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.contains(": chain #"))
        .collect();
    let summaries = lines.iter().filter(|l| l.contains("chains formed")).count();
    let frames = rows(&file, "/metrics/frames_dropped").len();
    eprintln!(
        "{} lines in {frames} frames: {} chain changes, {summaries} summaries",
        lines.len(),
        chain_lines.len()
    );
    assert!(frames >= 150, "{frames} frames");
    assert!(
        lines.len() as f64 <= MAX_EVENT_LINES_PER_FRAME * frames as f64,
        "{} lines for {frames} frames:\n{events}",
        lines.len()
    );
    assert!(
        chain_lines.len() >= 5,
        "too few chain changes to judge:\n{events}"
    );
    assert!(
        3 * chain_lines.len() > 2 * lines.len(),
        "the log is not dominated by chain changes:\n{events}"
    );
    // Every chain line is about a big chain: the size it names is at least the reporting
    // minimum (formed, split off, merged into), or, for a chain that ended, was.
    for line in &chain_lines {
        let size: usize = line
            .split('(')
            .nth(1)
            .and_then(|rest| rest.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no size in {line}"));
        let new_chain = line.contains(" formed ") || line.contains(" split off ");
        let least = if new_chain { 10 } else { 5 };
        assert!(size >= least, "a small chain reported: {line}");
    }
    assert!(
        (1..=8).contains(&summaries),
        "{summaries} summaries:\n{events}"
    );
    // The raw tracker's line for a split is gone.
    assert!(!events.contains(" broke into "), "{events}");
}
