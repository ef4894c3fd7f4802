//! The legend of a [`super::Figure`]: its entries (series, bands, reference lines, the error
//! bars' meaning, notes), wrapped to a width and placed inside the plot in the free corner
//! farthest from the data, or beside it when no corner is free (the caller's choice).

use super::Figure;
use super::Reference;
use super::layout::{LEGEND_SIZE, Rect};
use super::palette::{self, Marker};
use super::text::{drawn_width_px, wrap};
use plotters::style::RGBColor;

/// A legend entry's symbol.
#[derive(Clone, Copy, Debug)]
pub enum Symbol {
    /// A marker in a colour (with a line through it when the series has one).
    Marker(Marker, RGBColor, bool),
    /// A swatch of a band.
    Band,
    /// A dashed reference line.
    Line,
    /// An error bar.
    ErrorBar,
    /// Text only.
    None,
}

/// A legend entry: symbol, text, the text's top-left.
#[derive(Clone, Debug)]
pub struct Entry {
    /// What it shows.
    pub symbol: Symbol,
    /// Its text.
    pub text: String,
    /// Top-left of the text, px; the symbol sits left of it.
    pub at: (f64, f64),
}

/// The legend: its box and entries.
#[derive(Clone, Debug)]
pub struct Legend {
    /// The frame.
    pub frame: Rect,
    /// Entries in order.
    pub entries: Vec<Entry>,
}

pub(super) fn legend_entries(fig: &Figure, dropped: usize) -> Vec<(Symbol, String)> {
    let mut entries: Vec<(Symbol, String)> = fig
        .series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| {
            (
                Symbol::Marker(palette::marker(&s.key), palette::colour(&s.key), s.line),
                s.name.clone(),
            )
        })
        .collect();
    entries.extend(fig.bands.iter().map(|b| (Symbol::Band, b.label.clone())));
    entries.extend(fig.references.iter().map(|r| {
        let label = match r {
            Reference::Vertical { label, .. }
            | Reference::Horizontal { label, .. }
            | Reference::Marker { label, .. } => label.clone(),
        };
        (Symbol::Line, label)
    }));
    if fig
        .series
        .iter()
        .any(|s| s.points.iter().any(|p| p.y_se.is_some()))
    {
        entries.push((
            Symbol::ErrorBar,
            "error bars: mean \u{b1} 1 standard error over seeds".into(),
        ));
    }
    if dropped > 0 {
        entries.push((
            Symbol::None,
            format!("{dropped} value(s) of 0 or below not drawn on the log axis"),
        ));
    }
    entries.extend(fig.notes.iter().map(|n| (Symbol::None, n.clone())));
    entries
}

const SYMBOL_W: f64 = 30.0;
/// Padding inside the legend frame, px.
pub(super) const PAD: f64 = 8.0;

pub(super) fn legend_at(entries: &[(Symbol, String)], x0: f64, y0: f64, max_text_w: f64) -> Legend {
    let line_h = LEGEND_SIZE * 1.5;
    let mut out = Vec::new();
    let mut y = y0 + PAD;
    let mut widest: f64 = 0.0;
    for (symbol, text) in entries {
        let indent = if matches!(symbol, Symbol::None) {
            0.0
        } else {
            SYMBOL_W
        };
        for (k, line) in wrap(text, LEGEND_SIZE, max_text_w - indent)
            .into_iter()
            .enumerate()
        {
            let extra = if k > 0 && indent == 0.0 { 12.0 } else { 0.0 };
            widest = widest.max(indent + extra + drawn_width_px(&line, LEGEND_SIZE));
            out.push(Entry {
                symbol: if k == 0 { *symbol } else { Symbol::None },
                text: line,
                at: (x0 + PAD + indent + extra, y),
            });
            y += line_h;
        }
    }
    Legend {
        frame: Rect {
            x0,
            y0,
            x1: x0 + widest + 2.0 * PAD,
            y1: y - line_h + LEGEND_SIZE + PAD,
        },
        entries: out,
    }
}

fn shift(legend: &Legend, dx: f64, dy: f64) -> Legend {
    Legend {
        frame: Rect {
            x0: legend.frame.x0 + dx,
            y0: legend.frame.y0 + dy,
            x1: legend.frame.x1 + dx,
            y1: legend.frame.y1 + dy,
        },
        entries: legend
            .entries
            .iter()
            .map(|e| Entry {
                at: (e.at.0 + dx, e.at.1 + dy),
                ..e.clone()
            })
            .collect(),
    }
}

/// The legend inside the plot in the free corner farthest from the data, if one is free.
pub(super) fn legend_inside(
    entries: &[(Symbol, String)],
    plot: &Rect,
    data: &[Rect],
) -> Option<Legend> {
    let proto = legend_at(entries, 0.0, 0.0, (plot.x1 - plot.x0) * 0.55);
    let (w, h) = (proto.frame.x1, proto.frame.y1);
    let inset = 6.0;
    if w + 2.0 * inset > plot.x1 - plot.x0 || h + 2.0 * inset > plot.y1 - plot.y0 {
        return None;
    }
    let corners = [
        (plot.x1 - inset - w, plot.y0 + inset),
        (plot.x0 + inset, plot.y0 + inset),
        (plot.x1 - inset - w, plot.y1 - inset - h),
        (plot.x0 + inset, plot.y1 - inset - h),
    ];
    corners
        .iter()
        .map(|&(x, y)| shift(&proto, x, y))
        .filter(|l| data.iter().all(|d| !l.frame.grown(3.0).overlaps(d)))
        .map(|l| {
            let (cx, cy) = l.frame.centre();
            let nearest = data
                .iter()
                .map(|d| {
                    let (dx, dy) = d.centre();
                    (dx - cx).hypot(dy - cy)
                })
                .fold(f64::INFINITY, f64::min);
            (l, nearest)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(l, _)| l)
}
