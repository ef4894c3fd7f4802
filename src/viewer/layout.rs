//! What the recording contains and where: entity paths, timelines, units and the default
//! blueprint (the viewer layout embedded in every recording).
//!
//! ```text
//! world                       view coordinates: right-handed, Z up (static)
//! ├── box                     Boxes3D wireframe of the periodic cube [0, L)³ (static)
//! ├── field                   Arrows3D of the applied field direction, beside the box (static)
//! └── particles
//!     ├── shells              Ellipsoids3D, translucent, shell radius; centres every frame
//!     └── cores               Points3D, solid, core radius; positions every frame
//! run/parameters              TextDocument (markdown) of every run parameter (static)
//! run/legend                  TextDocument (markdown): what the particle colours mean, logged at
//!                             the start and at every change of the colouring mode
//! metrics/<quantity>[_unit]   Scalars on the metrics cadence (see METRICS)
//! └── change                  SeriesPoints (diamonds): the metric's last values again at every
//!                             change of sigma, Debye length or field, so each plot marks it
//! metrics/frames_dropped      Scalars every frame: frames the channel dropped so far
//! events                      TextLog: lasting chain changes and summaries of the transient ones
//!                             ([`super::chain_log`]), engine events, live-control changes (with
//!                             the new value) and refusals
//! controls/<value>[_unit]     Scalars: the values a schedule or the live controls act on, one
//!                             point at the start, two at every change (before and after, so the
//!                             plot is a step) and one at the end (see CONTROL_SERIES)
//! snapshots                   view coordinates and the box, once the first snapshot is taken (static)
//! └── step_<N>                Points3D, the particle centres at step N, shell radius (static)
//! ```
//!
//! **Units in the viewer**: lengths in **micrometres** (the engine works in metres; the particles
//! are a few hundred nanometres to a few micrometres, so micrometres keep the numbers near 1),
//! times in seconds. Metric series carry their unit in the path or the series name
//! (`min_surface_gap_nm`, `dt_s`, `steps_per_s`); the others are dimensionless.
//!
//! Both particle entities get the chain colours ([`super::colouring`]: contact chains saturated,
//! aligned chains without contact pale, singlets grey) and can be toggled separately in the
//! viewer. Shells are ellipsoids rather than points because Rerun 0.36 ignores the alpha
//! of `Points3D` colours (it only darkens them) while a solid-filled ellipsoid honours it.
//!
//! **Timelines**: `step` (sequence, the engine's step index) and `sim_time` (duration, simulated
//! seconds). Wall-clock `log_time` is turned off so a recording is reproducible.

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial3DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::frame::{ControlValues, MetricsSample};

/// Rerun application id; the viewer keys stored blueprints by it.
pub const APPLICATION_ID: &str = "coreshell_view";

/// Sequence timeline: the simulation step index.
pub const STEP_TIMELINE: &str = "step";
/// Duration timeline: simulated time, s.
pub const SIM_TIME_TIMELINE: &str = "sim_time";

/// Root of the 3D scene (carries the view coordinates).
pub const WORLD: &str = "world";
/// The periodic simulation box.
pub const BOX: &str = "world/box";
/// The applied field direction.
pub const FIELD: &str = "world/field";
/// Parent of the two particle entities.
pub const PARTICLES: &str = "world/particles";
/// Particle shells (translucent, shell radius).
pub const SHELLS: &str = "world/particles/shells";
/// Magnetic cores (solid, core radius).
pub const CORES: &str = "world/particles/cores";
/// The run's parameters as a text document.
pub const PARAMETERS: &str = "run/parameters";
/// What the particle colours mean, as a text document.
pub const LEGEND: &str = "run/legend";
/// The event log.
pub const EVENTS: &str = "events";
/// Frames the channel dropped so far (the logger's own series, not a [`MetricsSample`] field).
pub const FRAMES_DROPPED: &str = "metrics/frames_dropped";

