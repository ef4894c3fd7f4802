//! The benchmark's table: one [`Row`] per configuration, printed ([`table`]) and kept as a CSV
//! ([`write_csv`], [`read_csv`]) from which the figure can be redrawn without the runs.
//!
//! CSV columns: `config`, `wall_s` (over all seeds), `steps`, `mean_dt_s`, `max_z_<metric>`
//! for each of [`METRICS`], `max_gap_diff_m`, `threads`, `permutation_p` (empty for the
//! reference and with fewer than 2 runs a side), and `max_z_<metric>` for each of
//! [`ALIGNED_METRICS`]. Columns are read by name, so a table written before `threads`,
//! `permutation_p` or the aligned-chain columns existed reads with them missing.
//!
//! The printed table marks the aligned-chain columns `_al` and says under it that the
//! permutation p takes the contact metrics and the gap only.

use std::fmt::Write as _;
use std::path::Path;

/// Per-configuration result.
#[derive(Clone, Debug)]
pub struct Row {
    /// Configuration name.
    pub name: String,
    /// Threads of each of its runs (the benchmark runs as many runs at a time as it has cores);
    /// None for a row read from a CSV written before the column.
    pub threads: Option<usize>,
    /// Total wall time over the seeds, s.
    pub wall_s: f64,
    /// Total steps over the seeds.
    pub steps: u64,
    /// Mean step, s.
    pub mean_dt_s: f64,
    /// Largest z over checkpoints, per contact metric (singlet, CN, fragment, gap).
    pub max_z: [f64; 4],
    /// Largest z over checkpoints, per aligned-chain metric (singlet, CN, fragment); None for a
    /// row read from a CSV written before the columns.
    pub max_z_aligned: Option<[f64; 3]>,
    /// Largest |difference of means| of the minimum surface gap over checkpoints, m.
    pub max_gap_diff_m: f64,
    /// Permutation p of the worst z against the reference; None for the reference itself and
    /// for a table written before the column.
    pub permutation_p: Option<f64>,
}

/// Names of the compared metrics, in [`Row::max_z`] order.
pub const METRICS: [&str; 4] = [
    "singlet_ratio",
    "coordination_number",
    "largest_fragment_ratio",
    "min_surface_gap_m",
];

/// Names of the aligned-chain metrics, in [`Row::max_z_aligned`] order.
pub const ALIGNED_METRICS: [&str; 3] = [
    "aligned_singlet_ratio",
    "aligned_coordination_number",
    "aligned_largest_fragment_ratio",
];

/// The line under the printed table that says what its columns are.
pub const TABLE_LEGEND: &str = "z_single, z_cn, z_frag: the paper's contact metrics (overlap > 0); \
     z_*_al: the same of the aligned-chain graph; the permutation p takes the contact metrics and \
     z_gap only\n";

/// The table as printed: one line per configuration, columns aligned.
pub fn table(rows: &[Row]) -> String {
    // Wide enough for the longest name (`default-half-drift-half-step` is 28 characters).
    let width = rows.iter().map(|r| r.name.len()).fold(20, usize::max);
    let mut out = format!(
        "{:<width$} {:>7} {:>10} {:>12} {:>11} {:>8} {:>8} {:>8} {:>8} {:>12} {:>11} {:>8} {:>10}\n",
        "config",
        "threads",
        "wall_s",
        "steps",
        "mean_dt_s",
        "z_single",
        "z_cn",
        "z_frag",
        "z_gap",
        "gap_diff_nm",
        "z_single_al",
        "z_cn_al",
        "z_frag_al"
    );
    for r in rows {
        let aligned = |k: usize| {
            r.max_z_aligned
                .map_or_else(|| "-".to_string(), |z| format!("{:.2}", z[k]))
        };
        let _ = writeln!(
            out,
            "{:<width$} {:>7} {:>10.2} {:>12} {:>11.3e} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>12.4} {:>11} {:>8} {:>10}",
            r.name,
            r.threads.map_or_else(|| "-".to_string(), |t| t.to_string()),
            r.wall_s,
            r.steps,
            r.mean_dt_s,
            r.max_z[0],
            r.max_z[1],
            r.max_z[2],
            r.max_z[3],
            r.max_gap_diff_m * 1e9,
            aligned(0),
            aligned(1),
            aligned(2)
        );
    }
    out.push_str(TABLE_LEGEND);
    out
}

/// Writes the table as CSV.
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    let mut header = vec![
        "config".to_string(),
        "wall_s".into(),
        "steps".into(),
        "mean_dt_s".into(),
    ];
    header.extend(METRICS.iter().map(|m| format!("max_z_{m}")));
    header.extend([
        "max_gap_diff_m".into(),
        "threads".into(),
        "permutation_p".into(),
    ]);
    header.extend(ALIGNED_METRICS.iter().map(|m| format!("max_z_{m}")));
    w.write_record(&header).map_err(|e| err(&e))?;
    for r in rows {
        let mut rec = vec![
            r.name.clone(),
            format!("{}", r.wall_s),
            r.steps.to_string(),
            format!("{:e}", r.mean_dt_s),
        ];
        rec.extend(r.max_z.iter().map(|z| format!("{z}")));
        rec.push(format!("{:e}", r.max_gap_diff_m));
        rec.push(r.threads.map_or_else(String::new, |t| t.to_string()));
        rec.push(r.permutation_p.map_or_else(String::new, |p| format!("{p}")));
        match r.max_z_aligned {
            Some(z) => rec.extend(z.iter().map(|z| format!("{z}"))),
            None => rec.extend(ALIGNED_METRICS.map(|_| String::new())),
        }
        w.write_record(&rec).map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}

