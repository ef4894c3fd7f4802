//! Snapshot checkpoints: the state of a running simulation written as a preset that
//! `--preset FILE` loads again (format version [`FORMAT_VERSION`]): every parameter in force
//! (live changes included), the step and time in a comment, and `[initial] positions_dp`, the
//! centres in particle diameters.
//!
//! What a preset cannot hold is said in the file's header: velocities (a loaded checkpoint
//! starts at rest, at t = 0) and the remaining schedule. The preset loader refuses centres closer
//! than one diameter, while particles in contact overlap by the Hertz indentation (nanometres);
//! such pairs are pushed apart along their line of centres until they just touch, and the header
//! says how many and by how much at most.

use crate::presets::keys::{KEYS, Value};
use crate::presets::{FORMAT_VERSION, Preset};
use crate::simulation::Simulation;
use glam::DVec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Centre distance, in particle diameters, that separated contacts are given: just above
/// touching, so that the loader's `distance >= 1` holds after the round trip through text.
const TOUCHING_DP: f64 = 1.0 + 1e-6;
/// Sweeps over the pairs before giving up on separating contacts.
const MAX_SWEEPS: usize = 200;

/// Where checkpoints go and what they say about their origin.
#[derive(Clone, Debug)]
pub struct CheckpointTarget {
    /// Directory of the checkpoint files.
    pub dir: PathBuf,
    /// File name stem; a checkpoint is `<stem>-snapshot-step<N>.toml`.
    pub stem: String,
    /// Name of the preset the run started from.
    pub preset_name: String,
    /// Where that preset came from.
    pub preset_source: String,
    /// Its case label, written as `case` (which sets both diameters).
    pub case: Option<String>,
}

impl CheckpointTarget {
    /// Checkpoints next to the recording, else next to the metrics CSV, else in the working
    /// directory, named after that file.
    pub fn next_to(recording: Option<&Path>, metrics: Option<&Path>, preset: &Preset) -> Self {
        let (dir, stem) = match recording.or(metrics) {
            Some(file) => (
                file.parent()
                    .filter(|p| !p.as_os_str().is_empty())
                    .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
                file.file_stem().map_or_else(
                    || "coreshell".to_string(),
                    |s| s.to_string_lossy().into_owned(),
                ),
            ),
            None => (PathBuf::from("."), "coreshell".to_string()),
        };
        Self {
            dir,
            stem,
            preset_name: preset.name.clone(),
            preset_source: preset.source.clone(),
            case: preset.case.clone(),
        }
    }

    /// The checkpoint file of step `step`.
    pub fn path_for(&self, step: u64) -> PathBuf {
        self.dir
            .join(format!("{}-snapshot-step{step}.toml", self.stem))
    }
}

/// Writes the checkpoint of `sim` and returns its path. A file of that name that exists (an
/// earlier run of the same seed reaches the same step) is kept: the snapshot then takes the first
/// free name `<stem>-snapshot-step<N>.<k>.toml`.
pub fn write(target: &CheckpointTarget, sim: &Simulation) -> std::io::Result<PathBuf> {
    use std::io::Write as _;
    let first = target.path_for(sim.step_count());
    let text = checkpoint_toml(target, sim);
    for k in 0..1000u32 {
        let path = if k == 0 {
            first.clone()
        } else {
            first.with_extension(format!("{k}.toml"))
        };
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                f.write_all(text.as_bytes())?;
                f.sync_all()?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!("{} and 999 numbered names beside it exist", first.display()),
    ))
}

