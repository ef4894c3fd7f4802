//! Finished runs of the work-precision benchmark, kept on disk so that a long benchmark resumes
//! after an interruption and splits across the tasks of a cluster scheduler's job array.
//!
//! A run is one configuration on one seed. When it ends it is written to
//! `<out>/runs/<config>-seed<k>.toml`, first under a temporary name and then renamed, so a file
//! there is always complete. It holds the run's metrics at every checkpoint it reached, its final
//! positions, its wall time, the CPU time of its thread and its steps, and two fingerprints
//! ([`RunKey`]): the *inputs* fingerprint, the SHA-256 of its parameters (seed included, every
//! field printed exactly), its start and its checkpoint times; and the run's fingerprint, the
//! SHA-256 of the format version, the program that ran it (the SHA-256 of the executable's bytes,
//! also stored as the file's `program`) and the inputs fingerprint. A later benchmark or sweep
//! reuses a stored run when it computes the same fingerprint; another `--set`, duration or
//! checkpoint count reruns the run and replaces the file. A run another build made has the same
//! inputs fingerprint but another fingerprint: the sweep and the benchmark reuse it only when
//! asked to (`--reuse-other-builds`). A benchmark run file without an inputs fingerprint is
//! reused only for an earlier program named by its executable (`--earlier-build`), whose
//! fingerprint on these inputs must be the file's. A build that adds a parameter changes every
//! inputs fingerprint (the parameters are printed whole), so its runs are never taken for an
//! older build's. A reused run
//! keeps the wall and CPU time measured when it ran.
//!
//! A run that stopped early (a sweep's `--run-budget`) is stored the same way with the metrics of
//! the checkpoints it reached, fewer than its checkpoint times, and the budget that stopped it
//! ([`Trajectory::budget_s`]).
//!
//! Format version 2 added the program, the inputs fingerprint, the CPU time and the budget.
//! Version-1 files (no inputs fingerprint, no CPU time, always complete) are still read by
//! [`RunStore::load_record`] for reports, and never reused to skip a run.

use super::ensemble::Trajectory;
use crate::analysis::Metrics;
use crate::model::Parameters;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

/// Version of the stored run format.
pub const RUN_FORMAT_VERSION: u32 = 2;

/// The oldest format version [`RunStore::load_record`] still reads.
pub const OLDEST_READABLE_VERSION: u32 = 1;

/// The format versions a run is reused from: this program's only.
const CURRENT_VERSION: RangeInclusive<u32> = RUN_FORMAT_VERSION..=RUN_FORMAT_VERSION;

/// One task's share of the runs: the runs whose index `j` (configurations in order, seeds within
/// each) has `j % count == index`. Written `I/N` with `0 <= I < N`, as
/// `$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` gives it for `--array=0-(N-1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This task, from 0.
    pub index: usize,
    /// Number of tasks.
    pub count: usize,
}