/// Root of the live controls' series.
pub const CONTROLS: &str = "controls";
/// Root of the snapshots.
pub const SNAPSHOTS: &str = "snapshots";
/// The box drawn with the snapshots.
pub const SNAPSHOT_BOX: &str = "snapshots/box";

/// The static entity of the snapshot taken at `step`.
pub fn snapshot_path(step: u64) -> String {
    format!("{SNAPSHOTS}/step_{step}")
}

/// One series of the live controls.
#[derive(Clone, Copy, Debug)]
pub struct ControlSeries {
    /// Entity path, with the unit as a suffix when the value has one.
    pub path: &'static str,
    /// Title of the plot that shows it; entities with the same title share a plot.
    pub plot: &'static str,
    /// Series name, with its unit.
    pub name: &'static str,
    /// The value plotted, in the unit of the path.
    pub value: fn(&ControlValues) -> f64,
}

/// Every series of the live controls, in plot order.
pub const CONTROL_SERIES: &[ControlSeries] = &[
    ControlSeries {
        path: "controls/surface_charge_mC_per_m2",
        plot: "Surface charge (mC/m^2)",
        name: "sigma (mC/m^2)",
        value: |v| v.surface_charge_c_per_m2 * 1e3,
    },
    ControlSeries {
        path: "controls/debye_length_nm",
        plot: "Debye length (nm)",
        name: "Debye length (nm)",
        value: |v| v.debye_length_m * 1e9,
    },
    ControlSeries {
        path: "controls/field_on",
        plot: "Field on, paused (1 = yes)",
        name: "field on",
        value: |v| f64::from(u8::from(v.field_on)),
    },
    ControlSeries {
        path: "controls/paused",
        plot: "Field on, paused (1 = yes)",
        name: "paused",
        value: |v| f64::from(u8::from(v.paused)),
    },
    ControlSeries {
        path: "controls/frame_interval_s",
        plot: "Frame interval (s)",
        name: "frame interval (s)",
        value: |v| v.frame_interval_s,
    },
];

/// Viewer length units per metre: the viewer shows micrometres.
pub const VIEWER_UNITS_PER_M: f64 = 1e6;

/// A length in metres as viewer units (micrometres).
pub fn to_viewer_length(length_m: f64) -> f32 {
    (length_m * VIEWER_UNITS_PER_M) as f32
}

/// Particles a chain needs before the event log reports it ([`super::chain_log`]): 10, a quarter
/// of the 06-C05 box length (40 particle diameters), where a chain is seen across the room.
/// Chains of three to nine form, break and merge by the hundred and go into the summaries: over
/// 0.1 s of 06-C05 a minimum of 3 gave 441 chain lines, a minimum of 10 gave 163.
pub const MIN_REPORTED_CHAIN_SIZE: usize = 10;

/// Opacity of the shells, 0–255 (cores are opaque).
pub const SHELL_ALPHA: u8 = 70;

/// One metric entity: its path, the plot it goes in and its series.
#[derive(Clone, Copy, Debug)]
pub struct MetricSeries {
    /// Entity path, with the unit as a suffix when the quantity has one.
    pub path: &'static str,
    /// Title of the plot that shows it; entities with the same title share a plot.
    pub plot: &'static str,
    /// Series names, one per value, with units where they have one.
    pub names: &'static [&'static str],
    /// The values of the series, in the order of `names`.
    pub values: fn(&MetricsSample) -> Vec<f64>,
}

