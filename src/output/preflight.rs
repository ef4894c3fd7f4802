//! Checks every output path of a run before anything is created, so that a refused run leaves
//! every file it names exactly as it was.
//!
//! For each output (the recording, the metrics CSV, a benchmark's directory or report) the checks
//! are, in order:
//!
//! * the path is not a directory (a file output) or not a regular file (a directory output);
//! * its directory exists; when it does not, the nearest ancestor that exists is named, and an
//!   ancestor that is a regular file is reported as such, not as a missing directory;
//! * the program may write there: an existing regular file is opened for writing without
//!   truncation (so a read-only file or file system is caught), and for a new file a probe file
//!   with a hidden name is created in its directory and removed at once;
//! * no two outputs, and no output and an input (the preset file, the controls file), are the
//!   same file: paths are compared after canonicalisation (through symlinks, `./` and `..`), and
//!   existing files also by device and inode, so a hard link is caught as well.
//!
//! * an output that names an existing file is refused without `--force` ([`super::replace`]).
//!
//! Nothing here creates, truncates or modifies a file the user named; the only file created is
//! the probe, which is removed before the check returns.

use super::replace;
use crate::cli::Cli;
use crate::presets::InputError;
use std::fs::OpenOptions;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

/// What kind of thing an output path becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// A file the run creates or replaces.
    File,
    /// A directory the run creates if missing and writes files into.
    Directory,
}

/// One path the run will write, with the flag that named it.
#[derive(Clone, Debug)]
pub struct Output<'a> {
    /// The flag, e.g. `--metrics`.
    pub flag: &'static str,
    /// The path as given.
    pub path: &'a Path,
    /// File or directory.
    pub kind: OutputKind,
}

/// One path the run reads, with the flag that named it.
#[derive(Clone, Debug)]
pub struct Input<'a> {
    /// The flag, e.g. `--preset`.
    pub flag: &'static str,
    /// The path as given.
    pub path: &'a Path,
}

/// Why an output path is refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    /// A file output names a directory.
    #[error("{path}: is a directory; {flag} needs a file path")]
    IsDirectory {
        /// The flag.
        flag: &'static str,
        /// The path.
        path: String,
    },
    /// A directory output names something that is not a directory.
    #[error("{path}: is a file, not a directory; {flag} needs a directory")]
    NotADirectory {
        /// The flag.
        flag: &'static str,
        /// The path.
        path: String,
    },
    /// An ancestor of the path is a regular file.
    #[error("{path}: {ancestor} is a regular file, not a directory")]
    AncestorIsFile {
        /// The path.
        path: String,
        /// The ancestor that is a file.
        ancestor: String,
    },
    /// The directory the output goes in does not exist.
    #[error("{path}: the directory {dir} does not exist")]
    MissingDirectory {
        /// The path.
        path: String,
        /// The missing directory.
        dir: String,
    },
    /// The program cannot write there.
    #[error("{path}: {flag}: {reason}")]
    NotWritable {
        /// The flag.
        flag: &'static str,
        /// The path.
        path: String,
        /// What failed and the operating system's reason.
        reason: String,
    },
    /// Two outputs, or an output and an input, are the same file.
    #[error(
        "{flag} {path}: the same file as {other_flag} {other_path}; {what}: give each its own path"
    )]
    SameFile {
        /// The flag of the later output.
        flag: &'static str,
        /// Its path as given.
        path: String,
        /// The flag of the output or input it collides with.
        other_flag: &'static str,
        /// That path as given.
        other_path: String,
        /// What would be lost.
        what: &'static str,
    },
}

impl From<PathError> for InputError {
    fn from(e: PathError) -> Self {
        // The path (or the flag and path) leads, as in every input error; the rest follows it.
        let source = match &e {
            PathError::IsDirectory { path, .. }
            | PathError::NotADirectory { path, .. }
            | PathError::AncestorIsFile { path, .. }
            | PathError::MissingDirectory { path, .. }
            | PathError::NotWritable { path, .. } => path.clone(),
            PathError::SameFile { flag, path, .. } => format!("{flag} {path}"),
        };
        let text = e.to_string();
        let message = text
            .strip_prefix(&format!("{source}: "))
            .unwrap_or(&text)
            .to_string();
        InputError::new(source, message)
    }
}

