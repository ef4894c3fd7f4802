//! Checkpoints through the real binary: a run killed with SIGKILL after a checkpoint and resumed
//! with `--resume` writes the same metrics rows (every column but the wall time) as the same run
//! uninterrupted, on every integrator family (the inertial ones included), with a schedule, on
//! two threads, with the Ewald far field, and on a dense hard-sphere scene whose load solve holds
//! kept loop factorisations; a state saved and restored goes on bit for bit; and a
//! checkpoint that is truncated, damaged, or made for another preset or other parameters is
//! refused with exit code 2, leaving the files as they were.
//!
//! Why: long runs take hours and cluster nodes get preempted; a resumed run that drifted from
//! the uninterrupted one (a lost RNG state, warm start, neighbour-list order, clock) would make a
//! study depend on where its jobs were cut.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_coreshell-view"));
    c.arg("--headless").arg("--no-controls");
    c
}

fn run(args: &[String]) -> Output {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = common::wait_within(&mut child, Duration::from_secs(300));
    let out = child.wait_with_output().unwrap();
    assert!(status.is_some(), "{args:?} did not exit within 300 s");
    Output {
        status: status.unwrap(),
        ..out
    }
}

fn text(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

/// A sweep file in `dir` of one point (06-C05 without the double layer) and one seed, each run
/// `duration_s` long.
fn one_point_sweep(dir: &Path, duration_s: &str) -> PathBuf {
    let file = dir.join("one.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"one\"\nbase = \"06-C05\"\nseeds = [1]\nduration_s = {duration_s}\n\
             [axes]\nsurface_charge_mC_per_m2 = [0.0]\n"
        ),
    )
    .unwrap();
    file
}

/// The CSV without its last column (the wall time).
fn rows_sans_wall(csv: &Path) -> Vec<String> {
    let t = std::fs::read_to_string(csv).unwrap();
    assert!(t.ends_with('\n'), "a cut line in {}", csv.display());
    t.lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

/// The wall-clock checkpoint interval of run B, s. Every run below lasts at least ten times this
/// on an idle machine, so its first checkpoint comes before its end however fast the machine.
const CHECKPOINT_EVERY_S: &str = "0.01";

/// How run B is interrupted.
#[derive(Clone, Copy)]
enum Cut {
    /// SIGKILL as soon as the first checkpoint exists.
    KillAfterFirstCheckpoint,
    /// SIGTERM once the CSV has this many lines (the run writes a checkpoint as it stops).
    TermAfterLines(usize),
}

/// Runs `args` uninterrupted, then again with checkpoints, SIGKILLed after the first one, then
/// resumed; asserts the two CSVs agree and returns the step resumed at.
fn killed_and_resumed_matches(name: &str, args: &[&str]) -> u64 {
    cut_and_resumed_matches(name, args, Cut::KillAfterFirstCheckpoint)
}

/// [`killed_and_resumed_matches`] with the interruption `cut`.
fn cut_and_resumed_matches(name: &str, args: &[&str], cut: Cut) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    let a_csv = dir.path().join("a.csv");
    let b_csv = dir.path().join("b.csv");
    let ckpt = dir.path().join("b.ckpt");
    let mut a_args = args.clone();
    a_args.extend(["--metrics".into(), s(&a_csv), "-q".into()]);
    let a = run(&a_args);
    assert!(a.status.success(), "{name} A: {}", text(&a));

    let mut b_args = args.clone();
    b_args.extend([
        "--metrics".into(),
        s(&b_csv),
        "--checkpoint-every".into(),
        CHECKPOINT_EVERY_S.into(),
        "--checkpoint".into(),
        s(&ckpt),
        "-q".into(),
    ]);
    let mut child = bin()
        .args(&b_args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let lines = || std::fs::read_to_string(&b_csv).map_or(0, |t| t.lines().count());
    loop {
        let reached = match cut {
            Cut::KillAfterFirstCheckpoint => ckpt.exists(),
            Cut::TermAfterLines(n) => lines() >= n,
        };
        if reached || child.try_wait().unwrap().is_some() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "{name}: no checkpoint"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    match cut {
        // SIGKILL: nothing of the run's own ending happens.
        Cut::KillAfterFirstCheckpoint => {
            let _ = child.kill();
        }
        Cut::TermAfterLines(_) => unsafe {
            libc::kill(child.id() as i32, libc::SIGTERM);
        },
    }
    let b = child.wait_with_output().unwrap();
    assert!(
        ckpt.exists(),
        "{name}: the run ended before its first checkpoint (make it longer): {}",
        text(&b)
    );

    let mut r_args = args.clone();
    r_args.extend([
        "--metrics".into(),
        s(&b_csv),
        "--resume".into(),
        s(&ckpt),
        "--checkpoint-every".into(),
        "0.05".into(),
    ]);
    let r = run(&r_args);
    let err = text(&r);
    assert!(r.status.success(), "{name} resumed: {err}");
    let step: u64 = err
        .split("resuming ")
        .nth(1)
        .and_then(|t| t.split("step ").nth(1))
        .and_then(|t| t.split(',').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{name}: no resume notice: {err}"));
    let (ra, rb) = (rows_sans_wall(&a_csv), rows_sans_wall(&b_csv));
    assert_eq!(ra.len(), rb.len(), "{name}: row counts");
    for (k, (x, y)) in ra.iter().zip(&rb).enumerate() {
        assert_eq!(x, y, "{name}: row {k} differs (resumed at step {step})");
    }
    step
}

#[test]
fn a_resumed_langevin_run_is_the_uninterrupted_run() {
    let step = killed_and_resumed_matches(
        "langevin",
        &[
            "--preset",
            "06-C05",
            "--set",
            "integrator=langevin",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--duration",
            "2e-5",
        ],
    );
    assert!(step > 0);
}

#[test]
fn a_resumed_euler_run_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "euler",
        &[
            "--preset",
            "06-C05",
            "--set",
            "integrator=euler",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--duration",
            "2e-5",
        ],
    );
}

#[test]
fn a_resumed_overdamped_run_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "overdamped",
        &[
            "--preset",
            "06-C05",
            "--set",
            "integrator=overdamped",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--steps",
            "60000",
        ],
    );
}

