//! The only code that knows rerun: frame messages, the logger thread and the entity layout.
//!
//! The simulation thread sends owned [`Frame`]s through a bounded [`frame_channel`] that never
//! blocks it; the logger thread ([`spawn_logger`]) owns the Rerun recording stream,
//! tracks chain identities for stable colours ([`chain_identity`], [`colouring`]), keeps the
//! event log readable ([`chain_log`]) and writes the entities of
//! [`layout`] to the sinks chosen by [`ViewerArgs::sink_plan`]. Lengths arrive in metres and are
//! shown in micrometres; times are seconds.

pub mod args;
pub mod chain_identity;
pub mod chain_log;
pub mod channel;
pub mod colouring;
pub mod error;
pub mod frame;
pub mod lasting_clusters;
pub mod layout;
mod live_sink;
pub mod logger;
mod recording;
mod rrd_sink;
mod scene;
#[cfg(test)]
mod test_labels;

pub use args::{LiveViewer, SinkPlan, ViewerArgs};
pub use chain_identity::{ChainEvent, ChainId, ChainTracker, chain_color, open_chain_color};
pub use channel::{DroppedFrames, FrameSender, SendOutcome, frame_channel};
pub use colouring::ChainColouring;
pub use error::ViewerError;
pub use frame::{Event, EventLevel, Frame, MetricsSample, RunInfo};
pub use logger::{LoggerOptions, LoggerReport, spawn_logger};
