//! Pixel layout of a [`Figure`]: where the plot area, every tick label, the axis titles, the
//! legend and the annotations go. Computed once and drawn twice (PNG and SVG).
//!
//! Text boxes are reserved from the font's advance widths ([`super::text`]) with a margin
//! above for the bitmap's glyph placement; tick sets are taken densest first and the first
//! whose labels keep [`LABEL_GAP_PX`] between their boxes is labelled.

pub use super::legend::{Entry, Legend, Symbol};
use super::legend::{PAD, legend_at, legend_entries, legend_inside};
use super::text::{drawn_height_px, drawn_width_px, wrap};
use super::ticks::{self, Scale, format_value};
use super::{Figure, Reference};

/// Font sizes, px.
pub const TITLE_SIZE: f64 = 20.0;
/// Caption lines under the title.
pub const CAPTION_SIZE: f64 = 14.0;
/// Tick labels.
pub const TICK_SIZE: f64 = 14.0;
/// Axis titles.
pub const AXIS_TITLE_SIZE: f64 = 15.0;
/// Legend entries.
pub const LEGEND_SIZE: f64 = 13.0;
/// Annotations.
pub const ANNOTATION_SIZE: f64 = 12.0;
/// Least gap between two tick labels, px.
pub const LABEL_GAP_PX: f64 = 10.0;
/// Marker radius, px.
pub const MARKER_R: f64 = 5.0;
const MARGIN: f64 = 15.0;

/// An axis-aligned box, px: `x0 <= x1`, `y0 <= y1` (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    /// Whether the two boxes share interior area.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    /// Whether `o` lies within this box.
    pub fn contains(&self, o: &Rect) -> bool {
        o.x0 >= self.x0 && o.x1 <= self.x1 && o.y0 >= self.y0 && o.y1 <= self.y1
    }
    pub(super) fn grown(&self, by: f64) -> Rect {
        Rect {
            x0: self.x0 - by,
            y0: self.y0 - by,
            x1: self.x1 + by,
            y1: self.y1 + by,
        }
    }
    pub(super) fn centre(&self) -> (f64, f64) {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }
}

/// The box layout reserves for `text` at font size `size` with its top-left (or top-centre,
/// top-right) at `(x, y)`: `anchor` 0 left, 1 centre, 2 right.
pub fn text_box(text: &str, size: f64, x: f64, y: f64, anchor: u8) -> Rect {
    let w = drawn_width_px(text, size);
    let x0 = match anchor {
        0 => x,
        1 => x - w / 2.0,
        _ => x - w,
    };
    Rect {
        x0,
        y0: y - 0.25 * size,
        x1: x0 + w,
        y1: y + drawn_height_px(size),
    }
}

/// Values to pixels along one axis.
#[derive(Clone, Copy, Debug)]
pub struct AxisMap {
    /// Linear or log.
    pub scale: Scale,
    /// The value at `p0`.
    pub low: f64,
    /// The value at `p1`.
    pub high: f64,
    /// Pixel of `low`.
    pub p0: f64,
    /// Pixel of `high`.
    pub p1: f64,
}

impl AxisMap {
    /// The pixel of `v` (None where a log axis cannot show it).
    pub fn px(&self, v: f64) -> Option<f64> {
        let t = match self.scale {
            Scale::Linear => (v - self.low) / (self.high - self.low),
            Scale::Log => {
                if v <= 0.0 {
                    return None;
                }
                (v.ln() - self.low.ln()) / (self.high.ln() - self.low.ln())
            }
        };
        t.is_finite().then_some(self.p0 + t * (self.p1 - self.p0))
    }
    /// The pixel of `v`, clamped to the axis.
    pub fn px_clamped(&self, v: f64) -> f64 {
        let (a, b) = (self.p0.min(self.p1), self.p0.max(self.p1));
        match self.px(v) {
            Some(p) => p.clamp(a, b),
            None => self.p0,
        }
    }
}

/// A labelled tick.
#[derive(Clone, Debug)]
pub struct Tick {
    /// Pixel along its axis.
    pub px: f64,
    /// Label.
    pub label: String,
    /// The label's box.
    pub text_box: Rect,
}

/// A placed annotation: its text and top-left.
#[derive(Clone, Debug)]
pub struct Placed {
    /// The text.
    pub text: String,
    /// Top-left, px.
    pub at: (f64, f64),
    /// Its box.
    pub text_box: Rect,
}

