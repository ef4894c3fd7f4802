//! Opens the Rerun recording stream for a [`SinkPlan`].
//!
//! | plan              | sink                                                          |
//! |-------------------|---------------------------------------------------------------|
//! | save              | [`RrdFileSink`] (the footer when the stream drops; a failed   |
//! |                   | write is kept, named and never waited on)                     |
//! | connect           | [`LiveSink`] (non-blocking gRPC) to the given proxy URL       |
//! | spawn             | start `rerun` from `PATH`, then a [`LiveSink`] to its port    |
//! | save + live       | both, file first, through `set_sinks`: the file is complete   |
//! |                   | even if the viewer is unreachable or dies                     |
//!
//! A file that cannot be created is an error (nothing has been simulated yet). A viewer that
//! cannot be spawned is not: the run goes on with the sinks that remain, and the reason is
//! returned as a warning. A viewer that cannot be reached is never noticed here at all: the gRPC
//! client retries in the background, [`LiveSink`] stops feeding it, and the flush at the end
//! reports it (see the logger).

use std::path::Path;

use rerun::external::re_uri::ProxyUri;
use rerun::sink::LogSink;
use rerun::{RecordingStream, RecordingStreamBuilder, SpawnOptions};

use super::args::{LiveViewer, SinkPlan};
use super::error::ViewerError;
use super::frame::RunInfo;
use super::layout::{APPLICATION_ID, default_blueprint};
use super::live_sink::LiveSink;
use super::rrd_sink::{RecordingFailure, RrdFileSink};

/// A freshly opened stream and the non-fatal problems met while opening it.
pub(crate) struct Opened {
    /// The stream, or `None` when nothing is recorded (headless, or the only sink failed).
    pub(crate) stream: Option<RecordingStream>,
    /// Problems that did not stop the run (e.g. the viewer could not be spawned).
    pub(crate) warnings: Vec<String>,
    /// The file sink's failure, read once the stream is gone (None: no file).
    pub(crate) file_failure: Option<RecordingFailure>,
}

/// Opens the stream the plan asks for; the default blueprint is embedded and made active.
pub(crate) fn open(plan: &SinkPlan, info: &RunInfo) -> Result<Opened, ViewerError> {
    let mut warnings = Vec::new();
    let live = match &plan.live {
        Some(LiveViewer::Connect(uri)) => Some(uri.clone()),
        Some(LiveViewer::Spawn) => match spawn_viewer() {
            Ok(uri) => Some(uri),
            Err(reason) => {
                warnings.push(format!(
                    "could not start the Rerun viewer ({reason}); continuing without it"
                ));
                None
            }
        },
        None => None,
    };
    let builder = || {
        RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_name(info.label.as_str())
            .enabled(true)
            .with_blueprint(default_blueprint())
    };
    let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
    let mut file_failure = None;
    if let Some(path) = &plan.save {
        let sink = file_sink(path)?;
        file_failure = Some(sink.failure());
        sinks.push(Box::new(sink));
    }
    if let Some(uri) = live {
        sinks.push(Box::new(LiveSink::new(uri)));
    }
    let stream = (!sinks.is_empty()).then(|| builder().set_sinks(sinks));
    let stream = stream
        .transpose()
        .map_err(|err| ViewerError::Stream(err.to_string()))?;
    if let Some(stream) = &stream {
        stream.set_log_time_enabled(false);
    }
    Ok(Opened {
        stream,
        warnings,
        file_failure,
    })
}

/// Creates the `.rrd` file (truncating an old one).
fn file_sink(path: &Path) -> Result<RrdFileSink, ViewerError> {
    RrdFileSink::create(path).map_err(|err| ViewerError::CreateRecording {
        path: path.to_owned(),
        reason: err.to_string(),
    })
}

/// Starts a viewer (or finds one already listening on the default port) and returns its URL.
///
/// Waits until the new viewer listens (a few seconds at most), so it gets the whole run.
fn spawn_viewer() -> Result<ProxyUri, String> {
    let options = SpawnOptions {
        hide_welcome_screen: true,
        wait_for_bind: true,
        ..SpawnOptions::default()
    };
    let spawned = rerun::spawn(&options).map_err(|err| err.to_string())?;
    format!("rerun+http://127.0.0.1:{}/proxy", spawned.port)
        .parse()
        .map_err(|err: rerun::external::re_uri::Error| err.to_string())
}
