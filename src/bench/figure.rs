//! The work-precision figure: largest error (in standard errors of the difference from the
//! reference) against wall time,
//! log-log, one point per configuration and metric. PNG and SVG, DejaVu Sans from `assets/`.

use super::work_precision::{METRICS, Row};
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Draws `work_precision.png` and `work_precision.svg` into `dir`. The configuration named
/// `reference` (zero error by definition) is left out of the points and named in the caption.
pub fn draw(dir: &Path, preset: &str, reference: &str, rows: &[Row]) -> Result<(), String> {
    let rows: Vec<Row> = rows
        .iter()
        .filter(|r| r.name != reference)
        .cloned()
        .collect();
    let rows = rows.as_slice();
    // Registering twice is harmless: the same bytes are kept.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let png = dir.join("work_precision.png");
    let svg = dir.join("work_precision.svg");
    plot(
        BitMapBackend::new(&png, (1000, 650)).into_drawing_area(),
        preset,
        reference,
        rows,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    plot(
        SVGBackend::new(&svg, (1000, 650)).into_drawing_area(),
        preset,
        reference,
        rows,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(())
}

/// The smallest and largest wall time of `rows`, s: at least 1 ms, the largest at least twice the
/// smallest, and 1 to 10 s when no row has a positive finite one (only the reference was run).
fn wall_range(rows: &[Row]) -> (f64, f64) {
    let walls = || {
        rows.iter()
            .map(|r| r.wall_s)
            .filter(|w| w.is_finite() && *w > 0.0)
    };
    let low = walls().reduce(f64::min).unwrap_or(1.0).max(1e-3);
    let high = walls().reduce(f64::max).unwrap_or(10.0).max(low * 2.0);
    (low, high)
}

/// The values 1, 2 and 5 times a power of ten within `[low, high]` (`0 < low < high`).
fn one_two_five(low: f64, high: f64) -> Vec<f64> {
    let first = low.log10().floor() as i32;
    let last = high.log10().ceil() as i32;
    (first..=last)
        // Dividing by an exact power of ten rounds once: 0.005, not 0.005000000000000001.
        .flat_map(|e| {
            [1.0, 2.0, 5.0].map(|m| {
                if e < 0 {
                    m / 10f64.powi(-e)
                } else {
                    m * 10f64.powi(e)
                }
            })
        })
        .filter(|x| (low..=high).contains(x))
        .collect()
}

/// A tick's label: whole seconds from 1 s, the value as it prints below.
fn tick_label(x: f64) -> String {
    if x >= 1.0 {
        format!("{x:.0}")
    } else {
        format!("{x}")
    }
}

fn plot<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    preset: &str,
    reference: &str,
    rows: &[Row],
) -> Result<(), Box<dyn std::error::Error + 'static>>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let floor = 1e-2;
    let (wall_min, wall_max) = wall_range(rows);
    // From a tick below the points, so that one is labelled to their left.
    let x_low = one_two_five(wall_min / 20.0, wall_min / 1.5)
        .last()
        .copied()
        .unwrap_or(wall_min / 1.5);
    let x_high = wall_max * 4.0;
    let z_max = rows.iter().flat_map(|r| r.max_z).fold(2.0, f64::max) * 2.0;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            format!("work-precision, {preset}: largest error against {reference} vs wall time"),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x_low..x_high)
                .log_scale()
                .with_key_points(one_two_five(x_low, x_high)),
            (floor..z_max).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("wall time over all seeds (s)")
        .y_desc("max |mean - reference mean| / SE of the difference")
        .label_style(("sans-serif", 15))
        // At 1, 2 and 5 of every decade: the log axis's own labels are its decades only, and
        // the benchmark's points often lie within one decade (1,500-3,300 s on 24 Dec).
        .x_label_formatter(&|x| tick_label(*x))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            [(x_low, 2.0), (x_high, 2.0)],
            BLACK.mix(0.4),
        ))?
        .label("2 standard errors")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.4)));
    for (m, name) in METRICS.iter().enumerate() {
        let color = Palette99::pick(m).to_rgba();
        chart
            .draw_series(rows.iter().map(|r| {
                Circle::new(
                    (r.wall_s.max(wall_min), r.max_z[m].max(floor)),
                    5,
                    color.filled(),
                )
            }))?
            .label(*name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
    }
    for r in rows {
        let top = r.max_z.iter().copied().fold(floor, f64::max);
        chart.draw_series(std::iter::once(Text::new(
            r.name.clone(),
            (r.wall_s.max(wall_min), top * 1.25),
            ("sans-serif", 13),
        )))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    area.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_axis_has_ticks_at_one_two_and_five_of_each_decade_it_spans() {
        assert_eq!(
            one_two_five(1_000.0, 13_200.0),
            [1_000.0, 2_000.0, 5_000.0, 10_000.0]
        );
        assert_eq!(one_two_five(1.1, 4.0), [2.0]);
        assert_eq!(
            one_two_five(0.003, 0.3),
            [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
        );
        assert_eq!(tick_label(2_000.0), "2000");
        assert_eq!(tick_label(0.05), "0.05");
    }

    #[test]
    fn the_wall_range_is_finite_without_candidate_rows() {
        let row = |wall_s: f64| Row {
            name: "c".into(),
            threads: Some(1),
            wall_s,
            steps: 1,
            mean_dt_s: 1e-9,
            max_z: [0.0; 4],
            max_gap_diff_m: 0.0,
        };
        assert_eq!(wall_range(&[]), (1.0, 10.0));
        assert_eq!(wall_range(&[row(f64::NAN)]), (1.0, 10.0));
        assert_eq!(
            wall_range(&[row(1_516.4), row(1_551.8)]),
            (1_516.4, 3_032.8)
        );
        assert_eq!(wall_range(&[row(0.0), row(5.0)]), (5.0, 10.0));
    }
}
