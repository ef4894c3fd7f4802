//! Live parameter changes, checked exactly like a preset value: the key comes from
//! [`keys::KEYS`], the new value in the key's unit goes through [`Kind::check`], and a refusal
//! reads like the preset loader's (`key 'surface_charge_mC_per_m2' = 2000: expected a number with
//! 0 <= value <= 1000 mC/m^2`). Only keys a schedule may change are touched:
//! `surface_charge_mC_per_m2`, `debye_length_nm` and `field_on`.
//!
//! Stepped values are multiplied or divided by [`STEP_FACTOR`] (sqrt 2) and tidied ([`tidy`]): six
//! significant digits, or three when those are within 2e-5 of the value, so that two steps return
//! to a round value (1 -> 1.41421 -> 2, 25 -> 35.3553 -> 50 -> 35.3553 -> 25).
//!
//! [`Kind::check`]: crate::presets::keys::Kind::check

use crate::model::Parameters;
use crate::presets::keys::{self, Key, Value};
use crate::presets::round_values::tidy;

use super::command::{Command, STEP_FACTOR, Step};

/// Key of the surface charge density sigma.
pub const SURFACE_CHARGE_KEY: &str = "surface_charge_mC_per_m2";
/// Key of the Debye length.
pub const DEBYE_LENGTH_KEY: &str = "debye_length_nm";
/// Key of the applied field switch.
pub const FIELD_KEY: &str = "field_on";

/// Sigma, mC/m^2, of the first step up from 0 (EDL off).
pub const FIRST_SURFACE_CHARGE_MC_PER_M2: f64 = 1.0;

/// Sigma, mC/m^2, that `e` switches on when the run never had a non-zero one: the value of the
/// `edl-breakup` demo, above the critical sigma (about 10 mC/m^2) of 06-C05 chains.
pub const DEFAULT_EDL_SURFACE_CHARGE_MC_PER_M2: f64 = 25.0;

/// A checked change of one parameter.
#[derive(Clone, Debug)]
pub struct ParameterChange {
    /// The key.
    pub key: &'static Key,
    /// Its value before, in the key's unit.
    pub before: Value,
    /// Its value after, checked, in the key's unit.
    pub after: Value,
}

impl ParameterChange {
    /// Writes the new value into the parameters.
    pub fn apply(&self, p: &mut Parameters) {
        (self.key.set)(p, &self.after);
    }

    /// `key = after unit (was before)`.
    pub fn describe(&self) -> String {
        let unit = if self.key.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.key.unit)
        };
        format!(
            "{} = {}{unit} (was {})",
            self.key.name, self.after, self.before
        )
    }
}

/// The change a parameter command asks for, checked against `p`; `None` for commands that are
/// not parameter changes. `remembered_sigma_mc_per_m2` is what `e` switches back on.
pub fn plan(
    command: &Command,
    p: &Parameters,
    remembered_sigma_mc_per_m2: f64,
) -> Option<Result<ParameterChange, String>> {
    let (name, proposed) = match command {
        Command::ToggleEdl => {
            let sigma = real(&get(SURFACE_CHARGE_KEY, p));
            let next = if sigma > 0.0 {
                0.0
            } else {
                remembered_sigma_mc_per_m2
            };
            (SURFACE_CHARGE_KEY, Value::Real(next))
        }
        Command::SurfaceCharge(step) => {
            let sigma = real(&get(SURFACE_CHARGE_KEY, p));
            let next = match step {
                Step::Up if sigma == 0.0 => FIRST_SURFACE_CHARGE_MC_PER_M2,
                Step::Up => tidy(sigma * STEP_FACTOR),
                Step::Down if sigma == 0.0 => {
                    return Some(Err(format!(
                        "key '{SURFACE_CHARGE_KEY}' is already 0 (the EDL is off)"
                    )));
                }
                Step::Down => tidy(sigma / STEP_FACTOR),
            };
            (SURFACE_CHARGE_KEY, Value::Real(next))
        }
        Command::SetSurfaceCharge(text) => (SURFACE_CHARGE_KEY, typed_value(text)),
        Command::DebyeLength(step) => {
            let debye = real(&get(DEBYE_LENGTH_KEY, p));
            let next = match step {
                Step::Up => tidy(debye * STEP_FACTOR),
                Step::Down => tidy(debye / STEP_FACTOR),
            };
            (DEBYE_LENGTH_KEY, Value::Real(next))
        }
        Command::ToggleField => (FIELD_KEY, Value::Bool(!p.field_on)),
        _ => return None,
    };
    let key = keys::find(name).expect("the controls' keys exist");
    debug_assert!(
        key.schedulable,
        "{name} must be a key a schedule may change"
    );
    let before = (key.get)(p);
    let checked = key
        .kind
        .check(&proposed)
        .map(|after| ParameterChange { key, before, after })
        .ok_or_else(|| {
            format!(
                "key '{}' = {proposed}: expected {}",
                key.name,
                key.kind.allowed(key.unit)
            )
        })
        .and_then(|change| {
            let mut after = p.clone();
            change.apply(&mut after);
            if after.integrator.refuses_double_layer() && after.edl_on() {
                Err(format!(
                    "key '{}' = {proposed}: integrator = \"{}\" cannot resolve the \
                     double layer (run with integrator = {} to switch it on)",
                    key.name,
                    after.integrator.name(),
                    crate::presets::stiff_counterpart(after.integrator).name()
                ))
            } else {
                Ok(change)
            }
        });
    Some(checked)
}

