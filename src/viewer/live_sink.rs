//! A gRPC sink that never holds the recording hostage to an unreachable viewer.
//!
//! Rerun's `GrpcSink` queues at most 100 messages while it is still connecting and then blocks
//! the sender until the viewer appears, which may be never. Behind a `MultiSink` that also
//! blocks the file sink beside it: with a dead `--connect` address the `.rrd` stops receiving
//! data after a second or two of logging, and dropping the stream then waits forever (measured
//! with Rerun 0.36.3). [`LiveSink`] wraps the gRPC sink and only forwards what cannot block:
//!
//! - connected: every message (the viewer applies ordinary backpressure);
//! - still connecting: the first [`MAX_QUEUED_WHILE_CONNECTING`] messages (the blueprint and the
//!   static scene come first, so a late viewer still gets them), then nothing until it connects;
//! - disconnected (the viewer went away; the client never reconnects): nothing.
//!
//! Discarded messages are counted and reported by [`LogSink::flush_blocking`]. A viewer that is
//! connected but slow still applies backpressure: the logger then falls behind and the frame
//! channel drops frames, but the simulation never waits.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use rerun::external::re_log_types::LogMsg;
use rerun::external::re_uri::ProxyUri;
use rerun::log::ChunkBatcherConfig;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};

/// Messages handed to the gRPC client before it has connected; its own queue holds 100, and
/// flush commands travel through the same queue.
pub(crate) const MAX_QUEUED_WHILE_CONNECTING: u64 = 64;

/// Live-viewer sink that drops instead of blocking when the viewer is not there.
pub(crate) struct LiveSink {
    inner: GrpcSink,
    uri: ProxyUri,
    queued_while_connecting: AtomicU64,
    discarded: AtomicU64,
}

impl LiveSink {
    /// A sink streaming to the viewer's gRPC proxy at `uri` (connecting in the background).
    pub(crate) fn new(uri: ProxyUri) -> Self {
        Self {
            inner: GrpcSink::new(uri.clone()),
            uri,
            queued_while_connecting: AtomicU64::new(0),
            discarded: AtomicU64::new(0),
        }
    }
}

impl LogSink for LiveSink {
    fn send(&self, msg: LogMsg) {
        let forward = match self.inner.status() {
            GrpcSinkConnectionState::Connected => true,
            GrpcSinkConnectionState::Connecting { .. } => {
                self.queued_while_connecting.fetch_add(1, Ordering::Relaxed)
                    < MAX_QUEUED_WHILE_CONNECTING
            }
            GrpcSinkConnectionState::Disconnected(_) => false,
        };
        if forward {
            self.inner.send(msg);
        } else {
            self.discarded.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let flushed = self.inner.flush_blocking(timeout);
        let discarded = match self.discarded.load(Ordering::Relaxed) {
            0 => return flushed,
            n => format!("{n} messages were not sent to the viewer at {}", self.uri),
        };
        Err(match flushed {
            Ok(()) | Err(SinkFlushError::Timeout) => SinkFlushError::failed(discarded),
            Err(SinkFlushError::Failed { message }) => {
                SinkFlushError::failed(format!("{message}; {discarded}"))
            }
        })
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        self.inner.default_batcher_config()
    }
}
