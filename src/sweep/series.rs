//! The paper's studies as sweep points, and a user's own study from a sweep file.
//!
//! - `rst` (Figs 2-4): every shipped paper case without a double layer, on one curve per core
//!   size (0.5, 1, 2, 4 um), against its relative shell thickness RST = (d_p - d_c) / d_p.
//! - `edl` (Figs 5-7): the five cases of the paper's double-layer study (06-C05, 41-C40, 48-C40,
//!   15-C05, 120-C40) at a Debye length of 3 nm, against the surface charge density sigma over
//!   0.1-20 mC/m^2: eight log-spaced values for every case, and more around the charge where that
//!   case's contacts open (about 10 mC/m^2 for 06-C05, 3-5 for 120-C40 and 15-C05, above 20 for
//!   the 50 nm and RST 0.17 shells of 41-C40 and 48-C40).
//! - `gap` (Fig. 8): the cases the paper found without contacts (06-C05 from 15, 15-C05 from 3,
//!   120-C40 from 5 mC/m^2), sampled every 1e-4 s for the minimum surface distance averaged over
//!   0.2-1.0 s.
//! - `all`: the three together.
//!
//! A sweep file (TOML) names a base preset, axes of `--set` keys with their values (every
//! combination is a point), the seeds and the duration:
//!
//! ```toml
//! name = "charge-and-field"
//! base = "06-C05"
//! seeds = [1, 2, 3]
//! duration_s = 0.1
//! x = "surface_charge_mC_per_m2"   # the figure's x axis (default: the first key, alphabetically)
//! [axes]
//! surface_charge_mC_per_m2 = [1.0, 5.0, 10.0]
//! debye_length_nm = [3.0, 10.0]
//! ```

use super::plan::Point;
use crate::presets::{self, InputError};
use serde::Deserialize;
use std::path::Path;

/// The sweep's double-layer cases and their charges, mC/m^2.
const EDL_CASES: [(&str, &[f64]); 5] = [
    ("06-C05", &[7.0, 8.5, 12.5]),
    ("41-C40", &[15.0]),
    ("48-C40", &[15.0]),
    ("15-C05", &[0.5, 3.0]),
    ("120-C40", &[3.0, 4.0, 7.0]),
];
/// The eight log-spaced charges every double-layer case runs, mC/m^2.
const EDL_BASE_SIGMA: [f64; 8] = [0.1, 0.3, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0];
/// The cases without contacts (Fig. 8) and their charges, mC/m^2.
const GAP_CASES: [(&str, &[f64]); 3] = [
    ("06-C05", &[15.0, 17.5, 20.0]),
    ("15-C05", &[3.0, 5.0, 10.0, 15.0, 20.0]),
    ("120-C40", &[5.0, 10.0, 15.0, 20.0]),
];
/// The Debye length of the paper's double-layer study, nm.
const PAPER_DEBYE_NM: f64 = 3.0;

/// The points of a built-in series (`rst`, `edl`, `gap`, `all`), or None for another name.
pub fn builtin(name: &str) -> Option<Vec<Point>> {
    match name {
        "rst" => Some(rst()),
        "edl" => Some(edl()),
        "gap" => Some(gap()),
        "all" => Some([rst(), edl(), gap()].concat()),
        _ => None,
    }
}

/// The names [`builtin`] knows.
pub const BUILTIN: [&str; 4] = ["rst", "edl", "gap", "all"];

fn rst() -> Vec<Point> {
    let mut cases: Vec<_> = presets::shipped()
        .into_iter()
        .filter(|p| p.case.as_deref() == Some(p.name.as_str()))
        .filter(|p| p.params.surface_charge_c_per_m2 == 0.0)
        .collect();
    cases.sort_by(|a, b| {
        let key = |p: &presets::Preset| (p.params.core_diameter_m, p.params.particle_diameter_m);
        key(a).partial_cmp(&key(b)).expect("finite diameters")
    });
    cases
        .into_iter()
        .map(|p| Point {
            series: "rst".into(),
            curve: p.name.split_once('-').map_or("", |(_, c)| c).to_string(),
            x: p.params.relative_shell_thickness(),
            preset: p.name,
            assignments: Vec::new(),
            x_name: "relative_shell_thickness".into(),
        })
        .collect()
}

fn charge_points(series: &str, case: &str, sigmas: &[f64]) -> Vec<Point> {
    sigmas
        .iter()
        .map(|&s| Point {
            series: series.into(),
            curve: case.into(),
            preset: case.into(),
            assignments: vec![
                format!("debye_length_nm={PAPER_DEBYE_NM}"),
                format!("surface_charge_mC_per_m2={s}"),
            ],
            x_name: "surface_charge_mC_per_m2".into(),
            x: s,
        })
        .collect()
}

