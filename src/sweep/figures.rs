//! A sweep's figures, laid out like the paper's: each metric against RST with one curve per core
//! size (Figs 2-4), against the surface charge density on a log axis with one curve per case
//! (Figs 5-7), the minimum surface gap against the charge (Fig. 8), and each metric against the
//! first axis of a user sweep. Every point is the mean over seeds with its standard error as an
//! error bar; the contact metric (overlap > 0, the paper's) is drawn solid and the aligned-chain
//! metric (bonds within the alignment criteria, open or closed) dashed on the same axes, so the
//! thermally open bonds show as the gap between the two.

use super::plan::{Plan, Run};
use super::tables::{PointValue, point_values};
use crate::bench::ensemble::Trajectory;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Okabe-Ito, a palette colour-blind readers tell apart; a curve keeps its colour in every figure.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// One figure's content.
struct Figure {
    file_stem: String,
    title: String,
    x_label: String,
    y_label: String,
    log_x: bool,
    /// (curve label, colour, dashed, points (x, mean, se)).
    curves: Vec<(String, RGBColor, bool, Vec<(f64, f64, f64)>)>,
}

/// Draws every figure of the plan into `out` (PNG and SVG); returns how many.
pub fn draw_all(
    out: &Path,
    plan: &Plan,
    runs: &[Run],
    results: &[Option<Trajectory>],
) -> Result<usize, String> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let values = point_values(plan, runs, results);
    let mut series: Vec<&str> = plan.points.iter().map(|p| p.series.as_str()).collect();
    series.dedup();
    let mut drawn = 0;
    for s in series {
        for fig in figures_of(plan, &values, s) {
            draw(out, &fig)?;
            drawn += 1;
        }
    }
    Ok(drawn)
}

/// How a series is laid out: figure numbers, x axis, and the metrics drawn.
struct Layout {
    numbers: &'static [&'static str],
    x_label: String,
    log_x: bool,
    metrics: Vec<(&'static str, &'static str, &'static str)>,
}

fn layout(plan: &Plan, series: &str) -> Layout {
    let charge = "surface charge density (mC/m^2)".to_string();
    match series {
        "rst" => Layout {
            numbers: &["2", "3", "4"],
            x_label: "relative shell thickness (d_p - d_c) / d_p".into(),
            log_x: false,
            metrics: CONTACT_METRICS.to_vec(),
        },
        "edl" => Layout {
            numbers: &["5", "6", "7"],
            x_label: charge,
            log_x: true,
            metrics: CONTACT_METRICS.to_vec(),
        },
        "gap" => Layout {
            numbers: &["8"],
            x_label: charge,
            log_x: true,
            metrics: vec![(
                "min_surface_gap_m",
                "",
                "minimum surface distance (nm), mean over the last 80 % of the run",
            )],
        },
        _ => Layout {
            numbers: &[],
            x_label: plan
                .points
                .iter()
                .find(|p| p.series == series)
                .map_or("x".into(), |p| p.x_name.clone()),
            log_x: false,
            metrics: CONTACT_METRICS.to_vec(),
        },
    }
}

fn figures_of(plan: &Plan, values: &[PointValue], series: &str) -> Vec<Figure> {
    let layout = layout(plan, series);
    let mut curves: Vec<String> = plan
        .points
        .iter()
        .filter(|p| p.series == series)
        .map(|p| p.curve.clone())
        .collect();
    curves.dedup();
    layout
        .metrics
        .iter()
        .enumerate()
        .map(|(k, (contact, aligned, label))| {
            let scale = if *contact == "min_surface_gap_m" {
                1e9
            } else {
                1.0
            };
            let mut lines = Vec::new();
            for (c, curve) in curves.iter().enumerate() {
                let colour = PALETTE[c % PALETTE.len()];
                for (metric, dashed) in [(*contact, false), (*aligned, true)] {
                    if metric.is_empty() {
                        continue;
                    }
                    let mut pts: Vec<(f64, f64, f64)> = values
                        .iter()
                        .filter(|v| v.metric == metric)
                        .filter(|v| {
                            let p = &plan.points[v.point];
                            p.series == series && &p.curve == curve
                        })
                        .map(|v| (plan.points[v.point].x, v.mean * scale, v.se * scale))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let what = if dashed {
                        "aligned chains"
                    } else if aligned.is_empty() {
                        ""
                    } else {
                        "contacts"
                    };
                    let name = match (curve.is_empty(), what.is_empty()) {
                        (true, _) => what.to_string(),
                        (false, true) => curve.clone(),
                        (false, false) => format!("{curve}, {what}"),
                    };
                    lines.push((name, colour, dashed, pts));
                }
            }
            let number = layout.numbers.get(k).copied();
            Figure {
                file_stem: match number {
                    Some(n) => format!("fig{n}-{contact}"),
                    None => format!("{series}-{contact}"),
                },
                title: match number {
                    Some(n) => format!(
                        "Fig. {n}: {label} ({} seeds, {:e} s)",
                        plan.seeds.len(),
                        plan.duration_s
                    ),
                    None => format!("{label} ({series}, {} seeds)", plan.seeds.len()),
                },
                x_label: layout.x_label.clone(),
                y_label: label.to_string(),
                log_x: layout.log_x,
                curves: lines,
            }
        })
        .collect()
}

