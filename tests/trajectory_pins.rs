//! Trajectory pins: short runs of the binary on every integrator, the Ewald far field, a schedule
//! and two threads, each pinned by the SHA-256 of its metrics CSV without the wall-time column.
//!
//! A refactoring that changes no behaviour keeps every pin. A change that moves a trajectory on
//! purpose (a new integrator default, a different draw of the noise) updates the pins in the same
//! commit and says so in its message. The metrics are written in Rust's shortest round-trip
//! format, so the minimum surface gap alone pins the positions to the last bit of its pair.

use coreshell_view::model::IntegratorKind;
use coreshell_view::presets;
use coreshell_view::simulation::Simulation;
use sha2::{Digest, Sha256};
use std::process::Command;

/// The pinned runs: a name, the binary's arguments, the expected hash.
const PINS: &[(&str, &[&str], &str)] = &[
    (
        "hard-sphere (auto, 06-C05)",
        &["--preset", "06-C05", "--duration", "2e-4", "--seed", "7"],
        "77d68bc6490bfaef283bcd0b327c6e2f63a848ab9621ba0158982ecf60406528",
    ),
    (
        "hard-sphere on two threads",
        &[
            "--preset",
            "06-C05",
            "--duration",
            "2e-4",
            "--seed",
            "7",
            "--set",
            "threads=2",
        ],
        "77d68bc6490bfaef283bcd0b327c6e2f63a848ab9621ba0158982ecf60406528",
    ),
    (
        "overdamped-implicit (auto, 06-C05-sigma15)",
        &[
            "--preset",
            "06-C05-sigma15",
            "--duration",
            "1e-4",
            "--seed",
            "3",
        ],
        "ec8b34f618b88b820ad5fa35b1ea427436f270d4e606e81cf0610ac3d9479391",
    ),
    (
        "overdamped-implicit at the hard-sphere step limits",
        &[
            "--preset",
            "06-C05-sigma15",
            "--duration",
            "1e-4",
            "--seed",
            "3",
            "--set",
            "implicit_limit_scale=1",
        ],
        "adcefea2cfa2d1b91a31fa830ae089fd0082325794fefeabb72c3855510c81b2",
    ),
    (
        "langevin",
        &["--preset", "06-C05", "--steps", "300", "--seed", "5"],
        "417b7ded24c8321741774e9b8696374b0c45528e7f7e0898cd1d43f69c0049ca",
    ),
    (
        "euler",
        &[
            "--preset",
            "06-C05",
            "--steps",
            "300",
            "--seed",
            "5",
            "--set",
            "integrator=euler",
        ],
        "e9f86a77ec968fc5ff75fc63c68c9e8b8f187eec1328ab6268bdd8356b849982",
    ),
    (
        "overdamped",
        &[
            "--preset",
            "06-C05",
            "--steps",
            "300",
            "--seed",
            "5",
            "--set",
            "integrator=overdamped",
        ],
        "99561afdf21e36f80ed49967af09715ae715973e5f7a4065b0811b93b45cc98c",
    ),
    (
        "langevin, inertial case 40-C40",
        &["--preset", "40-C40", "--steps", "200", "--seed", "11"],
        "835680c552551e0feb259730284f43785300b31ed5b0b15a415ca6112b193f93",
    ),
    (
        "Ewald far field, N = 2500",
        &[
            "--preset",
            "06-C05",
            "--steps",
            "20",
            "--seed",
            "2",
            "--set",
            "n_particles=2500",
        ],
        "c4ada9ca2fd8adbaa4343f1263b6feeaecf40af2b44eda6be548fc670c6547e0",
    ),
    (
        "schedule (edl-breakup)",
        &[
            "--preset",
            "edl-breakup",
            "--duration",
            "2e-4",
            "--seed",
            "1",
        ],
        "7e18d9332999fdd4e60b0957d947b652287576b19073c033f76e1bc3ba5b1e27",
    ),
    (
        "schedule at the hard-sphere step limits",
        &[
            "--preset",
            "edl-breakup",
            "--duration",
            "2e-4",
            "--seed",
            "1",
            "--set",
            "implicit_limit_scale=1",
        ],
        "7cf13ee0efba181411e5de6c89e1ea486b28b1e459d08cf62ebbb8a9e9fbe772",
    ),
    (
        "inertial-hard-sphere, a chain pressed by its pull",
        &[
            "--preset",
            PRESSED_CHAIN,
            "--seed",
            "4",
            "--set",
            "integrator=inertial-hard-sphere",
        ],
        "5bea799a1c7d80ad1ce647113eb237001d65615740f6b6970dc396e5b15d0871",
    ),
    (
        "inertial-implicit, a chain pressed by its pull",
        &[
            "--preset",
            PRESSED_CHAIN,
            "--seed",
            "4",
            "--set",
            "integrator=inertial-implicit",
        ],
        "1cdf899d1421705bbec9b0fe2d5c66fa184380220015c51ff922aa10bb67fc78",
    ),
];