/// Every metric logged from a [`MetricsSample`], in plot order.
pub const METRICS: &[MetricSeries] = &[
    MetricSeries {
        path: "metrics/singlet_ratio",
        plot: "Singlet and largest-fragment ratios",
        names: &["singlet ratio", "singlet ratio (aligned)"],
        values: |m| vec![m.metrics.singlet_ratio, m.metrics.aligned_singlet_ratio],
    },
    MetricSeries {
        path: "metrics/largest_fragment_ratio",
        plot: "Singlet and largest-fragment ratios",
        names: &["largest fragment ratio", "largest fragment ratio (aligned)"],
        values: |m| {
            vec![
                m.metrics.largest_fragment_ratio,
                m.metrics.aligned_largest_fragment_ratio,
            ]
        },
    },
    MetricSeries {
        path: "metrics/coordination_number",
        plot: "Coordination number",
        names: &["coordination number"],
        values: |m| vec![m.metrics.coordination_number],
    },
    MetricSeries {
        path: "metrics/n_chains",
        plot: "Chains",
        names: &["chains", "aligned chains"],
        values: |m| vec![m.metrics.n_chains as f64, m.metrics.aligned_n_chains as f64],
    },
    MetricSeries {
        path: "metrics/mean_chain_size",
        plot: "Mean chain size",
        names: &["particles per chain"],
        values: |m| vec![m.metrics.mean_chain_size],
    },
    MetricSeries {
        path: "metrics/min_surface_gap_nm",
        plot: "Minimum surface gap (nm)",
        names: &["min surface gap (nm)"],
        values: |m| vec![m.metrics.min_surface_gap_m * 1e9],
    },
    MetricSeries {
        path: "metrics/dt_s",
        plot: "Time step (s)",
        names: &["dt (s)"],
        values: |m| vec![m.dt_s],
    },
    MetricSeries {
        path: "metrics/steps_per_s",
        plot: "Steps per wall-clock second",
        names: &["steps/s"],
        values: |m| vec![m.steps_per_s],
    },
];

/// The entity marking changes of the control values on the plot of `metric`.
pub fn change_marker_path(metric: &MetricSeries) -> String {
    format!("{}/change", metric.path)
}

/// Title of the plot of [`FRAMES_DROPPED`].
const FRAMES_DROPPED_PLOT: &str = "Frames dropped";

/// The default layout: the 3D scene large on the left, the metric plots in a grid beside it, the
/// event log (with the parameters and the snapshots in further tabs) below, the colour legend
/// beside it, and the control values' plots in tabs (surface charge first). The side panels and the
/// time panel start collapsed to leave the room to the data; time follows the newest frame on
/// `sim_time`.
pub fn default_blueprint() -> Blueprint {
    let scene =
        Spatial3DView::new("Particles (colours: see Legend)").with_origin(format!("/{WORLD}"));
    let plots = Grid::new(metric_views()).with_grid_columns(2);
    let top = Horizontal::new([scene.into(), plots.into()]).with_column_shares([3.0, 2.0]);
    let log = Tabs::new([
        TextLogView::new("Events")
            .with_origin(format!("/{EVENTS}"))
            .into(),
        TextDocumentView::new("Parameters")
            .with_origin(format!("/{PARAMETERS}"))
            .into(),
        Spatial3DView::new("Snapshots")
            .with_origin(format!("/{SNAPSHOTS}"))
            .into(),
    ]);
    let legend = TextDocumentView::new("Legend").with_origin(format!("/{LEGEND}"));
    let bottom = Horizontal::new([log.into(), legend.into(), Tabs::new(control_views()).into()])
        .with_column_shares([3.0, 1.2, 2.0]);
    let root = Vertical::new([top.into(), bottom.into()]).with_row_shares([3.0, 1.0]);
    let time = TimePanel::new()
        .with_timeline(SIM_TIME_TIMELINE)
        .with_play_state(PlayState::Following)
        .with_state(PanelState::Collapsed);
    Blueprint::new(root)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(time)
}

/// One time-series view per distinct plot title of the live controls.
fn control_views() -> Vec<ContainerLike> {
    let mut plots: Vec<(&str, Vec<String>)> = Vec::new();
    for series in CONTROL_SERIES {
        let entity = format!("/{}", series.path);
        match plots.iter_mut().find(|(title, _)| *title == series.plot) {
            Some((_, entities)) => entities.push(entity),
            None => plots.push((series.plot, vec![entity])),
        }
    }
    plots
        .into_iter()
        .map(|(title, entities)| {
            TimeSeriesView::new(title)
                .with_origin(format!("/{CONTROLS}"))
                .with_contents(entities)
                .into()
        })
        .collect()
}