#[test]
fn a_resumed_hard_sphere_run_is_the_uninterrupted_run_on_one_and_two_threads() {
    for threads in ["threads=1", "threads=2"] {
        killed_and_resumed_matches(
            &format!("hard-sphere {threads}"),
            &[
                "--preset",
                "06-C05",
                "--set",
                "integrator=hard-sphere",
                "--set",
                "n_particles=80",
                "--set",
                threads,
                "--duration",
                "2e-2",
            ],
        );
    }
}

/// Dense 40-C40 on hard spheres holds a kept loop factorisation of the load solve from its
/// first steps on ([`a_state_saved_while_a_loop_factorisation_is_held_goes_on_bit_for_bit`]),
/// so its checkpoints must carry that factorisation.
#[test]
fn a_resumed_dense_hard_sphere_run_holding_a_loop_factorisation_is_the_uninterrupted_run() {
    let step = killed_and_resumed_matches(
        "dense hard-sphere",
        &[
            "--preset",
            "40-C40",
            "--set",
            "integrator=hard-sphere",
            "--set",
            "n_particles=300",
            "--set",
            "volume_fraction=0.3",
            "--set",
            "threads=1",
            "--duration",
            "1e-3",
        ],
    );
    assert!(step > 0);
}

#[test]
fn a_resumed_overdamped_implicit_run_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "overdamped-implicit",
        &[
            "--preset",
            "06-C05-sigma10",
            "--set",
            "integrator=overdamped-implicit",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--duration",
            "1e-2",
        ],
    );
}

#[test]
fn a_resumed_inertial_hard_sphere_run_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "inertial-hard-sphere",
        &[
            "--preset",
            "06-C05",
            "--set",
            "integrator=inertial-hard-sphere",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--duration",
            "2e-2",
        ],
    );
}

#[test]
fn a_resumed_inertial_implicit_run_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "inertial-implicit",
        &[
            "--preset",
            "06-C05-sigma10",
            "--set",
            "integrator=inertial-implicit",
            "--set",
            "n_particles=60",
            "--set",
            "threads=1",
            "--duration",
            "5e-3",
        ],
    );
}

/// The Ewald far field (before, refused for checkpoints): its plan and real-space pair list are
/// saved, so the resumed run sums the same pairs in the same order.
#[test]
fn a_resumed_run_with_the_ewald_far_field_is_the_uninterrupted_run() {
    killed_and_resumed_matches(
        "ewald",
        &[
            "--preset",
            "06-C05",
            "--set",
            "integrator=langevin",
            "--set",
            "n_particles=200",
            "--set",
            "dipole_far_sum=ewald",
            "--set",
            "threads=1",
            "--duration",
            "4e-5",
        ],
    );
}

