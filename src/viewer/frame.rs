//! Owned messages from the simulation thread to the logger thread.
//!
//! The simulation thread builds a [`Frame`] on its frame cadence and sends it through a bounded
//! crossbeam channel; nothing is shared between the threads but these values. Lengths are in
//! metres and times in seconds (SI, as everywhere in the engine); the logger converts to whatever
//! the viewer wants.

/// Static description of a run, sent once before the first frame.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// Case label, e.g. `06-C05`.
    pub label: String,
    /// Number of particles.
    pub n_particles: usize,
    /// Edge of the periodic cube, m. The box spans `[0, L)` on each axis.
    pub box_length_m: f64,
    /// Particle (shell) radius, m.
    pub particle_radius_m: f64,
    /// Magnetic core radius, m.
    pub core_radius_m: f64,
    /// Unit vector of the applied field (the fixed dipole direction).
    pub field_direction: [f64; 3],
    /// Every parameter of the run, as `key = value  # unit` lines (shown as a text document).
    pub parameters_text: String,
    /// Nominal time step, s.
    pub dt_s: f64,
}

/// A metric sample as the viewer gets it: the analysis metrics plus the step and the speed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricsSample {
    /// The paper's metrics and the chain counts ([`crate::analysis::Metrics`]).
    pub metrics: crate::analysis::Metrics,
    /// Current time step, s.
    pub dt_s: f64,
    /// Simulation steps per wall-clock second since the previous sample.
    pub steps_per_s: f64,
}

/// Something that happened, for the event log.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Severity, used as the TextLog level.
    pub level: EventLevel,
    /// One line of text.
    pub text: String,
}

/// Severity of an [`Event`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventLevel {
    /// Ordinary progress (chain formed, schedule applied).
    Info,
    /// Something the user should look at (guard close to its limit, frames dropped).
    Warn,
}

/// One frame of the simulation, owned.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Step index.
    pub step: u64,
    /// Simulation time, s.
    pub time_s: f64,
    /// Particle centres, m, wrapped into the box. Empty for a frame that carries only events
    /// and metrics (the guard's stop, whose state may not be finite).
    pub positions_m: Vec<[f32; 3]>,
    /// Contact-cluster label per particle: `None` for a singlet, otherwise an arbitrary cluster
    /// index that is only meaningful within this frame (the logger gives chains stable colours).
    pub cluster_of: Vec<Option<u32>>,
    /// Aligned-cluster label per particle, labelled like `cluster_of` (empty: not analysed;
    /// every particle then counts as in no aligned chain).
    pub aligned_cluster_of: Vec<Option<u32>>,
    /// Metrics, when this frame falls on the metrics cadence.
    pub metrics: Option<MetricsSample>,
    /// Events since the previous frame.
    pub events: Vec<Event>,
    /// The values in force at the start and after every schedule entry since the previous
    /// frame, each at its own step, for a run without live controls (with live controls they
    /// travel on the controls' channel instead). Like `events` they ride on the next frame when
    /// this one is dropped.
    pub control_values: Vec<ControlRecord>,
}

/// The values the live controls act on, as the `controls/*` series show them (SI, like the rest
/// of the engine).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlValues {
    /// Surface charge density sigma, C/m^2 (0: EDL off).
    pub surface_charge_c_per_m2: f64,
    /// Debye length, m.
    pub debye_length_m: f64,
    /// Applied field on.
    pub field_on: bool,
    /// Stepping paused.
    pub paused: bool,
    /// Simulated time between frames, s.
    pub frame_interval_s: f64,
}

/// What a live control did, for the recording.
#[derive(Clone, Debug, PartialEq)]
pub enum ControlChange {
    /// The values in force: at the start, after every accepted change and at the end.
    Values(ControlValues),
    /// A line for the event log: an accepted change with its new value (info) or a refusal
    /// (warning).
    Event(Event),
    /// The particle centres at a snapshot, m, to be kept as a static entity.
    Snapshot {
        /// Particle centres, m, wrapped into the box.
        positions_m: Vec<[f32; 3]>,
    },
    /// The presenter asked for the next chain colouring (contact, aligned, both); the logger
    /// knows the mode in force and recolours at once.
    NextColouring,
}

/// One [`ControlChange`] at the step and time it was applied.
///
/// These travel on their own unbounded channel, not inside [`Frame`]s: a frame may be dropped
/// when the logger falls behind, a presenter's change must not be.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlRecord {
    /// Step index when it was applied (between this step and the next).
    pub step: u64,
    /// Simulation time, s.
    pub time_s: f64,
    /// What happened.
    pub change: ControlChange,
}