/// The checkpoint of `sim` as preset TOML.
pub fn checkpoint_toml(target: &CheckpointTarget, sim: &Simulation) -> String {
    // The run's own sampling goes on after loading, whatever duration the loader asks for.
    let mut params = sim.params().clone();
    params.sample_interval_s = params.sample_interval();
    let p = &params;
    let d_p = p.particle_diameter_m;
    let box_dp = sim.periodic_box().length_m / d_p;
    let mut positions_dp: Vec<DVec3> = sim.state().position_m.iter().map(|x| *x / d_p).collect();
    let separated = separate_contacts(&mut positions_dp, sim.neighbours().pairs(), box_dp);

    let mut out = String::new();
    let _ = writeln!(
        out,
        "# coreshell-view checkpoint of preset {} ({})",
        target.preset_name, target.preset_source
    );
    let _ = writeln!(
        out,
        "# taken at step {}, t = {:e} s; loading it starts again at t = 0",
        sim.step_count(),
        sim.time_s()
    );
    let _ = writeln!(
        out,
        "# not stored: velocities (the particles start at rest) and the rest of the schedule"
    );
    if separated.pairs > 0 {
        let _ = writeln!(
            out,
            "# {} contacts overlapping by up to {:.3} nm were opened to touching (the loader needs centres >= 1 d_p apart)",
            separated.pairs,
            separated.max_overlap_dp * d_p * 1e9
        );
    }
    if separated.remaining > 0 {
        let _ = writeln!(
            out,
            "# warning: {} pairs still closer than 1 d_p; the loader will refuse this file",
            separated.remaining
        );
    }
    let _ = writeln!(out, "format_version = {FORMAT_VERSION}");
    let description = format!(
        "Checkpoint of {} at step {}, t = {:.4e} s",
        target.preset_name,
        sim.step_count(),
        sim.time_s()
    );
    let _ = writeln!(out, "description = {}", toml::Value::String(description));
    if let Some(case) = &target.case {
        let _ = writeln!(out, "case = {}", toml::Value::String(case.clone()));
    }
    out.push_str("\n[parameters]\n");
    for key in KEYS {
        if target.case.is_some()
            && (key.name == "particle_diameter_um" || key.name == "core_diameter_um")
        {
            continue;
        }
        let _ = writeln!(out, "{} = {}", key.name, toml_value(&(key.get)(p)));
    }
    out.push_str("\n[initial]\npositions_dp = [\n");
    for x in &positions_dp {
        let _ = writeln!(out, "    [{:?}, {:?}, {:?}],", x.x, x.y, x.z);
    }
    out.push_str("]\n");
    out
}

/// A value as TOML text that reads back to the same value (`{:?}` of an f64 is the shortest
/// text that round-trips, with an exponent where one is shorter).
fn toml_value(v: &Value) -> String {
    match v {
        Value::Real(x) => format!("{x:?}"),
        Value::Int(i) => i.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Text(t) => toml::Value::String(t.clone()).to_string(),
    }
}

/// What [`separate_contacts`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Separated {
    /// Pairs that were closer than one diameter.
    pairs: usize,
    /// Their largest overlap, d_p.
    max_overlap_dp: f64,
    /// Pairs still closer than one diameter after the last sweep.
    remaining: usize,
}

