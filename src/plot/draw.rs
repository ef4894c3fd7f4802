//! Draws a [`Layout`] with plotters: into one bitmap for the PNG, and layer by layer for the
//! SVG, each layer in a `<g class="...">` group named for its role ([`LAYERS`]), which the
//! figure check reads.

use super::layout::{
    ANNOTATION_SIZE, AXIS_TITLE_SIZE, CAPTION_SIZE, LEGEND_SIZE, Layout, MARKER_R, Rect, Symbol,
    TICK_SIZE, TITLE_SIZE,
};
use super::palette::{self, Marker};
use super::{Figure, PlotError, Reference, text};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// The layers, bottom to top, by the class of their SVG group.
pub const LAYERS: [&str; 12] = [
    "background",
    "bands",
    "grid",
    "axes",
    "references",
    "data",
    "x-tick-labels",
    "y-tick-labels",
    "x-axis-title",
    "y-axis-title",
    "annotations",
    "legend",
];

const GREY: RGBColor = RGBColor(0x70, 0x70, 0x70);
const GRID: RGBColor = RGBColor(0xE4, 0xE4, 0xE4);
const BAND: RGBColor = RGBColor(0xD8, 0xD8, 0xD8);

fn register_font() {
    // Registering again is harmless: the same bytes are kept.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, text::FONT_BYTES);
}

fn font(size: f64, anchor: HPos) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size).into_font())
        .color(&BLACK)
        .pos(Pos::new(anchor, VPos::Top))
}

fn ip(x: f64, y: f64) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

fn dashed<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    from: (f64, f64),
    to: (f64, f64),
    style: ShapeStyle,
) -> DrawResult {
    let len = (to.0 - from.0).hypot(to.1 - from.1);
    let n = (len / 9.0).floor().max(1.0) as usize;
    for k in 0..n {
        let t0 = k as f64 / n as f64;
        let t1 = (k as f64 + 0.6) / n as f64;
        let p = |t: f64| ip(from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1));
        area.draw(&PathElement::new(vec![p(t0), p(t1)], style))
            .map_err(err)?;
    }
    Ok(())
}

/// Draws a marker centred on `(x, y)`.
pub fn marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    m: Marker,
    colour: RGBColor,
    x: f64,
    y: f64,
) -> DrawResult {
    let r = MARKER_R;
    let stroke = colour.stroke_width(2);
    match m {
        Marker::Circle => area.draw(&Circle::new(ip(x, y), r as i32, stroke)),
        Marker::Dot => area.draw(&Circle::new(ip(x, y), r as i32, colour.filled())),
        Marker::Ring => area.draw(&Circle::new(ip(x, y), (1.6 * r) as i32, stroke)),
        Marker::Square => area.draw(&Rectangle::new(
            [ip(x - r + 1.0, y - r + 1.0), ip(x + r - 1.0, y + r - 1.0)],
            stroke,
        )),
        Marker::Triangle => area.draw(&PathElement::new(
            vec![
                ip(x, y - r),
                ip(x + r, y + r * 0.8),
                ip(x - r, y + r * 0.8),
                ip(x, y - r),
            ],
            stroke,
        )),
        Marker::Diamond => area.draw(&PathElement::new(
            vec![
                ip(x, y - r),
                ip(x + r, y),
                ip(x, y + r),
                ip(x - r, y),
                ip(x, y - r),
            ],
            stroke,
        )),
    }
    .map_err(err)
}

fn error_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: f64,
    top: f64,
    bottom: f64,
    colour: RGBColor,
) -> DrawResult {
    let s = colour.stroke_width(1);
    area.draw(&PathElement::new(vec![ip(x, top), ip(x, bottom)], s))
        .map_err(err)?;
    for y in [top, bottom] {
        area.draw(&PathElement::new(vec![ip(x - 4.0, y), ip(x + 4.0, y)], s))
            .map_err(err)?;
    }
    Ok(())
}

fn text_at<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bitmap: bool,
    s: &str,
    size: f64,
    x: f64,
    y: f64,
    anchor: HPos,
) -> DrawResult {
    // plotters' bitmap text sits about a fifth of its size higher than the SVG's (its glyphs
    // hang from half the size above the baseline, not from the ascent).
    let y = if bitmap { y + 0.2 * size } else { y };
    area.draw(&Text::new(s.to_string(), ip(x, y), font(size, anchor)))
        .map_err(err)
}

