//! Presets: the only code that reads input files. A preset is a versioned TOML file naming a case
//! of the paper (or a demo), its parameters, an optional schedule of changes during the run and
//! optional explicit initial positions. Every value is checked against [`keys::KEYS`].
//!
//! ```toml
//! format_version = 1
//! description = "Fig. 5-8 EDL case, 0.5 um core, RST 0.17"
//! case = "06-C05"            # d_p = 0.6 um, d_c = 0.5 um (units of 100 nm)
//!
//! [parameters]
//! surface_charge_mC_per_m2 = 15.0
//!
//! [[schedule]]               # applied between steps once the time is reached
//! time_s = 2e-5
//! surface_charge_mC_per_m2 = 20.0
//!
//! [initial]
//! positions_dp = [[1.0, 1.0, 1.0], [1.0, 1.0, 2.1]]   # centres in particle diameters
//! ```

pub mod error;
pub mod keys;
pub mod listing;
pub mod round_values;

use crate::model::{IntegratorKind, Parameters};
pub use error::InputError;
use error::cut;
use glam::DVec3;
use keys::{Key, Value};
use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/embedded_presets.rs"));

/// The preset format this program reads.
pub const FORMAT_VERSION: i64 = 1;

/// The longest description kept whole, characters; a longer one is cut (see [`error::cut_to`]).
pub const MAX_DESCRIPTION_CHARS: usize = 200;

/// The densest packing the random initial arrangement reaches for N >= 200 on every seed tried
/// ([`crate::initial::random_positions_dp`], random sequential insertion, whose jamming limit is
/// about 0.384; a box of a few diameters, N = 20 or fewer, may jam below it); denser starts need
/// explicit `[initial]` positions.
pub const MAX_RANDOM_VOLUME_FRACTION: f64 = 0.35;

/// How far outside the box an explicit initial centre may lie, in box lengths: a centre is
/// wrapped into the box, and far beyond it the wrap would lose the position's digits.
pub const MAX_INITIAL_BOX_LENGTHS: f64 = 100.0;

/// A change of parameters at a time during the run.
#[derive(Clone, Debug)]
pub struct ScheduleEntry {
    /// When to apply it, s.
    pub time_s: f64,
    /// The keys and their checked values.
    pub changes: Vec<(&'static Key, Value)>,
}

impl ScheduleEntry {
    /// Applies the changes to parameters.
    pub fn apply(&self, p: &mut Parameters) {
        for (k, v) in &self.changes {
            (k.set)(p, v);
        }
    }

