//! The user-facing parameter keys: name (with its unit), allowed range, and how it maps onto the
//! SI [`Parameters`]. Preset files and `--set key=value` both go through this table, so a value is
//! checked the same way wherever it comes from.

use crate::model::{DipoleFarSum, IntegratorKind, NoiseIncrement, Parameters};
use std::fmt;

/// A value as written by the user.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// An integer.
    Int(i64),
    /// A boolean.
    Bool(bool),
    /// A word.
    Text(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Int(x) => write!(f, "{x}"),
            Value::Bool(x) => write!(f, "{x}"),
            Value::Text(x) => write!(f, "\"{}\"", super::error::cut(x)),
        }
    }
}

/// What a key accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number in `min ..= max`; `min_exclusive` makes the lower bound strict.
    Real {
        /// Lower bound.
        min: f64,
        /// Upper bound (inclusive).
        max: f64,
        /// Whether the lower bound is excluded.
        min_exclusive: bool,
    },
    /// An integer in `min ..= max`.
    Int {
        /// Lower bound.
        min: i64,
        /// Upper bound.
        max: i64,
    },
    /// true or false.
    Bool,
    /// One of a list of words.
    Choice(&'static [&'static str]),
}

impl Kind {
    /// The allowed range, as shown in error messages.
    pub fn allowed(&self, unit: &str) -> String {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        match self {
            Kind::Real {
                min,
                max,
                min_exclusive,
            } => {
                let op = if *min_exclusive { "<" } else { "<=" };
                format!("a number with {min} {op} value <= {max}{unit}")
            }
            Kind::Int { min, max } => format!("an integer with {min} <= value <= {max}"),
            Kind::Bool => "true or false".to_string(),
            Kind::Choice(words) => format!("one of {}", words.join(", ")),
        }
    }

    /// Checks a value, converting integers to reals where a real is expected.
    pub fn check(&self, v: &Value) -> Option<Value> {
        match (self, v) {
            (
                Kind::Real {
                    min,
                    max,
                    min_exclusive,
                },
                Value::Real(_) | Value::Int(_),
            ) => {
                let x = match v {
                    Value::Real(x) => *x,
                    Value::Int(i) => *i as f64,
                    _ => unreachable!(),
                };
                let above = if *min_exclusive { x > *min } else { x >= *min };
                (x.is_finite() && above && x <= *max).then_some(Value::Real(x))
            }
            (Kind::Int { min, max }, Value::Int(i)) => (i >= min && i <= max).then_some(v.clone()),
            (Kind::Bool, Value::Bool(_)) => Some(v.clone()),
            (Kind::Choice(words), Value::Text(t)) => {
                words.contains(&t.as_str()).then_some(v.clone())
            }
            _ => None,
        }
    }
}

/// One parameter key.
pub struct Key {
    /// The name, with its unit where one applies.
    pub name: &'static str,
    /// Unit, for messages and listings ("" when dimensionless).
    pub unit: &'static str,
    /// One line of help.
    pub help: &'static str,
    /// What it accepts.
    pub kind: Kind,
    /// Whether a schedule may change it during a run.
    pub schedulable: bool,
    /// Reads the value from the parameters, in the key's unit.
    pub get: fn(&Parameters) -> Value,
    /// Writes a checked value into the parameters (converting to SI).
    pub set: fn(&mut Parameters, &Value),
}

fn real(v: &Value) -> f64 {
    match v {
        Value::Real(x) => *x,
        Value::Int(i) => *i as f64,
        _ => unreachable!("checked by Kind::check"),
    }
}
fn int(v: &Value) -> i64 {
    match v {
        Value::Int(i) => *i,
        _ => unreachable!("checked by Kind::check"),
    }
}
fn boolean(v: &Value) -> bool {
    match v {
        Value::Bool(b) => *b,
        _ => unreachable!("checked by Kind::check"),
    }
}

const fn positive(max: f64) -> Kind {
    Kind::Real {
        min: 0.0,
        max,
        min_exclusive: true,
    }
}
const fn non_negative(max: f64) -> Kind {
    Kind::Real {
        min: 0.0,
        max,
        min_exclusive: false,
    }
}

