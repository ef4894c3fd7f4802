//! The rows of `bench stress` ([`rows`]) and the estimate of each long row's wall time, from
//! which its timeout follows ([`Row::timeout`]).
//!
//! The rows: steps of 10x and 100x the stable one on every integrator; sigma = 100 mC/m^2 with
//! a 0.3 nm Debye length; volume fractions 0.1-0.4; N = 10^5; particles exactly on the periodic
//! boundary; box-spanning chains; every integrator on every preset; each EDL preset soaked. The
//! default keeps the suite to minutes (the preset rows at N = 50 for 1e-4 s, a fixed-step
//! integrator for at most [`DEFAULT_STEP_BUDGET`] steps, the soaks for 1e-5 s); `--long` runs
//! every preset at its own N for 1e-4 s and each EDL preset's soak for 1 s.
//!
//! A preset or soak row carries the estimate of its wall time (`--list-presets`' model,
//! [`crate::presets::listing::estimated_wall_s`], with the row's integrator and N), and may run
//! [`BUDGET_FACTOR`] times that before it is killed as a violation, or `--row-timeout` if that
//! is longer: a `--long` soak of a large EDL preset takes hours, not the ten minutes that bound
//! the short rows. `bench stress --long --list` shows every row's estimate and the total.

use super::stress::{INTEGRATORS, Row, strings};
use crate::model::IntegratorKind;
use crate::presets::listing::estimated_wall_s;
use crate::presets::{self, EMBEDDED, InputError, Preset};
use crate::simulation::Simulation;

/// How many times its estimated wall time a row may run before it is killed: the estimate's
/// model is a lower bound for unmeasured adaptive cases (`docs/speed-and-accuracy.md`).
pub const BUDGET_FACTOR: f64 = 4.0;

/// The estimated wall time of `preset` run with `integrator`, the assignment `n` (if any) and
/// `duration` (seconds, as text), s.
fn estimate_s(preset: &Preset, integrator: &str, n: Option<&str>, duration: &str) -> Option<f64> {
    let mut p = preset.clone();
    presets::apply_assignment(&mut p, &format!("integrator={integrator}"), "bench stress").ok()?;
    if let Some(n) = n {
        presets::apply_assignment(&mut p, n, "bench stress").ok()?;
    }
    estimated_wall_s(&p, duration.parse().ok()?)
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
                    budget_s: None,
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
            budget_s: None,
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
            budget_s: None,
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
        budget_s: None,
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
                budget_s: None,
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
            let budget_s = estimate_s(&preset, integrator, sweep_n, &sweep_s);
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
                budget_s,
            });
        }
        if presets::fast_integrator(&preset) == IntegratorKind::OverdampedImplicit {
            let duration = if long { "1" } else { "1e-5" };
            let mut args = strings(&["--preset", name]);
            if let Some(n) = sweep_n {
                args.extend(set(n.into()));
            }
            args.extend(strings(&["--duration", duration]));
            let budget_s = estimate_s(&preset, "auto", sweep_n, duration);
            out.push(Row {
                name: format!("soak-{name}"),
                what: format!("EDL preset soaked for {duration} s at integrator = auto"),
                args,
                files: Vec::new(),
                save: false,
                must_refuse: false,
                budget_s,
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

    /// The issue's long rows: N = 10^5, every preset at its own N for 1e-4 s on every
    /// integrator, every EDL preset soaked for 1 s, each long row with a budget of its own.
    #[test]
    fn the_long_rows_are_the_issues_with_a_budget_each() {
        let rows = rows(true).unwrap();
        assert!(rows.iter().any(|r| {
            r.name == "n-100000"
                && r.args
                    .windows(2)
                    .any(|w| w == ["--set", "n_particles=100000"])
        }));
        for (name, _, _) in EMBEDDED {
            let preset = presets::load(name).unwrap();
            for integrator in INTEGRATORS {
                let row = rows
                    .iter()
                    .find(|r| r.name == format!("preset-{name}-{integrator}"))
                    .unwrap();
                assert!(
                    !row.args.iter().any(|a| a.starts_with("n_particles")),
                    "{name}"
                );
                assert!(row.args.windows(2).any(|w| w == ["--duration", "1e-4"]));
                // A row the program refuses (hard spheres with a double layer) has no estimate.
                let mut p = preset.clone();
                let runs =
                    presets::apply_assignment(&mut p, &format!("integrator={integrator}"), "t")
                        .is_ok()
                        && Simulation::new(p.params, p.initial_positions_dp.as_deref()).is_ok();
                assert_eq!(row.budget_s.is_some_and(|b| b > 0.0), runs, "{}", row.name);
            }
            let soak = rows.iter().find(|r| r.name == format!("soak-{name}"));
            let edl = presets::fast_integrator(&preset) == IntegratorKind::OverdampedImplicit;
            assert_eq!(soak.is_some(), edl, "{name}");
            if let Some(soak) = soak {
                assert!(soak.args.windows(2).any(|w| w == ["--duration", "1"]));
                let budget = soak.budget_s.unwrap();
                let timeout = soak.timeout(std::time::Duration::from_secs(600));
                assert!(timeout.as_secs_f64() >= BUDGET_FACTOR * budget - 1e-6);
            }
        }
    }

    #[test]
    fn the_generated_presets_parse() {
        for (text, n) in [boundary_preset(), spanning_chains_preset()] {
            let p = presets::parse(&text, "stress", "stress").unwrap();
            assert_eq!(p.initial_positions_dp.unwrap().len(), n);
        }
    }
}