/// Checks the outputs and inputs of a run of the main command (`--save`, `--metrics`, `--preset`
/// when it is a file, `--controls-from` when it is a file).
pub fn check_run(cli: &Cli) -> Result<(), InputError> {
    let mut outputs = Vec::new();
    if let Some(p) = &cli.viewer.save {
        outputs.push(Output {
            flag: "--save",
            path: p,
            kind: OutputKind::File,
        });
    }
    if let Some(p) = &cli.metrics {
        outputs.push(Output {
            flag: "--metrics",
            path: p,
            kind: OutputKind::File,
        });
    }
    let checkpoint = crate::checkpoint::command::checkpoint_path(cli);
    if cli.checkpoint_every.is_some() {
        outputs.push(Output {
            flag: "--checkpoint",
            path: &checkpoint,
            kind: OutputKind::File,
        });
    }
    let mut inputs = Vec::new();
    // The checkpoint resumed from may be the one the run goes on writing (replaced whole).
    if let Some(p) = cli
        .resume
        .as_deref()
        .filter(|p| cli.checkpoint_every.is_none() || identity(p) != identity(&checkpoint))
    {
        inputs.push(Input {
            flag: "--resume",
            path: p,
        });
    }
    let preset = Path::new(&cli.preset);
    if preset.is_file() {
        inputs.push(Input {
            flag: "--preset",
            path: preset,
        });
    }
    if let Some(p) = cli.controls_from.as_deref().filter(|p| p.is_file()) {
        inputs.push(Input {
            flag: "--controls-from",
            path: p,
        });
    }
    check(&outputs, &inputs).map_err(InputError::from)?;
    check_existing(cli, &checkpoint)
}

/// Refuses, without `--force`, an output that would replace a file the user has
/// ([`replace::existing_output`]): `--save`; `--metrics` unless the run resumes (it continues
/// that CSV); the checkpoint unless it is the file resumed from.
fn check_existing(cli: &Cli, checkpoint: &Path) -> Result<(), InputError> {
    let force = cli.force;
    if let Some(p) = &cli.viewer.save {
        let why = if cli.resume.is_some() {
            "a resumed run records its part to a new file, so that the recording of the run \
             before the checkpoint is kept; name a new file, or pass --force to replace it"
        } else {
            replace::FORCE_OR_RENAME
        };
        replace::existing_output("--save", p, force, why)?;
    }
    if let Some(p) = cli.metrics.as_deref().filter(|_| cli.resume.is_none()) {
        replace::existing_output("--metrics", p, force, replace::FORCE_OR_RENAME)?;
    }
    let resumed_from = cli.resume.as_deref().map(identity);
    if cli.checkpoint_every.is_some() && resumed_from != Some(identity(checkpoint)) {
        replace::existing_output(
            "--checkpoint",
            checkpoint,
            force,
            "continue that run with --resume, name another file with --checkpoint, or pass \
             --force to replace it at the first checkpoint",
        )?;
    }
    Ok(())
}

/// Checks every output, then that no two of them and no output and input are the same file.
pub fn check(outputs: &[Output<'_>], inputs: &[Input<'_>]) -> Result<(), PathError> {
    for o in outputs {
        check_one(o)?;
    }
    for (n, o) in outputs.iter().enumerate() {
        let id = identity(o.path);
        for earlier in &outputs[..n] {
            if identity(earlier.path) == id {
                return Err(PathError::SameFile {
                    flag: o.flag,
                    path: o.path.display().to_string(),
                    other_flag: earlier.flag,
                    other_path: earlier.path.display().to_string(),
                    what: "one output would overwrite the other",
                });
            }
        }
        for i in inputs {
            if identity(i.path) == id {
                return Err(PathError::SameFile {
                    flag: o.flag,
                    path: o.path.display().to_string(),
                    other_flag: i.flag,
                    other_path: i.path.display().to_string(),
                    what: "the output would overwrite the input",
                });
            }
        }
    }
    Ok(())
}

/// Checks one output: its kind, its directory and that it can be written, creating nothing.
pub fn check_one(o: &Output<'_>) -> Result<(), PathError> {
    let shown = o.path.display().to_string();
    let meta = std::fs::metadata(o.path);
    match (o.kind, &meta) {
        (OutputKind::File, Ok(m)) if m.is_dir() => {
            return Err(PathError::IsDirectory {
                flag: o.flag,
                path: shown,
            });
        }
        (OutputKind::Directory, Ok(m)) if !m.is_dir() => {
            return Err(PathError::NotADirectory {
                flag: o.flag,
                path: shown,
            });
        }
        _ => {}
    }
    let not_writable = |reason: String| PathError::NotWritable {
        flag: o.flag,
        path: shown.clone(),
        reason,
    };
    let cannot_create = |dir: &Path, e: std::io::Error| {
        not_writable(format!("cannot create a file in {}: {e}", dir.display()))
    };
    match (o.kind, meta) {
        (OutputKind::File, Ok(m)) => {
            // Only regular files are probed: opening a FIFO for writing could wait for a reader.
            if m.is_file() {
                OpenOptions::new()
                    .write(true)
                    .open(o.path)
                    .map_err(|e| not_writable(format!("cannot open it for writing: {e}")))?;
            }
            Ok(())
        }
        (OutputKind::Directory, Ok(_)) => {
            probe_directory(o.path).map_err(|e| cannot_create(o.path, e))
        }
        (kind, Err(_)) => {
            let dir = match kind {
                OutputKind::File => parent_of(o.path),
                OutputKind::Directory => o.path.to_path_buf(),
            };
            let existing = nearest_existing_ancestor(&dir);
            match std::fs::metadata(&existing) {
                Ok(m) if !m.is_dir() => Err(PathError::AncestorIsFile {
                    path: shown,
                    ancestor: existing.display().to_string(),
                }),
                _ if kind == OutputKind::File && existing != dir => {
                    Err(PathError::MissingDirectory {
                        path: shown,
                        dir: dir.display().to_string(),
                    })
                }
                _ => probe_directory(&existing).map_err(|e| cannot_create(&existing, e)),
            }
        }
    }
}

