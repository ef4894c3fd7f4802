//! The figure check: what can be asserted about a figure from its SVG text alone.
//!
//! [`problems`] reads the groups the drawing writes ([`super::draw::LAYERS`]) and reports
//! - tick labels whose boxes overlap (within an axis, or an x label with a y label),
//! - an axis without a title,
//! - a legend frame that overlaps a data element (marker, error bar or line),
//! - annotations that overlap each other.
//!
//! Text boxes are computed from the SVG as a browser draws it: the font's advance widths at
//! the element's `font-size` (an em), its `text-anchor`, its baseline (`y` plus `dy`) with the
//! font's ascent above and descent below, and its `rotate` transform. Nothing here reads the
//! layout that placed the text, so a layout bug shows up as a problem.

use super::layout::Rect;
use super::text::{ascent_em, descent_em, width_em};

/// An element of the SVG: its tag, attributes, text content and the class of its group.
#[derive(Clone, Debug, Default)]
pub struct Element {
    /// Tag name.
    pub tag: String,
    /// Attributes in order.
    pub attrs: Vec<(String, String)>,
    /// Text content (unescaped), for `<text>`.
    pub text: String,
    /// Class of the enclosing `<g>`, empty outside any.
    pub group: String,
}

impl Element {
    /// An attribute's value.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
    fn num(&self, name: &str) -> Option<f64> {
        self.attr(name).and_then(|v| v.trim().parse().ok())
    }
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn parse_attrs(s: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(eq) = rest.find("=\"") {
        let name = rest[..eq].trim().to_string();
        let after = &rest[eq + 2..];
        let Some(end) = after.find('"') else { break };
        out.push((name, unescape(&after[..end])));
        rest = &after[end + 1..];
    }
    out
}

/// The elements of an SVG document, in order.
pub fn parse(svg: &str) -> Vec<Element> {
    let mut out = Vec::new();
    let mut groups: Vec<String> = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find('<') {
        rest = &rest[start + 1..];
        let Some(end) = rest.find('>') else { break };
        let tag_text = &rest[..end];
        rest = &rest[end + 1..];
        if let Some(closing) = tag_text.strip_prefix('/') {
            if closing.trim() == "g" {
                groups.pop();
            }
            continue;
        }
        let self_closing = tag_text.ends_with('/');
        let tag_text = tag_text.trim_end_matches('/');
        let (tag, attrs) = tag_text
            .split_once(char::is_whitespace)
            .unwrap_or((tag_text, ""));
        let attrs = parse_attrs(attrs);
        if tag == "g" {
            let class = attrs
                .iter()
                .find(|(k, _)| k == "class")
                .map_or(String::new(), |(_, v)| v.clone());
            if !self_closing {
                groups.push(class);
            }
            continue;
        }
        let mut text = String::new();
        if tag == "text"
            && !self_closing
            && let Some(close) = rest.find("</text>")
        {
            text = unescape(rest[..close].trim());
            rest = &rest[close + "</text>".len()..];
        }
        out.push(Element {
            tag: tag.to_string(),
            attrs,
            text,
            group: groups.last().cloned().unwrap_or_default(),
        });
    }
    out
}

/// The box of a `<text>` element as drawn, px.
pub fn text_box(e: &Element) -> Option<Rect> {
    let size = e.num("font-size")?;
    let (x, y) = (e.num("x")?, e.num("y")?);
    let dy = e.attr("dy").unwrap_or("0");
    let shift = if let Some(v) = dy.strip_suffix("em") {
        v.parse::<f64>().ok()? * size
    } else if let Some(v) = dy.strip_suffix("ex") {
        // DejaVu Sans has an x-height of 0.55 em.
        v.parse::<f64>().ok()? * 0.55 * size
    } else {
        dy.parse().unwrap_or(0.0)
    };
    let baseline = y + shift;
    let w = width_em(&e.text) * size;
    let x0 = match e.attr("text-anchor").unwrap_or("start") {
        "middle" => x - w / 2.0,
        "end" => x - w,
        _ => x,
    };
    let r = Rect {
        x0,
        y0: baseline - ascent_em() * size,
        x1: x0 + w,
        y1: baseline + descent_em() * size,
    };
    Some(match e.attr("transform") {
        Some(t) => rotate(&r, t)?,
        None => r,
    })
}

/// `r` under `rotate(angle, cx, cy)`.
fn rotate(r: &Rect, transform: &str) -> Option<Rect> {
    let inner = transform.strip_prefix("rotate(")?.strip_suffix(')')?;
    let v: Vec<f64> = inner
        .split(',')
        .map(|s| s.trim().parse().ok())
        .collect::<Option<_>>()?;
    let (a, cx, cy) = match v.as_slice() {
        [a] => (*a, 0.0, 0.0),
        [a, cx, cy] => (*a, *cx, *cy),
        _ => return None,
    };
    let (s, c) = a.to_radians().sin_cos();
    let corners = [(r.x0, r.y0), (r.x1, r.y0), (r.x0, r.y1), (r.x1, r.y1)];
    let moved: Vec<(f64, f64)> = corners
        .iter()
        .map(|&(x, y)| {
            let (dx, dy) = (x - cx, y - cy);
            (cx + dx * c - dy * s, cy + dx * s + dy * c)
        })
        .collect();
    Some(Rect {
        x0: moved.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        y0: moved.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
        x1: moved.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
        y1: moved.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
    })
}

/// The box of a shape (`circle`, `rect`, `polyline`, `polygon`, `line`), px.
pub fn shape_box(e: &Element) -> Option<Rect> {
    match e.tag.as_str() {
        "circle" => {
            let (cx, cy, r) = (e.num("cx")?, e.num("cy")?, e.num("r")?);
            Some(Rect {
                x0: cx - r,
                y0: cy - r,
                x1: cx + r,
                y1: cy + r,
            })
        }
        "rect" => {
            let (x, y) = (e.num("x")?, e.num("y")?);
            Some(Rect {
                x0: x,
                y0: y,
                x1: x + e.num("width")?,
                y1: y + e.num("height")?,
            })
        }
        "line" => Some(Rect {
            x0: e.num("x1")?.min(e.num("x2")?),
            y0: e.num("y1")?.min(e.num("y2")?),
            x1: e.num("x1")?.max(e.num("x2")?),
            y1: e.num("y1")?.max(e.num("y2")?),
        }),
        "polyline" | "polygon" => {
            let pts: Vec<(f64, f64)> = e
                .attr("points")?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            (!pts.is_empty()).then(|| Rect {
                x0: pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
                y0: pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
                x1: pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
                y1: pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
            })
        }
        _ => None,
    }
}

/// Whether `frame` covers the shape `e` (whose box is `b`): a polyline is judged by its segments,
/// sampled every pixel, since the box of a line across the plot overlaps every corner.
fn covers(frame: &Rect, e: &Element, b: &Rect) -> bool {
    if !frame.overlaps(b) {
        return false;
    }
    if e.tag != "polyline" {
        return true;
    }
    let pts: Vec<(f64, f64)> = e
        .attr("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect();
    let inside = |(x, y): (f64, f64)| {
        (frame.x0..=frame.x1).contains(&x) && (frame.y0..=frame.y1).contains(&y)
    };
    if pts.len() == 1 {
        return inside(pts[0]);
    }
    pts.windows(2).any(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let n = ((x1 - x0).hypot(y1 - y0).ceil() as usize).max(1);
        (0..=n).any(|k| {
            let t = k as f64 / n as f64;
            inside((x0 + t * (x1 - x0), y0 + t * (y1 - y0)))
        })
    })
}

fn texts<'a>(elements: &'a [Element], group: &'a str) -> impl Iterator<Item = &'a Element> {
    elements
        .iter()
        .filter(move |e| e.group == group && e.tag == "text")
}

fn overlapping_pairs(boxes: &[(String, Rect)], what: &str, out: &mut Vec<String>) {
    for (i, (a, ra)) in boxes.iter().enumerate() {
        for (b, rb) in &boxes[i + 1..] {
            if ra.overlaps(rb) {
                out.push(format!("{what} \"{a}\" and \"{b}\" overlap"));
            }
        }
    }
}

/// Everything wrong with the figure in `svg` that its text shows; empty if nothing is.
pub fn problems(svg: &str) -> Vec<String> {
    let elements = parse(svg);
    let mut out = Vec::new();
    let labelled = |group: &str| -> Vec<(String, Rect)> {
        texts(&elements, group)
            .filter_map(|e| Some((e.text.clone(), text_box(e)?)))
            .collect()
    };
    let x_labels = labelled("x-tick-labels");
    let y_labels = labelled("y-tick-labels");
    if x_labels.is_empty() {
        out.push("the x axis has no tick labels".into());
    }
    if y_labels.is_empty() {
        out.push("the y axis has no tick labels".into());
    }
    overlapping_pairs(&x_labels, "x tick labels", &mut out);
    overlapping_pairs(&y_labels, "y tick labels", &mut out);
    for (a, ra) in &x_labels {
        for (b, rb) in &y_labels {
            if ra.overlaps(rb) {
                out.push(format!(
                    "x tick label \"{a}\" and y tick label \"{b}\" overlap"
                ));
            }
        }
    }
    for (axis, group) in [("x", "x-axis-title"), ("y", "y-axis-title")] {
        if !texts(&elements, group).any(|e| !e.text.trim().is_empty()) {
            out.push(format!("the {axis} axis has no title"));
        }
    }
    let legend = elements
        .iter()
        .filter(|e| e.group == "legend" && e.tag == "rect")
        .find_map(shape_box);
    match legend {
        None => out.push("the figure has no legend frame".into()),
        Some(frame) => {
            for e in elements.iter().filter(|e| e.group == "data") {
                if let Some(b) = shape_box(e)
                    && covers(&frame, e, &b)
                {
                    out.push(format!(
                            "the legend frame ({:.0}, {:.0})-({:.0}, {:.0}) covers a data {} at ({:.0}, {:.0})-({:.0}, {:.0})",
                            frame.x0, frame.y0, frame.x1, frame.y1, e.tag, b.x0, b.y0, b.x1, b.y1
                        ));
                }
            }
        }
    }
    overlapping_pairs(&labelled("annotations"), "annotations", &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "<svg width=\"400\" height=\"300\" viewBox=\"0 0 400 300\" xmlns=\"http://www.w3.org/2000/svg\">\n";

    fn label(x: f64, text: &str) -> String {
        format!(
            "<text x=\"{x}\" y=\"250\" dy=\"0.76em\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"11.29\" opacity=\"1\" fill=\"#000000\">\n{text}\n</text>\n"
        )
    }

    fn figure(x_labels: &str, legend_rect: &str) -> String {
        format!(
            "{HEAD}<g class=\"x-tick-labels\">\n{x_labels}</g>\n<g class=\"y-tick-labels\">\n{}</g>\n\
             <g class=\"x-axis-title\">\n{}</g>\n<g class=\"y-axis-title\">\n<text x=\"15\" y=\"150\" dy=\"0.76em\" text-anchor=\"middle\" font-size=\"12\" transform=\"rotate(270, 15, 150)\">\nz score\n</text>\n</g>\n\
             <g class=\"data\">\n<circle cx=\"200\" cy=\"100\" r=\"5\" opacity=\"1\" fill=\"none\" stroke=\"#0072B2\" stroke-width=\"2\"/>\n</g>\n\
             <g class=\"legend\">\n{legend_rect}</g>\n</svg>\n",
            "<text x=\"60\" y=\"100\" dy=\"0.76em\" text-anchor=\"end\" font-size=\"11.29\">\n1\n</text>\n",
            label(200.0, "wall time (s)"),
        )
    }

    #[test]
    fn the_check_passes_a_clean_figure_and_flags_colliding_labels_and_a_covering_legend() {
        let clean = figure(
            &(label(100.0, "1 000 s") + &label(200.0, "2 000 s")),
            "<rect x=\"300\" y=\"20\" width=\"80\" height=\"40\" opacity=\"1\" fill=\"#FFFFFF\"/>\n",
        );
        assert_eq!(problems(&clean), Vec::<String>::new());
        // The old figure's labels: 7000.0 to 10000.0 at 40 px apart run into each other.
        let colliding = figure(
            &(label(100.0, "7000.0") + &label(130.0, "8000.0") + &label(160.0, "9000.0")),
            "<rect x=\"300\" y=\"20\" width=\"80\" height=\"40\"/>\n",
        );
        let p = problems(&colliding);
        assert!(
            p.iter()
                .any(|m| m.contains("\"7000.0\" and \"8000.0\" overlap")),
            "{p:?}"
        );
        let covering = figure(
            &label(100.0, "1 s"),
            "<rect x=\"150\" y=\"80\" width=\"100\" height=\"40\"/>\n",
        );
        let p = problems(&covering);
        assert!(
            p.iter().any(|m| m.contains("covers a data circle")),
            "{p:?}"
        );
        let untitled = clean.replace(&label(200.0, "wall time (s)"), "");
        assert!(problems(&untitled).contains(&"the x axis has no title".to_string()));
    }

    #[test]
    fn a_line_is_judged_by_its_segments_not_by_its_box() {
        let with_line = |points: &str| {
            figure(
                &label(100.0, "1 s"),
                "<rect x=\"300\" y=\"20\" width=\"80\" height=\"40\"/>\n",
            )
            .replace(
                "</g>\n<g class=\"legend\">",
                &format!(
                    "<polyline points=\"{points}\" fill=\"none\"/>\n</g>\n<g class=\"legend\">"
                ),
            )
        };
        // From the bottom left to the top right under the legend's corner: its box holds the
        // legend, the line itself passes below it.
        assert_eq!(problems(&with_line("100,200 400,70")), Vec::<String>::new());
        // Through the legend.
        let p = problems(&with_line("100,200 340,40"));
        assert!(
            p.iter().any(|m| m.contains("covers a data polyline")),
            "{p:?}"
        );
    }

    #[test]
    fn a_rotated_title_box_stands_upright() {
        let e = &parse(&figure("", ""))
            .into_iter()
            .find(|e| e.group == "y-axis-title")
            .unwrap();
        let b = text_box(e).unwrap();
        assert!(b.y1 - b.y0 > 2.0 * (b.x1 - b.x0), "{b:?}");
        let (cx, cy) = ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0);
        assert!((cx - 15.0).abs() < 8.0 && (cy - 150.0).abs() < 8.0, "{b:?}");
    }
}
