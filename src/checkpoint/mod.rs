//! Checkpoints of a whole run: `--checkpoint-every SECONDS` writes the full state to
//! `--checkpoint FILE`, and `--resume FILE` continues the run from it, bit for bit the run an
//! uninterrupted one with the same command line (seed and thread count) takes: the same steps,
//! the same metric rows.
//!
//! The cadence is wall-clock time: what a checkpoint protects against is losing hours of work to
//! a preempted node or a killed job, which costs wall time whatever the simulated time does (an
//! adaptive run may simulate a microsecond in an hour). A stop by SIGTERM, SIGHUP or SIGINT (a
//! scheduler's preemption notice) writes one more checkpoint before the run ends.
//!
//! What is saved: the simulation ([`crate::simulation`]'s `saved_state`: parameters in force,
//! step, time, particles, forces, noise stream, neighbour list, held far field, the stepper's own
//! state) and the run loop's ([`crate::run::LoopMark`]: the next sample and frame times, the
//! schedule's position, the observations so far, the CSV's length and digest). Each stateful
//! part writes its own fields through [`SavedState`]; a part that cannot be saved makes the run
//! refuse that checkpoint with a message, and it is tried again at the next pass of the loop.
//!
//! File layout (format [`FORMAT_VERSION`]): the magic `coreshell-view checkpoint\n`, the format
//! version (u32), the payload's length (u64), the payload, and the SHA-256 of everything before
//! it. Numbers are little-endian, floats their raw bits ([`state`]). The payload is the origin
//! ([`Origin`]: program version, preset, the parameters the run started with, threads, step
//! limit), the loop's mark, then the simulation. A checkpoint is written whole to a hidden
//! temporary file beside its path, flushed to the disk (`fsync`) and renamed over the previous one,
//! so the file is always either the previous checkpoint or the new one, never half of one.
//!
//! Refusals (exit code 2, nothing written): a file that is not a checkpoint, of another format
//! version, truncated or damaged (digest); one made by another program version, from another
//! preset, with other parameters (the first differing key is named), another thread count or
//! step limit.

pub mod command;
pub mod resumable;
pub mod state;

pub use state::{SavedState, StateError, StateReader, StateWriter};

use crate::model::Parameters;
use crate::presets::keys::KEYS;
use crate::run::LoopMark;
use crate::simulation::Simulation;
use sha2::{Digest, Sha256};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Version of the file layout; a checkpoint of another version is refused.
pub const FORMAT_VERSION: u32 = 2;
/// The first bytes of every checkpoint.
pub const MAGIC: &[u8] = b"coreshell-view checkpoint\n";
/// The extension of a checkpoint's default name.
pub const EXTENSION: &str = "ckpt";

/// Where a run came from: what must be the same for a resumed run to continue it.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    /// The program's version.
    pub program_version: String,
    /// The preset's name.
    pub preset: String,
    /// The parameters the run started with (after `--set`, `--duration`, `--steps`).
    pub parameters: Parameters,
    /// The thread count in use (the sums' split depends on it).
    pub threads: usize,
    /// `--steps`.
    pub max_steps: Option<u64>,
}

impl Origin {
    /// The origin of a run of `preset` starting with `parameters`.
    pub fn new(preset: &str, parameters: &Parameters, max_steps: Option<u64>) -> Self {
        Self {
            program_version: env!("CARGO_PKG_VERSION").to_string(),
            preset: preset.to_string(),
            parameters: parameters.clone(),
            threads: parameters.resolved_threads(),
            max_steps,
        }
    }

    fn save(&self, w: &mut StateWriter) -> Result<(), StateError> {
        w.section("origin");
        w.str(&self.program_version);
        w.str(&self.preset);
        w.json(&self.parameters)?;
        w.usize(self.threads);
        w.bool(self.max_steps.is_some());
        w.u64(self.max_steps.unwrap_or(0));
        Ok(())
    }

    fn load(r: &mut StateReader<'_>) -> Result<Self, StateError> {
        r.section("origin")?;
        let program_version = r.str()?;
        let preset = r.str()?;
        let parameters = r.json()?;
        let threads = r.usize()?;
        let some = r.bool()?;
        let steps = r.u64()?;
        Ok(Self {
            program_version,
            preset,
            parameters,
            threads,
            max_steps: some.then_some(steps),
        })
    }

