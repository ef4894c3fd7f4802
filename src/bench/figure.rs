//! The work-precision figure, drawn with the shared plotting module ([`crate::plot`]).
//!
//! Each configuration other than the reference is a column of four markers at its cost (wall
//! time over all seeds, log axis), one per metric at its error: the worst z over the
//! checkpoints, `z = |mean - reference mean| / SE of the difference`, on a linear axis from 0
//! (a z of 0, an exact match, is a point at 0, not below a log axis's floor). The band
//! `z <= 2` is shaded. The reference is a dashed vertical line at its own cost, labelled with
//! its name. Beside each configuration's markers: its name and the permutation p of its worst z
//! (when known). The legend says what every configuration is, and the caption names the preset,
//! the seeds, the duration, the checkpoints and the reference.

use super::report_table::{METRICS, Row};
use crate::plot::{Annotation, Axis, Band, Figure, Point, Reference, Scale, Series, Unit};
use std::path::Path;

/// What the figure's caption says about the benchmark.
#[derive(Clone, Debug)]
pub struct Caption<'a> {
    /// Preset name.
    pub preset: &'a str,
    /// `--set` changes applied to it.
    pub sets: &'a [String],
    /// The seeds each configuration ran on.
    pub seeds: &'a [u64],
    /// Simulated time per run, s.
    pub duration_s: f64,
    /// Checkpoints per run.
    pub checkpoints: usize,
    /// The configuration the others are compared with.
    pub reference: &'a str,
    /// The table the figure is redrawn from, when not from the runs.
    pub table: Option<&'a Path>,
}

/// Names of the metrics as the legend writes them, in [`METRICS`] order.
pub const METRIC_NAMES: [&str; 4] = [
    "singlet ratio",
    "coordination number",
    "largest fragment ratio",
    "minimum surface gap",
];

/// `1-16`, or the seeds listed when they are not consecutive.
fn seed_text(seeds: &[u64]) -> String {
    match seeds {
        [] => "no seeds".into(),
        [one] => format!("seed {one}"),
        [first, .., last] if seeds.windows(2).all(|w| w[1] == w[0] + 1) => {
            format!("{} seeds ({first}-{last})", seeds.len())
        }
        _ => format!(
            "seeds {}",
            seeds
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The figure of `rows` (the reference's row among them or not); `describe` says what a
/// configuration is, by name (empty: nothing to say).
pub fn figure(rows: &[Row], caption: &Caption, describe: &dyn Fn(&str) -> String) -> Figure {
    let mut fig = Figure::new(
        format!(
            "Work-precision, {}: each configuration's cost against its error",
            caption.preset
        ),
        Axis::new("wall time over all seeds", Unit::Si("s"), Scale::Log),
        Axis::new("worst z over the checkpoints", Unit::None, Scale::Linear),
    );
    let sets = if caption.sets.is_empty() {
        String::new()
    } else {
        format!(" with --set {}", caption.sets.join(", --set "))
    };
    fig.caption.push(format!(
        "preset {}{sets}; {}, {} per run, {} checkpoints; reference: {}",
        caption.preset,
        seed_text(caption.seeds),
        crate::plot::ticks::format_value(caption.duration_s, Unit::Si("s")),
        caption.checkpoints,
        caption.reference,
    ));
    fig.caption.push(
        "z = |mean - reference mean| / SE of the difference, per metric; the reference's own z \
         are 0 by definition"
            .into(),
    );
    let candidates: Vec<&Row> = rows
        .iter()
        .filter(|r| r.name != caption.reference)
        .collect();
    let has_p = candidates.iter().any(|r| r.permutation_p.is_some());
    fig.caption.push(if has_p {
        "p: how often the reference's and the configuration's runs, relabelled at random, give a \
         worst z as large (small p: a real difference)"
            .into()
    } else {
        match caption.table {
            Some(t) => format!(
                "redrawn from {}, which does not record the permutation p",
                t.file_name()
                    .map_or(t.display().to_string(), |f| f.to_string_lossy().into())
            ),
            None => "no permutation p (fewer than 2 runs a side)".into(),
        }
    });
    for (m, key) in METRICS.iter().enumerate() {
        fig.series.push(Series {
            name: METRIC_NAMES[m].into(),
            key: (*key).into(),
            line: false,
            points: candidates
                .iter()
                .map(|r| Point::new(r.wall_s, r.max_z[m]))
                .collect(),
        });
    }
    fig.bands.push(Band {
        low: 0.0,
        high: 2.0,
        label: "within 2 standard errors of the reference".into(),
    });
    let z_max = candidates
        .iter()
        .flat_map(|r| r.max_z)
        .filter(|z| z.is_finite())
        .fold(2.5f64, f64::max);
    // Room above the highest marker for the labels beside it.
    fig.y.range = Some(crate::plot::ticks::nice_range(
        0.0,
        z_max * 1.3,
        Scale::Linear,
    ));
    if let Some(r) = rows.iter().find(|r| r.name == caption.reference) {
        fig.references.push(Reference::Vertical {
            x: r.wall_s,
            label: format!("reference: {}", r.name),
        });
    }
    for r in &candidates {
        let top = r
            .max_z
            .iter()
            .copied()
            .filter(|z| z.is_finite())
            .fold(0.0, f64::max);
        fig.annotations.push(Annotation {
            x: r.wall_s,
            y: top,
            text: match r.permutation_p {
                Some(p) => format!("{}: p = {}", r.name, format_p(p)),
                None => r.name.clone(),
            },
        });
    }
    for r in rows {
        let what = describe(&r.name);
        let role = if r.name == caption.reference && r.name != "reference" {
            " (reference)"
        } else {
            ""
        };
        fig.notes.push(if what.is_empty() {
            format!("{}{role}", r.name)
        } else {
            format!("{}{role}: {what}", r.name)
        });
    }
    fig
}

/// p to two significant figures: `0.34`, `0.001`.
fn format_p(p: f64) -> String {
    if p >= 0.01 {
        format!("{p:.2}")
    } else {
        format!("{p:.3}")
    }
}

/// Draws `<stem>.png` and `<stem>.svg`.
pub fn draw(
    stem: &Path,
    rows: &[Row],
    caption: &Caption,
    describe: &dyn Fn(&str) -> String,
) -> Result<(), String> {
    figure(rows, caption, describe)
        .save(stem)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_caption_names_the_seeds_as_a_range_or_a_list() {
        assert_eq!(seed_text(&[1, 2, 3, 4]), "4 seeds (1-4)");
        assert_eq!(seed_text(&[17]), "seed 17");
        assert_eq!(seed_text(&[1, 3]), "seeds 1, 3");
        assert_eq!(format_p(0.3367), "0.34");
        assert_eq!(format_p(0.000999), "0.001");
    }
}