/// The paper's three contact metrics with their aligned-chain twins and axis titles.
const CONTACT_METRICS: [(&str, &str, &str); 3] = [
    ("singlet_ratio", "aligned_singlet_ratio", "singlet ratio"),
    (
        "coordination_number",
        "aligned_coordination_number",
        "coordination number",
    ),
    (
        "largest_fragment_ratio",
        "aligned_largest_fragment_ratio",
        "largest fragment ratio",
    ),
];

fn draw(out: &Path, fig: &Figure) -> Result<(), String> {
    let png = out.join(format!("{}.png", fig.file_stem));
    let svg = out.join(format!("{}.svg", fig.file_stem));
    plot(
        BitMapBackend::new(&png, (900, 600)).into_drawing_area(),
        fig,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    plot(SVGBackend::new(&svg, (900, 600)).into_drawing_area(), fig)
        .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(())
}

fn plot<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    fig: &Figure,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let all: Vec<&(f64, f64, f64)> = fig.curves.iter().flat_map(|c| &c.3).collect();
    let finite = |v: f64| v.is_finite();
    let xs: Vec<f64> = all.iter().map(|p| p.0).filter(|x| finite(*x)).collect();
    let lows: Vec<f64> = all
        .iter()
        .map(|p| p.1 - if p.2.is_finite() { p.2 } else { 0.0 })
        .filter(|y| finite(*y))
        .collect();
    let highs: Vec<f64> = all
        .iter()
        .map(|p| p.1 + if p.2.is_finite() { p.2 } else { 0.0 })
        .filter(|y| finite(*y))
        .collect();
    let (mut x0, mut x1) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if !(x0.is_finite() && x1.is_finite()) {
        (x0, x1) = (0.1, 1.0);
    }
    let (mut y0, mut y1) = (
        lows.iter().copied().fold(f64::INFINITY, f64::min).min(0.0),
        highs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    if !(y0.is_finite() && y1.is_finite()) || y1 <= y0 {
        (y0, y1) = (0.0, 1.0);
    }
    let pad_y = (y1 - y0) * 0.08;
    let (body, legend) = area.split_horizontally(660);
    let mut builder = ChartBuilder::on(&body);
    builder
        .caption(&fig.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64);
    if fig.log_x {
        let (lo, hi) = (x0 / 1.5, x1 * 1.5);
        let mut chart = builder.build_cartesian_2d((lo..hi).log_scale(), y0..y1 + pad_y)?;
        chart
            .configure_mesh()
            .x_desc(&fig.x_label)
            .y_desc(&fig.y_label)
            .x_label_formatter(&|x| short_number(*x))
            .y_label_formatter(&|y| short_number(*y))
            .label_style(("sans-serif", 13))
            .draw()?;
        draw_curves(&mut chart, fig)?;
    } else {
        let pad_x = ((x1 - x0) * 0.05).max(1e-3);
        let mut chart = builder.build_cartesian_2d(x0 - pad_x..x1 + pad_x, y0..y1 + pad_y)?;
        chart
            .configure_mesh()
            .x_desc(&fig.x_label)
            .y_desc(&fig.y_label)
            .x_label_formatter(&|x| short_number(*x))
            .y_label_formatter(&|y| short_number(*y))
            .label_style(("sans-serif", 13))
            .draw()?;
        draw_curves(&mut chart, fig)?;
    }
    // The legend beside the plot, never over the data.
    for (k, (name, colour, dashed, _)) in fig.curves.iter().enumerate() {
        let y = 60 + 22 * k as i32;
        let style = ShapeStyle::from(colour).stroke_width(2);
        if *dashed {
            for s in 0..3 {
                legend.draw(&PathElement::new(
                    vec![(8 + s * 9, y), (13 + s * 9, y)],
                    style,
                ))?;
            }
        } else {
            legend.draw(&PathElement::new(vec![(8, y), (32, y)], style))?;
        }
        legend.draw(&Text::new(name.clone(), (40, y - 7), ("sans-serif", 13)))?;
    }
    area.present()?;
    Ok(())
}

fn draw_curves<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<DB, Cartesian2d<X, plotters::coord::types::RangedCoordf64>>,
    fig: &Figure,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    for (_, colour, dashed, pts) in &fig.curves {
        let style = ShapeStyle::from(colour).stroke_width(2);
        let line: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.0, p.1))
            .filter(|p| p.1.is_finite())
            .collect();
        if *dashed {
            chart.draw_series(DashedLineSeries::new(line.clone(), 6, 4, style))?;
        } else {
            chart.draw_series(LineSeries::new(line.clone(), style))?;
        }
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, style.filled())))?;
        // Error bars: one standard error above and below the mean.
        chart.draw_series(
            pts.iter()
                .filter(|p| p.1.is_finite() && p.2.is_finite() && p.2 > 0.0)
                .map(|p| PathElement::new(vec![(p.0, p.1 - p.2), (p.0, p.1 + p.2)], style)),
        )?;
    }
    Ok(())
}

/// A tick number without a trailing `.0`: `0.1`, `2`, `15`, `1e-5`.
pub fn short_number(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{x:.0e}");
    }
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_numbers_carry_no_trailing_zeros() {
        assert_eq!(short_number(2.0), "2");
        assert_eq!(short_number(0.1), "0.1");
        assert_eq!(short_number(0.25), "0.25");
        assert_eq!(short_number(15.0), "15");
        assert_eq!(short_number(1e-5), "1e-5");
        assert_eq!(short_number(0.0), "0");
    }
}
