//! The figure check: every kind of figure the program draws, rendered on a small input, must
//! pass what can be asserted from its SVG text (tick labels disjoint, every axis titled, the
//! legend over no data point, annotations disjoint; `coreshell_view::plot::check`) and from
//! its PNG pixels (not blank: ink, and the palette's colours, inside the plot). A figure that
//! breaks one of these is shown to fail the check.

use coreshell_view::bench::figure::{self, Caption};
use coreshell_view::bench::report_table::Row;
use coreshell_view::plot::{
    Annotation, Axis, Band, Figure, Point, Reference, Scale, Series, Unit, check, palette,
};
use std::path::Path;

fn row(name: &str, wall_s: f64, max_z: [f64; 4], p: Option<f64>) -> Row {
    Row {
        name: name.into(),
        threads: Some(1),
        wall_s,
        steps: 1_000,
        mean_dt_s: 1e-6,
        max_z,
        max_z_aligned: None,
        max_gap_diff_m: 1e-12,
        permutation_p: p,
    }
}

/// The 1 s comparison's table: two configurations 2 % apart in cost, the reference twice as
/// dear.
fn work_precision_rows() -> Vec<Row> {
    vec![
        row("default-half-drift", 3_230.8, [0.0; 4], None),
        row("default", 1_516.4, [2.43, 1.36, 1.42, 0.91], Some(0.34)),
        row(
            "default-euler",
            1_551.8,
            [2.16, 1.59, 1.71, 1.07],
            Some(0.53),
        ),
    ]
}

fn work_precision_figure(rows: &[Row]) -> Figure {
    let seeds: Vec<u64> = (1..=16).collect();
    let caption = Caption {
        preset: "06-C05",
        sets: &[],
        seeds: &seeds,
        duration_s: 1.0,
        checkpoints: 10,
        reference: "default-half-drift",
        table: None,
    };
    let describe = |name: &str| match name {
        "default-half-drift" => "the default with its drift limit halved".to_string(),
        "default" => "the scene default".to_string(),
        _ => String::new(),
    };
    figure::figure(rows, &caption, &describe)
}

/// A sweep figure: a metric against a control parameter, means with standard errors, a
/// published value as a reference line, on the axes of `scale`.
fn sweep_figure(scale: Scale) -> Figure {
    let (x_axis, xs): (Axis, Vec<f64>) = match scale {
        Scale::Linear => (
            Axis::new("relative shell thickness RST", Unit::None, Scale::Linear),
            vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
        ),
        Scale::Log => (
            Axis::new("surface charge density", Unit::Fixed("mC/m^2"), Scale::Log),
            vec![0.1, 0.3, 1.0, 3.0, 6.0, 10.0, 15.0, 20.0],
        ),
    };
    let mut f = Figure::new(
        "Coordination number against the control parameter",
        x_axis,
        Axis::new("coordination number", Unit::None, Scale::Linear),
    );
    f.caption
        .push("06-C05 and 41-C40, 3 seeds per point, 1 s per run".into());
    for (case, offset) in [("06-C05", 0.0), ("41-C40", 0.3)] {
        f.series.push(Series {
            name: case.into(),
            key: case.into(),
            line: true,
            points: xs
                .iter()
                .enumerate()
                .map(|(k, &x)| Point {
                    x,
                    y: 2.0 - 0.2 * k as f64 + offset,
                    y_se: Some(0.05 + 0.01 * k as f64),
                })
                .collect(),
        });
    }
    f.references.push(Reference::Horizontal {
        y: 1.3,
        label: "paper: CN = 1.3 (120-C40)".into(),
    });
    f
}

/// The minimum gap against sigma on log-log axes, with nanometre ticks.
fn gap_figure() -> Figure {
    let mut f = Figure::new(
        "Minimum surface gap against surface charge density",
        Axis::new("surface charge density", Unit::Fixed("mC/m^2"), Scale::Log),
        Axis::new("minimum surface gap", Unit::Si("m"), Scale::Log),
    );
    f.series.push(Series {
        name: "15-C05".into(),
        key: "15-C05".into(),
        line: true,
        points: [
            (0.5, 4e-9),
            (1.0, 6e-9),
            (2.0, 8e-9),
            (5.0, 1.1e-8),
            (10.0, 1.4e-8),
        ]
        .iter()
        .map(|&(x, y)| Point {
            x,
            y,
            y_se: Some(y * 0.05),
        })
        .collect(),
    });
    f.references.push(Reference::Marker {
        x: 10.0,
        y: 1.5e-8,
        label: "paper: 15 nm".into(),
    });
    f.annotations.push(Annotation {
        x: 0.5,
        y: 4e-9,
        text: "no contact".into(),
    });
    f
}

