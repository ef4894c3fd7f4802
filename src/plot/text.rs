//! Text extents from the advance widths of DejaVu Sans, the font every figure is drawn in.
//!
//! Layout and the figure check measure text the same way: the sum of the glyphs' advances and
//! kerning in em, scaled by the font size. plotters draws a bitmap glyph at the scale whose
//! ascent-to-descent height is its size (an em of `size / 1.164` for DejaVu Sans) and writes an
//! SVG `font-size` of `size / 1.24`; [`drawn_width_px`] takes the larger of the two, so what
//! layout keeps apart stays apart in both files.

use ab_glyph::{Font, FontRef};
use std::sync::OnceLock;

/// The font's bytes, registered with plotters as `sans-serif`.
pub static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the shipped font parses"))
}

fn units_per_em() -> f64 {
    f64::from(font().units_per_em().unwrap_or(2048.0))
}

/// Width of `text` in em: advances plus kerning over the font's units per em.
pub fn width_em(text: &str) -> f64 {
    let f = font();
    let mut units = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            units += f.kern_unscaled(p, id);
        }
        units += f.h_advance_unscaled(id);
        prev = Some(id);
    }
    f64::from(units) / units_per_em()
}

/// Ascent above the baseline, em.
pub fn ascent_em() -> f64 {
    f64::from(font().ascent_unscaled()) / units_per_em()
}

/// Descent below the baseline (positive), em.
pub fn descent_em() -> f64 {
    -f64::from(font().descent_unscaled()) / units_per_em()
}

/// Ascent plus descent, em (1.164 for DejaVu Sans).
pub fn height_em() -> f64 {
    ascent_em() + descent_em()
}

/// Width, px, of `text` drawn by plotters at font size `size` (its bitmap width, the wider of
/// the bitmap's and the SVG's).
pub fn drawn_width_px(text: &str, size: f64) -> f64 {
    width_em(text) * size / height_em()
}

/// Height, px, that layout reserves for a line of text at font size `size`.
pub fn drawn_height_px(size: f64) -> f64 {
    size
}

/// Splits `text` at spaces into lines no wider than `width_px` at font size `size` (a word
/// wider than that keeps a line of its own).
pub fn wrap(text: &str, size: f64, width_px: f64) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && drawn_width_px(&candidate, size) > width_px {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_follow_the_glyphs_and_wrapping_keeps_lines_within_the_width() {
        assert!((height_em() - 1.164).abs() < 0.01, "{}", height_em());
        // Digits are tabular in DejaVu Sans: 0.636 em each.
        assert!((width_em("0000") - 4.0 * width_em("0")).abs() < 1e-9);
        assert!(width_em("W") > width_em("i"));
        let lines = wrap("one two three four five six seven", 20.0, 120.0);
        assert!(lines.len() > 1, "{lines:?}");
        assert!(
            lines.iter().all(|l| drawn_width_px(l, 20.0) <= 120.0),
            "{lines:?}"
        );
        assert_eq!(lines.join(" "), "one two three four five six seven");
    }
}