fn plot_rect(r: &Rect) -> [(i32, i32); 2] {
    [ip(r.x0, r.y0), ip(r.x1, r.y1)]
}

/// Draws one layer of the figure (`bitmap`: for the PNG).
fn layer<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bitmap: bool,
    fig: &Figure,
    l: &Layout,
    name: &str,
) -> DrawResult {
    let plot = l.plot;
    let cx = f64::from(l.size.0) / 2.0;
    match name {
        "background" => {
            area.fill(&WHITE).map_err(err)?;
            for (t, y) in &l.title {
                text_at(area, bitmap, t, TITLE_SIZE, cx, *y, HPos::Center)?;
            }
            for (t, y) in &l.caption {
                text_at(area, bitmap, t, CAPTION_SIZE, cx, *y, HPos::Center)?;
            }
        }
        "bands" => {
            for b in &fig.bands {
                let y0 = l.y.px_clamped(b.high);
                let y1 = l.y.px_clamped(b.low);
                area.draw(&Rectangle::new(
                    [ip(plot.x0, y0), ip(plot.x1, y1)],
                    BAND.mix(0.6).filled(),
                ))
                .map_err(err)?;
            }
        }
        "grid" => {
            for t in &l.x_ticks {
                area.draw(&PathElement::new(
                    vec![ip(t.px, plot.y0), ip(t.px, plot.y1)],
                    GRID.stroke_width(1),
                ))
                .map_err(err)?;
            }
            for t in &l.y_ticks {
                area.draw(&PathElement::new(
                    vec![ip(plot.x0, t.px), ip(plot.x1, t.px)],
                    GRID.stroke_width(1),
                ))
                .map_err(err)?;
            }
        }
        "axes" => {
            area.draw(&Rectangle::new(plot_rect(&plot), BLACK.stroke_width(1)))
                .map_err(err)?;
            let tick = |x0: f64, y0: f64, x1: f64, y1: f64| {
                area.draw(&PathElement::new(vec![ip(x0, y0), ip(x1, y1)], BLACK))
                    .map_err(err)
            };
            for t in &l.x_ticks {
                tick(t.px, plot.y1, t.px, plot.y1 + 6.0)?;
            }
            for &p in &l.x_minor {
                tick(p, plot.y1, p, plot.y1 + 3.0)?;
            }
            for t in &l.y_ticks {
                tick(plot.x0 - 6.0, t.px, plot.x0, t.px)?;
            }
            for &p in &l.y_minor {
                tick(plot.x0 - 3.0, p, plot.x0, p)?;
            }
        }
        "references" => {
            for r in &fig.references {
                let style = BLACK.mix(0.75).stroke_width(2);
                match r {
                    Reference::Vertical { x, .. } => {
                        if let Some(px) = l.x.px(*x) {
                            dashed(area, (px, plot.y0), (px, plot.y1), style)?;
                        }
                    }
                    Reference::Horizontal { y, .. } => {
                        if let Some(py) = l.y.px(*y) {
                            dashed(area, (plot.x0, py), (plot.x1, py), style)?;
                        }
                    }
                    Reference::Marker { x, y, .. } => {
                        if let (Some(px), Some(py)) = (l.x.px(*x), l.y.px(*y)) {
                            area.draw(&Cross::new(ip(px, py), MARKER_R as i32 + 1, style))
                                .map_err(err)?;
                        }
                    }
                }
            }
        }
        "data" => {
            for s in &fig.series {
                let colour = palette::colour(&s.key);
                let m = palette::marker(&s.key);
                let pts: Vec<(f64, f64, Option<f64>, f64)> = s
                    .points
                    .iter()
                    .filter_map(|p| Some((l.x.px(p.x)?, l.y.px(p.y)?, p.y_se, p.y)))
                    .collect();
                if s.line && pts.len() > 1 {
                    area.draw(&PathElement::new(
                        pts.iter().map(|p| ip(p.0, p.1)).collect::<Vec<_>>(),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?;
                }
                for &(px, py, se, y) in &pts {
                    if let Some(se) = se {
                        error_bar(
                            area,
                            px,
                            l.y.px_clamped(y + se),
                            l.y.px_clamped(y - se),
                            colour,
                        )?;
                    }
                    marker(area, m, colour, px, py)?;
                }
            }
        }
        "x-tick-labels" => {
            for t in &l.x_ticks {
                text_at(
                    area,
                    bitmap,
                    &t.label,
                    TICK_SIZE,
                    t.px,
                    t.text_box.y0 + 0.25 * TICK_SIZE,
                    HPos::Center,
                )?;
            }
        }
        "y-tick-labels" => {
            for t in &l.y_ticks {
                text_at(
                    area,
                    bitmap,
                    &t.label,
                    TICK_SIZE,
                    t.text_box.x1,
                    t.text_box.y0 + 0.25 * TICK_SIZE,
                    HPos::Right,
                )?;
            }
        }
        "x-axis-title" => {
            let (t, x, y) = &l.x_title;
            text_at(area, bitmap, t, AXIS_TITLE_SIZE, *x, *y, HPos::Center)?;
        }
        "y-axis-title" => {
            let (t, x, y) = &l.y_title;
            let style = font(AXIS_TITLE_SIZE, HPos::Center).transform(FontTransform::Rotate270);
            area.draw(&Text::new(t.clone(), ip(*x, *y), style))
                .map_err(err)?;
        }
        "annotations" => {
            for a in &l.annotations {
                text_at(
                    area,
                    bitmap,
                    &a.text,
                    ANNOTATION_SIZE,
                    a.at.0,
                    a.at.1,
                    HPos::Left,
                )?;
            }
        }
        "legend" => {
            let f = &l.legend.frame;
            area.draw(&Rectangle::new(plot_rect(f), WHITE.mix(0.92).filled()))
                .map_err(err)?;
            area.draw(&Rectangle::new(plot_rect(f), GREY.stroke_width(1)))
                .map_err(err)?;
            for e in &l.legend.entries {
                let (tx, ty) = e.at;
                let (sx, sy) = (tx - 16.0, ty + LEGEND_SIZE * 0.45);
                match e.symbol {
                    Symbol::Marker(m, c, line) => {
                        if line {
                            area.draw(&PathElement::new(
                                vec![ip(sx - 11.0, sy), ip(sx + 11.0, sy)],
                                c.stroke_width(2),
                            ))
                            .map_err(err)?;
                        }
                        marker(area, m, c, sx, sy)?;
                    }
                    Symbol::Band => {
                        area.draw(&Rectangle::new(
                            [ip(sx - 11.0, sy - 6.0), ip(sx + 11.0, sy + 6.0)],
                            BAND.mix(0.6).filled(),
                        ))
                        .map_err(err)?;
                    }
                    Symbol::Line => dashed(
                        area,
                        (sx - 11.0, sy),
                        (sx + 11.0, sy),
                        BLACK.mix(0.75).stroke_width(2),
                    )?,
                    Symbol::ErrorBar => error_bar(area, sx, sy - 6.0, sy + 6.0, GREY)?,
                    Symbol::None => {}
                }
                text_at(area, bitmap, &e.text, LEGEND_SIZE, tx, ty, HPos::Left)?;
            }
        }
        other => return Err(format!("no layer {other}")),
    }
    Ok(())
}

/// The SVG document, one `<g class>` group per layer.
pub fn svg(fig: &Figure, l: &Layout) -> Result<String, PlotError> {
    register_font();
    let mut doc = String::new();
    for (k, name) in LAYERS.iter().enumerate() {
        let mut part = String::new();
        {
            let area = SVGBackend::with_string(&mut part, l.size).into_drawing_area();
            layer(&area, false, fig, l, name).map_err(PlotError::Draw)?;
            area.present().map_err(|e| PlotError::Draw(err(e)))?;
        }
        let (head, rest) = part
            .split_once('\n')
            .ok_or_else(|| PlotError::Draw("an empty SVG layer".into()))?;
        if k == 0 {
            doc.push_str(head);
            doc.push('\n');
        }
        let body = rest.trim_end().strip_suffix("</svg>").unwrap_or(rest);
        doc.push_str(&format!("<g class=\"{name}\">\n{body}</g>\n"));
    }
    doc.push_str("</svg>\n");
    Ok(doc)
}

/// Writes the PNG.
pub fn png(fig: &Figure, l: &Layout, path: &Path) -> Result<(), PlotError> {
    register_font();
    let io = |e: String| PlotError::Io {
        path: path.to_path_buf(),
        message: e,
    };
    let area = BitMapBackend::new(path, l.size).into_drawing_area();
    for name in LAYERS {
        layer(&area, true, fig, l, name).map_err(PlotError::Draw)?;
    }
    area.present().map_err(|e| io(err(e)))
}
