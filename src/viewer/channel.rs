//! The frame channel from the simulation thread to the logger thread.
//!
//! It is bounded and the sending side never blocks: when the logger (or the viewer behind it) is
//! slower than the simulation, the newest frame is dropped and counted instead of stalling the
//! step loop. The count is shared with the logger through [`DroppedFrames`], so the recording and
//! the end-of-run summary can say how many frames were lost. Only viewer frames go through here;
//! the metrics CSV is written by the engine and never drops a row.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam_channel::{Receiver, Sender, TrySendError};

use super::frame::Frame;

/// Shared count of frames dropped because the channel was full.
#[derive(Clone, Debug, Default)]
pub struct DroppedFrames(Arc<AtomicU64>);

impl DroppedFrames {
    /// Frames dropped so far.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }

    fn increment(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// What happened to a frame handed to [`FrameSender::try_send`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SendOutcome {
    /// The frame is queued for the logger.
    Queued,
    /// The channel was full; the frame was dropped and counted.
    Dropped,
    /// The logger is gone (its receiver was dropped); nothing more will be recorded.
    Disconnected,
}

/// Sending half of the frame channel, held by the simulation thread.
#[derive(Clone, Debug)]
pub struct FrameSender {
    tx: Sender<Frame>,
    dropped: DroppedFrames,
}

/// A bounded frame channel holding at most `capacity` frames.
///
/// With `capacity == 0` a frame only goes through if the logger is already waiting for one.
pub fn frame_channel(capacity: usize) -> (FrameSender, Receiver<Frame>) {
    let (tx, rx) = crossbeam_channel::bounded(capacity);
    let sender = FrameSender {
        tx,
        dropped: DroppedFrames::default(),
    };
    (sender, rx)
}

impl FrameSender {
    /// Queues `frame` without ever blocking; when the channel is full the frame is dropped and
    /// counted.
    pub fn try_send(&self, frame: Frame) -> SendOutcome {
        match self.tx.try_send(frame) {
            Ok(()) => SendOutcome::Queued,
            Err(TrySendError::Full(_)) => {
                self.dropped.increment();
                SendOutcome::Dropped
            }
            Err(TrySendError::Disconnected(_)) => SendOutcome::Disconnected,
        }
    }

    /// Queues the last frame of a run, waiting for room if the logger is behind: at the end the
    /// simulation has nothing left to do, and the final state and events must not be dropped.
    /// Returns false when the logger is gone.
    pub fn send_final(&self, frame: Frame) -> bool {
        self.tx.send(frame).is_ok()
    }

    /// Frames dropped so far because the channel was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.get()
    }

    /// A handle on the drop count, for the logger (it outlives this sender).
    pub fn dropped_counter(&self) -> DroppedFrames {
        self.dropped.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(step: u64) -> Frame {
        Frame {
            step,
            time_s: step as f64,
            positions_m: vec![[0.0; 3]],
            cluster_of: vec![None],
            aligned_cluster_of: Vec::new(),
            metrics: None,
            events: Vec::new(),
            control_values: Vec::new(),
        }
    }

    #[test]
    fn a_full_channel_drops_and_counts_the_newest_frames() {
        let (tx, rx) = frame_channel(2);
        let outcomes: Vec<_> = (0..5).map(|step| tx.try_send(frame(step))).collect();
        use SendOutcome::*;
        assert_eq!(outcomes, [Queued, Queued, Dropped, Dropped, Dropped]);
        assert_eq!(tx.dropped(), 3);
        let received: Vec<u64> = rx.try_iter().map(|f| f.step).collect();
        assert_eq!(received, [0, 1], "the queued frames arrive in order");
        assert_eq!(tx.try_send(frame(5)), Queued, "room again after draining");
    }

    #[test]
    fn the_counter_is_shared_and_outlives_the_sender() {
        let (tx, _rx) = frame_channel(0);
        let counter = tx.dropped_counter();
        let clone = tx.clone();
        assert_eq!(tx.try_send(frame(0)), SendOutcome::Dropped);
        assert_eq!(clone.try_send(frame(1)), SendOutcome::Dropped);
        drop((tx, clone));
        assert_eq!(counter.get(), 2);
    }

    #[test]
    fn a_gone_logger_is_reported_not_counted() {
        let (tx, rx) = frame_channel(4);
        drop(rx);
        assert_eq!(tx.try_send(frame(0)), SendOutcome::Disconnected);
        assert_eq!(tx.dropped(), 0);
    }
}
