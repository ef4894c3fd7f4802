//! Errors at the viewer boundary: resolving the sink flags and opening the recording.
//!
//! Every variant is something the user can act on, and its `Display` says what and where. Errors
//! that happen *while* logging (a viewer that went away, a flush that timed out) are never
//! returned as a [`ViewerError`]: they are collected in the logger's report instead, because a
//! viewer must never stop the run.

use std::path::PathBuf;

/// The one-line install hint printed whenever the viewer is missing.
///
/// The viewer must match the SDK's minor version (0.36): Rerun's wire and file formats change
/// between minor versions, so a different viewer may refuse or misread the stream.
pub const INSTALL_HINT: &str = "install the Rerun viewer with `pip install rerun-sdk==0.36.3`";

/// Why the viewer side could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// `--save` names a file that cannot be a recording (checked before anything is written).
    #[error("cannot save the recording to {}: {reason}", path.display())]
    SavePath {
        /// The path as given on the command line.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },

    /// `--connect` was given something that is not a Rerun gRPC proxy URL.
    #[error(
        "cannot connect to {url:?}: {reason} (expected e.g. rerun+http://127.0.0.1:9876/proxy)"
    )]
    ConnectUrl {
        /// The URL as given on the command line.
        url: String,
        /// What is wrong with it.
        reason: String,
    },

    /// Flags that exclude each other (clap refuses them too; this covers values built in code).
    #[error("conflicting viewer flags: {0}")]
    ConflictingFlags(String),

    /// `--spawn` was asked for but there is no `rerun` executable on `PATH`.
    #[error("--spawn needs the Rerun viewer, but there is no `rerun` on PATH: {INSTALL_HINT}")]
    ViewerNotFound,

    /// The recording file could not be created.
    #[error("cannot create the recording {}: {reason}", path.display())]
    CreateRecording {
        /// The file that could not be created.
        path: PathBuf,
        /// The underlying error, as text.
        reason: String,
    },

    /// The Rerun recording stream could not be started.
    #[error("cannot start the Rerun recording stream: {0}")]
    Stream(String),

    /// The logger thread could not be started.
    #[error("cannot start the logger thread: {0}")]
    Thread(#[source] std::io::Error),
}