    /// The changes as `key = value` text.
    pub fn describe(&self) -> String {
        self.changes
            .iter()
            .map(|(k, v)| format!("{} = {}", k.name, v))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A loaded, checked preset.
#[derive(Clone, Debug)]
pub struct Preset {
    /// Name (file stem).
    pub name: String,
    /// Where it came from (path, or `preset NAME` for a shipped one).
    pub source: String,
    /// The case label, e.g. `06-C05`, when the preset names one.
    pub case: Option<String>,
    /// One line describing it.
    pub description: String,
    /// The parameters.
    pub params: Parameters,
    /// Time-stamped changes, sorted by time.
    pub schedule: Vec<ScheduleEntry>,
    /// Explicit initial centres in units of d_p.
    pub initial_positions_dp: Option<Vec<DVec3>>,
}

impl Preset {
    /// The name, with the description in parentheses when there is one.
    pub fn title(&self) -> String {
        if self.description.trim().is_empty() {
            self.name.clone()
        } else {
            format!("{} ({})", self.name, self.description)
        }
    }
}

/// Loads a shipped preset by name, or a preset file by path (anything with a `/` or ending in
/// `.toml`).
pub fn load(name_or_path: &str) -> Result<Preset, InputError> {
    if name_or_path.contains('/') || name_or_path.ends_with(".toml") {
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| {
            InputError::new(name_or_path, format!("cannot read the preset file: {e}"))
        })?;
        let name = path.file_stem().map_or_else(
            || name_or_path.to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        parse(&text, name_or_path, &name)
    } else {
        let (_, _, text) = EMBEDDED.iter().find(|(n, _, _)| *n == name_or_path).ok_or_else(|| {
            InputError::new(
                format!("preset {name_or_path}"),
                "no shipped preset has this name (see --list-presets, or give a path to a .toml file)",
            )
        })?;
        parse(text, &format!("preset {name_or_path}"), name_or_path)
    }
}

/// Every shipped preset, parsed.
pub fn shipped() -> Vec<Preset> {
    EMBEDDED
        .iter()
        .map(|(name, _, text)| {
            parse(text, &format!("preset {name}"), name).expect("shipped presets are valid")
        })
        .collect()
}

/// Parses preset text; `source` names it in errors.
pub fn parse(text: &str, source: &str, name: &str) -> Result<Preset, InputError> {
    let err = |m: String| InputError::new(source, m);
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        // Line breaks before the error's first byte, plus one: right also when the error is at
        // the start of a line (where counting the lines of the text before it gives the line
        // before), and never slicing inside a character.
        let line = e.span().map_or(1, |s| {
            let start = s.start.min(text.len());
            text.as_bytes()[..start]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1
        });
        err(format!(
            "line {line}: invalid TOML: {}",
            e.message().lines().next().unwrap_or("")
        ))
    })?;
    match table.get("format_version") {
        None => {
            return Err(err(format!(
                "missing 'format_version' (this program reads format_version = {FORMAT_VERSION})"
            )));
        }
        Some(toml::Value::Integer(FORMAT_VERSION)) => {}
        Some(v) => {
            return Err(err(format!(
                "key 'format_version' = {}: unsupported; this program reads format_version = {FORMAT_VERSION}",
                cut(&v.to_string())
            )));
        }
    }
    let mut params = Parameters::default();
    let mut description = String::new();
    let mut case = None;
    let mut schedule = Vec::new();
    let mut initial = None;
    let mut explicit_diameter = false;
    for (key, value) in &table {
        match key.as_str() {
            "format_version" => {}
            "description" => {
                let text = value
                    .as_str()
                    .ok_or_else(|| err("key 'description': expected a string".into()))?;
                description = error::cut_to(text, MAX_DESCRIPTION_CHARS);
            }
            "case" => {
                let label = value.as_str().ok_or_else(|| {
                    err("key 'case': expected a string such as \"06-C05\"".into())
                })?;
                let (dp, dc) = parse_case(label).ok_or_else(|| {
                    err(format!(
                        "key 'case' = \"{}\": expected PP-CCC, particle and core diameters in units of 100 nm (e.g. \"06-C05\", \"210-C40\")",
                        cut(label)
                    ))
                })?;
                params.particle_diameter_m = dp;
                params.core_diameter_m = dc;
                case = Some(label.to_string());
            }
            "parameters" => {
                let t = value
                    .as_table()
                    .ok_or_else(|| err("'parameters' must be a table ([parameters])".into()))?;
                for (k, v) in t {
                    if k == "particle_diameter_um" || k == "core_diameter_um" {
                        explicit_diameter = true;
                    }
                    let key = lookup(k, source, "parameters.")?;
                    set_checked(&mut params, key, toml_value(v), source, "parameters.")?;
                }
            }
            "schedule" => {
                let entries = value.as_array().ok_or_else(|| {
                    err("'schedule' must be an array of tables ([[schedule]])".into())
                })?;
                for (n, e) in entries.iter().enumerate() {
                    schedule.push(parse_schedule_entry(e, n, source)?);
                }
            }
            "initial" => initial = Some(parse_initial(value, source)?),
            other => {
                return Err(err(format!(
                    "unknown top-level key '{}'; allowed: format_version, description, case, [parameters], [[schedule]], [initial]",
                    cut(other)
                )));
            }
        }
    }
    if case.is_some() && explicit_diameter {
        return Err(err("'case' already sets the diameters; remove parameters.particle_diameter_um / core_diameter_um or the case".into()));
    }
    schedule.sort_by(|a: &ScheduleEntry, b| a.time_s.total_cmp(&b.time_s));
    let preset = Preset {
        name: name.to_string(),
        source: source.to_string(),
        case,
        description,
        params,
        schedule,
        initial_positions_dp: initial,
    };
    validate(&preset, source)?;
    Ok(preset)
}

/// Applies one `--set key=value` to a preset and re-checks it.
pub fn apply_set(preset: &mut Preset, assignment: &str) -> Result<(), InputError> {
    apply_assignment(preset, assignment, "--set")
}

/// Applies one `key=value` from the command-line option `source` and re-checks the preset.
pub fn apply_assignment(
    preset: &mut Preset,
    assignment: &str,
    source: &str,
) -> Result<(), InputError> {
    refuse_control_characters(assignment, source)?;
    let (k, v) = assignment.split_once('=').ok_or_else(|| {
        InputError::new(
            source,
            format!(
                "'{}': expected key=value, e.g. surface_charge_mC_per_m2=15",
                cut(assignment)
            ),
        )
    })?;
    let (k, v) = (k.trim(), v.trim());
    if k == "duration_s" {
        // The same as --duration, so the two spellings the README gives behave alike.
        return apply_duration(preset, v, source);
    }
    let key = lookup(k, source, "")?;
    set_checked(&mut preset.params, key, command_line_value(v), source, "")?;
    if key.name == "particle_diameter_um" || key.name == "core_diameter_um" {
        preset.case = None;
    }
    validate(preset, source)
}

/// The integrator that solves the double layer where `kind` (a hard-sphere stepper) cannot:
/// `overdamped-implicit` for `hard-sphere`, `inertial-implicit` for `inertial-hard-sphere`.
pub fn stiff_counterpart(kind: IntegratorKind) -> IntegratorKind {
    if kind.is_adaptive_inertial() {
        IntegratorKind::InertialImplicit
    } else {
        IntegratorKind::OverdampedImplicit
    }
}

/// The fast path of a preset's scene: `hard-sphere` when the double layer stays off for the whole
/// run (parameters and every schedule entry), `overdamped-implicit` otherwise.
pub fn fast_integrator(preset: &Preset) -> IntegratorKind {
    let mut after = preset.params.clone();
    let mut edl = after.edl_on();
    for entry in &preset.schedule {
        entry.apply(&mut after);
        edl |= after.edl_on();
    }
    if edl {
        IntegratorKind::OverdampedImplicit
    } else {
        IntegratorKind::HardSphere
    }
}

/// Selects the fast path of the scene ([`fast_integrator`]) as the option `source` (`--fast`).
pub fn apply_fast(preset: &mut Preset, source: &str) -> Result<(), InputError> {
    let name = fast_integrator(preset).name();
    apply_assignment(preset, &format!("integrator={name}"), source)
}

/// Sets the run's duration from the option `source` (`--duration`, a benchmark's duration):
/// like `duration_s=...`, but a sample interval longer than the new duration is shortened to it,
/// so a short run still samples its end instead of being refused.
pub fn apply_duration(preset: &mut Preset, duration: &str, source: &str) -> Result<(), InputError> {
    refuse_control_characters(duration, source)?;
    let key = lookup("duration_s", source, "")?;
    set_checked(
        &mut preset.params,
        key,
        command_line_value(duration.trim()),
        source,
        "",
    )?;
    let p = &mut preset.params;
    p.sample_interval_s = p.sample_interval_s.min(p.duration_s);
    validate(preset, source)
}

/// A value written on the command line, read as a TOML value (`15`, `1e-4`, `true`, `"euler"`),
/// else taken as a word (`euler`). Exactly one value: anything TOML would read past it is not
/// silently dropped but makes the whole text a word, which no key accepts unless it is one.
fn command_line_value(v: &str) -> Value {
    match toml::from_str::<toml::Table>(&format!("v = {v}")) {
        Ok(t) if t.len() == 1 => toml_value(&t["v"]),
        _ => Value::Text(v.to_string()),
    }
}

/// Refuses a command-line assignment holding a line break or another control character: TOML
/// would end the value there and silently drop the rest.
fn refuse_control_characters(text: &str, source: &str) -> Result<(), InputError> {
    match text.chars().position(char::is_control) {
        None => Ok(()),
        Some(at) => {
            let c = text.chars().nth(at).unwrap_or(' ');
            Err(InputError::new(
                source,
                format!(
                    "'{}': a value cannot hold a line break or other control character \
                     (U+{:04X} at character {}); give each assignment its own --set",
                    cut(&text.escape_debug().to_string()),
                    c as u32,
                    at + 1
                ),
            ))
        }
    }
}

fn lookup(k: &str, source: &str, prefix: &str) -> Result<&'static Key, InputError> {
    keys::find(k).ok_or_else(|| {
        let hint = keys::closest(k).map_or(String::new(), |c| format!("; did you mean '{c}'?"));
        InputError::new(
            source,
            format!(
                "key '{prefix}{}' is not a parameter{hint} (--list-params shows them all)",
                cut(k)
            ),
        )
    })
}