/// The scene of the inertial paths' pins: a chain of five 40-C40 particles at contact, whose
/// dipole pull presses every contact, so that each step's solve holds contact loads
/// ([`the_inertial_pins_hold_contact_loads_on_every_step`]).
const PRESSED_CHAIN: &str = "tests/presets/pressed-chain.toml";

/// Runs the binary headless with a metrics CSV and returns the hash of the CSV without `wall_s`.
fn csv_hash(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(args)
        .args(["--headless", "-q", "--no-controls", "--metrics"])
        .arg(&csv)
        .output()
        .expect("run coreshell-view");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = header.iter().position(|c| *c == "wall_s").unwrap();
    let mut hasher = Sha256::new();
    let mut rows = 0;
    for line in std::iter::once(header.join(",").as_str()).chain(lines) {
        let kept: Vec<&str> = line
            .split(',')
            .enumerate()
            .filter(|(i, _)| *i != wall)
            .map(|(_, f)| f)
            .collect();
        hasher.update(kept.join(",").as_bytes());
        hasher.update(b"\n");
        rows += 1;
    }
    assert!(rows > 2, "{args:?}: only {rows} lines");
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn every_pinned_run_keeps_its_trajectory() {
    let mut moved = Vec::new();
    for (name, args, expected) in PINS {
        let got = csv_hash(args);
        if got != *expected {
            moved.push(format!("{name}: expected {expected}, got {got}"));
        }
    }
    assert!(
        moved.is_empty(),
        "trajectories moved:\n{}",
        moved.join("\n")
    );
}

/// The inertial pins run where loads are held: on every step of the pinned scene (through the
/// library, the same preset, seed and integrator) some contact of the chain is pressed. On
/// `inertial-hard-sphere` a bond carries a static load (`Simulation::hard_sphere_bonds`); on
/// `inertial-implicit` a pair sits in the pair law's well at the overlap of a compressive
/// end-of-step load (`Simulation::well_pairs`, negative balance gap). The solve's own held loads
/// are not exposed; these are what the run shows of them.
#[test]
fn the_inertial_pins_hold_contact_loads_on_every_step() {
    for (kind, set) in [
        (
            IntegratorKind::InertialHardSphere,
            "integrator=inertial-hard-sphere",
        ),
        (
            IntegratorKind::InertialImplicit,
            "integrator=inertial-implicit",
        ),
    ] {
        let mut preset = presets::load(PRESSED_CHAIN).unwrap();
        presets::apply_set(&mut preset, set).unwrap();
        presets::apply_set(&mut preset, "seed=4").unwrap();
        assert_eq!(preset.params.integrator, kind);
        let duration = preset.params.duration_s;
        let mut sim = Simulation::new(
            preset.params.clone(),
            preset.initial_positions_dp.as_deref(),
        )
        .unwrap();
        sim.set_horizon_s(duration);
        let (mut steps, mut loaded, mut most_pressed) = (0usize, 0usize, 0usize);
        while sim.time_s() < duration * (1.0 - 1e-9) {
            sim.step().expect("stable");
            steps += 1;
            let pressed = match kind {
                IntegratorKind::InertialHardSphere => sim
                    .hard_sphere_bonds()
                    .iter()
                    .filter(|b| b.load_n > 0.0)
                    .count(),
                _ => sim.well_pairs().iter().filter(|w| w.gap_m < 0.0).count(),
            };
            loaded += usize::from(pressed > 0);
            most_pressed = most_pressed.max(pressed);
        }
        eprintln!("{set}: {steps} steps, {loaded} with a pressed contact, up to {most_pressed}");
        assert!(steps >= 5, "{set}: {steps} steps");
        assert_eq!(loaded, steps, "{set}: steps without a pressed contact");
        assert!(
            most_pressed >= 2,
            "{set}: at most {most_pressed} pressed contacts"
        );
    }
}
