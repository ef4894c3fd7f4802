//! Turns [`RunInfo`] and [`Frame`]s into Rerun archetypes on the entities of [`layout`].
//!
//! Static data (box, field, parameters, series names, particle sizes) is logged once; each frame
//! logs only what changes: positions, the particle colours when they changed (chain membership
//! or the colouring mode, [`ChainColouring`]), metrics when the frame carries a sample, the
//! lasting chain changes ([`ChainLog`]) and events. A change of sigma, Debye length or field,
//! from a schedule or a key, is a step of the `controls/*` series and a marker on every metric
//! plot. Lengths arrive in metres and are logged in micrometres ([`layout::to_viewer_length`]).
//! The caller sets the timelines before [`SceneLogger::log_frame`] and
//! [`SceneLogger::log_control`]; this module never touches time.

use rerun::{
    Arrows3D, Boxes3D, Color, Ellipsoids3D, FillMode, Points3D, RecordingStream,
    RecordingStreamResult, Scalars, SeriesLines, SeriesPoints, TextDocument, TextLog,
    ViewCoordinates,
    components::{MarkerShape, MediaType, Radius, TextLogLevel},
};

use std::collections::HashMap;

use super::chain_identity::{ChainId, ChainTracker, chain_color};
use super::chain_log::{ChainLine, ChainLog, PERSISTENCE_FRAMES, SUMMARY_EVERY_FRAMES};
use super::colouring::ChainColouring;
use super::frame::{
    ControlChange, ControlRecord, ControlValues, Event, EventLevel, Frame, MetricsSample, RunInfo,
};
use super::lasting_clusters::{LastingClusters, QUORUM_FRAMES, WINDOW_FRAMES};
use super::layout::{
    self, CONTROL_SERIES, METRICS, SHELL_ALPHA, change_marker_path, to_viewer_length,
};

/// Colour of the box edges (sRGB).
const BOX_COLOR: [u8; 3] = [170, 170, 170];
/// Colour of the field arrow (sRGB).
const FIELD_COLOR: [u8; 3] = [240, 200, 40];
/// Text colour of informational engine events (every log line gets an explicit colour, so none
/// borrows the colour of a chain event).
const INFO_TEXT_COLOR: [u8; 3] = [215, 215, 215];
/// Text colour of warnings.
const WARN_TEXT_COLOR: [u8; 3] = [255, 170, 60];
/// Colour of the particles of a snapshot (sRGB).
const SNAPSHOT_COLOR: [u8; 3] = [120, 200, 160];
/// Colour of the markers of a change of sigma, Debye length or field on the metric plots.
const CHANGE_MARKER_COLOR: [u8; 3] = [255, 255, 255];
/// Name of those markers in the plots' legends.
const CHANGE_MARKER_NAME: &str = "sigma / Debye length / field changed";