fn set_checked(
    p: &mut Parameters,
    key: &'static Key,
    v: Value,
    source: &str,
    prefix: &str,
) -> Result<(), InputError> {
    let checked = key.kind.check(&v).ok_or_else(|| {
        InputError::new(
            source,
            format!(
                "key '{prefix}{}' = {v}: expected {}",
                key.name,
                key.kind.allowed(key.unit)
            ),
        )
    })?;
    (key.set)(p, &checked);
    Ok(())
}

fn toml_value(v: &toml::Value) -> Value {
    match v {
        toml::Value::Float(x) => Value::Real(*x),
        toml::Value::Integer(i) => Value::Int(*i),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::String(s) => Value::Text(s.clone()),
        other => Value::Text(other.to_string()),
    }
}

/// Parses a case label `PP-CCC` (units of 100 nm) into (d_p, d_c) in metres.
pub fn parse_case(label: &str) -> Option<(f64, f64)> {
    let (p, c) = label.split_once("-C")?;
    let digits = |s: &str| {
        (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse::<u32>().ok())
            .flatten()
    };
    let (p, c) = (digits(p)?, digits(c)?);
    (p > 0 && c <= p).then_some((p as f64 * 1e-7, c as f64 * 1e-7))
}

fn parse_schedule_entry(
    e: &toml::Value,
    n: usize,
    source: &str,
) -> Result<ScheduleEntry, InputError> {
    let err = |m: String| InputError::new(source, m);
    let here = format!("schedule[{n}]");
    let t = e
        .as_table()
        .ok_or_else(|| err(format!("{here}: expected a table")))?;
    let time_s = match t.get("time_s") {
        Some(toml::Value::Float(x)) if *x >= 0.0 && x.is_finite() => *x,
        Some(toml::Value::Integer(i)) if *i >= 0 => *i as f64,
        Some(v) => {
            return Err(err(format!(
                "key '{here}.time_s' = {v}: expected a number of seconds >= 0"
            )));
        }
        None => {
            return Err(err(format!(
                "{here}: missing 'time_s' (when the change applies, s)"
            )));
        }
    };
    let mut changes = Vec::new();
    for (k, v) in t.iter().filter(|(k, _)| *k != "time_s") {
        let key = lookup(k, source, &format!("{here}."))?;
        if !key.schedulable {
            let allowed: Vec<_> = keys::KEYS
                .iter()
                .filter(|k| k.schedulable)
                .map(|k| k.name)
                .collect();
            return Err(err(format!(
                "key '{here}.{k}' cannot change during a run; a schedule may set {}",
                allowed.join(", ")
            )));
        }
        let value = toml_value(v);
        let checked = key.kind.check(&value).ok_or_else(|| {
            err(format!(
                "key '{here}.{k}' = {value}: expected {}",
                key.kind.allowed(key.unit)
            ))
        })?;
        changes.push((key, checked));
    }
    if changes.is_empty() {
        return Err(err(format!(
            "{here}: no change given (set one of surface_charge_mC_per_m2, debye_length_nm, field_on)"
        )));
    }
    Ok(ScheduleEntry { time_s, changes })
}