/// The figure in pixels.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Figure size, px.
    pub size: (u32, u32),
    /// Title lines, centred: text and top.
    pub title: Vec<(String, f64)>,
    /// Caption lines, centred: text and top.
    pub caption: Vec<(String, f64)>,
    /// The plot area.
    pub plot: Rect,
    /// x mapping.
    pub x: AxisMap,
    /// y mapping.
    pub y: AxisMap,
    /// Labelled x ticks.
    pub x_ticks: Vec<Tick>,
    /// Unlabelled x ticks, px.
    pub x_minor: Vec<f64>,
    /// Labelled y ticks.
    pub y_ticks: Vec<Tick>,
    /// Unlabelled y ticks, px.
    pub y_minor: Vec<f64>,
    /// x title: text, centre x, top y.
    pub x_title: (String, f64, f64),
    /// y title (rotated): text, left x of the rotated text, centre y.
    pub y_title: (String, f64, f64),
    /// Legend.
    pub legend: Legend,
    /// Annotations and reference labels.
    pub annotations: Vec<Placed>,
    /// Points a log axis could not show.
    pub dropped: usize,
}

fn finite_positive(v: f64, scale: Scale) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

/// The data's extent on one axis, for the range.
fn extent(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| finite_positive(*v, scale)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return match scale {
            Scale::Log => (1.0, 10.0),
            Scale::Linear => (0.0, 1.0),
        };
    }
    (lo, hi)
}

/// Labels `values` at `pixels`; None when two labels come closer than [`LABEL_GAP_PX`].
fn try_labels(
    values: &[f64],
    map: &AxisMap,
    unit: ticks::Unit,
    place: impl Fn(&str, f64) -> Rect,
    horizontal: bool,
) -> Option<Vec<Tick>> {
    let ticks: Vec<Tick> = values
        .iter()
        .filter_map(|&v| {
            let px = map.px(v)?;
            // A unit that takes no prefix is said once, in the axis title.
            let label = match unit {
                ticks::Unit::Fixed(_) => ticks::format_number(v),
                _ => format_value(v, unit),
            };
            let text_box = place(&label, px);
            Some(Tick {
                px,
                label,
                text_box,
            })
        })
        .collect();
    let clear = ticks.windows(2).all(|w| {
        let (a, b) = (&w[0].text_box, &w[1].text_box);
        if horizontal {
            b.x0 - a.x1 >= LABEL_GAP_PX || a.x0 - b.x1 >= LABEL_GAP_PX
        } else {
            b.y0 - a.y1 >= LABEL_GAP_PX / 2.0 || a.y0 - b.y1 >= LABEL_GAP_PX / 2.0
        }
    });
    clear.then_some(ticks)
}

/// The densest candidate set whose labels fit, with the densest set's other values as minor
/// ticks; the sparsest set if none fits.
fn choose_ticks(
    candidates: &[Vec<f64>],
    map: &AxisMap,
    unit: ticks::Unit,
    place: impl Fn(&str, f64) -> Rect + Copy,
    horizontal: bool,
) -> (Vec<Tick>, Vec<f64>) {
    let mut chosen_index = candidates.len().saturating_sub(1);
    let chosen = candidates
        .iter()
        .enumerate()
        .filter(|(_, set)| set.len() >= 2 || candidates.iter().all(|s| s.len() < 2))
        .find_map(|(k, set)| {
            let ticks = try_labels(set, map, unit, place, horizontal)?;
            chosen_index = k;
            Some(ticks)
        })
        .or_else(|| {
            candidates
                .last()
                .map(|s| try_labels(&s[..1.min(s.len())], map, unit, place, horizontal))
                .unwrap_or_default()
        })
        .unwrap_or_default();
    // A log axis keeps every 1-2-5 value as a minor tick; a linear one the next denser step.
    let minor_set = match map.scale {
        Scale::Log => candidates.first(),
        Scale::Linear => chosen_index.checked_sub(1).and_then(|k| candidates.get(k)),
    };
    let minor = minor_set
        .map(|set| {
            set.iter()
                .filter_map(|&v| map.px(v))
                .filter(|p| chosen.iter().all(|t| (t.px - p).abs() > 0.5))
                .collect()
        })
        .unwrap_or_default();
    (chosen, minor)
}

fn candidates(scale: Scale, low: f64, high: f64) -> Vec<Vec<f64>> {
    match scale {
        Scale::Log => ticks::log_candidates(low, high),
        Scale::Linear => ticks::linear_candidates(low, high),
    }
}