/// Stopped by SIGTERM after the schedule's entry (t = 2e-4 s of 4e-4 s, row 101 of 201): the
/// resumed run must not apply it again, and goes on with the charge it set.
#[test]
fn a_resumed_run_with_a_schedule_is_the_uninterrupted_run() {
    let step = cut_and_resumed_matches(
        "schedule",
        &[
            "--preset",
            "edl-breakup",
            "--set",
            "integrator=overdamped-implicit",
            "--set",
            "n_particles=150",
            "--set",
            "threads=1",
        ],
        Cut::TermAfterLines(130),
    );
    assert!(step > 0);
}

/// A sweep killed while a run is in progress resumes that run from its checkpoint and stores
/// the result an uninterrupted sweep stores (all but the wall and CPU time).
#[test]
fn a_killed_sweep_resumes_its_run_from_the_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let file = one_point_sweep(dir.path(), "2e-2");
    let sweep = |out: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_coreshell-view"));
        c.args(["sweep", &s(&file), "--out", &s(out), "--jobs", "1", "-q"])
            .env("CORESHELL_SWEEP_CHECKPOINT_S", "0.1");
        c
    };
    let stored = |out: &Path| {
        let runs = out.join("runs");
        let toml = std::fs::read_dir(&runs)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "toml"))
            .expect("a stored run");
        let text = std::fs::read_to_string(toml).unwrap();
        text.lines()
            .filter(|l| !l.starts_with("wall_s") && !l.starts_with("cpu_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let a = dir.path().join("a");
    assert!(sweep(&a).output().unwrap().status.success());
    let b = dir.path().join("b");
    let mut child = sweep(&b).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    let checkpoint = || {
        std::fs::read_dir(b.join("runs")).ok().and_then(|d| {
            d.map(|e| e.unwrap().path())
                .find(|p| p.extension().is_some_and(|e| e == "ckpt"))
        })
    };
    while checkpoint().is_none() && child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(300));
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(
        checkpoint().is_some(),
        "the sweep finished before its first checkpoint"
    );
    let again = sweep(&b).output().unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{err}");
    assert!(err.contains("resumed at step"), "{err}");
    assert!(
        checkpoint().is_none(),
        "the checkpoint outlived the stored run"
    );
    assert_eq!(stored(&a), stored(&b));
}

/// A short run of 06-C05 with a checkpoint, stopped by SIGTERM (which writes one); returns the
/// directory, the CSV and the checkpoint.
fn a_checkpoint() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let ckpt = dir.path().join("m.ckpt");
    let child = bin()
        .args([
            "--preset",
            "06-C05",
            "--set",
            "n_particles=40",
            "--steps",
            "100000000",
        ])
        .args(["--metrics", &s(&csv), "--checkpoint-every", "1000", "-q"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(start.elapsed() < Duration::from_secs(120), "no rows");
        std::thread::sleep(Duration::from_millis(5));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(143), "{}", text(&out));
    assert!(ckpt.exists(), "SIGTERM wrote no checkpoint: {}", text(&out));
    (dir, csv, ckpt)
}

fn resume_args(csv: &Path, ckpt: &Path) -> Vec<String> {
    [
        "--preset",
        "06-C05",
        "--set",
        "n_particles=40",
        "--steps",
        "100000000",
    ]
    .iter()
    .map(|a| a.to_string())
    .chain(["--metrics".into(), s(csv), "--resume".into(), s(ckpt)])
    .collect()
}

#[test]
fn a_truncated_or_damaged_checkpoint_is_refused_with_exit_2() {
    let (_dir, csv, ckpt) = a_checkpoint();
    let good = std::fs::read(&ckpt).unwrap();
    let csv_before = std::fs::read(&csv).unwrap();
    let mut damaged = good.clone();
    let middle = damaged.len() / 2;
    damaged[middle] ^= 0x40;
    for (what, bytes, expected) in [
        ("truncated", good[..good.len() - 100].to_vec(), "truncated"),
        ("damaged", damaged, "damaged"),
        ("empty", Vec::new(), "not a coreshell-view checkpoint"),
    ] {
        std::fs::write(&ckpt, &bytes).unwrap();
        let out = run(&resume_args(&csv, &ckpt));
        let err = text(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(expected) && err.contains("--resume"),
            "{what}: {err}"
        );
        assert_eq!(
            std::fs::read(&csv).unwrap(),
            csv_before,
            "{what}: the CSV changed"
        );
    }
}