/// Pushes apart the pairs (from the neighbour list, which holds every pair in contact) whose
/// centres are closer than one diameter, half each along their minimum-image line of centres,
/// until they are [`TOUCHING_DP`] apart. Repeated sweeps settle chains, where opening one
/// contact tightens the next.
fn separate_contacts(x: &mut [DVec3], pairs: &[[u32; 2]], box_dp: f64) -> Separated {
    let image = |d: DVec3| d - box_dp * (d / box_dp).round();
    let distance = |x: &[DVec3], [i, j]: [u32; 2]| image(x[j as usize] - x[i as usize]).length();
    let mut result = Separated::default();
    for &pair in pairs {
        let r = distance(x, pair);
        if r < 1.0 {
            result.pairs += 1;
            result.max_overlap_dp = result.max_overlap_dp.max(1.0 - r);
        }
    }
    if result.pairs == 0 {
        return result;
    }
    for _ in 0..MAX_SWEEPS {
        let mut moved = false;
        for &[i, j] in pairs {
            let (i, j) = (i as usize, j as usize);
            let d = image(x[j] - x[i]);
            let r = d.length();
            if r >= 1.0 {
                continue;
            }
            let direction = if r > 0.0 { d / r } else { DVec3::Z };
            let push = 0.5 * (TOUCHING_DP - r) * direction;
            x[i] -= push;
            x[j] += push;
            moved = true;
        }
        if !moved {
            return result;
        }
    }
    result.remaining = pairs
        .iter()
        .filter(|&&pair| distance(x, pair) < 1.0)
        .count();
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    #[test]
    fn a_chain_in_contact_is_opened_to_touching() {
        let box_dp = 10.0;
        // Five particles along z, each 0.01 d_p into the next, the last one across the boundary.
        let mut x: Vec<DVec3> = (0..5)
            .map(|k| DVec3::new(1.0, 1.0, (7.0 + 0.99 * k as f64) % box_dp))
            .collect();
        let pairs: Vec<[u32; 2]> = (0..4).map(|k| [k, k + 1]).collect();
        let s = separate_contacts(&mut x, &pairs, box_dp);
        assert_eq!(s.pairs, 4);
        assert!((s.max_overlap_dp - 0.01).abs() < 1e-9, "{s:?}");
        assert_eq!(s.remaining, 0);
        for &[i, j] in &pairs {
            let mut d = x[j as usize] - x[i as usize];
            d -= box_dp * (d / box_dp).round();
            assert!(
                d.length() >= 1.0 && d.length() < 1.0 + 1e-5,
                "{}",
                d.length()
            );
        }
    }

    #[test]
    fn a_snapshot_never_replaces_a_file_that_exists() {
        let preset = presets::load("tests/presets/two-touching.toml").unwrap();
        let sim = Simulation::new(
            preset.params.clone(),
            preset.initial_positions_dp.as_deref(),
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let rrd = dir.path().join("run.rrd");
        let target = CheckpointTarget::next_to(Some(&rrd), None, &preset);
        let theirs = target.path_for(0);
        std::fs::write(&theirs, "a file the user had").unwrap();
        let first = write(&target, &sim).unwrap();
        let second = write(&target, &sim).unwrap();
        assert_eq!(
            std::fs::read_to_string(&theirs).unwrap(),
            "a file the user had"
        );
        assert_eq!(first, dir.path().join("run-snapshot-step0.1.toml"));
        assert_eq!(second, dir.path().join("run-snapshot-step0.2.toml"));
        assert!(
            std::fs::read_to_string(&first)
                .unwrap()
                .contains("# taken at step 0")
        );
    }

    #[test]
    fn a_checkpoint_loads_back_with_the_same_parameters_and_positions() {
        let mut preset = presets::load("tests/presets/two-touching.toml").unwrap();
        presets::apply_set(&mut preset, "surface_charge_mC_per_m2=12.5").unwrap();
        presets::apply_set(&mut preset, "sample_interval_s=0").unwrap();
        let mut sim = Simulation::new(
            preset.params.clone(),
            preset.initial_positions_dp.as_deref(),
        )
        .unwrap();
        sim.change_parameters(|p| p.debye_length_m = 2.12132e-9);
        for _ in 0..10 {
            sim.step().unwrap();
        }
        let target = CheckpointTarget::next_to(Some(Path::new("out/run.rrd")), None, &preset);
        assert_eq!(
            target.path_for(10),
            Path::new("out/run-snapshot-step10.toml")
        );
        let text = checkpoint_toml(&target, &sim);
        assert!(text.contains("# taken at step 10, t = "), "{text}");
        let loaded = presets::parse(&text, "checkpoint", "checkpoint")
            .unwrap_or_else(|e| panic!("{e}\n{text}"));
        // The checkpoint carries the run's sampling, so a continuation of any duration keeps it.
        assert_eq!(sim.params().sample_interval_s, 0.0);
        assert_eq!(
            loaded.params.sample_interval_s,
            sim.params().sample_interval()
        );
        for key in presets::keys::KEYS {
            if key.name == "sample_interval_s" {
                continue;
            }
            match ((key.get)(&loaded.params), (key.get)(sim.params())) {
                (Value::Real(a), Value::Real(b)) => {
                    assert!((a - b).abs() <= 1e-12 * b.abs(), "{}: {a} != {b}", key.name)
                }
                (a, b) => assert_eq!(a, b, "{}", key.name),
            }
        }
        assert_eq!(loaded.case.as_deref(), Some("06-C05"));
        let d_p = sim.params().particle_diameter_m;
        let back = loaded.initial_positions_dp.unwrap();
        for (a, b) in back.iter().zip(&sim.state().position_m) {
            assert_eq!(
                *a,
                *b / d_p,
                "no contact here, so the centres are written exactly"
            );
        }
    }
}