/// Boxes of everything data-like, px: markers with their error bars, line segments (sampled),
/// reference lines and markers.
pub fn data_boxes(fig: &Figure, x: &AxisMap, y: &AxisMap) -> Vec<Rect> {
    let mut boxes = Vec::new();
    for s in &fig.series {
        let mut previous: Option<(f64, f64)> = None;
        for p in &s.points {
            let (Some(px), Some(py)) = (x.px(p.x), y.px(p.y)) else {
                continue;
            };
            let mut b = Rect {
                x0: px - MARKER_R,
                y0: py - MARKER_R,
                x1: px + MARKER_R,
                y1: py + MARKER_R,
            };
            if let Some(se) = p.y_se {
                let top = y.px_clamped(p.y + se);
                let bottom = y.px_clamped(p.y - se);
                b.y0 = b.y0.min(top.min(bottom));
                b.y1 = b.y1.max(top.max(bottom));
            }
            boxes.push(b);
            if s.line {
                if let Some((qx, qy)) = previous {
                    // Boxes 4 px wide every 3 px along the segment, so no legend fits between.
                    let n = (((px - qx).hypot(py - qy) / 3.0).ceil() as u32).max(2);
                    for k in 1..n {
                        let t = f64::from(k) / f64::from(n);
                        let (cx, cy) = (qx + t * (px - qx), qy + t * (py - qy));
                        boxes.push(Rect {
                            x0: cx - 2.0,
                            y0: cy - 2.0,
                            x1: cx + 2.0,
                            y1: cy + 2.0,
                        });
                    }
                }
                previous = Some((px, py));
            }
        }
    }
    for r in &fig.references {
        match r {
            Reference::Vertical { x: v, .. } => {
                if let Some(px) = x.px(*v) {
                    boxes.push(Rect {
                        x0: px - 1.5,
                        y0: y.p1.min(y.p0),
                        x1: px + 1.5,
                        y1: y.p1.max(y.p0),
                    });
                }
            }
            Reference::Horizontal { y: v, .. } => {
                if let Some(py) = y.px(*v) {
                    boxes.push(Rect {
                        x0: x.p0,
                        y0: py - 1.5,
                        x1: x.p1,
                        y1: py + 1.5,
                    });
                }
            }
            Reference::Marker { x: vx, y: vy, .. } => {
                if let (Some(px), Some(py)) = (x.px(*vx), y.px(*vy)) {
                    boxes.push(Rect {
                        x0: px - MARKER_R - 1.0,
                        y0: py - MARKER_R - 1.0,
                        x1: px + MARKER_R + 1.0,
                        y1: py + MARKER_R + 1.0,
                    });
                }
            }
        }
    }
    boxes
}

/// Places each annotation at the first of several spots around its anchor that stays in the
/// plot and overlaps nothing in `taken` (which grows as they are placed).
fn place_annotations(
    fig: &Figure,
    x: &AxisMap,
    y: &AxisMap,
    plot: &Rect,
    taken: &mut Vec<Rect>,
) -> Vec<Placed> {
    let s = ANNOTATION_SIZE;
    let mut out = Vec::new();
    let mut place = |text: &str, spots: Vec<(f64, f64, u8)>, taken: &mut Vec<Rect>| {
        let fits = |r: &Rect| plot.contains(r) && taken.iter().all(|t| !t.overlaps(r));
        let choice = spots
            .iter()
            .map(|&(ax, ay, anchor)| (text_box(text, s, ax, ay, anchor), anchor, ax, ay))
            .find(|(r, ..)| fits(r))
            .or_else(|| {
                spots
                    .first()
                    .map(|&(ax, ay, a)| (text_box(text, s, ax, ay, a), a, ax, ay))
            });
        if let Some((r, _, _, _)) = choice {
            taken.push(r.grown(2.0));
            out.push(Placed {
                text: text.to_string(),
                at: (r.x0, r.y0 + 0.25 * s),
                text_box: r,
            });
        }
    };
    let h = s * 1.3;
    for r in &fig.references {
        match r {
            Reference::Vertical { x: v, label } => {
                if let Some(px) = x.px(*v) {
                    let spots = (0..6)
                        .flat_map(|k| {
                            let top = plot.y0 + 6.0 + f64::from(k) * h;
                            [(px + 5.0, top, 0u8), (px - 5.0, top, 2u8)]
                        })
                        .collect();
                    place(label, spots, taken);
                }
            }
            Reference::Horizontal { y: v, label } => {
                if let Some(py) = y.px(*v) {
                    let spots = vec![
                        (plot.x1 - 6.0, py - h - 2.0, 2u8),
                        (plot.x1 - 6.0, py + 4.0, 2u8),
                        (plot.x0 + 6.0, py - h - 2.0, 0u8),
                    ];
                    place(label, spots, taken);
                }
            }
            Reference::Marker {
                x: vx,
                y: vy,
                label,
            } => {
                if let (Some(px), Some(py)) = (x.px(*vx), y.px(*vy)) {
                    let spots = vec![
                        (px + 9.0, py - s / 2.0, 0u8),
                        (px - 9.0, py - s / 2.0, 2u8),
                        (px, py - 9.0 - h, 1u8),
                        (px, py + 9.0, 1u8),
                    ];
                    place(label, spots, taken);
                }
            }
        }
    }
    for a in &fig.annotations {
        let (Some(px), Some(py)) = (x.px(a.x), y.px(a.y)) else {
            continue;
        };
        let mut spots = vec![
            (px, py - MARKER_R - 4.0 - h, 1u8),
            (px + MARKER_R + 5.0, py - s / 2.0, 0u8),
            (px - MARKER_R - 5.0, py - s / 2.0, 2u8),
            (px, py + MARKER_R + 4.0, 1u8),
        ];
        for k in 1..8 {
            let up = py - MARKER_R - 4.0 - h * (1.0 + f64::from(k));
            spots.push((px, up, 1));
            spots.push((px + MARKER_R + 5.0, up, 0));
            spots.push((px - MARKER_R - 5.0, up, 2));
        }
        place(&a.text, spots, taken);
    }
    out
}

