//! Colours and markers, one per metric or case, the same in every figure.
//!
//! The palette is Okabe and Ito's (2008), distinguishable with the common colour-vision
//! deficiencies; its yellow, too pale on white, is last. A key the table below does not list
//! (a custom case) gets a colour from a hash of its name, so it too keeps its colour from
//! figure to figure. Markers differ by key as well, so a figure still reads in grey.

use plotters::style::RGBColor;

/// Okabe-Ito colours, in the order keys without a fixed colour draw from.
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xD5, 0x5E, 0x00), // vermillion
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0xF0, 0xE4, 0x42), // yellow
];

/// A marker's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// Open circle.
    Circle,
    /// Open square.
    Square,
    /// Open triangle, apex up.
    Triangle,
    /// Open diamond.
    Diamond,
    /// Filled circle.
    Dot,
    /// Open circle larger than the others, drawn around a point's own marker to single it out.
    Ring,
}

/// The open markers a key without a fixed one is given: the filled dot stays the aligned-chain
/// metrics' own, as the figures' captions say ("open markers: contacts; dots: aligned").
const OPEN_MARKERS: [Marker; 4] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
];

/// Keys with a fixed palette index: the paper's metrics (contact and aligned-chain versions
/// of a metric share a colour and differ in marker), then the paper's EDL cases and core sizes.
const FIXED: &[(&str, usize)] = &[
    ("singlet_ratio", 0),
    ("coordination_number", 1),
    ("largest_fragment_ratio", 2),
    ("min_surface_gap_m", 3),
    ("aligned_singlet_ratio", 0),
    ("aligned_coordination_number", 1),
    ("aligned_largest_fragment_ratio", 2),
    ("mean_chain_size", 4),
    ("06-C05", 0),
    ("41-C40", 1),
    ("48-C40", 2),
    ("15-C05", 3),
    ("120-C40", 4),
    ("C05", 0),
    ("C10", 1),
    ("C20", 2),
    ("C40", 3),
    (SHORT_KEY, 6),
];

fn hash(key: &str) -> usize {
    // FNV-1a: stable across runs and builds, unlike the standard library's hasher.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in key.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h as usize
}

/// Prefix of a key for the aligned-chain version of a case's curve (`aligned:06-C05`): the case's
/// colour, with the aligned-chain marker.
pub const ALIGNED_PREFIX: &str = "aligned:";

/// Key of the overlay that marks points short of their plan's duration (a sweep's partial
/// runs): a black ring around the point's own marker.
pub const SHORT_KEY: &str = "short-of-duration";

/// The colour of `key` in every figure.
pub fn colour(key: &str) -> RGBColor {
    let key = key.strip_prefix(ALIGNED_PREFIX).unwrap_or(key);
    let index = FIXED
        .iter()
        .find(|(k, _)| *k == key)
        .map_or_else(|| hash(key) % (OKABE_ITO.len() - 1), |(_, i)| *i);
    OKABE_ITO[index]
}

/// The marker of `key` in every figure: aligned-chain metrics are squares where their contact
/// versions are circles, the four metrics of the work-precision figure four shapes.
pub fn marker(key: &str) -> Marker {
    match key {
        "singlet_ratio" => Marker::Circle,
        "coordination_number" => Marker::Square,
        "largest_fragment_ratio" => Marker::Triangle,
        "min_surface_gap_m" => Marker::Diamond,
        SHORT_KEY => Marker::Ring,
        k if k.starts_with("aligned_") || k.starts_with(ALIGNED_PREFIX) => Marker::Dot,
        k => OPEN_MARKERS[hash(k) % OPEN_MARKERS.len()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_metrics_have_distinct_fixed_colours_and_unknown_keys_a_stable_one() {
        let metrics = [
            "singlet_ratio",
            "coordination_number",
            "largest_fragment_ratio",
            "min_surface_gap_m",
        ];
        for (i, a) in metrics.iter().enumerate() {
            for b in &metrics[i + 1..] {
                assert_ne!(colour(a), colour(b), "{a} {b}");
                assert_ne!(marker(a), marker(b), "{a} {b}");
            }
        }
        assert_eq!(
            colour("coordination_number"),
            colour("aligned_coordination_number")
        );
        assert_ne!(
            marker("coordination_number"),
            marker("aligned_coordination_number")
        );
        assert_eq!(colour("my-case"), colour("my-case"));
        assert_eq!(colour("aligned:120-C40"), colour("120-C40"));
        assert_eq!(marker("aligned:120-C40"), Marker::Dot);
        // A curve's contact key is never drawn as the aligned metrics' dot, whatever its hash.
        for case in [
            "06-C05", "15-C05", "41-C40", "48-C40", "120-C40", "C05", "C10", "C20", "C40",
        ] {
            for k in 0..50 {
                let key = format!("{case}-{k}");
                assert_ne!(marker(&key), Marker::Dot, "{key}");
            }
        }
        // Yellow is kept for nothing by default: it is too pale for a marker on white.
        assert_ne!(colour("my-case"), OKABE_ITO[7]);
    }
}