    /// Checks that `run` continues the run this origin describes; the error names what differs.
    pub fn check(&self, run: &Origin) -> Result<(), String> {
        let differs = |what: &str, made: &str, now: &str| {
            Err(format!(
                "made with {what} {made}, this run has {now}: resume with the command line of the \
                 interrupted run"
            ))
        };
        if self.program_version != run.program_version {
            return differs(
                "program version",
                &self.program_version,
                &run.program_version,
            );
        }
        if self.preset != run.preset {
            return differs("preset", &self.preset, &run.preset);
        }
        if self.parameters != run.parameters {
            let key = KEYS.iter().find_map(|k| {
                let (made, now) = ((k.get)(&self.parameters), (k.get)(&run.parameters));
                (made != now).then(|| (k.name, made.to_string(), now.to_string()))
            });
            return match key {
                Some((name, made, now)) => differs(
                    &format!("key '{name}' ="),
                    &made,
                    &format!("'{name}' = {now}"),
                ),
                None => Err(
                    "made with other parameters (a value differs below the precision shown)".into(),
                ),
            };
        }
        if self.threads != run.threads {
            return differs(
                "threads =",
                &self.threads.to_string(),
                &format!("{} (set --set threads={})", run.threads, self.threads),
            );
        }
        if self.max_steps != run.max_steps {
            let shown = |s: Option<u64>| s.map_or("no --steps".into(), |n| format!("--steps {n}"));
            return differs("", &shown(self.max_steps), &shown(run.max_steps));
        }
        Ok(())
    }
}

/// A checkpoint read from its file.
#[derive(Debug)]
pub struct Checkpoint {
    /// The file it was read from.
    pub path: PathBuf,
    /// Where the run came from.
    pub origin: Origin,
    /// The run loop's state.
    pub mark: LoopMark,
    /// The simulation's step and time, for messages.
    pub step: u64,
    /// Simulation time, s.
    pub time_s: f64,
    simulation: Vec<u8>,
}

/// Why a checkpoint could not be used (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{path}: {reason}")]
pub struct CheckpointError {
    /// The file, as given.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

impl Checkpoint {
    /// Reads and checks `path` (layout, version, digest).
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let fail = |reason: String| CheckpointError {
            path: path.display().to_string(),
            reason,
        };
        let bytes =
            std::fs::read(path).map_err(|e| fail(format!("cannot read the checkpoint: {e}")))?;
        let payload = unwrap_file(&bytes).map_err(fail)?;
        let mut r = StateReader::new(payload);
        let state = |e: StateError| fail(e.to_string());
        let origin = Origin::load(&mut r).map_err(state)?;
        let mark = LoopMark::load(&mut r).map_err(state)?;
        let simulation = r.bytes().map_err(state)?.to_vec();
        let (step, time_s) = peek_step(&simulation).map_err(state)?;
        Ok(Self {
            path: path.to_path_buf(),
            origin,
            mark,
            step,
            time_s,
            simulation,
        })
    }

    /// Restores `sim` (made from the parameters the run started with) to the checkpoint.
    pub fn restore(&self, sim: &mut Simulation) -> Result<(), CheckpointError> {
        let mut r = StateReader::new(&self.simulation);
        sim.load_state(&mut r)
            .and_then(|()| {
                if r.remaining() == 0 {
                    Ok(())
                } else {
                    Err(StateError::Corrupt(format!(
                        "{} bytes after the simulation's state",
                        r.remaining()
                    )))
                }
            })
            .map_err(|e| CheckpointError {
                path: self.path.display().to_string(),
                reason: e.to_string(),
            })
    }
}

/// The step and time at the start of a simulation's saved state.
fn peek_step(simulation: &[u8]) -> Result<(u64, f64), StateError> {
    let mut r = StateReader::new(simulation);
    r.section("simulation")?;
    let _params: Parameters = r.json()?;
    let _in_force = r.f64()?;
    Ok((r.u64()?, r.f64()?))
}

/// The checkpoint of a run: `origin`, the loop's `mark` and the simulation, as the file's bytes.
pub fn encode(origin: &Origin, mark: &LoopMark, sim: &Simulation) -> Result<Vec<u8>, StateError> {
    let mut w = StateWriter::new();
    origin.save(&mut w)?;
    mark.save(&mut w);
    let mut s = StateWriter::new();
    sim.save_state(&mut s)?;
    w.bytes(&s.into_bytes());
    let payload = w.into_bytes();
    let mut file = Vec::with_capacity(payload.len() + 80);
    file.extend_from_slice(MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    file.extend_from_slice(&payload);
    let digest = Sha256::digest(&file);
    file.extend_from_slice(&digest);
    Ok(file)
}

/// The payload of a checkpoint file, after checking its magic, version, length and digest.
fn unwrap_file(bytes: &[u8]) -> Result<&[u8], String> {
    let head = MAGIC.len() + 4 + 8;
    if !bytes.starts_with(MAGIC) {
        return Err("not a coreshell-view checkpoint (its first bytes are not the magic)".into());
    }
    if bytes.len() < head {
        return Err("the checkpoint is truncated (it ends inside its header)".into());
    }
    let version = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(format!(
            "checkpoint format version {version}; this program reads version {FORMAT_VERSION}"
        ));
    }
    let len = u64::from_le_bytes(bytes[MAGIC.len() + 4..head].try_into().unwrap());
    let expected = (head as u64).saturating_add(len).saturating_add(32);
    if bytes.len() as u64 != expected {
        return Err(format!(
            "the checkpoint is truncated or damaged: {} bytes, its header says {expected}",
            bytes.len()
        ));
    }
    let end = head + len as usize;
    if Sha256::digest(&bytes[..end])[..] != bytes[end..] {
        return Err("the checkpoint is damaged: its SHA-256 digest does not match".into());
    }
    Ok(&bytes[head..end])
}