/// One time-series view per distinct plot title, holding the entities with that title.
fn metric_views() -> Vec<ContainerLike> {
    let mut plots: Vec<(&str, Vec<String>)> = Vec::new();
    let all = METRICS
        .iter()
        .flat_map(|m| [(m.plot, m.path.to_owned()), (m.plot, change_marker_path(m))])
        .chain([(FRAMES_DROPPED_PLOT, FRAMES_DROPPED.to_owned())]);
    for (plot, path) in all {
        let entity = format!("/{path}");
        match plots.iter_mut().find(|(title, _)| *title == plot) {
            Some((_, entities)) => entities.push(entity),
            None => plots.push((plot, vec![entity])),
        }
    }
    plots
        .into_iter()
        .map(|(title, entities)| {
            TimeSeriesView::new(title)
                .with_origin("/metrics")
                .with_contents(entities)
                .into()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_metric_has_one_name_per_value_and_a_unique_path() {
        let sample = MetricsSample::default();
        for metric in METRICS {
            assert_eq!(
                (metric.values)(&sample).len(),
                metric.names.len(),
                "{}",
                metric.path
            );
            assert!(metric.path.starts_with("metrics/"), "{}", metric.path);
            let same_path = METRICS.iter().filter(|m| m.path == metric.path).count();
            assert_eq!(same_path, 1, "{} appears twice", metric.path);
        }
        assert!(METRICS.iter().all(|m| m.path != FRAMES_DROPPED));
    }

    #[test]
    fn metric_values_convert_units() {
        let sample = MetricsSample {
            metrics: crate::analysis::Metrics {
                min_surface_gap_m: -2.5e-9,
                n_chains: 3,
                aligned_n_chains: 4,
                ..Default::default()
            },
            ..MetricsSample::default()
        };
        let by_path = |path: &str| {
            let metric = METRICS.iter().find(|m| m.path == path).unwrap();
            (metric.values)(&sample)
        };
        let gap = by_path("metrics/min_surface_gap_nm");
        assert!((gap[0] + 2.5).abs() < 1e-12, "{gap:?}");
        assert_eq!(by_path("metrics/n_chains"), [3.0, 4.0]);
    }

    #[test]
    fn plots_group_entities_by_title_in_table_order() {
        let views = metric_views();
        let titles: std::collections::BTreeSet<_> = METRICS.iter().map(|m| m.plot).collect();
        assert_eq!(
            views.len(),
            titles.len() + 1,
            "one view per title plus frames dropped"
        );
    }

    #[test]
    fn control_series_have_unique_paths_under_controls_and_four_plots() {
        for series in CONTROL_SERIES {
            assert!(series.path.starts_with("controls/"), "{}", series.path);
            assert_eq!(
                CONTROL_SERIES
                    .iter()
                    .filter(|s| s.path == series.path)
                    .count(),
                1
            );
        }
        assert_eq!(control_views().len(), 4);
        let v = ControlValues {
            surface_charge_c_per_m2: 0.025,
            debye_length_m: 3e-9,
            field_on: true,
            paused: false,
            frame_interval_s: 1e-6,
        };
        let values: Vec<f64> = CONTROL_SERIES.iter().map(|s| (s.value)(&v)).collect();
        assert!(
            (values[0] - 25.0).abs() < 1e-12 && (values[1] - 3.0).abs() < 1e-12,
            "{values:?}"
        );
        assert_eq!(&values[2..], [1.0, 0.0, 1e-6]);
        assert_eq!(snapshot_path(42), "snapshots/step_42");
    }

    #[test]
    fn lengths_are_shown_in_micrometres() {
        assert_eq!(to_viewer_length(2.5e-6), 2.5);
    }
}