/// A typed value as the preset loader would see it: an integer, a real, or else text (which the
/// check refuses for a numeric key).
pub fn typed_value(text: &str) -> Value {
    let text = text.trim();
    if let Ok(i) = text.parse::<i64>() {
        Value::Int(i)
    } else if let Ok(x) = text.parse::<f64>() {
        Value::Real(x)
    } else {
        Value::Text(text.to_string())
    }
}

fn get(name: &str, p: &Parameters) -> Value {
    (keys::find(name).expect("the controls' keys exist").get)(p)
}

fn real(v: &Value) -> f64 {
    match v {
        Value::Real(x) => *x,
        Value::Int(i) => *i as f64,
        _ => f64::NAN,
    }
}

#[cfg(test)]
// The tidied sqrt 2 steps (1.41421, 2.12132) are the values under test, not approximations.
#[allow(clippy::approx_constant)]
mod tests {
    use super::*;
    use crate::model::IntegratorKind;
    use crate::presets;

    fn params(sigma_mc: f64) -> Parameters {
        Parameters {
            surface_charge_c_per_m2: sigma_mc * 1e-3,
            ..Parameters::default()
        }
    }

    fn after(command: Command, p: &Parameters) -> Value {
        plan(&command, p, DEFAULT_EDL_SURFACE_CHARGE_MC_PER_M2)
            .unwrap()
            .unwrap()
            .after
    }

    #[test]
    fn sigma_steps_by_sqrt_2_and_starts_at_one_from_zero() {
        for (step, from, to) in [
            (Step::Up, 0.0, 1.0),
            (Step::Up, 1.0, 1.41421),
            (Step::Up, 1.41421, 2.0),
            (Step::Up, 25.0, 35.3553),
            (Step::Up, 35.3553, 50.0),
            (Step::Down, 35.3553, 25.0),
        ] {
            let got = after(Command::SurfaceCharge(step), &params(from));
            assert_eq!(got, Value::Real(to), "{step:?} from {from}");
        }
        let refused = plan(&Command::SurfaceCharge(Step::Down), &params(0.0), 25.0)
            .unwrap()
            .unwrap_err();
        assert!(refused.contains("already 0"), "{refused}");
    }

    #[test]
    fn edl_off_and_back_on_uses_the_remembered_sigma() {
        assert_eq!(after(Command::ToggleEdl, &params(15.0)), Value::Real(0.0));
        assert_eq!(
            plan(&Command::ToggleEdl, &params(0.0), 15.0)
                .unwrap()
                .unwrap()
                .after,
            Value::Real(15.0)
        );
    }

    #[test]
    fn out_of_range_values_are_refused_with_the_preset_loaders_message() {
        let p = params(0.0);
        let typed = |t: &str| plan(&Command::SetSurfaceCharge(t.into()), &p, 25.0).unwrap();
        assert_eq!(typed("12.5").unwrap().after, Value::Real(12.5));
        assert_eq!(
            typed("30").unwrap().after,
            Value::Real(30.0),
            "integers are accepted as reals"
        );
        let message = typed("2000").unwrap_err();
        assert_eq!(
            message,
            "key 'surface_charge_mC_per_m2' = 2000: expected a number with 0 <= value <= 1000 mC/m^2"
        );
        // The same text as `--set` gives for the same value.
        let mut preset = presets::load("06-C05").unwrap();
        let loader = presets::apply_set(&mut preset, "surface_charge_mC_per_m2=2000").unwrap_err();
        assert_eq!(loader.message, message);
        assert!(typed("-1").unwrap_err().contains("= -1: expected"));
        assert!(typed("inf").is_err());
        assert_eq!(
            typed("abc").unwrap_err(),
            "key 'surface_charge_mC_per_m2' = \"abc\": expected a number with 0 <= value <= 1000 mC/m^2"
        );
        // Stepping up past the range is refused the same way.
        let high = params(800.0);
        let refused = plan(&Command::SurfaceCharge(Step::Up), &high, 25.0)
            .unwrap()
            .unwrap_err();
        assert!(
            refused.starts_with("key 'surface_charge_mC_per_m2' = 1131.37: expected"),
            "{refused}"
        );
    }

    #[test]
    fn hard_sphere_runs_refuse_to_switch_the_double_layer_on() {
        let mut p = params(0.0);
        p.integrator = IntegratorKind::HardSphere;
        let refused = plan(&Command::SetSurfaceCharge("15".into()), &p, 25.0)
            .unwrap()
            .unwrap_err();
        assert_eq!(
            refused,
            "key 'surface_charge_mC_per_m2' = 15: integrator = \"hard-sphere\" cannot resolve the \
             double layer (run with integrator = overdamped-implicit to switch it on)"
        );
        // Zero stays allowed, and so do the other keys.
        assert!(
            plan(&Command::SetSurfaceCharge("0".into()), &p, 25.0)
                .unwrap()
                .is_ok()
        );
        assert!(plan(&Command::ToggleField, &p, 25.0).unwrap().is_ok());
    }

    #[test]
    fn debye_length_and_field_change_through_their_keys() {
        let mut p = params(0.0);
        let down = plan(&Command::DebyeLength(Step::Down), &p, 25.0)
            .unwrap()
            .unwrap();
        assert_eq!(down.before, Value::Real(3.0));
        assert_eq!(down.after, Value::Real(2.12132));
        down.apply(&mut p);
        assert!((p.debye_length_m - 2.12132e-9).abs() < 1e-20);
        assert_eq!(down.describe(), "debye_length_nm = 2.12132 nm (was 3)");
        let field = plan(&Command::ToggleField, &p, 25.0).unwrap().unwrap();
        field.apply(&mut p);
        assert!(!p.field_on);
        assert_eq!(field.describe(), "field_on = false (was true)");
        assert!(plan(&Command::Quit, &p, 25.0).is_none());
    }
}