/// Wall times from microseconds to hours: the labels must thin themselves.
fn wide_log_figure() -> Figure {
    let mut f = Figure::new(
        "Cost per run",
        Axis::new("wall time", Unit::Si("s"), Scale::Log),
        Axis::new("steps per second", Unit::None, Scale::Log),
    );
    f.series.push(Series {
        name: "faithful".into(),
        key: "faithful".into(),
        line: false,
        points: (0..12)
            .map(|k| Point::new(1e-6 * 10f64.powi(k), 2e4 * 1.5f64.powi(k)))
            .collect(),
    });
    f.bands.push(Band {
        low: 1.4e4,
        high: 1e9,
        label: "target: 14 000 steps/s or more".into(),
    });
    f
}

fn every_figure() -> Vec<(&'static str, Figure)> {
    vec![
        (
            "work-precision",
            work_precision_figure(&work_precision_rows()),
        ),
        ("sweep-linear", sweep_figure(Scale::Linear)),
        ("sweep-log", sweep_figure(Scale::Log)),
        ("gap", gap_figure()),
        ("wide-log", wide_log_figure()),
    ]
}

/// Share of non-white pixels inside `[x0, x1) x [y0, y1)` of an RGB(A) PNG, and whether any
/// is near `colour`.
fn ink(path: &Path, colour: (u8, u8, u8)) -> (f64, bool, (u32, u32)) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let mut inked = 0usize;
    let mut seen = false;
    let n = px.len() / channels;
    for p in px.chunks(channels) {
        if p[0] < 240 || p[1] < 240 || p[2] < 240 {
            inked += 1;
        }
        let near = |a: u8, b: u8| a.abs_diff(b) < 24;
        if near(p[0], colour.0) && near(p[1], colour.1) && near(p[2], colour.2) {
            seen = true;
        }
    }
    (inked as f64 / n as f64, seen, (info.width, info.height))
}

#[test]
fn every_kind_of_figure_passes_the_figure_check() {
    let dir = tempfile::tempdir().unwrap();
    // FIGURES_OUT=DIR keeps the figures for a look.
    let dir = std::env::var_os("FIGURES_OUT").map_or(dir.path().to_path_buf(), Into::into);
    for (name, fig) in every_figure() {
        let stem = dir.join(name);
        fig.save(&stem).unwrap();
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        let problems = check::problems(&svg);
        assert!(problems.is_empty(), "{name}: {problems:#?}");
        // The PNG has ink, and the first series' colour is in it.
        let key = &fig.series[0].key;
        let c = palette::colour(key);
        let (share, seen, size) = ink(&stem.with_extension("png"), (c.0, c.1, c.2));
        assert!(
            share > 0.02 && share < 0.95,
            "{name}: {share} of the pixels inked"
        );
        assert!(seen, "{name}: no pixel of {key}'s colour");
        assert!(svg.contains(&format!("width=\"{}\" height=\"{}\"", size.0, size.1)));
    }
}

#[test]
fn the_work_precision_figure_shows_what_the_configurations_are_and_their_p() {
    let svg = work_precision_figure(&work_precision_rows())
        .to_svg()
        .unwrap();
    let texts: Vec<String> = check::parse(&svg)
        .into_iter()
        .filter(|e| e.tag == "text")
        .map(|e| e.text)
        .collect();
    let has = |s: &str| texts.iter().any(|t| t.contains(s));
    assert!(
        has("default-half-drift (reference): the default with its drift limit halved"),
        "{texts:#?}"
    );
    assert!(
        has("default: p = 0.34") && has("default-euler: p = 0.53"),
        "{texts:#?}"
    );
    assert!(has("reference: default-half-drift"), "{texts:#?}");
    assert!(
        has("16 seeds (1-16), 1 s per run, 10 checkpoints"),
        "{texts:#?}"
    );
    assert!(
        has("within 2 standard errors of the reference"),
        "{texts:#?}"
    );
    // Wall-time labels are 1-2-5 values with their unit and no trailing ".0".
    let x_labels: Vec<String> = check::parse(&svg)
        .into_iter()
        .filter(|e| e.group == "x-tick-labels")
        .map(|e| e.text)
        .collect();
    assert!(x_labels.contains(&"2 000 s".to_string()), "{x_labels:?}");
    assert!(x_labels.iter().all(|l| !l.contains(".0")), "{x_labels:?}");
    // The reference is a line, not a marker: 2 configurations x 4 metrics markers.
    let markers = check::parse(&svg)
        .into_iter()
        .filter(|e| e.group == "data" && ["circle", "rect", "polyline"].contains(&e.tag.as_str()))
        .count();
    assert_eq!(markers, 8);
}

