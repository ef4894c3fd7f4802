//! Our own `.rrd` file sink: the log messages encoded with Rerun's encoder (the stream header,
//! compressed protobuf messages, the footer with its manifest: what Rerun's own `FileSink`
//! writes) straight into a buffered file, on the thread that sends them.
//!
//! Why not Rerun's `FileSink` (0.36.3): its writer thread stops at the first failed write and
//! reports it only to Rerun's log, and dropping the stream afterwards waits for that thread
//! forever, so a full disk hung the program at exit. Here a failed write is kept
//! ([`RrdFileSink::failure`]: the file and the operating system's error), every later message is
//! dropped at once, and the footer is never attempted after a failure, so nothing waits and the
//! run reports the file as not written (exit code 4).

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use parking_lot::Mutex;
use rerun::external::re_log_encoding::{CrateVersion, Encoder, EncodingOptions};
use rerun::external::re_log_types::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};

/// Why the recording could not be written whole, shared with the logger (None: no failure).
pub type RecordingFailure = Arc<Mutex<Option<String>>>;

/// A file sink that reports its write errors.
pub struct RrdFileSink {
    encoder: Mutex<Option<Encoder<BufWriter<File>>>>,
    path: PathBuf,
    failure: RecordingFailure,
}

impl RrdFileSink {
    /// Creates (truncates) `path` and writes the stream header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let file = BufWriter::with_capacity(1 << 20, File::create(path)?);
        let encoder = Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            file,
        )
        .map_err(std::io::Error::other)?;
        Ok(Self {
            encoder: Mutex::new(Some(encoder)),
            path: path.to_owned(),
            failure: Arc::default(),
        })
    }

    /// The failure of this sink, readable after the stream (and the sink) are gone.
    pub fn failure(&self) -> RecordingFailure {
        Arc::clone(&self.failure)
    }

    /// Keeps the first failure and stops writing.
    fn fail(&self, encoder: &mut Option<Encoder<BufWriter<File>>>, error: String) {
        let mut failure = self.failure.lock();
        if failure.is_none() {
            *failure = Some(format!(
                "the recording could not be written completely: {error}"
            ));
        }
        // Dropped without its footer: nothing more is written (the encoder's own drop would
        // try the footer again).
        if let Some(enc) = encoder.take() {
            std::mem::forget(enc);
        }
    }

    /// Writes the footer and flushes to the disk; called when the stream drops the sink.
    fn finish(&self) {
        let mut encoder = self.encoder.lock();
        let Some(enc) = encoder.as_mut() else {
            return;
        };
        let finished = enc
            .finish()
            .map_err(|e| e.to_string())
            .and_then(|()| enc.flush_blocking().map_err(|e| e.to_string()));
        match finished {
            Err(e) => self.fail(&mut encoder, e),
            Ok(()) => {
                if let Some(enc) = encoder.take() {
                    match enc.into_inner() {
                        Ok(mut file) => {
                            let synced = file
                                .flush()
                                .and_then(|()| file.get_ref().sync_all())
                                .map_err(|e| e.to_string());
                            if let Err(e) = synced {
                                self.fail(&mut None, e);
                            }
                        }
                        Err(e) => self.fail(&mut None, e.to_string()),
                    }
                }
            }
        }
    }
}

impl Drop for RrdFileSink {
    fn drop(&mut self) {
        self.finish();
    }
}

impl LogSink for RrdFileSink {
    fn send(&self, msg: LogMsg) {
        let mut encoder = self.encoder.lock();
        let Some(enc) = encoder.as_mut() else {
            return;
        };
        if let Err(e) = enc.append(&msg) {
            self.fail(&mut encoder, e.to_string());
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut encoder = self.encoder.lock();
        if let Some(enc) = encoder.as_mut()
            && let Err(e) = enc.flush_blocking()
        {
            self.fail(&mut encoder, e.to_string());
        }
        match self.failure.lock().as_ref() {
            Some(why) => Err(SinkFlushError::failed(format!(
                "{}: {why}",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }
}
