//! Helpers shared by the integration tests: the real Rerun CLI for recordings, the Boltzmann
//! oracle of a loaded bond ([`boltzmann`]), runs to checkpoints on threads of seeds
//! ([`checkpoints`]), and start positions.
#![allow(dead_code)]

pub mod boltzmann;
pub mod checkpoints;
pub mod paired;

use coreshell_view::model::{IntegratorKind, Parameters};
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus};
use std::time::{Duration, Instant};

/// The `time_s` (first column) of a metrics CSV's last row.
pub fn last_row_time_s(table: &str) -> f64 {
    let last = table.lines().last().expect("a row");
    let first = last.split(',').next().expect("a column");
    first
        .parse()
        .unwrap_or_else(|e| panic!("time_s of the last row {last:?}: {e}"))
}

/// Waits for `child` to exit, at most `patience`; None when it had not, after killing it (the
/// caller fails with what it knows of the run).
pub fn wait_within(child: &mut Child, patience: Duration) -> Option<ExitStatus> {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        if start.elapsed() > patience {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The Rerun 0.36.3 CLI: `RERUN_BIN`, else `~/.cache/rerun-venv/bin/rerun` (where `.ci/run`
/// installs it), else `rerun` on `PATH`. Panics with install instructions when there is none.
pub fn rerun_bin() -> PathBuf {
    if let Some(bin) = std::env::var_os("RERUN_BIN") {
        return PathBuf::from(bin);
    }
    if let Some(home) = std::env::var_os("HOME") {
        let venv = Path::new(&home).join(".cache/rerun-venv/bin/rerun");
        if venv.is_file() {
            return venv;
        }
    }
    let on_path = std::env::var_os("PATH").and_then(|path| {
        std::env::split_paths(&path)
            .map(|dir| dir.join("rerun"))
            .find(|candidate| candidate.is_file())
    });
    on_path.unwrap_or_else(|| {
        panic!(
            "these tests need the Rerun 0.36.3 CLI: set RERUN_BIN, or \
             `python3 -m venv ~/.cache/rerun-venv && ~/.cache/rerun-venv/bin/pip install \
             rerun-sdk==0.36.3`"
        )
    })
}

/// Runs `rerun <args>` and returns (success, stdout + stderr).
pub fn rerun(args: &[&str], file: &Path) -> (bool, String) {
    let output = Command::new(rerun_bin())
        .args(args)
        .arg(file)
        .env("RERUN_ANALYTICS", "false")
        .output()
        .expect("the rerun CLI runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.success(), text)
}

/// A head-to-tail pair run at 40x its contact step with explicit Euler: the magnetic pull
/// overshoots into a deep overlap and the stability guard stops the run (exit code 3).
pub const BLOW_UP_SCENE: &[&str] = &[
    "--preset",
    "tests/presets/two-touching.toml",
    "--set",
    "time_step_s=2e-7",
    "--set",
    "integrator=euler",
    "--set",
    "duration_s=1e-4",
    "--set",
    "sample_interval_s=2e-7",
];

/// Relative standard deviation of one 3-D squared displacement `|dr|^2` of an isotropic Gaussian
/// displacement: `Var(|dr|^2) = 3 * 2 s^4` against the mean `3 s^2`, so `sqrt(6) / 3`.
pub const REL_SD_SQUARED_DISPLACEMENT: f64 = 0.816_496_580_927_726;

/// The rms length of a set of vectors.
pub fn rms(a: &[DVec3]) -> f64 {
    (a.iter().map(|x| x.length_squared()).sum::<f64>() / a.len() as f64).sqrt()
}

/// rms |a - b| / rms |b|: the relative rms error of forces `a` against the reference `b`.
pub fn relative_rms_error(a: &[DVec3], b: &[DVec3]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length_squared())
        .sum();
    (num / a.len() as f64).sqrt() / rms(b)
}

/// A start of `n` particles, in diameters: the `cluster` first, then the rest on a grid 3
/// diameters apart from (5, 5, 2), 8 x 8 per layer, away from a cluster placed at x, y < 4.
pub fn cluster_and_grid(cluster: &[DVec3], n: usize) -> Vec<DVec3> {
    let grid = (0..n - cluster.len()).map(|m| {
        DVec3::new(
            5.0 + 3.0 * (m % 8) as f64,
            5.0 + 3.0 * ((m / 8) % 8) as f64,
            2.0 + 3.0 * (m / 64) as f64,
        )
    });
    cluster.iter().copied().chain(grid).collect()
}

/// The surface gap, m, at which the repulsion `law` of a head-to-tail pair of contact distance
/// `d` balances its dipole pull `6 P / (d + h)^4` (energy `-2 P / r^3`, `P` the dipole
/// prefactor), by bisection on (0, 30 nm).
pub fn head_to_tail_balance_gap_m(
    law: &coreshell_view::forces::pair_law::PairLaw,
    dipole_prefactor: f64,
    d: f64,
) -> f64 {
    let pull = |h: f64| 6.0 * dipole_prefactor / (d + h).powi(4);
    let (mut lo, mut hi) = (0.0, 30e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if law.force_n(mid) > pull(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The surface gap of particles 0 and 1 of `sim` (minimum image), m.
pub fn pair_gap_m(sim: &coreshell_view::simulation::Simulation) -> f64 {
    let p = &sim.state().position_m;
    sim.periodic_box().minimum_image(p[1] - p[0]).length() - sim.params().particle_diameter_m
}

/// A 40-C40 pair (d_p = d_c = 4 um, last-approach Stokes number 1.3) alone in a large box, on
/// `integrator`, with or without the Brownian force.
pub fn pair_40(integrator: IntegratorKind, brownian: bool) -> Parameters {
    Parameters {
        particle_diameter_m: 4e-6,
        core_diameter_m: 4e-6,
        n_particles: 2,
        volume_fraction: 1e-6,
        integrator,
        brownian_force: brownian,
        dipole_far_every_steps: 1,
        sample_interval_s: 1e-3,
        duration_s: 1e-3,
        threads: 1,
        ..Parameters::default()
    }
}