/// The directory a file path goes in (`.` for a bare file name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `dir` itself if it exists, else its nearest ancestor that does (`.` for a relative path none
/// of whose ancestors exists).
fn nearest_existing_ancestor(dir: &Path) -> PathBuf {
    dir.ancestors()
        .filter(|a| !a.as_os_str().is_empty())
        .find(|a| std::fs::symlink_metadata(a).is_ok())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Creates and removes a probe file with a hidden, unique name in `dir`.
fn probe_directory(dir: &Path) -> std::io::Result<()> {
    let name = format!(".coreshell-view-probe-{}", std::process::id());
    let probe = dir.join(name);
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => std::fs::remove_file(&probe),
        // A probe left by a killed earlier check of this process id: the directory is writable.
        Err(e) if e.kind() == ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(e),
    }
}

/// What a path refers to: the canonical path (of the file, or of its directory joined with its
/// name when it does not exist yet) and, for an existing file, its device and inode.
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    /// An existing file.
    Inode(u64, u64),
    /// A path that does not exist yet, canonicalised through its directory.
    Path(PathBuf),
}

fn identity(path: &Path) -> Identity {
    if let Some((dev, ino)) = inode(path) {
        return Identity::Inode(dev, ino);
    }
    if let Ok(p) = std::fs::canonicalize(path) {
        return Identity::Path(p);
    }
    let dir = std::fs::canonicalize(parent_of(path)).unwrap_or_else(|_| parent_of(path));
    Identity::Path(match path.file_name() {
        Some(name) => dir.join(name),
        None => dir,
    })
}

/// The device and inode of an existing file (through symlinks).
#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt as _;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_path: &Path) -> Option<(u64, u64)> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file<'a>(flag: &'static str, path: &'a Path) -> Output<'a> {
        Output {
            flag,
            path,
            kind: OutputKind::File,
        }
    }

    #[test]
    fn a_parent_that_is_a_regular_file_is_named_as_such() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("plain");
        std::fs::write(&f, "x").unwrap();
        for path in [f.join("m.csv"), f.join("deeper/m.csv")] {
            let err = check_one(&file("--metrics", &path)).unwrap_err();
            assert!(
                matches!(&err, PathError::AncestorIsFile { ancestor, .. } if *ancestor == f.display().to_string()),
                "{err}"
            );
            assert!(err.to_string().contains("is a regular file"), "{err}");
        }
    }

    #[test]
    fn a_missing_directory_is_named_and_nothing_is_created() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/m.csv");
        let err = check_one(&file("--metrics", &path)).unwrap_err();
        assert!(matches!(err, PathError::MissingDirectory { .. }), "{err}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        // A directory output may be created later: its nearest existing ancestor is probed.
        let out = Output {
            flag: "--out",
            path: &path,
            kind: OutputKind::Directory,
        };
        check_one(&out).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn an_existing_file_is_checked_without_being_touched() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("good.rrd");
        std::fs::write(&f, "keep me").unwrap();
        check_one(&file("--save", &f)).unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "keep me");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn proc_is_not_writable() {
        let path = Path::new("/proc/m.csv");
        let err = check_one(&file("--metrics", path)).unwrap_err();
        assert!(matches!(err, PathError::NotWritable { .. }), "{err}");
    }

    #[test]
    fn the_same_file_through_dot_and_symlink_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("r.rrd");
        let dotted = dir.path().join(".").join("r.rrd");
        let err = check(&[file("--save", &a), file("--metrics", &dotted)], &[]).unwrap_err();
        assert!(matches!(err, PathError::SameFile { .. }), "{err}");
        let text = err.to_string();
        assert!(
            text.contains("--save") && text.contains("--metrics"),
            "{text}"
        );

        let preset = dir.path().join("p.toml");
        std::fs::write(&preset, "format_version = 1\n").unwrap();
        let link = dir.path().join("link.csv");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&preset, &link).unwrap();
        let input = Input {
            flag: "--preset",
            path: &preset,
        };
        let err = check(&[file("--metrics", &link)], &[input]).unwrap_err();
        assert!(err.to_string().contains("--preset"), "{err}");
        assert_eq!(
            std::fs::read_to_string(&preset).unwrap(),
            "format_version = 1\n"
        );
        check(
            &[
                file("--save", &a),
                file("--metrics", &preset.with_extension("csv")),
            ],
            &[],
        )
        .unwrap();
    }
}