fn edl() -> Vec<Point> {
    EDL_CASES
        .iter()
        .flat_map(|(case, extra)| {
            let mut sigmas: Vec<f64> = EDL_BASE_SIGMA.iter().chain(extra.iter()).copied().collect();
            sigmas.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
            sigmas.dedup();
            charge_points("edl", case, &sigmas)
        })
        .collect()
}

fn gap() -> Vec<Point> {
    GAP_CASES
        .iter()
        .flat_map(|(case, sigmas)| charge_points("gap", case, sigmas))
        .collect()
}

/// A sweep file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: Option<String>,
    base: String,
    seeds: Option<Vec<u64>>,
    duration_s: Option<f64>,
    x: Option<String>,
    axes: toml::Table,
}

/// A user's sweep: its name, points, and the seeds and duration it asks for.
#[derive(Debug)]
pub struct UserSweep {
    /// Name of the study.
    pub name: String,
    /// Every combination of the axes.
    pub points: Vec<Point>,
    /// Seeds, if the file gives them.
    pub seeds: Option<Vec<u64>>,
    /// Duration, if the file gives it, s.
    pub duration_s: Option<f64>,
}

/// Reads a sweep file; every axis key and value is checked against the base preset.
pub fn from_file(path: &Path) -> Result<UserSweep, InputError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(&shown, format!("cannot read the sweep file: {e}")))?;
    let file: SweepFile = toml::from_str(&text)
        .map_err(|e| InputError::new(&shown, format!("not a sweep file: {}", e.message())))?;
    let base =
        presets::load(&file.base).map_err(|e| InputError::new(&shown, format!("base: {e}")))?;
    if file.axes.is_empty() {
        return Err(InputError::new(
            &shown,
            "[axes] is empty: give at least one key with a list of values",
        ));
    }
    let mut combos: Vec<Vec<(String, String, f64)>> = vec![Vec::new()];
    for (key, values) in &file.axes {
        let toml::Value::Array(values) = values else {
            return Err(InputError::new(
                &shown,
                format!("axes.{key}: must be a list of values, e.g. {key} = [1.0, 2.0]"),
            ));
        };
        if values.is_empty() {
            return Err(InputError::new(&shown, format!("axes.{key}: no values")));
        }
        let mut next = Vec::new();
        let mut seen: Vec<(String, f64)> = Vec::new();
        for v in values {
            let text = v.to_string();
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .unwrap_or(f64::NAN);
            // Two equal values would be two points at one place on a curve (and, written alike,
            // one stored run for both): `1` and `1.0` are the same value.
            if let Some((first, _)) = seen
                .iter()
                .find(|(t, seen_x)| *t == text || (x.is_finite() && *seen_x == x))
            {
                return Err(InputError::new(
                    &shown,
                    format!("axes.{key}: {text} is listed twice (as {first} and {text})"),
                ));
            }
            seen.push((text.clone(), x));
            let mut probe = base.clone();
            presets::apply_assignment(&mut probe, &format!("{key}={text}"), &shown)?;
            for c in &combos {
                let mut c = c.clone();
                c.push((key.clone(), text.clone(), x));
                next.push(c);
            }
        }
        combos = next;
    }
    let name = file.name.unwrap_or_else(|| {
        path.file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned())
    });
    if let Some(seeds) = &file.seeds {
        if seeds.is_empty() {
            return Err(InputError::new(&shown, "seeds: give at least one seed"));
        }
        if let Some(s) = seeds
            .iter()
            .enumerate()
            .find_map(|(i, s)| seeds[..i].contains(s).then_some(s))
        {
            return Err(InputError::new(
                &shown,
                format!("seeds: seed {s} is listed twice (one seed is one run of a point)"),
            ));
        }
    }
    if let Some(d) = file.duration_s
        && !(d > 0.0 && d.is_finite())
    {
        return Err(InputError::new(
            &shown,
            format!("duration_s = {d}: must be a positive number of seconds"),
        ));
    }
    let x_axis = match file.x {
        Some(x) if file.axes.contains_key(&x) => x,
        Some(x) => {
            return Err(InputError::new(
                &shown,
                format!("x = \"{x}\": not one of the [axes] keys"),
            ));
        }
        None => file.axes.keys().next().cloned().unwrap_or_default(),
    };
    if let Some(toml::Value::Array(values)) = file.axes.get(&x_axis)
        && let Some(v) = values.iter().find(|v| !(v.is_float() || v.is_integer()))
    {
        return Err(InputError::new(
            &shown,
            format!(
                "axes.{x_axis}: {v} is not a number, and the figures' x axis ({x_axis}) needs \
                 numbers; put this key on another axis and name a numeric one with x = \"KEY\""
            ),
        ));
    }
    let points = combos
        .into_iter()
        .map(|c| {
            let (on_x, others): (Vec<_>, Vec<_>) = c.iter().partition(|(k, _, _)| *k == x_axis);
            Point {
                series: name.clone(),
                curve: others
                    .iter()
                    .map(|(k, v, _)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                preset: file.base.clone(),
                x: on_x[0].2,
                assignments: c.iter().map(|(k, v, _)| format!("{k}={v}")).collect(),
                x_name: x_axis.clone(),
            }
        })
        .collect();
    Ok(UserSweep {
        name,
        points,
        seeds: file.seeds,
        duration_s: file.duration_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rst_series_has_every_core_size_in_order_of_thickness() {
        let points = builtin("rst").unwrap();
        for curve in ["C05", "C10", "C20", "C40"] {
            let xs: Vec<f64> = points
                .iter()
                .filter(|p| p.curve == curve)
                .map(|p| p.x)
                .collect();
            assert!(xs.len() >= 5, "{curve}: {xs:?}");
            assert!(xs.windows(2).all(|w| w[0] < w[1]), "{curve}: {xs:?}");
            assert!(xs[0] < 0.2 && *xs.last().unwrap() > 0.6, "{curve}: {xs:?}");
        }
        assert!(points.iter().all(|p| p.assignments.is_empty()));
    }

    #[test]
    fn the_edl_series_gives_every_case_at_least_eight_charges_from_0_1_to_20() {
        let points = builtin("edl").unwrap();
        for (case, _) in EDL_CASES {
            let xs: Vec<f64> = points
                .iter()
                .filter(|p| p.curve == case)
                .map(|p| p.x)
                .collect();
            assert!(xs.len() >= 8, "{case}: {xs:?}");
            assert_eq!((xs[0], *xs.last().unwrap()), (0.1, 20.0), "{case}");
            assert!(xs.windows(2).all(|w| w[0] < w[1]), "{case}: {xs:?}");
        }
        // Every point's assignments are accepted by its preset.
        for p in points.iter().chain(&builtin("gap").unwrap()) {
            p.preset(1e-3, 1e-5).unwrap();
        }
    }

    #[test]
    fn a_sweep_file_makes_every_combination_and_names_a_bad_key() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("s.toml");
        std::fs::write(
            &good,
            "base = \"06-C05\"\nseeds = [1, 2]\nduration_s = 1e-3\n\
             x = \"surface_charge_mC_per_m2\"\n[axes]\nsurface_charge_mC_per_m2 = [1.0, 5.0, 10.0]\n\
             debye_length_nm = [3.0, 10.0]\n",
        )
        .unwrap();
        let s = from_file(&good).unwrap();
        assert_eq!(s.name, "s");
        assert_eq!(s.points.len(), 6);
        assert_eq!(s.seeds, Some(vec![1, 2]));
        let p = s
            .points
            .iter()
            .find(|p| p.x == 5.0 && p.curve == "debye_length_nm=10.0")
            .unwrap();
        assert_eq!(p.x_name, "surface_charge_mC_per_m2");
        assert!(
            p.assignments
                .contains(&"surface_charge_mC_per_m2=5.0".to_string())
        );
        let bad = dir.path().join("b.toml");
        std::fs::write(&bad, "base = \"06-C05\"\n[axes]\nno_such_key = [1]\n").unwrap();
        let e = from_file(&bad).unwrap_err().to_string();
        assert!(e.contains("no_such_key"), "{e}");
    }

    #[test]
    fn a_sweep_file_with_a_value_or_seed_twice_or_a_word_on_x_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let refused = |body: &str| {
            let path = dir.path().join("s.toml");
            std::fs::write(&path, format!("base = \"06-C05\"\n{body}")).unwrap();
            from_file(&path).unwrap_err().to_string()
        };
        let e = refused("[axes]\nsurface_charge_mC_per_m2 = [1, 5.0, 1.0]\n");
        assert!(
            e.contains("axes.surface_charge_mC_per_m2") && e.contains("listed twice"),
            "{e}"
        );
        let e = refused("seeds = [1, 2, 1]\n[axes]\nsurface_charge_mC_per_m2 = [1.0]\n");
        assert!(e.contains("seed 1 is listed twice"), "{e}");
        let e = refused(
            "x = \"dipole_far_sum\"\n[axes]\ndipole_far_sum = [\"minimum-image\", \"ewald\"]\n\
             surface_charge_mC_per_m2 = [1.0]\n",
        );
        assert!(
            e.contains("axes.dipole_far_sum") && e.contains("not a number"),
            "{e}"
        );
        // A word on another axis is a curve, and fine.
        let path = dir.path().join("ok.toml");
        std::fs::write(
            &path,
            "base = \"06-C05\"\nx = \"surface_charge_mC_per_m2\"\n[axes]\n\
             surface_charge_mC_per_m2 = [1.0, 2.0]\ndipole_far_sum = [\"minimum-image\", \"ewald\"]\n",
        )
        .unwrap();
        assert_eq!(from_file(&path).unwrap().points.len(), 4);
    }
}
