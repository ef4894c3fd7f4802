//! The fast paths (hard spheres, implicit pairs) stress-tested: every shipped preset with the
//! double layer on its fast path, and the paper's smallest and largest particles at the largest
//! drift and noise steps the presets accept, dilute and dense. Every run must complete with
//! finite metrics, no overlap beyond the Hertz scale (1 nm) and no step left with an unconverged
//! Newton solve (the run summary counts them).
//!
//! It guards against three faults of the fast paths:
//! * the inversion of a load above the EDL force at contact cycling between the EDL and Hertz
//!   branches of the pair law (41-C40-sigma20 and 48-C40-sigma20 on their fast path: a blow-up
//!   at the default settings, or 40 Newton iterations a step);
//! * on the implicit path at drift and noise limits of 0.1 d_p, an explicit (weak) pair passing
//!   into contact unresisted within one step, an overlap of up to 0.2 R that a guard looking only
//!   at the force pass (which holds no contact force on these paths) would not see;
//! * on the hard-sphere path at a drift limit of 0.1 d_p, the guard stopping a legitimate step
//!   (a predicted step may pass the drift limit by half).

use std::process::Command;

/// Runs the binary; returns its exit code, stderr and the smallest surface gap of the metrics.
fn run(preset: &str, extra: &[&str]) -> (Option<i32>, String, f64) {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("m.csv");
    let mut args = vec![
        "--preset",
        preset,
        "--headless",
        "--metrics",
        csv.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = Command::new(env!("CARGO_BIN_EXE_coreshell-view"))
        .args(&args)
        .output()
        .expect("run coreshell-view");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let table = std::fs::read_to_string(&csv).unwrap_or_default();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let gap_col = header.iter().position(|h| *h == "min_surface_gap_m");
    let mut min_gap = f64::INFINITY;
    for line in lines {
        assert!(
            !line.contains("NaN") && !line.to_lowercase().contains("inf"),
            "{preset} {extra:?}: {line}"
        );
        let v: f64 = line
            .split(',')
            .nth(gap_col.expect("a gap column"))
            .unwrap()
            .parse()
            .unwrap();
        min_gap = min_gap.min(v);
    }
    (o.status.code(), err, min_gap)
}

fn assert_physical(preset: &str, extra: &[&str]) {
    let (code, err, min_gap) = run(preset, extra);
    assert_eq!(code, Some(0), "{preset} {extra:?}: {err}");
    assert!(
        !err.contains("unconverged") || err.contains(" 0 steps left unconverged"),
        "{preset} {extra:?}: {err}"
    );
    assert!(
        min_gap > -1e-9,
        "{preset} {extra:?}: an overlap of {:.3e} m",
        -min_gap
    );
}

#[test]
fn every_double_layer_preset_runs_its_fast_path_at_the_defaults() {
    for preset in [
        "06-C05-sigma10",
        "06-C05-sigma15",
        "15-C05-sigma3",
        "120-C40-sigma5",
        "41-C40-sigma20",
        "48-C40-sigma20",
        "edl-breakup",
    ] {
        assert_physical(
            preset,
            &["--fast", "--duration", "1e-4", "--set", "n_particles=120"],
        );
    }
}

#[test]
fn the_fast_paths_at_their_largest_steps_stay_physical() {
    for (preset, integrator) in [
        ("06-C05", "hard-sphere"),
        ("40-C40", "hard-sphere"),
        ("06-C05-sigma15", "overdamped-implicit"),
        ("41-C40-sigma20", "overdamped-implicit"),
        ("48-C40-sigma20", "overdamped-implicit"),
    ] {
        for volume_fraction in ["0.05", "0.3"] {
            assert_physical(
                preset,
                &[
                    "--duration",
                    "5e-4",
                    "--set",
                    &format!("integrator={integrator}"),
                    "--set",
                    "n_particles=80",
                    "--set",
                    &format!("volume_fraction={volume_fraction}"),
                    "--set",
                    "hard_sphere_max_drift_dp=0.1",
                    "--set",
                    "hard_sphere_max_noise_dp=0.1",
                ],
            );
        }
    }
}
