//! Named configurations for the work-precision benchmark: each is a list of `key=value`
//! assignments applied on top of the preset (the same checks as `--set`).
//!
//! A custom configuration is written `name:key=value;key=value`. The base they apply to is the
//! faithful path: a preset whose integrator is `auto` (the program's default) is benchmarked
//! with `integrator = langevin` unless a configuration sets the integrator; `default` is the
//! program's scene default (`integrator = auto`) and `faithful` BAOAB with the far field every
//! 100 steps.

use crate::presets::keys::{self, Value};
use crate::presets::{self, InputError, Preset};

/// A named configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Name shown in tables and figures.
    pub name: String,
    /// `key=value` assignments.
    pub assignments: Vec<String>,
}

/// The reference: BAOAB at the automatic step with the full dipole sum every step.
pub const REFERENCE: &str = "reference";

/// The shipped configurations: (name, assignments, what it is).
pub const NAMED: &[(&str, &[&str], &str)] = &[
    (
        REFERENCE,
        &["integrator=langevin", "dipole_far_every_steps=1"],
        "BAOAB, automatic step, full dipole sum every step",
    ),
    (
        "reference-half-dt",
        &[
            "integrator=langevin",
            "dipole_far_every_steps=1",
            "dt_fraction_of_contact_period=0.025",
            "dt_fraction_of_momentum_time=0.05",
        ],
        "the reference at half its step (shows the reference is converged)",
    ),
    (
        "default",
        &["integrator=auto"],
        "the program's scene default (integrator = auto: the fast path where inertia is negligible)",
    ),
    (
        "faithful",
        &["integrator=langevin"],
        "BAOAB at the automatic step, far field every 100 steps (the default where inertia matters)",
    ),
    (
        "mts-20",
        &["dipole_far_every_steps=20"],
        "far field every 20 steps",
    ),
    (
        "mts-1000",
        &["dipole_far_every_steps=1000"],
        "far field every 1000 steps",
    ),
    (
        "coarse-dt",
        &["dt_fraction_of_contact_period=0.1"],
        "defaults at twice the step (1/10 of the contact period)",
    ),
    (
        "euler",
        &["integrator=euler"],
        "the paper's explicit Euler scheme, far field every 100 steps",
    ),
    (
        "hard-sphere",
        &["integrator=hard-sphere"],
        "overdamped hard spheres, adaptive step (drift <= 0.01 d_p), Boltzmann-sampled bonds (no EDL)",
    ),
    (
        "hard-sphere-two-solves",
        &["integrator=hard-sphere", "hard_sphere_predict_step=false"],
        "the hard-sphere path with a deterministic solve for each step and a second with the noise",
    ),
    (
        "hard-sphere-tight",
        &["integrator=hard-sphere", "hard_sphere_max_drift_dp=0.0025"],
        "the hard-sphere path at a quarter of its drift limit",
    ),
    (
        "implicit",
        &["integrator=overdamped-implicit"],
        "overdamped, Hertz and EDL implicit per pair, adaptive step (drift <= 0.02 d_p at the default implicit_limit_scale), Boltzmann-sampled well gaps",
    ),
    (
        "inertial",
        &["integrator=inertial-hard-sphere"],
        "inertial hard spheres: exact drag and noise over an adaptive step (drift <= 0.01 d_p), contact loads held over the step, Boltzmann-sampled bonds (no EDL)",
    ),
    (
        "inertial-tight",
        &[
            "integrator=inertial-hard-sphere",
            "hard_sphere_max_drift_dp=0.0025",
        ],
        "the inertial hard-sphere path at a quarter of its drift limit",
    ),
    (
        "inertial-implicit",
        &["integrator=inertial-implicit"],
        "inertial, Hertz and EDL implicit per pair, adaptive step (drift <= 0.01 d_p), Boltzmann-sampled well gaps",
    ),
    (
        "implicit-tight",
        &[
            "integrator=overdamped-implicit",
            "hard_sphere_max_drift_dp=0.0025",
            "hard_sphere_max_noise_dp=0.00125",
        ],
        "the implicit path at a quarter of its drift limit and half its Brownian step",
    ),
    (
        "implicit-unscaled",
        &["integrator=overdamped-implicit", "implicit_limit_scale=1"],
        "the implicit path at the hard-sphere path's step limits (implicit_limit_scale = 1)",
    ),
];