/// Logs everything that is the same for the whole run, as static data.
pub(crate) fn log_statics(rec: &RecordingStream, info: &RunInfo) -> RecordingStreamResult<()> {
    let edge = to_viewer_length(info.box_length_m);
    rec.log_static(layout::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    rec.log_static(
        layout::BOX,
        &Boxes3D::from_mins_and_sizes([[0.0; 3]], [[edge; 3]])
            .with_fill_mode(FillMode::MajorWireframe)
            .with_colors([BOX_COLOR])
            .with_radii([Radius::new_ui_points(1.0)]),
    )?;
    rec.log_static(layout::FIELD, &field_arrow(info))?;
    rec.log_static(
        layout::PARAMETERS,
        &TextDocument::new(parameters_markdown(info)).with_media_type(MediaType::markdown()),
    )?;
    for metric in METRICS {
        rec.log_static(
            metric.path,
            &SeriesLines::new().with_names(metric.names.iter().copied()),
        )?;
    }
    for metric in METRICS {
        let k = metric.names.len();
        rec.log_static(
            change_marker_path(metric),
            &SeriesPoints::new()
                .with_names(vec![CHANGE_MARKER_NAME; k])
                .with_markers(vec![MarkerShape::Diamond; k])
                .with_marker_sizes(vec![6.0; k])
                .with_colors(vec![CHANGE_MARKER_COLOR; k]),
        )?;
    }
    rec.log_static(
        layout::FRAMES_DROPPED,
        &SeriesLines::new().with_names(["frames dropped"]),
    )?;

    // Sizes never change: log them once as one-element batches, which the viewer applies to
    // every instance (checked on a rendered screenshot); positions follow every frame as partial
    // updates.
    let shell = to_viewer_length(info.particle_radius_m);
    rec.log_static(
        layout::SHELLS,
        &Ellipsoids3D::update_fields()
            .with_half_sizes([[shell; 3]])
            .with_fill_mode(FillMode::Solid),
    )?;
    rec.log_static(
        layout::CORES,
        &Points3D::update_fields().with_radii([to_viewer_length(info.core_radius_m)]),
    )?;
    Ok(())
}

/// The field direction as an arrow of 0.4 L, beside the box (outside its x = 0 and y = 0 faces,
/// starting at 0.3 L height).
fn field_arrow(info: &RunInfo) -> Arrows3D {
    let edge = to_viewer_length(info.box_length_m);
    let norm = info
        .field_direction
        .iter()
        .map(|c| c * c)
        .sum::<f64>()
        .sqrt();
    let unit = if norm > 0.0 {
        info.field_direction.map(|c| (c / norm) as f32)
    } else {
        [0.0, 0.0, 1.0]
    };
    Arrows3D::from_vectors([unit.map(|c| c * 0.4 * edge)])
        .with_origins([[-0.1 * edge, -0.1 * edge, 0.3 * edge]])
        .with_radii([Radius::new_ui_points(2.0)])
        .with_colors([FIELD_COLOR])
        .with_labels(["field"])
}

/// The parameters document: a short summary in viewer units, then the engine's own listing.
fn parameters_markdown(info: &RunInfo) -> String {
    let [x, y, z] = info.field_direction;
    format!(
        "# Run {label}\n\n\
         - {n} particles, shell radius {r:.1} nm, core radius {rc:.1} nm\n\
         - periodic box edge {l:.3} µm (viewer lengths are in µm)\n\
         - field direction ({x:.3}, {y:.3}, {z:.3}), nominal dt {dt:.3e} s\n\n\
         ```text\n{text}\n```\n",
        label = info.label,
        n = info.n_particles,
        r = info.particle_radius_m * 1e9,
        rc = info.core_radius_m * 1e9,
        l = info.box_length_m * 1e6,
        dt = info.dt_s,
        text = info.parameters_text.trim_end(),
    )
}

/// Per-run state of the frame logging: chain identities, the chain log, the colouring, what was
/// last coloured and the control values.
#[derive(Debug)]
pub(crate) struct SceneLogger {
    /// Contact chains (every chain of two or more, for the colours).
    tracker: ChainTracker,
    /// The contact clusters that last over frames, and their chains: what the chain log reads.
    lasting: LastingClusters,
    lasting_tracker: ChainTracker,
    /// Aligned chains (for the colours only).
    aligned: ChainTracker,
    chain_log: ChainLog,
    colouring: ChainColouring,
    /// Colours last logged, and whether the legend of the mode in force is logged.
    coloured: Option<Vec<[u8; 3]>>,
    legend_logged: bool,
    /// The last metric sample (for the change markers).
    last_sample: Option<MetricsSample>,
    controls: ControlsLogger,
}

impl SceneLogger {
    /// For the run described by `info`, colouring by `colouring` until a key changes it.
    pub(crate) fn new(info: &RunInfo, colouring: ChainColouring) -> Self {
        Self {
            tracker: ChainTracker::new(),
            lasting: LastingClusters::new(WINDOW_FRAMES, QUORUM_FRAMES),
            lasting_tracker: ChainTracker::new(),
            aligned: ChainTracker::new(),
            chain_log: ChainLog::new(
                layout::MIN_REPORTED_CHAIN_SIZE,
                PERSISTENCE_FRAMES,
                SUMMARY_EVERY_FRAMES,
            ),
            colouring,
            coloured: None,
            legend_logged: false,
            last_sample: None,
            controls: ControlsLogger::new(info),
        }
    }

    /// Logs positions and the particle colours; returns the chain log's lines of this frame,
    /// each with the colour its chain has on screen.
    fn log_particles(
        &mut self,
        rec: &RecordingStream,
        frame: &Frame,
    ) -> RecordingStreamResult<Vec<(ChainLine, [u8; 3])>> {
        let positions: Vec<[f32; 3]> = frame
            .positions_m
            .iter()
            .map(|p| p.map(|c| (f64::from(c) * layout::VIEWER_UNITS_PER_M) as f32))
            .collect();
        self.tracker.update(&frame.cluster_of);
        if frame.aligned_cluster_of.len() == frame.cluster_of.len() {
            self.aligned.update(&frame.aligned_cluster_of);
        }
        let lasting = self.lasting.update(&frame.cluster_of);
        let chain_events = self.lasting_tracker.update(&lasting);
        let lines =
            self.chain_log
                .update(self.lasting_tracker.chain_of(), &chain_events, frame.time_s);

        let cores = Points3D::update_fields().with_positions(positions.iter().copied());
        let shells = Ellipsoids3D::update_fields().with_centers(positions.iter().copied());
        self.log_colours(rec, cores, shells)?;
        Ok(lines
            .into_iter()
            .map(|line| {
                let colour = self.colour_on_screen(line.chain);
                (line, colour)
            })
            .collect())
    }

    /// The colour most particles of the chain log's chain `id` have on screen; a chain no
    /// longer there (it broke up or dissolved) gets its own hue, a summary the text colour.
    fn colour_on_screen(&self, id: Option<ChainId>) -> [u8; 3] {
        let Some(id) = id else {
            return INFO_TEXT_COLOR;
        };
        let mut votes: HashMap<[u8; 3], usize> = HashMap::new();
        if let Some(colours) = &self.coloured {
            for (colour, chain) in colours.iter().zip(self.lasting_tracker.chain_of()) {
                if *chain == Some(id) {
                    *votes.entry(*colour).or_default() += 1;
                }
            }
        }
        votes
            .into_iter()
            .max_by_key(|&(colour, n)| (n, colour))
            .map_or_else(|| chain_color(Some(id)), |(colour, _)| colour)
    }

    /// Logs `cores` and `shells`, with the particle colours when they changed.
    fn log_colours(
        &mut self,
        rec: &RecordingStream,
        mut cores: Points3D,
        mut shells: Ellipsoids3D,
    ) -> RecordingStreamResult<()> {
        let colours = self
            .colouring
            .colours(self.tracker.chain_of(), self.aligned.chain_of());
        if self.coloured.as_ref() != Some(&colours) {
            cores = cores.with_colors(colours.iter().map(|&[r, g, b]| Color::from_rgb(r, g, b)));
            shells = shells.with_colors(
                colours
                    .iter()
                    .map(|&[r, g, b]| Color::from_unmultiplied_rgba(r, g, b, SHELL_ALPHA)),
            );
            self.coloured = Some(colours);
        }
        if !self.legend_logged {
            self.log_legend(rec)?;
        }
        rec.log(layout::CORES, &cores)?;
        rec.log(layout::SHELLS, &shells)
    }

    /// Logs the legend of the colouring in force.
    fn log_legend(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        self.legend_logged = true;
        rec.log(
            layout::LEGEND,
            &TextDocument::new(self.colouring.legend()).with_media_type(MediaType::markdown()),
        )
    }

    /// Logs one frame at the time the caller has set.
    pub(crate) fn log_frame(
        &mut self,
        rec: &RecordingStream,
        frame: &Frame,
    ) -> RecordingStreamResult<()> {
        // A frame without positions carries only events and metrics (e.g. the guard's stop).
        let chain_lines = if frame.positions_m.is_empty() {
            Vec::new()
        } else {
            self.log_particles(rec, frame)?
        };

        if let Some(sample) = &frame.metrics {
            for metric in METRICS {
                rec.log(metric.path, &Scalars::new((metric.values)(sample)))?;
            }
            self.last_sample = Some(sample.clone());
        }
        for (line, colour) in &chain_lines {
            log_chain_line(rec, line, *colour)?;
        }
        for event in &frame.events {
            log_event(rec, event)?;
        }
        Ok(())
    }

    /// Logs one control record at the time the caller has set: a change of the values in force
    /// is also marked on every metric plot, a colouring request recolours at once.
    pub(crate) fn log_control(
        &mut self,
        rec: &RecordingStream,
        record: &ControlRecord,
    ) -> RecordingStreamResult<()> {
        match &record.change {
            ControlChange::NextColouring => {
                self.colouring = self.colouring.next();
                log_event(
                    rec,
                    &Event {
                        level: EventLevel::Info,
                        text: format!(
                            "t = {:.4e} s: live control: colouring by {} chains",
                            record.time_s,
                            self.colouring.name()
                        ),
                    },
                )?;
                self.log_legend(rec)?;
                if self.coloured.is_some() {
                    self.log_colours(
                        rec,
                        Points3D::update_fields(),
                        Ellipsoids3D::update_fields(),
                    )?;
                }
                Ok(())
            }
            ControlChange::Values(values) => {
                let physics_changed = self.controls.last.is_some_and(|last| {
                    (
                        last.surface_charge_c_per_m2,
                        last.debye_length_m,
                        last.field_on,
                    ) != (
                        values.surface_charge_c_per_m2,
                        values.debye_length_m,
                        values.field_on,
                    )
                });
                if physics_changed && let Some(sample) = &self.last_sample {
                    for metric in METRICS {
                        rec.log(
                            change_marker_path(metric),
                            &Scalars::new((metric.values)(sample)),
                        )?;
                    }
                }
                self.controls.log(rec, record)
            }
            _ => self.controls.log(rec, record),
        }
    }

    /// Logs the end of the run at the time the caller has set: the summary of the transient
    /// chain changes not yet summarised, and the values in force once more (the series' last
    /// point).
    pub(crate) fn finish(&mut self, rec: &RecordingStream) -> RecordingStreamResult<()> {
        if let Some(line) = self.chain_log.finish() {
            log_chain_line(rec, &line, INFO_TEXT_COLOR)?;
        }
        if let Some(last) = self.controls.last {
            log_control_values(rec, &last)?;
        }
        Ok(())
    }
}

/// Logs one line of the chain log in `colour` (its chain's, or the text colour for a summary).
fn log_chain_line(
    rec: &RecordingStream,
    line: &ChainLine,
    [r, g, b]: [u8; 3],
) -> RecordingStreamResult<()> {
    let text = TextLog::new(line.text.as_str())
        .with_level(TextLogLevel::INFO)
        .with_color(Color::from_rgb(r, g, b));
    rec.log(layout::EVENTS, &text)
}

/// Logs the live controls' records: events, the `controls/*` series and snapshots.
#[derive(Debug)]
pub(crate) struct ControlsLogger {
    /// Values last logged to the series.
    last: Option<ControlValues>,
    /// Whether the snapshots' static scene (view coordinates, box) is logged.
    snapshot_scene: bool,
    box_edge: f32,
    shell_radius: f32,
}

impl ControlsLogger {
    /// For the run described by `info`.
    pub(crate) fn new(info: &RunInfo) -> Self {
        Self {
            last: None,
            snapshot_scene: false,
            box_edge: to_viewer_length(info.box_length_m),
            shell_radius: to_viewer_length(info.particle_radius_m),
        }
    }

    /// Logs one record at the time the caller has set.
    pub(crate) fn log(
        &mut self,
        rec: &RecordingStream,
        record: &ControlRecord,
    ) -> RecordingStreamResult<()> {
        match &record.change {
            ControlChange::Values(values) => {
                match self.last {
                    None => {
                        for series in CONTROL_SERIES {
                            rec.log_static(
                                series.path,
                                &SeriesLines::new().with_names([series.name]),
                            )?;
                        }
                    }
                    // The old values again at the time of the change: the plot steps.
                    Some(last) if last != *values => log_control_values(rec, &last)?,
                    Some(_) => {}
                }
                log_control_values(rec, values)?;
                self.last = Some(*values);
            }
            ControlChange::Event(event) => log_event(rec, event)?,
            // Handled by the scene logger, which knows the colours.
            ControlChange::NextColouring => {}
            ControlChange::Snapshot { positions_m } => {
                if !self.snapshot_scene {
                    rec.log_static(layout::SNAPSHOTS, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
                    rec.log_static(
                        layout::SNAPSHOT_BOX,
                        &Boxes3D::from_mins_and_sizes([[0.0; 3]], [[self.box_edge; 3]])
                            .with_fill_mode(FillMode::MajorWireframe)
                            .with_colors([BOX_COLOR])
                            .with_radii([Radius::new_ui_points(1.0)]),
                    )?;
                    self.snapshot_scene = true;
                }
                let positions = positions_m
                    .iter()
                    .map(|p| p.map(|c| (f64::from(c) * layout::VIEWER_UNITS_PER_M) as f32));
                rec.log_static(
                    layout::snapshot_path(record.step),
                    &Points3D::new(positions)
                        .with_radii([self.shell_radius])
                        .with_colors([SNAPSHOT_COLOR]),
                )?;
            }
        }
        Ok(())
    }
}

fn log_control_values(rec: &RecordingStream, values: &ControlValues) -> RecordingStreamResult<()> {
    for series in CONTROL_SERIES {
        rec.log(series.path, &Scalars::single((series.value)(values)))?;
    }
    Ok(())
}

/// Logs one engine event to the event log.
pub(crate) fn log_event(rec: &RecordingStream, event: &Event) -> RecordingStreamResult<()> {
    let (level, [r, g, b]) = match event.level {
        EventLevel::Info => (TextLogLevel::INFO, INFO_TEXT_COLOR),
        EventLevel::Warn => (TextLogLevel::WARN, WARN_TEXT_COLOR),
    };
    let line = TextLog::new(event.text.as_str())
        .with_level(level)
        .with_color(Color::from_rgb(r, g, b));
    rec.log(layout::EVENTS, &line)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info() -> RunInfo {
        RunInfo {
            label: "06-C05".to_owned(),
            n_particles: 3,
            box_length_m: 10e-6,
            particle_radius_m: 500e-9,
            core_radius_m: 250e-9,
            field_direction: [0.0, 0.0, 2.0],
            parameters_text: "phi = 0.05  # volume fraction\n".to_owned(),
            dt_s: 1e-9,
        }
    }

    #[test]
    fn the_parameters_document_shows_viewer_units_and_the_listing() {
        let text = parameters_markdown(&info());
        assert!(text.starts_with("# Run 06-C05"), "{text}");
        assert!(text.contains("shell radius 500.0 nm"), "{text}");
        assert!(text.contains("box edge 10.000 µm"), "{text}");
        assert!(
            text.contains("```text\nphi = 0.05  # volume fraction\n```"),
            "{text}"
        );
    }
}