fn parse_initial(v: &toml::Value, source: &str) -> Result<Vec<DVec3>, InputError> {
    let err = |m: String| InputError::new(source, m);
    let t = v
        .as_table()
        .ok_or_else(|| err("'initial' must be a table ([initial])".into()))?;
    if let Some(other) = t.keys().find(|k| *k != "positions_dp") {
        return Err(err(format!(
            "unknown key 'initial.{other}'; allowed: positions_dp"
        )));
    }
    let rows = t
        .get("positions_dp")
        .and_then(|p| p.as_array())
        .ok_or_else(|| {
            err(
                "key 'initial.positions_dp': expected an array of [x, y, z] in particle diameters"
                    .into(),
            )
        })?;
    rows.iter()
        .enumerate()
        .map(|(n, row)| {
            let xyz: Option<Vec<f64>> = row.as_array().map(|a| {
                a.iter().filter_map(|c| c.as_float().or_else(|| c.as_integer().map(|i| i as f64))).collect()
            });
            match xyz {
                Some(c) if c.len() == 3 && row.as_array().is_some_and(|a| a.len() == 3) && c.iter().all(|x| x.is_finite()) => {
                    Ok(DVec3::new(c[0], c[1], c[2]))
                }
                _ => Err(err(format!("key 'initial.positions_dp[{n}]' = {}: expected [x, y, z], three numbers in particle diameters", cut(&row.to_string())))),
            }
        })
        .collect()
}

