//! Frames out to the logger thread: the positions and chain labels of a step, with the events,
//! the metrics sample and the schedule's parameter values gathered since the last frame.
//!
//! Frames go through the bounded channel with `try_send`: a slow viewer loses frames (counted),
//! never events or metrics, which ride on the next frame. The last frame of a run waits for room
//! instead, and a blow-up sends an events-only frame (the state may hold non-finite values).

use crate::integrate::guard::BlowUp;
use crate::simulation::Simulation;
use crate::viewer::channel::{FrameSender, SendOutcome};
use crate::viewer::frame::{
    ControlChange, ControlRecord, ControlValues, Event, EventLevel, Frame, MetricsSample,
};

/// The simulation thread's end of the frame channel and what waits for the next frame.
pub(super) struct FrameOut {
    tx: Option<FrameSender>,
    events: Vec<Event>,
    pending_metrics: Option<MetricsSample>,
    /// The values a schedule set, for the `controls/*` series of a run without live controls
    /// (the live controls send their own).
    control_values: Vec<ControlRecord>,
    sent: u64,
}

impl FrameOut {
    /// Frames to `tx`; with `None` nothing is recorded and events are not kept.
    pub(super) fn new(tx: Option<FrameSender>) -> Self {
        Self {
            tx,
            events: Vec::new(),
            pending_metrics: None,
            control_values: Vec::new(),
            sent: 0,
        }
    }

    /// Whether anything is recorded.
    pub(super) fn is_on(&self) -> bool {
        self.tx.is_some()
    }

    /// An event for the recording's log, sent with the next frame.
    pub(super) fn event(&mut self, level: EventLevel, text: String) {
        if self.is_on() {
            self.events.push(Event { level, text });
        }
    }

    /// The metrics sample the next frame carries (replacing one not sent yet).
    pub(super) fn set_metrics(&mut self, sample: MetricsSample) {
        self.pending_metrics = Some(sample);
    }

    /// Records the values in force now (sigma, Debye length, field), sent with the next frame.
    pub(super) fn record_values(&mut self, sim: &Simulation, frame_interval_s: f64) {
        if !self.is_on() {
            return;
        }
        let p = sim.params();
        self.control_values.push(ControlRecord {
            step: sim.step_count(),
            time_s: sim.time_s(),
            change: ControlChange::Values(ControlValues {
                surface_charge_c_per_m2: p.surface_charge_c_per_m2,
                debye_length_m: p.debye_length_m,
                field_on: p.field_on,
                paused: false,
                frame_interval_s,
            }),
        });
    }

    /// Sends the frame of the current state at `time_s` with its chain labels. A dropped frame
    /// loses its positions only: its events and metrics ride on the next one. The `last` frame
    /// of a run waits for room.
    pub(super) fn send(
        &mut self,
        sim: &Simulation,
        time_s: f64,
        cluster_of: Vec<Option<u32>>,
        aligned_cluster_of: Vec<Option<u32>>,
        last: bool,
    ) {
        let Some(tx) = &self.tx else {
            return;
        };
        let frame = Frame {
            step: sim.step_count(),
            time_s,
            positions_m: sim
                .state()
                .position_m
                .iter()
                .map(|p| p.as_vec3().to_array())
                .collect(),
            cluster_of,
            aligned_cluster_of,
            metrics: self.pending_metrics.take(),
            events: std::mem::take(&mut self.events),
            control_values: std::mem::take(&mut self.control_values),
        };
        if last {
            tx.send_final(frame);
        } else {
            let (carried_events, carried_metrics, carried_values) = (
                frame.events.clone(),
                frame.metrics.clone(),
                frame.control_values.clone(),
            );
            if tx.try_send(frame) == SendOutcome::Dropped {
                self.events = carried_events;
                self.pending_metrics = carried_metrics;
                self.control_values = carried_values;
            }
        }
        self.sent += 1;
    }

    /// The last frame after a blow-up: events only (with the guard's message), since the state
    /// may hold non-finite values by now.
    pub(super) fn send_blow_up(&mut self, b: &BlowUp) {
        let Some(tx) = &self.tx else {
            return;
        };
        self.events.push(Event {
            level: EventLevel::Warn,
            text: b.to_string(),
        });
        tx.send_final(Frame {
            step: b.step,
            time_s: b.time_s,
            positions_m: Vec::new(),
            cluster_of: Vec::new(),
            aligned_cluster_of: Vec::new(),
            metrics: self.pending_metrics.take(),
            events: std::mem::take(&mut self.events),
            control_values: std::mem::take(&mut self.control_values),
        });
    }

    /// Frames handed to the channel.
    pub(super) fn sent(&self) -> u64 {
        self.sent
    }

    /// Frames the channel dropped because it was full.
    pub(super) fn dropped(&self) -> u64 {
        self.tx.as_ref().map_or(0, |f| f.dropped())
    }
}