#[test]
fn a_checkpoint_of_another_preset_or_other_parameters_is_refused_with_exit_2() {
    let (_dir, csv, ckpt) = a_checkpoint();
    let csv_before = std::fs::read(&csv).unwrap();
    let mut other_preset = resume_args(&csv, &ckpt);
    other_preset[1] = "10-C05".into();
    let mut other_seed = resume_args(&csv, &ckpt);
    other_seed.extend(["--seed".into(), "99".into()]);
    for (what, args, expected) in [
        ("preset", other_preset, "preset 06-C05"),
        ("seed", other_seed, "'seed'"),
    ] {
        let out = run(&args);
        let err = text(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(expected), "{what}: {err}");
        assert_eq!(
            std::fs::read(&csv).unwrap(),
            csv_before,
            "{what}: the CSV changed"
        );
    }
    // A new run does not replace a checkpoint it was not resumed from.
    let out = run(&[
        "--preset".into(),
        "06-C05".into(),
        "--steps".into(),
        "10".into(),
        "--checkpoint-every".into(),
        "1".into(),
        "--checkpoint".into(),
        s(&ckpt),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("--resume"), "{}", text(&out));
}

/// A dense hard-sphere scene of 40-C40 (N = 300 at a volume fraction of 0.3) whose contact
/// network holds loops: the load solve keeps factorisations between steps.
fn dense_hard_sphere() -> coreshell_view::model::Parameters {
    let mut preset = coreshell_view::presets::load("40-C40").unwrap();
    for a in [
        "integrator=hard-sphere",
        "n_particles=300",
        "volume_fraction=0.3",
        "threads=1",
        "duration_s=1",
    ] {
        coreshell_view::presets::apply_assignment(&mut preset, a, "test").unwrap();
    }
    preset.params
}

/// The positions' bits, the step and the time of `s`.
fn state_bits(s: &coreshell_view::simulation::Simulation) -> (u64, u64, Vec<[u64; 3]>) {
    let p = s
        .state()
        .position_m
        .iter()
        .map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .collect();
    (s.step_count(), s.time_s().to_bits(), p)
}

/// Saved after 3,000 adaptive hard-sphere steps of a run with the Ewald far field and restored
/// into a fresh simulation, the state goes on bit for bit (that a list built again would sum in
/// another order is shown on a larger box by the pair list's own test,
/// `a_restored_list_sums_as_the_kept_one_and_a_fresh_one_does_not`).
#[test]
fn a_state_saved_with_the_ewald_far_field_goes_on_bit_for_bit() {
    use coreshell_view::checkpoint::{SavedState, StateReader, StateWriter};
    use coreshell_view::simulation::Simulation;
    let mut preset = coreshell_view::presets::load("06-C05").unwrap();
    for a in [
        "integrator=hard-sphere",
        "n_particles=200",
        "dipole_far_sum=ewald",
        "threads=1",
    ] {
        coreshell_view::presets::apply_assignment(&mut preset, a, "test").unwrap();
    }
    let mut a = Simulation::new(preset.params.clone(), None).unwrap();
    a.set_horizon_s(1.0);
    for _ in 0..3_000 {
        a.step().unwrap();
    }
    let mut w = StateWriter::new();
    a.save_state(&mut w).unwrap();
    let bytes = w.into_bytes();
    let mut b = Simulation::new(preset.params, None).unwrap();
    b.load_state(&mut StateReader::new(&bytes)).unwrap();
    b.set_horizon_s(1.0);
    for k in 0..1000 {
        a.step().unwrap();
        b.step().unwrap();
        assert!(
            state_bits(&a) == state_bits(&b),
            "{k} steps after the checkpoint, the states differ"
        );
    }
}

/// Saved while the load solve holds a kept loop factorisation (before, such a state refused
/// every checkpoint, and on dense scenes a checkpoint never came) and restored into a fresh
/// simulation, the state goes on bit for bit as the uninterrupted simulation does.
#[test]
fn a_state_saved_while_a_loop_factorisation_is_held_goes_on_bit_for_bit() {
    use coreshell_view::checkpoint::{SavedState, StateReader, StateWriter};
    use coreshell_view::simulation::Simulation;
    let params = dense_hard_sphere();
    let mut a = Simulation::new(params.clone(), None).unwrap();
    a.set_horizon_s(1.0);
    let mut held_at = None;
    for _ in 0..20_000 {
        a.step().unwrap();
        if a.holds_kept_factorisation() {
            held_at = Some(a.step_count());
            break;
        }
    }
    let held_at = held_at.expect("no kept factorisation in 20,000 steps: make the scene denser");
    let mut w = StateWriter::new();
    a.save_state(&mut w).unwrap();
    let bytes = w.into_bytes();
    let mut b = Simulation::new(params, None).unwrap();
    b.load_state(&mut StateReader::new(&bytes)).unwrap();
    b.set_horizon_s(1.0);
    let mut held_after = 0;
    for k in 0..300 {
        a.step().unwrap();
        b.step().unwrap();
        held_after += usize::from(a.holds_kept_factorisation());
        assert!(
            state_bits(&a) == state_bits(&b),
            "held at step {held_at}: {k} steps on, the states differ"
        );
    }
    eprintln!("held at step {held_at}; held at {held_after} of the next 300 steps");
}

/// A checkpoint interval too long for a `Duration` (1e30 s) once panicked in
/// `Duration::from_secs_f64`: `--checkpoint-every 1e30` is refused with the range, and
/// `CORESHELL_SWEEP_CHECKPOINT_S=1e30` is clamped to 1e9 s with a warning, the sweep completing.
#[test]
fn a_huge_checkpoint_interval_is_refused_or_clamped_not_a_panic() {
    let out = run(&[
        "--steps".into(),
        "2".into(),
        "--checkpoint-every".into(),
        "1e30".into(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("1e9"), "{}", text(&out));

    let dir = tempfile::tempdir().unwrap();
    let file = one_point_sweep(dir.path(), "1e-4");
    let out = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args([
            "sweep",
            &s(&file),
            "--out",
            &s(&dir.path().join("o")),
            "--jobs",
            "1",
            "-q",
        ])
        .env("CORESHELL_SWEEP_CHECKPOINT_S", "1e30")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: CORESHELL_SWEEP_CHECKPOINT_S = 1e30 s is above 1e9 s"),
        "{err}"
    );
}

/// Saved while the inertial path records captured landings still ringing (their energies set the
/// sampled bond states) and restored into a fresh simulation, the state and the sampled metrics
/// go on bit for bit as the uninterrupted simulation's do.
#[test]
fn a_state_saved_while_landings_ring_goes_on_bit_for_bit() {
    use coreshell_view::checkpoint::{SavedState, StateReader, StateWriter};
    use coreshell_view::simulation::Simulation;
    let mut preset = coreshell_view::presets::load("40-C40").unwrap();
    for a in [
        "integrator=inertial-hard-sphere",
        "n_particles=100",
        "threads=1",
    ] {
        coreshell_view::presets::apply_assignment(&mut preset, a, "test").unwrap();
    }
    let mut a = Simulation::new(preset.params.clone(), None).unwrap();
    a.set_horizon_s(1.0);
    let mut ringing = 0;
    for _ in 0..50_000 {
        a.step().unwrap();
        ringing = a.ringing_landings();
        if ringing > 0 {
            break;
        }
    }
    assert!(ringing > 0, "no landing rings in 50,000 steps");
    let mut w = StateWriter::new();
    a.save_state(&mut w).unwrap();
    let bytes = w.into_bytes();
    let mut b = Simulation::new(preset.params, None).unwrap();
    b.load_state(&mut StateReader::new(&bytes)).unwrap();
    assert_eq!(b.ringing_landings(), ringing);
    b.set_horizon_s(1.0);
    let sampled = |s: &mut Simulation| {
        let m = s.analyse().metrics;
        [m.singlet_ratio, m.coordination_number, m.min_surface_gap_m].map(f64::to_bits)
    };
    for k in 1..=200 {
        a.step().unwrap();
        b.step().unwrap();
        assert!(
            state_bits(&a) == state_bits(&b),
            "{k} steps after the checkpoint, the states differ"
        );
        assert!(
            sampled(&mut a) == sampled(&mut b),
            "{k} steps after the checkpoint ({ringing} landings ringing at it), the sampled \
             metrics differ"
        );
    }
}