macro_rules! real_key {
    ($name:literal, $unit:literal, $help:literal, $kind:expr, $sched:literal, $field:ident, $scale:expr) => {
        Key {
            name: $name,
            unit: $unit,
            help: $help,
            kind: $kind,
            schedulable: $sched,
            get: |p| Value::Real(p.$field / $scale),
            set: |p, v| p.$field = real(v) * $scale,
        }
    };
}
macro_rules! int_key {
    ($name:literal, $unit:literal, $help:literal, $min:expr, $max:expr, $field:ident, $ty:ty) => {
        Key {
            name: $name,
            unit: $unit,
            help: $help,
            kind: Kind::Int {
                min: $min,
                max: $max,
            },
            schedulable: false,
            get: |p| Value::Int(p.$field as i64),
            set: |p, v| p.$field = int(v) as $ty,
        }
    };
}
macro_rules! bool_key {
    ($name:literal, $help:literal, $sched:literal, $field:ident) => {
        Key {
            name: $name,
            unit: "",
            help: $help,
            kind: Kind::Bool,
            schedulable: $sched,
            get: |p| Value::Bool(p.$field),
            set: |p, v| p.$field = boolean(v),
        }
    };
}

/// Every key, in the order listings show them.
pub static KEYS: &[Key] = &[
    real_key!(
        "particle_diameter_um",
        "um",
        "particle (core + shell) diameter d_p",
        positive(1000.0),
        false,
        particle_diameter_m,
        1e-6
    ),
    real_key!(
        "core_diameter_um",
        "um",
        "magnetic core diameter d_c (at most d_p)",
        non_negative(1000.0),
        false,
        core_diameter_m,
        1e-6
    ),
    real_key!(
        "core_density_kg_per_m3",
        "kg/m^3",
        "core (iron) density",
        positive(1e5),
        false,
        core_density_kg_per_m3,
        1.0
    ),
    real_key!(
        "shell_density_kg_per_m3",
        "kg/m^3",
        "shell (silica) density",
        positive(1e5),
        false,
        shell_density_kg_per_m3,
        1.0
    ),
    real_key!(
        "magnetisation_A_per_m",
        "A/m",
        "core magnetisation M (moment M V_core along +z)",
        non_negative(1e7),
        false,
        core_magnetisation_a_per_m,
        1.0
    ),
    real_key!(
        "shell_youngs_modulus_GPa",
        "GPa",
        "Young's modulus of the shell, used for every contact",
        positive(1e4),
        false,
        shell_youngs_modulus_pa,
        1e9
    ),
    real_key!(
        "shell_poisson_ratio",
        "",
        "Poisson's ratio of the shell",
        non_negative(0.49),
        false,
        shell_poisson_ratio,
        1.0
    ),
    real_key!(
        "viscosity_Pa_s",
        "Pa s",
        "fluid viscosity eta",
        positive(1e3),
        false,
        viscosity_pa_s,
        1.0
    ),
    real_key!(
        "temperature_K",
        "K",
        "temperature T (0: no Brownian force)",
        non_negative(1e4),
        false,
        temperature_k,
        1.0
    ),
    real_key!(
        "relative_permittivity",
        "",
        "relative permittivity of the fluid",
        Kind::Real {
            min: 1.0,
            max: 1e3,
            min_exclusive: false
        },
        false,
        relative_permittivity,
        1.0
    ),
    real_key!(
        "debye_length_nm",
        "nm",
        "Debye length 1/kappa",
        positive(1e4),
        true,
        debye_length_m,
        1e-9
    ),
    real_key!(
        "surface_charge_mC_per_m2",
        "mC/m^2",
        "surface charge density sigma (0: EDL off)",
        non_negative(1000.0),
        true,
        surface_charge_c_per_m2,
        1e-3
    ),
    int_key!(
        "n_particles",
        "",
        "number of particles N",
        1,
        10_000_000,
        n_particles,
        usize
    ),
    real_key!(
        "volume_fraction",
        "",
        "solid volume fraction phi (sets the box, eq. 9)",
        positive(0.5),
        false,
        volume_fraction,
        1.0
    ),
    bool_key!(
        "field_on",
        "applied field on (moments along +z) or off (moments zero)",
        true,
        field_on
    ),
    bool_key!(
        "magnetic_force",
        "dipole-dipole force (eq. 6)",
        false,
        magnetic_force
    ),
    bool_key!(
        "contact_force",
        "Hertz contact force (eq. 2)",
        false,
        contact_force
    ),
    bool_key!("drag_force", "Stokes drag (eq. 3)", false, drag_force),
    bool_key!(
        "brownian_force",
        "Brownian force (eq. 4)",
        false,
        brownian_force
    ),
    real_key!(
        "edl_cutoff_debye_lengths",
        "Debye lengths",
        "surface gap beyond which the EDL force is dropped",
        Kind::Real {
            min: 1.0,
            max: 100.0,
            min_exclusive: false
        },
        false,
        edl_cutoff_debye_lengths,
        1.0
    ),
    real_key!(
        "dipole_cutoff_dp",
        "d_p",
        "dipole cut-off (0: all pairs, minimum image)",
        non_negative(1e6),
        false,
        dipole_cutoff_dp,
        1.0
    ),
    int_key!(
        "dipole_far_every_steps",
        "steps",
        "multiple time stepping: recompute the dipole far field every n steps (1: every step)",
        1,
        1_000_000,
        dipole_far_every_steps,
        u32
    ),
    real_key!(
        "dipole_far_max_drift_dp",
        "d_p",
        "multiple time stepping: also recompute the far field once a particle has moved this far",
        positive(10.0),
        false,
        dipole_far_max_drift_dp,
        1.0
    ),
    real_key!(
        "dipole_near_inner_dp",
        "d_p",
        "near/far dipole switch: inner radius",
        Kind::Real {
            min: 1.0,
            max: 1e3,
            min_exclusive: false
        },
        false,
        dipole_near_inner_dp,
        1.0
    ),
    real_key!(
        "dipole_near_outer_dp",
        "d_p",
        "near/far dipole switch: outer radius (above the inner one)",
        Kind::Real {
            min: 1.0,
            max: 1e3,
            min_exclusive: true
        },
        false,
        dipole_near_outer_dp,
        1.0
    ),
    Key {
        name: "hard_sphere_noise",
        unit: "",
        help: "adaptive integrators: Brownian displacement, euler (a fresh draw per step), leimkuhler-matthews (the mean of this step's and the next step's draws: stiff explicit modes sampled exactly) or auto (leimkuhler-matthews on hard-sphere, euler on overdamped-implicit)",
        kind: Kind::Choice(&["euler", "leimkuhler-matthews", "auto"]),
        schedulable: false,
        get: |p| Value::Text(p.hard_sphere_noise.name().to_string()),
        set: |p, v| {
            if let Value::Text(t) = v {
                p.hard_sphere_noise = NoiseIncrement::from_name(t).expect("checked by Kind::check");
            }
        },
    },
    Key {
        name: "dipole_far_sum",
        unit: "",
        help: "dipole far field: minimum-image (all pairs), ewald (particle mesh), auto (ewald from N = 2000)",
        kind: Kind::Choice(&["minimum-image", "ewald", "auto"]),
        schedulable: false,
        get: |p| Value::Text(p.dipole_far_sum.name().to_string()),
        set: |p, v| {
            if let Value::Text(t) = v {
                p.dipole_far_sum = DipoleFarSum::from_name(t).expect("checked by Kind::check");
            }
        },
    },
    Key {
        name: "integrator",
        unit: "",
        help: "time integrator (auto: hard-sphere or overdamped-implicit where inertia is negligible, else langevin)",
        kind: Kind::Choice(&[
            "auto",
            "euler",
            "langevin",
            "overdamped",
            "hard-sphere",
            "overdamped-implicit",
        ]),
        schedulable: false,
        get: |p| Value::Text(p.integrator.name().to_string()),
        set: |p, v| {
            if let Value::Text(t) = v {
                p.integrator = IntegratorKind::from_name(t).expect("checked by Kind::check");
            }
        },
    },
    real_key!(
        "time_step_s",
        "s",
        "time step (0: derived from the case)",
        non_negative(1.0),
        false,
        time_step_s,
        1.0
    ),
    real_key!(
        "dt_fraction_of_contact_period",
        "",
        "automatic inertial step as a fraction of the contact period",
        Kind::Real {
            min: 0.0,
            max: 0.5,
            min_exclusive: true
        },
        false,
        dt_fraction_of_contact_period,
        1.0
    ),
    real_key!(
        "dt_fraction_of_momentum_time",
        "",
        "automatic inertial step as a fraction of m/gamma",
        positive(10.0),
        false,
        dt_fraction_of_momentum_time,
        1.0
    ),
    real_key!(
        "dt_fraction_of_overdamped_limit",
        "",
        "automatic overdamped step as a fraction of gamma/k",
        positive(1.0),
        false,
        dt_fraction_of_overdamped_limit,
        1.0
    ),
    real_key!(
        "hard_sphere_max_drift_dp",
        "",
        "adaptive integrators (hard-sphere, overdamped-implicit): largest drift in one step, particle diameters",
        positive(0.1),
        false,
        hard_sphere_max_drift_dp,
        1.0
    ),
    real_key!(
        "hard_sphere_bond_reach_dp",
        "",
        "hard-sphere stepper: the analysis counts a pair within this gap of contact as a possible bond, particle diameters (0: the drift limit)",
        non_negative(0.05),
        false,
        hard_sphere_bond_reach_dp,
        1.0
    ),
    real_key!(
        "hard_sphere_max_noise_dp",
        "",
        "adaptive integrators: rms Brownian displacement per component in the longest step, particle diameters",
        positive(0.1),
        false,
        hard_sphere_max_noise_dp,
        1.0
    ),
    bool_key!(
        "hard_sphere_predict_step",
        "adaptive integrators: predict the step from the last drift (one load solve per step)",
        false,
        hard_sphere_predict_step
    ),
    real_key!(
        "hard_sphere_max_step_s",
        "s",
        "adaptive integrators: largest step (0: the Brownian limit)",
        non_negative(1.0),
        false,
        hard_sphere_max_step_s,
        1.0
    ),
    real_key!(
        "implicit_load_tolerance",
        "",
        "overdamped-implicit: Newton tolerance on each pair load, in units of F_ht",
        positive(1e-2),
        false,
        implicit_load_tolerance,
        1.0
    ),
    real_key!(
        "implicit_weak_relaxation",
        "",
        "overdamped-implicit: pairs with 2 k dt / gamma below this are explicit (0: all implicit)",
        Kind::Real {
            min: 0.0,
            max: 1.5,
            min_exclusive: false
        },
        false,
        implicit_weak_relaxation,
        1.0
    ),
    real_key!(
        "implicit_limit_scale",
        "",
        "overdamped-implicit: its adaptive step limits (hard_sphere_max_drift_dp, hard_sphere_max_noise_dp) times this (1: the hard-sphere path's)",
        Kind::Real {
            min: 1.0,
            max: 8.0,
            min_exclusive: false
        },
        false,
        implicit_limit_scale,
        1.0
    ),
    real_key!(
        "duration_s",
        "s",
        "simulated time",
        positive(1e6),
        false,
        duration_s,
        1.0
    ),
    real_key!(
        "sample_interval_s",
        "s",
        "interval between metric samples (CSV rows) (0: 100 per run)",
        non_negative(1e6),
        false,
        sample_interval_s,
        1.0
    ),
    real_key!(
        "frame_interval_s",
        "s",
        "interval between viewer frames (0: about 200 per run)",
        non_negative(1e6),
        false,
        frame_interval_s,
        1.0
    ),
    int_key!(
        "seed",
        "",
        "seed of the arrangement and the noise",
        0,
        i64::MAX,
        seed,
        u64
    ),
    int_key!(
        "threads",
        "",
        "threads for the pair sums, the near-pair pass and the hard-sphere load solve (0: every core); results depend on it, reproducibly",
        0,
        1024,
        threads,
        usize
    ),
    real_key!(
        "neighbour_skin_dp",
        "d_p",
        "Verlet-list skin",
        positive(10.0),
        false,
        neighbour_skin_dp,
        1.0
    ),
    real_key!(
        "guard_max_overlap_fraction_of_radius",
        "R",
        "stability guard: largest Hertz overlap",
        positive(1.0),
        false,
        guard_max_overlap_fraction_of_radius,
        1.0
    ),
    real_key!(
        "guard_max_step_fraction_of_skin",
        "skin",
        "stability guard: largest displacement per step",
        positive(0.5),
        false,
        guard_max_step_fraction_of_skin,
        1.0
    ),
    real_key!(
        "aligned_gap_max_dp",
        "d_p",
        "aligned chains: largest surface gap of a bond",
        non_negative(10.0),
        false,
        aligned_gap_max_dp,
        1.0
    ),
    real_key!(
        "aligned_angle_max_deg",
        "deg",
        "aligned chains: largest bond angle to the field",
        non_negative(90.0),
        false,
        aligned_angle_max_deg,
        1.0
    ),
];

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Key({})", self.name)
    }
}

/// The key of a name.
pub fn find(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// The closest key name, for "did you mean" hints.
pub fn closest(name: &str) -> Option<&'static str> {
    KEYS.iter()
        .map(|k| (strsim::jaro_winkler(name, k.name), k.name))
        .filter(|(score, _)| *score > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n)
}

/// Every parameter as `key = value  # [unit] help; allowed: range` lines, for listings and the
/// recording.
pub fn describe(p: &Parameters) -> String {
    let mut out = String::new();
    for k in KEYS {
        let unit = if k.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", k.unit)
        };
        // What `auto` resolves to at these parameters (a schedule or live control that switches
        // the double layer moves it between the two overdamped paths).
        let resolved = if k.name == "integrator" && p.integrator == IntegratorKind::Auto {
            format!("; here {}", p.integrator_in_use().name())
        } else {
            String::new()
        };
        out.push_str(&format!(
            "{} = {}  #{} {}; allowed: {}{resolved}\n",
            k.name,
            (k.get)(p),
            unit,
            k.help,
            k.kind.allowed(k.unit)
        ));
    }
    out
}