/// Checks relations between keys that no single range expresses.
fn validate(p: &Preset, source: &str) -> Result<(), InputError> {
    let err = |m: String| Err(InputError::new(source, m));
    let q = &p.params;
    if q.core_diameter_m > q.particle_diameter_m * (1.0 + 1e-12) {
        return err(format!(
            "key 'core_diameter_um' = {}: must not exceed particle_diameter_um = {}",
            q.core_diameter_m * 1e6,
            q.particle_diameter_m * 1e6
        ));
    }
    if q.dipole_near_outer_dp <= q.dipole_near_inner_dp {
        return err(format!(
            "key 'dipole_near_outer_dp' = {}: must exceed dipole_near_inner_dp = {}",
            q.dipole_near_outer_dp, q.dipole_near_inner_dp
        ));
    }
    if q.integrator == IntegratorKind::Overdamped && !q.drag_force {
        return err(
            "key 'integrator' = \"overdamped\": needs drag_force = true (the mobility is 1/gamma)"
                .into(),
        );
    }
    if q.integrator.is_adaptive() && !q.drag_force {
        return err(format!(
            "key 'integrator' = \"{}\": needs drag_force = true (the mobility is 1/gamma)",
            q.integrator.name()
        ));
    }
    if q.integrator.refuses_double_layer() {
        let name = q.integrator.name();
        let instead = stiff_counterpart(q.integrator).name();
        if q.edl_on() {
            return err(format!(
                "key 'integrator' = \"{name}\": the double layer is on (surface_charge_mC_per_m2 = {}); \
                 hard spheres cannot resolve its {} nm range: set the charge to 0 or use {instead}",
                round_values::tidy(q.surface_charge_c_per_m2 * 1e3),
                round_values::tidy(q.debye_length_m * 1e9)
            ));
        }
        // The schedule applies in order; no entry may switch the double layer on.
        let mut after = q.clone();
        for (n, entry) in p.schedule.iter().enumerate() {
            entry.apply(&mut after);
            if after.edl_on() {
                return err(format!(
                    "schedule[{n}] switches the double layer on (surface_charge_mC_per_m2 = {}) but \
                     integrator = \"{name}\" cannot resolve it: use {instead} for this preset",
                    after.surface_charge_c_per_m2 * 1e3
                ));
            }
        }
    }
    if q.sample_interval_s > q.duration_s {
        return err(format!(
            "key 'sample_interval_s' = {}: must not exceed duration_s = {}",
            q.sample_interval_s, q.duration_s
        ));
    }
    if p.initial_positions_dp.is_none() && q.volume_fraction > MAX_RANDOM_VOLUME_FRACTION {
        return err(format!(
            "key 'volume_fraction' = {}: the random initial arrangement places at most \
             {MAX_RANDOM_VOLUME_FRACTION} without overlaps (random sequential insertion jams near \
             0.38); give [initial] positions_dp in a preset file for a denser start",
            q.volume_fraction
        ));
    }
    if let Some(pos) = &p.initial_positions_dp {
        if pos.len() != q.n_particles {
            return err(format!(
                "key 'initial.positions_dp': {} positions given but n_particles = {}",
                pos.len(),
                q.n_particles
            ));
        }
        let box_dp =
            (std::f64::consts::PI * q.n_particles as f64 / (6.0 * q.volume_fraction)).cbrt();
        let reach_dp = MAX_INITIAL_BOX_LENGTHS * box_dp;
        if let Some((i, c)) = pos
            .iter()
            .enumerate()
            .find(|(_, c)| c.abs().max_element() > reach_dp)
        {
            return err(format!(
                "key 'initial.positions_dp[{i}]' = [{:?}, {:?}, {:?}]: out of range; each coordinate \
                 must lie within {MAX_INITIAL_BOX_LENGTHS} box lengths of the origin \
                 (|x| <= {reach_dp:.4} d_p for the box of {box_dp:.4} d_p)",
                c.x, c.y, c.z
            ));
        }
        for i in 0..pos.len() {
            for j in (i + 1)..pos.len() {
                let mut d = pos[j] - pos[i];
                d -= box_dp * (d / box_dp).round();
                if d.length() < 1.0 {
                    return err(format!(
                        "key 'initial.positions_dp': particles {i} and {j} overlap (centres {:.4} d_p apart in the periodic box of {box_dp:.4} d_p; at least 1 is needed)",
                        d.length()
                    ));
                }
            }
        }
    }
    Ok(())
}