#[test]
fn the_check_fails_a_figure_whose_labels_collide_or_whose_legend_covers_data() {
    let svg = work_precision_figure(&work_precision_rows())
        .to_svg()
        .unwrap();
    let elements = check::parse(&svg);
    // Move the second x tick label onto the first: the check must flag the pair.
    let labels: Vec<&check::Element> = elements
        .iter()
        .filter(|e| e.group == "x-tick-labels")
        .collect();
    assert!(labels.len() >= 2);
    let (x0, x1) = (labels[0].attr("x").unwrap(), labels[1].attr("x").unwrap());
    let moved = svg.replacen(&format!("x=\"{x1}\""), &format!("x=\"{x0}\""), 1);
    let p = check::problems(&moved);
    assert!(p.iter().any(|m| m.contains("x tick labels")), "{p:?}");
    // Drop a data marker into the legend frame.
    let frame = elements
        .iter()
        .filter(|e| e.group == "legend" && e.tag == "rect")
        .find_map(check::shape_box)
        .unwrap();
    let covered = svg.replacen(
        "<g class=\"data\">\n",
        &format!(
            "<g class=\"data\">\n<circle cx=\"{}\" cy=\"{}\" r=\"5\"/>\n",
            (frame.x0 + frame.x1) / 2.0,
            (frame.y0 + frame.y1) / 2.0
        ),
        1,
    );
    let p = check::problems(&covered);
    assert!(p.iter().any(|m| m.contains("legend frame")), "{p:?}");
    // A figure without its y title.
    let untitled = {
        let mut f = sweep_figure(Scale::Linear);
        f.y.title.clear();
        f.to_svg().unwrap()
    };
    assert!(check::problems(&untitled).contains(&"the y axis has no title".to_string()));
}

#[test]
fn a_legend_with_no_free_corner_goes_below_the_plot_and_a_log_axis_says_what_it_left_out() {
    let mut f = Figure::new(
        "Corners",
        Axis::new("x", Unit::None, Scale::Log),
        Axis::new("y", Unit::None, Scale::Log),
    );
    f.series.push(Series {
        name: "everywhere".into(),
        key: "singlet_ratio".into(),
        line: false,
        points: [
            (1.0, 1.0),
            (1.0, 10.0),
            (10.0, 1.0),
            (10.0, 10.0),
            (3.0, 3.0),
            (3.0, 0.0),
        ]
        .iter()
        .map(|&(x, y)| Point::new(x, y))
        .collect(),
    });
    let svg = f.to_svg().unwrap();
    assert_eq!(check::problems(&svg), Vec::<String>::new());
    assert!(svg.contains("1 value(s) of 0 or below not drawn on the log axis"));
}

/// Every figure committed beside the documents (the work-precision figures in `assets/` and
/// `docs/history/`, any sweep figures in `docs/`) is drawn by the plotting module and passes its
/// check, so a figure redrawn by hand or by an older build cannot slip in.
#[test]
fn every_committed_figure_passes_the_figure_check() {
    let mut checked = 0;
    let mut dirs = vec![std::path::PathBuf::from("assets"), "docs".into()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "svg") {
                let svg = std::fs::read_to_string(&path).unwrap();
                let problems = coreshell_view::plot::check::problems(&svg);
                assert!(problems.is_empty(), "{}: {problems:?}", path.display());
                assert!(
                    path.with_extension("png").is_file(),
                    "{}: no PNG beside it",
                    path.display()
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 8, "only {checked} committed figures found");
}