/// The configurations run when none are named.
pub const DEFAULT_SET: &[&str] = &[
    REFERENCE,
    "reference-half-dt",
    "faithful",
    "mts-1000",
    "coarse-dt",
    "euler",
];

/// The controls of the step size, one or more per integrator: halving them all halves the step
/// of whichever integrator runs (a control at 0, "derived", stays derived and follows the halved
/// fractions).
const STEP_KEYS: &[&str] = &[
    "time_step_s",
    "dt_fraction_of_contact_period",
    "dt_fraction_of_momentum_time",
    "dt_fraction_of_overdamped_limit",
    "hard_sphere_max_drift_dp",
    "hard_sphere_max_noise_dp",
    "hard_sphere_max_step_s",
];

/// The name of [`half_step`]'s configuration.
pub fn half_step_name(name: &str) -> String {
    format!("{name}-half-step")
}

/// `config` at half its step: its assignments followed by every step control of `applied` (the
/// preset with `config` applied) halved. It shows whether a reference is converged.
pub fn half_step(config: &Config, applied: &Preset) -> Config {
    let mut assignments = config.assignments.clone();
    for name in STEP_KEYS {
        let key = keys::find(name).expect("a step control is a key");
        if let Value::Real(v) = (key.get)(&applied.params)
            && v > 0.0
        {
            assignments.push(format!("{name}={:?}", v / 2.0));
        }
    }
    Config {
        name: half_step_name(&config.name),
        assignments,
    }
}

/// Parses a configuration name or a `name:key=value;...` definition.
pub fn parse(spec: &str) -> Result<Config, InputError> {
    if let Some((name, body)) = spec.split_once(':') {
        let assignments: Vec<String> = body
            .split(';')
            .map(str::trim)
            .filter(|a| !a.is_empty())
            .map(String::from)
            .collect();
        return Ok(Config {
            name: name.to_string(),
            assignments,
        });
    }
    NAMED
        .iter()
        .find(|(n, _, _)| *n == spec)
        .map(|(n, a, _)| Config {
            name: n.to_string(),
            assignments: a.iter().map(|s| s.to_string()).collect(),
        })
        .ok_or_else(|| {
            let names: Vec<_> = NAMED.iter().map(|(n, _, _)| *n).collect();
            InputError::new(
                "--configs",
                format!(
                    "'{spec}' is not a configuration; use one of {} or name:key=value;key=value",
                    names.join(", ")
                ),
            )
        })
}

/// The preset with a configuration applied.
pub fn apply(preset: &Preset, config: &Config) -> Result<Preset, InputError> {
    let mut p = preset.clone();
    for a in &config.assignments {
        presets::apply_assignment(&mut p, a, &format!("--configs {}", config.name))?;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_step_halves_the_step_of_the_faithful_and_the_hard_sphere_paths() {
        let preset = presets::load("06-C05").unwrap();
        for (name, check) in [
            ("faithful", "dt_fraction_of_contact_period"),
            ("hard-sphere-tight", "hard_sphere_max_drift_dp"),
        ] {
            let config = parse(name).unwrap();
            let full = apply(&preset, &config).unwrap();
            let half_config = half_step(&config, &full);
            assert_eq!(half_config.name, format!("{name}-half-step"));
            let half = apply(&preset, &half_config).unwrap();
            let key = keys::find(check).unwrap();
            let (Value::Real(a), Value::Real(b)) =
                ((key.get)(&full.params), (key.get)(&half.params))
            else {
                panic!("{check} is not real")
            };
            assert_eq!(b, a / 2.0, "{name}: {check}");
            // Everything else the configuration sets is kept.
            assert_eq!(half.params.integrator, full.params.integrator);
            if name == "faithful" {
                let dt = |p: &Preset| {
                    crate::simulation::Simulation::new(p.params.clone(), None)
                        .unwrap()
                        .dt_s()
                };
                assert!((dt(&half) / dt(&full) - 0.5).abs() < 1e-12);
            }
        }
    }
}
