//! A sweep's figures, laid out like the paper's: each metric against RST with one curve per core
//! size (Figs 2-4), against the surface charge density on a log axis with one curve per case
//! (Figs 5-7), the minimum surface gap against the charge (Fig. 8), and each metric against the
//! chosen axis of a user sweep. Every point is the mean over seeds with its standard error as an
//! error bar; the contact metric (overlap > 0, the paper's) and the aligned-chain metric (bonds
//! within the alignment criteria, open or closed) of a curve share its colour on the same axes,
//! so the thermally open bonds show as the gap between the two. A point whose stored seeds did
//! not all reach the plan's duration (a run budget stopped one) is drawn at the time they all
//! reached ([`super::tables`]) and ringed in black, legend entry "short of 1 s"
//! (the plan's duration). Drawn with [`crate::plot`].

use super::plan::{Plan, Run};
use super::tables::{PointValue, point_values};
use crate::bench::ensemble::Trajectory;
use crate::plot::{Axis, Figure, Point, Scale, Series, Unit, palette};
use std::path::Path;

/// Draws every figure of the plan into `out` (PNG and SVG); returns how many.
pub fn draw_all(
    out: &Path,
    plan: &Plan,
    runs: &[Run],
    results: &[Option<Trajectory>],
) -> Result<usize, String> {
    let values = point_values(plan, runs, results);
    let mut series: Vec<&str> = plan.points.iter().map(|p| p.series.as_str()).collect();
    series.dedup();
    let mut drawn = 0;
    for s in series {
        for (stem, fig) in figures_of(plan, &values, s) {
            fig.save(&out.join(stem)).map_err(|e| e.to_string())?;
            drawn += 1;
        }
    }
    Ok(drawn)
}

/// How a series is laid out: figure numbers, x axis, and the metrics drawn.
struct Layout {
    numbers: &'static [&'static str],
    x_axis: Axis,
    metrics: Vec<(&'static str, &'static str, &'static str)>,
}

fn layout(plan: &Plan, series: &str) -> Layout {
    let charge = || Axis::new("surface charge density", Unit::Fixed("mC/m^2"), Scale::Log);
    match series {
        "rst" => Layout {
            numbers: &["2", "3", "4"],
            x_axis: Axis::new(
                "relative shell thickness (d_p - d_c) / d_p",
                Unit::None,
                Scale::Linear,
            ),
            metrics: CONTACT_METRICS.to_vec(),
        },
        "edl" => Layout {
            numbers: &["5", "6", "7"],
            x_axis: charge(),
            metrics: CONTACT_METRICS.to_vec(),
        },
        "gap" => Layout {
            numbers: &["8"],
            x_axis: charge(),
            metrics: vec![(
                "min_surface_gap_m",
                "",
                "minimum surface distance (nm), mean over the last 80 % of the run",
            )],
        },
        _ => Layout {
            numbers: &[],
            x_axis: Axis::new(
                plan.points
                    .iter()
                    .find(|p| p.series == series)
                    .map_or("x".into(), |p| p.x_name.clone()),
                Unit::None,
                Scale::Linear,
            ),
            metrics: CONTACT_METRICS.to_vec(),
        },
    }
}

fn figures_of(plan: &Plan, values: &[PointValue], series: &str) -> Vec<(String, Figure)> {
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
            let gap = *contact == "min_surface_gap_m";
            let number = layout.numbers.get(k).copied();
            let title = match number {
                Some(n) => format!("Fig. {n}: {label}"),
                None => format!("{label} against {}", layout.x_axis.title),
            };
            let y_axis = if gap {
                Axis::new("minimum surface distance", Unit::Si("m"), Scale::Linear)
            } else {
                Axis::new(*label, Unit::None, Scale::Linear)
            };
            let mut fig = Figure::new(title, layout.x_axis.clone(), y_axis);
            fig.caption.push(format!(
                "sweep {}: mean over {} seeds at t = {:e} s{}",
                plan.name,
                plan.seeds.len(),
                plan.duration_s,
                if gap {
                    ", each run's gap averaged over the last 80 % of the time it reached"
                } else {
                    ""
                }
            ));
            let short: Vec<&PointValue> = values
                .iter()
                .filter(|v| v.metric == *contact || (!aligned.is_empty() && v.metric == *aligned))
                .filter(|v| plan.points[v.point].series == series)
                .filter(|v| v.short)
                .collect();
            let shortfall = short_label(plan.duration_s);
            let in_series: Vec<usize> = (0..plan.points.len())
                .filter(|&k| plan.points[k].series == series)
                .collect();
            let not_run = in_series
                .iter()
                .filter(|&&k| !values.iter().any(|v| v.point == k && v.metric == *contact))
                .count();
            if not_run > 0 {
                fig.caption.push(format!(
                    "{not_run} of {} points not run yet (listed with their estimated cost in the \
                     report)",
                    in_series.len()
                ));
            }
            if !aligned.is_empty() {
                fig.caption.push(
                    "open markers: contacts (overlap > 0, the paper's metric); dots: aligned \
                     chains (bonds along the field, open or closed)"
                        .into(),
                );
            }
            for curve in &curves {
                for (metric, is_aligned) in [(*contact, false), (*aligned, true)] {
                    if metric.is_empty() {
                        continue;
                    }
                    let mut points: Vec<Point> = values
                        .iter()
                        .filter(|v| v.metric == metric)
                        .filter(|v| {
                            let p = &plan.points[v.point];
                            p.series == series && &p.curve == curve
                        })
                        .map(|v| Point {
                            x: plan.points[v.point].x,
                            y: v.mean,
                            y_se: v.se.is_finite().then_some(v.se),
                        })
                        .collect();
                    points.sort_by(|a, b| a.x.total_cmp(&b.x));
                    let base = if curve.is_empty() {
                        series
                    } else {
                        curve.as_str()
                    };
                    let name = match (is_aligned, aligned.is_empty()) {
                        (true, _) => format!("{base}, aligned chains"),
                        (false, true) => base.to_string(),
                        (false, false) => format!("{base}, contacts"),
                    };
                    let key = if is_aligned {
                        format!("{}{base}", palette::ALIGNED_PREFIX)
                    } else {
                        base.to_string()
                    };
                    fig.series.push(Series {
                        name,
                        key,
                        line: true,
                        points,
                    });
                }
            }
            if !short.is_empty() {
                let n = short
                    .iter()
                    .map(|v| v.point)
                    .collect::<std::collections::BTreeSet<_>>();
                fig.caption.push(format!(
                    "{} {shortfall} (ringed): a run budget stopped their runs; drawn at the time \
                     all their seeds reached",
                    if n.len() == 1 {
                        "1 point".to_string()
                    } else {
                        format!("{} points", n.len())
                    }
                ));
                fig.series.push(Series {
                    name: shortfall.clone(),
                    key: palette::SHORT_KEY.to_string(),
                    line: false,
                    points: short
                        .iter()
                        .map(|v| Point::new(plan.points[v.point].x, v.mean))
                        .collect(),
                });
            }
            let stem = match number {
                Some(n) => format!("fig{n}-{contact}"),
                None => format!("{series}-{contact}"),
            };
            (stem, fig)
        })
        .collect()
}

/// The legend entry of the points short of the plan's duration: "short of 1 s".
pub fn short_label(duration_s: f64) -> String {
    format!(
        "short of {} s",
        crate::plot::ticks::format_number(duration_s)
    )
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