/// Reads a table written by [`write_csv`] (or by an earlier version, without its last columns).
pub fn read_csv(path: &Path) -> Result<Vec<Row>, String> {
    let bad = |m: String| format!("{}: {m}", path.display());
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let column = |name: &str| header.iter().position(|h| h == name);
    let required = |name: &str| column(name).ok_or_else(|| bad(format!("no column {name}")));
    let name_col = required("config")?;
    let wall = required("wall_s")?;
    let steps = required("steps")?;
    let dt = required("mean_dt_s")?;
    let z: Vec<usize> = METRICS
        .iter()
        .map(|m| required(&format!("max_z_{m}")))
        .collect::<Result<_, _>>()?;
    let gap = required("max_gap_diff_m")?;
    let threads = column("threads");
    let p = column("permutation_p");
    let aligned: Option<Vec<usize>> = ALIGNED_METRICS
        .iter()
        .map(|m| column(&format!("max_z_{m}")))
        .collect();
    let mut rows = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let r = record.map_err(|e| bad(e.to_string()))?;
        let num = |k: usize| {
            r.get(k).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| {
                bad(format!(
                    "row {}: column {} is not a number",
                    line + 1,
                    header[k]
                ))
            })
        };
        let optional = |k: Option<usize>| k.and_then(|k| r.get(k)).and_then(|v| v.parse().ok());
        let max_z_aligned = aligned.as_ref().and_then(|cols| {
            let z: Option<Vec<f64>> = cols.iter().map(|&k| optional(Some(k))).collect();
            z.map(|z| [z[0], z[1], z[2]])
        });
        rows.push(Row {
            name: r.get(name_col).unwrap_or_default().to_string(),
            threads: optional(threads).map(|t: f64| t as usize),
            wall_s: num(wall)?,
            steps: num(steps)? as u64,
            mean_dt_s: num(dt)?,
            max_z: [num(z[0])?, num(z[1])?, num(z[2])?, num(z[3])?],
            max_z_aligned,
            max_gap_diff_m: num(gap)?,
            permutation_p: optional(p),
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_columns_line_up_under_a_long_configuration_name() {
        let row = |name: &str| Row {
            name: name.to_string(),
            threads: Some(1),
            wall_s: 12.5,
            steps: 1_000,
            mean_dt_s: 1e-9,
            max_z: [0.5; 4],
            max_z_aligned: Some([0.25; 3]),
            max_gap_diff_m: 1e-12,
            permutation_p: None,
        };
        let old = Row {
            max_z_aligned: None,
            ..row("old")
        };
        let text = table(&[row("a"), row("default-half-drift-half-step"), old]);
        let text = text
            .strip_suffix(TABLE_LEGEND)
            .expect("the legend under the table");
        let lengths: Vec<usize> = text.lines().map(str::len).collect();
        assert_eq!(lengths.len(), 4, "{text}");
        assert!(lengths.iter().all(|&l| l == lengths[0]), "{text}");
        // Every column starts where the header's does.
        let header_threads = text.lines().next().unwrap().find(" threads").unwrap();
        assert!(
            text.lines().all(|l| l.as_bytes()[header_threads] == b' '),
            "{text}"
        );
    }

    #[test]
    fn a_table_reads_back_as_written_and_an_old_one_without_its_last_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let rows = vec![
            Row {
                name: "reference".into(),
                threads: Some(1),
                wall_s: 3_230.8,
                steps: 16_278_391,
                mean_dt_s: 9.8e-7,
                max_z: [0.0; 4],
                max_z_aligned: Some([0.0; 3]),
                max_gap_diff_m: 0.0,
                permutation_p: None,
            },
            Row {
                name: "default".into(),
                threads: Some(1),
                wall_s: 1_516.4,
                steps: 10_749_809,
                mean_dt_s: 1.5e-6,
                max_z: [2.43, 1.36, 1.42, 0.91],
                max_z_aligned: Some([0.5, 3.25, 1.0]),
                max_gap_diff_m: 1.3e-12,
                permutation_p: Some(0.34),
            },
        ];
        write_csv(&path, &rows).unwrap();
        let back = read_csv(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1].permutation_p, Some(0.34));
        assert_eq!(back[0].permutation_p, None);
        assert_eq!(back[1].max_z, rows[1].max_z);
        assert_eq!(back[1].max_z_aligned, rows[1].max_z_aligned);
        std::fs::write(
            &path,
            "config,wall_s,steps,mean_dt_s,max_z_singlet_ratio,max_z_coordination_number,max_z_largest_fragment_ratio,max_z_min_surface_gap_m,max_gap_diff_m\n\
             default,1516.38,10749809,1.48e-6,2.43,1.35,1.42,0.91,1.28e-12\n",
        )
        .unwrap();
        let old = read_csv(&path).unwrap();
        assert_eq!((old[0].threads, old[0].permutation_p), (None, None));
        assert_eq!(old[0].max_z_aligned, None);
        assert_eq!(old[0].max_z[0], 2.43);
    }
}