impl Shard {
    /// Whether run number `j` belongs to this shard.
    pub fn owns(&self, j: usize) -> bool {
        j % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not I/N with whole numbers 0 <= I < N (for example 0/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// The SHA-256 of the running executable, in hex: the identity of the code that computes a run
/// ([`program_identity_of`] the running executable). On Linux it reads `/proc/self/exe`, which
/// stays the started binary even if the file was rebuilt since.
pub fn program_identity() -> std::io::Result<String> {
    program_identity_of(Path::new("/proc/self/exe"))
        .or_else(|_| program_identity_of(&std::env::current_exe()?))
}

/// The SHA-256 of the executable at `path`, in hex.
pub fn program_identity_of(path: &Path) -> std::io::Result<String> {
    Ok(hex(&Sha256::digest(std::fs::read(path)?)))
}

/// The inputs fingerprint of a run: what makes its result what it is, apart from the program.
pub fn inputs_fingerprint(
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    checkpoints_s: &[f64],
) -> String {
    let mut h = Sha256::new();
    // Debug prints every field, and each f64 exactly (shortest round-trip form).
    h.update(format!("inputs\n{params:?}\n"));
    match initial_dp {
        Some(p) => h.update(format!("start {p:?}\n")),
        None => h.update("start random\n"),
    }
    h.update(format!("checkpoints {checkpoints_s:?}\n"));
    hex(&h.finalize())
}

/// The fingerprint of a run of `program` on inputs with the fingerprint `inputs`.
pub fn fingerprint_of(program: &str, inputs: &str) -> String {
    let mut h = Sha256::new();
    h.update(format!(
        "format {RUN_FORMAT_VERSION}\nprogram {program}\ninputs {inputs}\n"
    ));
    hex(&h.finalize())
}

/// The fingerprint of a run: what makes its result what it is, the program included.
pub fn fingerprint(
    program: &str,
    params: &Parameters,
    initial_dp: Option<&[DVec3]>,
    checkpoints_s: &[f64],
) -> String {
    fingerprint_of(
        program,
        &inputs_fingerprint(params, initial_dp, checkpoints_s),
    )
}

/// A run's identity in the store: the program, the inputs fingerprint, and the fingerprint of
/// both.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunKey {
    /// The SHA-256 of the program ([`program_identity`]).
    pub program: String,
    /// [`inputs_fingerprint`].
    pub inputs: String,
    /// [`fingerprint_of`] the two.
    pub fingerprint: String,
}

impl RunKey {
    /// The key of a run of `program` on these inputs.
    pub fn new(
        program: &str,
        params: &Parameters,
        initial_dp: Option<&[DVec3]>,
        checkpoints_s: &[f64],
    ) -> Self {
        let inputs = inputs_fingerprint(params, initial_dp, checkpoints_s);
        Self {
            program: program.to_string(),
            fingerprint: fingerprint_of(program, &inputs),
            inputs,
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The file format of one stored run.
#[derive(Serialize, Deserialize)]
struct RunFile {
    format_version: u32,
    config: String,
    seed: u64,
    fingerprint: String,
    /// The program's SHA-256 (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    program: Option<String>,
    /// The inputs fingerprint (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    inputs: Option<String>,
    wall_s: f64,
    /// CPU time of the run's thread, s (version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cpu_s: Option<f64>,
    /// The simulated time reached, s (version 2; the last checkpoint time in version 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reached_s: Option<f64>,
    /// The run budget (CPU s) that stopped the run before its end; absent: it ran to its end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    budget_s: Option<f64>,
    steps: u64,
    mean_dt_s: f64,
    checkpoints_s: Vec<f64>,
    final_positions_m: Vec<[f64; 3]>,
    metrics: Vec<Metrics>,
}

impl RunFile {
    fn into_trajectory(self) -> Trajectory {
        Trajectory {
            seed: self.seed,
            metrics: self.metrics,
            final_positions_m: self
                .final_positions_m
                .iter()
                .map(|&p| DVec3::from_array(p))
                .collect(),
            wall: Duration::from_secs_f64(self.wall_s.max(0.0)),
            cpu: self.cpu_s.map(|s| Duration::from_secs_f64(s.max(0.0))),
            budget_s: self.budget_s,
            steps: self.steps,
            mean_dt_s: self.mean_dt_s,
        }
    }
}

/// A stored run as [`RunStore::load_record`] reads it, whatever made it.
#[derive(Clone, Debug)]
pub struct StoredRun {
    /// The run.
    pub trajectory: Trajectory,
    /// The file's format version.
    pub format_version: u32,
    /// The program that made it (None in version-1 files).
    pub program: Option<String>,
    /// Its inputs fingerprint (None in version-1 files: the inputs cannot be checked).
    pub inputs: Option<String>,
}

/// What the store holds for a run.
#[derive(Debug)]
pub enum Stored {
    /// A run with the same fingerprint.
    Reusable(Trajectory),
    /// No file for the run.
    Missing,
    /// A file that cannot be reused, and why.
    Stale(String),
}

/// A name as a file-name stem: characters other than letters, digits, `.`, `-` and `_` become
/// `_`.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes `text` to a temporary file beside `path` and renames it into place, so a reader (or a
/// run resumed after a kill) never sees half a file; the temporary file is removed on failure.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })
}

/// The directory of stored runs.
#[derive(Clone, Debug)]
pub struct RunStore {
    dir: PathBuf,
}

impl RunStore {
    /// Opens (creating it if needed) the store in `dir`.
    pub fn open(dir: PathBuf) -> std::io::Result<Self> {
        std::fs::create_dir_all(&dir)?;
        Ok(Self { dir })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the run of `config` on `seed` is kept. Characters other than letters, digits, `.`,
    /// `-` and `_` in the name become `_` (the file records the real name).
    pub fn path(&self, config: &str, seed: u64) -> PathBuf {
        self.dir
            .join(format!("{}-seed{seed}.toml", file_stem(config)))
    }

    /// The stored run of `config` on `seed`, if its fingerprint is `fingerprint`.
    pub fn load(&self, config: &str, seed: u64, fingerprint: &str) -> Stored {
        self.load_keyed(config, seed, fingerprint, None)
    }

    /// The stored run of `config` on `seed`, if its fingerprint is `key`'s, or, with
    /// `other_builds`, if its inputs fingerprint is `key`'s although another program made it.
    pub fn load_reusing(
        &self,
        config: &str,
        seed: u64,
        key: &RunKey,
        other_builds: bool,
    ) -> Stored {
        self.load_keyed(
            config,
            seed,
            &key.fingerprint,
            Some((key.inputs.as_str(), other_builds)),
        )
    }

    /// As [`load_reusing`](Self::load_reusing), and also a file written without its inputs
    /// fingerprint (a benchmark run file that records the fingerprint only) when its
    /// fingerprint is that of `key`'s inputs run by one of the `earlier` programs (SHA-256 of
    /// executables, [`program_identity_of`]): the inputs are checked all the same, through the
    /// fingerprint.
    pub fn load_reusing_earlier(
        &self,
        config: &str,
        seed: u64,
        key: &RunKey,
        other_builds: bool,
        earlier: &[String],
    ) -> Stored {
        match self.load_reusing(config, seed, key, other_builds) {
            Stored::Stale(why) if !earlier.is_empty() => {
                let Ok(file) = self.read(config, seed, CURRENT_VERSION) else {
                    return Stored::Stale(why);
                };
                let by_earlier = file.inputs.is_none()
                    && earlier
                        .iter()
                        .any(|p| fingerprint_of(p, &key.inputs) == file.fingerprint);
                if by_earlier {
                    Stored::Reusable(file.into_trajectory())
                } else {
                    Stored::Stale(why)
                }
            }
            other => other,
        }
    }

    /// The file of `config` on `seed` if it is there, parses, has one of the format `versions`
    /// and is this run's own (not another name that maps to the same file); else what the store
    /// holds instead: [`Stored::Missing`] or [`Stored::Stale`] with why. The one reader of run
    /// files: reuse and reports differ only in the versions they take.
    fn read(
        &self,
        config: &str,
        seed: u64,
        versions: RangeInclusive<u32>,
    ) -> Result<RunFile, Stored> {
        let path = self.path(config, seed);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Stored::Missing),
            Err(e) => return Err(Stored::Stale(format!("{}: {e}", path.display()))),
        };
        let file: RunFile = toml::from_str(&text)
            .map_err(|e| Stored::Stale(format!("{}: not a stored run: {e}", path.display())))?;
        if !versions.contains(&file.format_version) {
            return Err(Stored::Stale(format!(
                "{}: format version {} (this program writes {RUN_FORMAT_VERSION})",
                path.display(),
                file.format_version
            )));
        }
        if file.config != config || file.seed != seed {
            return Err(Stored::Stale(format!(
                "{}: another run's file",
                path.display()
            )));
        }
        Ok(file)
    }

    fn load_keyed(
        &self,
        config: &str,
        seed: u64,
        fingerprint: &str,
        inputs: Option<(&str, bool)>,
    ) -> Stored {
        let file = match self.read(config, seed, CURRENT_VERSION) {
            Ok(f) => f,
            Err(not) => return not,
        };
        if file.fingerprint == fingerprint {
            return Stored::Reusable(file.into_trajectory());
        }
        let path = self.path(config, seed);
        match inputs {
            Some((inputs, other_builds)) if file.inputs.as_deref() == Some(inputs) => {
                if other_builds {
                    Stored::Reusable(file.into_trajectory())
                } else {
                    Stored::Stale(format!(
                        "{}: made by another build of the program (--reuse-other-builds reuses it)",
                        path.display()
                    ))
                }
            }
            _ => Stored::Stale(format!(
                "{}: made with other parameters or by another build of the program",
                path.display()
            )),
        }
    }

    /// The stored run of `config` on `seed` whatever program or parameters made it (for reports
    /// made from stored runs by another build), if there is a readable one.
    pub fn load_any(&self, config: &str, seed: u64) -> Option<Trajectory> {
        self.load_record(config, seed).map(|r| r.trajectory)
    }

    /// The stored run of `config` on `seed` with where it came from, whatever program or
    /// parameters made it, in any readable format version.
    pub fn load_record(&self, config: &str, seed: u64) -> Option<StoredRun> {
        let file = self
            .read(config, seed, OLDEST_READABLE_VERSION..=RUN_FORMAT_VERSION)
            .ok()?;
        Some(StoredRun {
            format_version: file.format_version,
            program: file.program.clone(),
            inputs: file.inputs.clone(),
            trajectory: file.into_trajectory(),
        })
    }

    /// Writes a finished run (atomically: a temporary file renamed into place); returns its path.
    /// The file records the fingerprint only, without program and inputs.
    pub fn save(
        &self,
        config: &str,
        fingerprint: &str,
        checkpoints_s: &[f64],
        run: &Trajectory,
    ) -> std::io::Result<PathBuf> {
        self.write(config, fingerprint, None, checkpoints_s, run)
    }

    /// Writes a run, finished or stopped by its budget, with its program and inputs fingerprint
    /// (atomically); returns its path.
    pub fn save_keyed(
        &self,
        config: &str,
        key: &RunKey,
        checkpoints_s: &[f64],
        run: &Trajectory,
    ) -> std::io::Result<PathBuf> {
        self.write(config, &key.fingerprint, Some(key), checkpoints_s, run)
    }

    fn write(
        &self,
        config: &str,
        fingerprint: &str,
        key: Option<&RunKey>,
        checkpoints_s: &[f64],
        run: &Trajectory,
    ) -> std::io::Result<PathBuf> {
        let reached = run
            .metrics
            .len()
            .checked_sub(1)
            .and_then(|k| checkpoints_s.get(k).copied());
        let file = RunFile {
            format_version: RUN_FORMAT_VERSION,
            config: config.to_string(),
            seed: run.seed,
            fingerprint: fingerprint.to_string(),
            program: key.map(|k| k.program.clone()),
            inputs: key.map(|k| k.inputs.clone()),
            wall_s: run.wall.as_secs_f64(),
            cpu_s: run.cpu.map(|c| c.as_secs_f64()),
            reached_s: reached,
            budget_s: run.budget_s,
            steps: run.steps,
            mean_dt_s: run.mean_dt_s,
            checkpoints_s: checkpoints_s.to_vec(),
            final_positions_m: run.final_positions_m.iter().map(|p| p.to_array()).collect(),
            metrics: run.metrics.clone(),
        };
        let text = toml::to_string(&file).map_err(std::io::Error::other)?;
        let path = self.path(config, run.seed);
        write_atomically(&path, &text)?;
        Ok(path)
    }
}

/// A version-2 run file's text as format version 1 wrote it: without the program, inputs
/// fingerprint, CPU time and reached time, and with `format_version = 1`. Test support for the
/// reading of old stores (the unit tests here and `tests/sweep.rs`); no command writes version 1.
#[doc(hidden)]
pub fn as_version_1(text: &str) -> String {
    text.lines()
        .filter(|l| {
            !["program =", "inputs =", "cpu_s =", "reached_s ="]
                .iter()
                .any(|k| l.starts_with(k))
        })
        .map(|l| {
            if l.starts_with("format_version =") {
                "format_version = 1"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(seed: u64) -> Trajectory {
        Trajectory {
            seed,
            metrics: vec![
                Metrics {
                    singlet_ratio: 0.1 + 1e-17,
                    min_surface_gap_m: -3.2e-12,
                    n_contacts: 7,
                    ..Metrics::default()
                },
                Metrics {
                    min_surface_gap_m: f64::INFINITY,
                    ..Metrics::default()
                },
            ],
            final_positions_m: vec![DVec3::new(1e-6, -2.5e-7, 1.0 / 3.0)],
            wall: Duration::from_millis(1234),
            cpu: Some(Duration::from_millis(1000)),
            budget_s: None,
            steps: 99,
            mean_dt_s: 1.0 / 7.0 * 1e-9,
        }
    }

    #[test]
    fn a_saved_run_loads_back_exactly_under_its_fingerprint_only() {
        let dir = tempfile::tempdir().unwrap();
        let store = RunStore::open(dir.path().join("runs")).unwrap();
        let r = run(3);
        assert!(matches!(store.load("a b", 3, "f1"), Stored::Missing));
        let path = store.save("a b", "f1", &[1e-3, 2e-3], &r).unwrap();
        assert_eq!(path.file_name().unwrap(), "a_b-seed3.toml");
        let Stored::Reusable(back) = store.load("a b", 3, "f1") else {
            panic!("not reusable")
        };
        assert_eq!(back.metrics, r.metrics);
        assert_eq!(back.final_positions_m, r.final_positions_m);
        assert_eq!(
            (back.steps, back.mean_dt_s, back.wall),
            (99, r.mean_dt_s, r.wall)
        );
        assert!(matches!(store.load("a b", 3, "f2"), Stored::Stale(_)));
        // Another name that maps to the same file is not taken for this one.
        assert!(matches!(store.load("a_b", 3, "f1"), Stored::Stale(_)));
        // No temporary file is left beside it.
        let names: Vec<_> = std::fs::read_dir(store.dir()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn another_builds_run_is_reused_only_when_asked_and_a_version_1_file_only_read() {
        let dir = tempfile::tempdir().unwrap();
        let store = RunStore::open(dir.path().to_path_buf()).unwrap();
        let p = Parameters::default();
        let mine = RunKey::new("prog", &p, None, &[1e-3]);
        let theirs = RunKey::new("prog2", &p, None, &[1e-3]);
        assert_eq!(mine.inputs, theirs.inputs);
        assert_ne!(mine.fingerprint, theirs.fingerprint);
        store.save_keyed("c", &theirs, &[1e-3], &run(2)).unwrap();
        let Stored::Stale(why) = store.load_reusing("c", 2, &mine, false) else {
            panic!("reused without being asked")
        };
        assert!(why.contains("--reuse-other-builds"), "{why}");
        assert!(matches!(
            store.load_reusing("c", 2, &mine, true),
            Stored::Reusable(_)
        ));
        let other_inputs = RunKey::new("prog", &p, None, &[2e-3]);
        assert!(matches!(
            store.load_reusing("c", 2, &other_inputs, true),
            Stored::Stale(_)
        ));
        let record = store.load_record("c", 2).unwrap();
        assert_eq!(record.program.as_deref(), Some("prog2"));
        assert_eq!(record.trajectory.cpu, Some(Duration::from_millis(1000)));

        // The same file as version 1 wrote it: no program, inputs or CPU time.
        let text = std::fs::read_to_string(store.path("c", 2)).unwrap();
        std::fs::write(store.path("c", 2), as_version_1(&text)).unwrap();
        let record = store.load_record("c", 2).unwrap();
        assert_eq!(
            (record.format_version, record.program, record.inputs),
            (1, None, None)
        );
        assert_eq!(record.trajectory.cpu, None);
        assert_eq!(record.trajectory.metrics, run(2).metrics);
        assert!(matches!(
            store.load_reusing("c", 2, &theirs, true),
            Stored::Stale(_)
        ));
    }

    #[test]
    fn a_file_without_inputs_is_reused_only_for_a_named_earlier_program_on_the_same_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let store = RunStore::open(dir.path().to_path_buf()).unwrap();
        let p = Parameters::default();
        let mine = RunKey::new("prog", &p, None, &[1e-3]);
        // As the benchmark stored runs before: the fingerprint only.
        let old = fingerprint("old", &p, None, &[1e-3]);
        store.save("c", &old, &[1e-3], &run(2)).unwrap();
        let earlier = ["other".to_string(), "old".to_string()];
        assert!(matches!(
            store.load_reusing("c", 2, &mine, true),
            Stored::Stale(_)
        ));
        assert!(matches!(
            store.load_reusing_earlier("c", 2, &mine, true, &earlier[..1]),
            Stored::Stale(_)
        ));
        assert!(matches!(
            store.load_reusing_earlier("c", 2, &mine, false, &earlier),
            Stored::Reusable(_)
        ));
        let other_inputs = RunKey::new("prog", &p, None, &[2e-3]);
        assert!(matches!(
            store.load_reusing_earlier("c", 2, &other_inputs, true, &earlier),
            Stored::Stale(_)
        ));
    }

    #[test]
    fn a_damaged_file_is_stale_not_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let store = RunStore::open(dir.path().to_path_buf()).unwrap();
        std::fs::write(store.path("x", 1), "format_version = 1\nconfig = \"x\"\n").unwrap();
        let Stored::Stale(why) = store.load("x", 1, "f") else {
            panic!("not stale")
        };
        assert!(why.contains("not a stored run"), "{why}");
    }

    #[test]
    fn the_fingerprint_follows_program_parameters_start_and_checkpoints() {
        let p = Parameters::default();
        let base = fingerprint("prog", &p, None, &[1e-3]);
        assert_eq!(base, fingerprint("prog", &p, None, &[1e-3]));
        assert_eq!(base.len(), 64);
        let seeded = Parameters {
            seed: p.seed + 1,
            ..p.clone()
        };
        let start = [DVec3::ZERO, DVec3::X];
        for other in [
            fingerprint("prog2", &p, None, &[1e-3]),
            fingerprint("prog", &seeded, None, &[1e-3]),
            fingerprint("prog", &p, Some(&start), &[1e-3]),
            fingerprint("prog", &p, None, &[1e-3, 2e-3]),
        ] {
            assert_ne!(base, other);
        }
    }

    #[test]
    fn shards_are_parsed_and_split_the_runs_between_them() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        let owned: Vec<usize> = (0..8).filter(|&j| s.owns(j)).collect();
        assert_eq!(owned, [1, 4, 7]);
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
    }
}