/// Writes `bytes` to `path` atomically: a hidden temporary file beside it, flushed to the disk,
/// renamed over `path` (the previous checkpoint stays until then), and the directory flushed.
/// The temporary file is removed on failure.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map_or_else(|| "checkpoint".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.partial-{}", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    // The rename itself reaches the disk with the directory.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The longest wall-clock interval between checkpoints, s (about 32 years; a longer one means
/// "never" and is clamped to this, which `Duration` holds).
pub const MAX_INTERVAL_S: f64 = 1e9;

/// The checkpoint interval `text` (seconds of wall time) given by `source` (e.g. an environment
/// variable): a positive number, clamped to [`MAX_INTERVAL_S`]; `Err` says what is wrong with it
/// (not a number, not positive). `Ok((interval, Some(note)))` when it was clamped.
pub fn wall_interval(text: &str, source: &str) -> Result<(Duration, Option<String>), String> {
    let shown = crate::presets::error::cut(text);
    match text.trim().parse::<f64>() {
        Ok(s) if s > MAX_INTERVAL_S => Ok((
            Duration::from_secs_f64(MAX_INTERVAL_S),
            Some(format!(
                "{source} = {shown} s is above {MAX_INTERVAL_S:e} s: using {MAX_INTERVAL_S:e} s"
            )),
        )),
        Ok(s) if s > 0.0 => Ok((Duration::from_secs_f64(s), None)),
        Ok(_) => Err(format!(
            "{source} = {shown}: expected a number of seconds above 0"
        )),
        Err(_) => Err(format!(
            "{source} = {shown}: expected a number of seconds, e.g. 60"
        )),
    }
}

/// The wall time between a sweep run's checkpoints: `default`, or the environment variable
/// `name` when it is set ([`wall_interval`]: a value above [`MAX_INTERVAL_S`] is clamped; one
/// that is not a positive number is ignored); what was done about a bad value is said on
/// standard error once per process.
pub fn interval_from_env(name: &str, default: Duration) -> Duration {
    static SAID: std::sync::Once = std::sync::Once::new();
    let Ok(text) = std::env::var(name) else {
        return default;
    };
    let (every, note) = match wall_interval(&text, name) {
        Ok(ok) => ok,
        Err(why) => (
            default,
            Some(format!("{why}; using {} s", default.as_secs_f64())),
        ),
    };
    if let Some(note) = note {
        SAID.call_once(|| eprintln!("warning: {note}"));
    }
    every
}

/// The default checkpoint path: beside the metrics CSV, else the recording, named after it with
/// the extension [`EXTENSION`], else `coreshell.ckpt` in the working directory.
pub fn default_path(metrics: Option<&Path>, recording: Option<&Path>) -> PathBuf {
    match metrics.or(recording) {
        Some(file) => file.with_extension(EXTENSION),
        None => PathBuf::from(format!("coreshell.{EXTENSION}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_byte_or_a_cut_is_refused() {
        let mut file = MAGIC.to_vec();
        file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        file.extend_from_slice(&3u64.to_le_bytes());
        file.extend_from_slice(b"abc");
        let digest = Sha256::digest(&file);
        file.extend_from_slice(&digest);
        assert_eq!(unwrap_file(&file).unwrap(), b"abc");
        let mut damaged = file.clone();
        let at = MAGIC.len() + 13;
        damaged[at] ^= 1;
        assert!(unwrap_file(&damaged).unwrap_err().contains("digest"));
        for cut in [3, MAGIC.len() + 2, file.len() - 1] {
            assert!(unwrap_file(&file[..cut]).is_err(), "cut at {cut}");
        }
        let mut other = file.clone();
        other[MAGIC.len()] = 9;
        assert!(unwrap_file(&other).unwrap_err().contains("version 9"));
    }

    #[test]
    fn a_huge_interval_is_clamped_and_a_bad_one_refused() {
        let (d, note) = wall_interval("1e30", "X").unwrap();
        assert_eq!(d, Duration::from_secs_f64(MAX_INTERVAL_S));
        assert!(note.unwrap().contains("1e30"));
        assert_eq!(wall_interval("inf", "X").unwrap().0, d);
        assert_eq!(
            wall_interval("0.5", "X").unwrap(),
            (Duration::from_millis(500), None)
        );
        for bad in ["0", "-1", "NaN", "soon"] {
            assert!(wall_interval(bad, "X").unwrap_err().contains("X"), "{bad}");
        }
    }

    #[test]
    fn another_parameter_is_named() {
        let p = Parameters::default();
        let a = Origin::new("06-C05", &p, None);
        let mut q = p.clone();
        q.seed += 1;
        let b = Origin::new("06-C05", &q, None);
        let e = a.check(&b).unwrap_err();
        assert!(e.contains("'seed'"), "{e}");
        let c = Origin::new("10-C05", &p, None);
        assert!(a.check(&c).unwrap_err().contains("preset 06-C05"));
        assert!(a.check(&a.clone()).is_ok());
    }
}
