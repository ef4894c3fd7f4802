//! The plotting module every figure of the program is drawn with: a [`Figure`] is described
//! in data coordinates (axes, series of points with their standard errors, shaded bands,
//! references, annotations), laid out in pixels once ([`layout`]), and drawn by plotters into a
//! PNG and an SVG from the same layout ([`draw`]).
//!
//! Design:
//! - **Axes.** Log axes tick at 1, 2 and 5 of each decade, linear ones at 1, 2 or 5 times a
//!   power of ten. Layout measures every label with the font's advance widths ([`text`]) and
//!   labels the densest tick set whose labels keep a gap between them; the ticks it thins out
//!   stay as unlabelled minor ticks. Labels are written for their range ([`ticks`]: `1 000 s`,
//!   `2 ms`, `1e-5`, no trailing `.0`), and every axis has a title with its unit.
//! - **Colour.** One colour and marker per metric or case in every figure, from the
//!   colour-blind-safe Okabe-Ito palette ([`palette`]).
//! - **What is drawn is what it is.** A mean carries its error bar (the standard error over
//!   seeds, said in the legend); a reference is a line or a labelled marker, never a point on the
//!   floor of a log axis; a value a log axis cannot show (zero or negative) is left out and the
//!   legend says how many were.
//! - **Nothing covers data.** The legend goes in the corner of the plot area that overlaps no
//!   marker, error bar or line and is farthest from the data, or below the plot when no corner
//!   is free; annotations (a p value beside its points, a reference's label) take the first of
//!   several places around their anchor that overlaps nothing placed before.
//! - **Checkable.** The SVG groups its elements by role (`<g class="x-tick-labels">`,
//!   `"legend"`, `"data"`, ...) so the figure check ([`check`]) can assert from the file that
//!   tick labels do not overlap, every axis has a title and the legend covers no data point.
//!
//! Sizes are pixels of the PNG (the SVG has the same view box); fonts are DejaVu Sans from
//! `assets/fonts/`, embedded in the program.

pub mod check;
pub mod draw;
pub mod layout;
pub mod legend;
pub mod palette;
pub mod text;
pub mod ticks;

pub use palette::Marker;
pub use ticks::{Scale, Unit};

use std::path::{Path, PathBuf};

/// One axis of a figure.
#[derive(Clone, Debug)]
pub struct Axis {
    /// What the axis measures, without the unit (`wall time over all seeds`).
    pub title: String,
    /// The unit, written after the title in parentheses and after each tick label.
    pub unit: Unit,
    /// Linear or log.
    pub scale: Scale,
    /// A fixed range; None: the data's, widened to the nearest ticks.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// An axis with its range taken from the data.
    pub fn new(title: impl Into<String>, unit: Unit, scale: Scale) -> Self {
        Self {
            title: title.into(),
            unit,
            scale,
            range: None,
        }
    }

    /// The title as drawn: `title (unit)`.
    pub fn full_title(&self) -> String {
        match self.unit.symbol() {
            Some(u) => format!("{} ({u})", self.title),
            None => self.title.clone(),
        }
    }
}

/// A point of a series: a value, or a mean with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Abscissa, in the x axis's unit.
    pub x: f64,
    /// Ordinate (a mean where `y_se` is set), in the y axis's unit.
    pub y: f64,
    /// Standard error of `y` over seeds: drawn as a bar of plus and minus one SE.
    pub y_se: Option<f64>,
}

impl Point {
    /// A point without an error bar.
    pub fn new(x: f64, y: f64) -> Self {
        Self { x, y, y_se: None }
    }
}

/// Points of one metric or case.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// The metric or case, which sets colour and marker ([`palette`]).
    pub key: String,
    /// Join the points with a line (in the order given).
    pub line: bool,
    /// The points.
    pub points: Vec<Point>,
}

/// A shaded horizontal band, `low <= y <= high` (e.g. within two standard errors).
#[derive(Clone, Debug)]
pub struct Band {
    /// Lower edge, y units.
    pub low: f64,
    /// Upper edge, y units.
    pub high: f64,
    /// Legend text.
    pub label: String,
}

/// A reference value, drawn as what it is.
#[derive(Clone, Debug)]
pub enum Reference {
    /// A vertical line at `x` (a reference configuration's cost).
    Vertical {
        /// Position, x units.
        x: f64,
        /// Label beside the line (and in the legend).
        label: String,
    },
    /// A horizontal line at `y` (a published value).
    Horizontal {
        /// Position, y units.
        y: f64,
        /// Label above the line (and in the legend).
        label: String,
    },
    /// A labelled marker at a point.
    Marker {
        /// Position, x units.
        x: f64,
        /// Position, y units.
        y: f64,
        /// Label beside the marker (and in the legend).
        label: String,
    },
}

/// Text placed near a point of the data (a p value beside its points).
#[derive(Clone, Debug)]
pub struct Annotation {
    /// Anchor, x units.
    pub x: f64,
    /// Anchor, y units.
    pub y: f64,
    /// The text (one line).
    pub text: String,
}

/// A figure in data coordinates.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title, one line.
    pub title: String,
    /// Lines under the title (what was run, and what the figure leaves out), wrapped to fit.
    pub caption: Vec<String>,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The data.
    pub series: Vec<Series>,
    /// Shaded bands, drawn under the data.
    pub bands: Vec<Band>,
    /// References.
    pub references: Vec<Reference>,
    /// Annotations.
    pub annotations: Vec<Annotation>,
    /// Legend lines of text only (what each configuration is).
    pub notes: Vec<String>,
    /// Width of the figure, px.
    pub width_px: u32,
    /// Height of the plot area, px (the figure is as tall as its title, caption and legend need).
    pub plot_height_px: u32,
}

impl Figure {
    /// An empty figure 1000 px wide with a plot area 440 px high.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            caption: Vec::new(),
            x,
            y,
            series: Vec::new(),
            bands: Vec::new(),
            references: Vec::new(),
            annotations: Vec::new(),
            notes: Vec::new(),
            width_px: 1000,
            plot_height_px: 440,
        }
    }

    /// The SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        draw::svg(self, &layout::layout(self))
    }

    /// Writes `<stem>.png` and `<stem>.svg`.
    pub fn save(&self, stem: &Path) -> Result<(), PlotError> {
        let l = layout::layout(self);
        let with = |ext: &str| PathBuf::from(format!("{}.{ext}", stem.display()));
        let svg = with("svg");
        std::fs::write(&svg, draw::svg(self, &l)?).map_err(|e| PlotError::Io {
            path: svg.clone(),
            message: e.to_string(),
        })?;
        draw::png(self, &l, &with("png"))
    }
}

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be written.
    #[error("{}: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// plotters failed to draw.
    #[error("drawing a figure: {0}")]
    Draw(String),
}