/// Lays `fig` out.
pub fn layout(fig: &Figure) -> Layout {
    let w = f64::from(fig.width_px);
    let mut top = MARGIN;
    let mut title = Vec::new();
    for line in wrap(&fig.title, TITLE_SIZE, w - 2.0 * MARGIN) {
        title.push((line, top));
        top += TITLE_SIZE * 1.3;
    }
    let mut caption = Vec::new();
    for c in &fig.caption {
        for line in wrap(c, CAPTION_SIZE, w - 2.0 * MARGIN) {
            caption.push((line, top));
            top += CAPTION_SIZE * 1.35;
        }
    }
    top += 12.0;

    let xs = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.x))
        .chain(fig.references.iter().filter_map(|r| match r {
            Reference::Vertical { x, .. } | Reference::Marker { x, .. } => Some(*x),
            Reference::Horizontal { .. } => None,
        }))
        .chain(fig.annotations.iter().map(|a| a.x));
    let ys = fig
        .series
        .iter()
        .flat_map(|s| {
            s.points.iter().flat_map(|p| {
                let se = p.y_se.unwrap_or(0.0);
                [p.y, p.y - se, p.y + se]
            })
        })
        .chain(fig.bands.iter().flat_map(|b| [b.low, b.high]))
        .chain(fig.references.iter().filter_map(|r| match r {
            Reference::Horizontal { y, .. } | Reference::Marker { y, .. } => Some(*y),
            Reference::Vertical { .. } => None,
        }));
    let (x_low, x_high) = fig.x.range.unwrap_or_else(|| {
        let (lo, hi) = extent(xs, fig.x.scale);
        ticks::nice_range(lo, hi, fig.x.scale)
    });
    let (y_low, y_high) = fig.y.range.unwrap_or_else(|| {
        let (lo, hi) = extent(ys, fig.y.scale);
        ticks::nice_range(lo, hi, fig.y.scale)
    });

    let plot_h = f64::from(fig.plot_height_px);
    let y = AxisMap {
        scale: fig.y.scale,
        low: y_low,
        high: y_high,
        p0: top + plot_h,
        p1: top,
    };
    // The y labels first (their spacing depends only on the height), then the width they take.
    let y_cands = candidates(fig.y.scale, y_low, y_high);
    let place_y_probe =
        |label: &str, py: f64| text_box(label, TICK_SIZE, 0.0, py - TICK_SIZE / 2.0, 2);
    let (probe, _) = choose_ticks(&y_cands, &y, fig.y.unit, place_y_probe, false);
    let y_label_w = probe
        .iter()
        .map(|t| t.text_box.x1 - t.text_box.x0)
        .fold(0.0, f64::max);
    let y_title_w = AXIS_TITLE_SIZE * 1.3;
    let plot_x0 = MARGIN + y_title_w + 10.0 + y_label_w + 8.0;
    // Room right of the plot for half the last x label.
    let plot_x1 = w - MARGIN - 35.0;
    let plot = Rect {
        x0: plot_x0,
        y0: top,
        x1: plot_x1,
        y1: top + plot_h,
    };
    let place_y = move |label: &str, py: f64| {
        text_box(label, TICK_SIZE, plot_x0 - 8.0, py - TICK_SIZE / 2.0, 2)
    };
    let (y_ticks, y_minor) = choose_ticks(&y_cands, &y, fig.y.unit, place_y, false);
    let x = AxisMap {
        scale: fig.x.scale,
        low: x_low,
        high: x_high,
        p0: plot.x0,
        p1: plot.x1,
    };
    let x_label_top = plot.y1 + 8.0;
    let place_x = move |label: &str, px: f64| text_box(label, TICK_SIZE, px, x_label_top, 1);
    let (x_ticks, x_minor) = choose_ticks(
        &candidates(fig.x.scale, x_low, x_high),
        &x,
        fig.x.unit,
        place_x,
        true,
    );
    let x_title_top = x_label_top + TICK_SIZE * 1.3 + 8.0;
    let x_title = (fig.x.full_title(), (plot.x0 + plot.x1) / 2.0, x_title_top);
    let y_title = (fig.y.full_title(), MARGIN, (plot.y0 + plot.y1) / 2.0);

    let dropped = fig
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| x.px(p.x).is_none() || y.px(p.y).is_none())
        .count();
    let data = data_boxes(fig, &x, &y);
    let entries = legend_entries(fig, dropped);
    let below_top = x_title_top + AXIS_TITLE_SIZE * 1.3 + 12.0;
    let legend = legend_inside(&entries, &plot, &data).unwrap_or_else(|| {
        legend_at(
            &entries,
            plot.x0,
            below_top,
            w - plot.x0 - MARGIN - 2.0 * PAD,
        )
    });
    let mut taken = data.clone();
    if plot.contains(&legend.frame) {
        taken.push(legend.frame.grown(2.0));
    }
    let annotations = place_annotations(fig, &x, &y, &plot, &mut taken);
    let bottom = legend.frame.y1.max(below_top - 12.0) + MARGIN;
    Layout {
        size: (fig.width_px, bottom.ceil() as u32),
        title,
        caption,
        plot,
        x,
        y,
        x_ticks,
        x_minor,
        y_ticks,
        y_minor,
        x_title,
        y_title,
        legend,
        annotations,
        dropped,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Axis, Figure, Point, Series};
    use super::*;
    use crate::plot::Unit;

    fn figure(points: &[(f64, f64)]) -> Figure {
        let mut f = Figure::new(
            "t",
            Axis::new("x", Unit::Si("s"), Scale::Log),
            Axis::new("y", Unit::None, Scale::Linear),
        );
        f.series.push(Series {
            name: "singlet ratio".into(),
            key: "singlet_ratio".into(),
            line: false,
            points: points.iter().map(|&(x, y)| Point::new(x, y)).collect(),
        });
        f
    }

    #[test]
    fn a_wide_log_axis_thins_its_labels_to_decades_and_keeps_the_rest_as_minor_ticks() {
        let l = layout(&figure(&[(1e-3, 1.0), (1e4, 2.0)]));
        assert!(l.x_ticks.len() >= 3, "{:?}", l.x_ticks);
        for w in l.x_ticks.windows(2) {
            assert!(w[1].text_box.x0 - w[0].text_box.x1 >= LABEL_GAP_PX, "{w:?}");
        }
        assert!(!l.x_minor.is_empty());
        assert!(l.x_ticks.iter().all(|t| !t.label.ends_with(".0 s")));
    }

    #[test]
    fn the_legend_takes_a_free_corner_and_moves_below_when_every_corner_has_data() {
        let l = layout(&figure(&[(1.0, 0.0), (10.0, 1.0)]));
        let data = data_boxes(&figure(&[(1.0, 0.0), (10.0, 1.0)]), &l.x, &l.y);
        assert!(l.plot.contains(&l.legend.frame));
        assert!(data.iter().all(|d| !d.overlaps(&l.legend.frame)));
        let corners = [(1.0, 0.0), (1.0, 1.0), (10.0, 0.0), (10.0, 1.0), (3.0, 0.5)];
        let l = layout(&figure(&corners));
        assert!(
            l.legend.frame.y0 > l.plot.y1,
            "{:?} {:?}",
            l.legend.frame,
            l.plot
        );
    }
}
