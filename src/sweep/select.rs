//! `--cases`: the part of a series a sweep runs now.
//!
//! A selection names cases (`10-C05`: that preset's points in every series of the plan), a
//! case within one series (`edl:15-C05`), or one point by its id (as `--dry-run` lists it,
//! `edl-15-C05-debye_length_nm=3-surface_charge_mC_per_m2=20`). It filters which runs are run, never the plan: the plan
//! written to `<out>/sweep.toml` stays the whole series, so every run a partial sweep stores has
//! the fingerprint a later full sweep on the same `--out` computes and reuses, and the tables,
//! figures and report made from the store list the points that did not run. A name that matches
//! no point of the plan is refused, so a typo never silently runs nothing.

use super::plan::{Plan, Point};
use crate::presets::InputError;

/// The cases a sweep runs now (every case without `--cases`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    /// `(series, case)`; a `None` series matches every series. Empty: everything.
    entries: Vec<(Option<String>, String)>,
}

impl Selection {
    /// Parses `--cases`, checking every entry against the plan's points.
    pub fn parse(cases: Option<&[String]>, plan: &Plan) -> Result<Self, InputError> {
        let mut entries = Vec::new();
        for raw in cases.unwrap_or_default() {
            let raw = raw.trim();
            if raw.is_empty() {
                continue;
            }
            let entry = match raw.split_once(':') {
                Some((series, case)) => (Some(series.to_string()), case.to_string()),
                None => (None, raw.to_string()),
            };
            let one = Self {
                entries: vec![entry.clone()],
            };
            if !plan.points.iter().any(|p| one.selects(p)) {
                let mut known: Vec<String> = plan.points.iter().map(case_of).collect();
                known.sort();
                known.dedup();
                return Err(InputError::new(
                    "--cases",
                    format!(
                        "'{raw}' matches no point of sweep {} (its cases: {}; write SERIES:CASE \
                         for one series, e.g. edl:{})",
                        plan.name,
                        known.join(", "),
                        known.first().map_or("06-C05", |s| s.as_str())
                    ),
                ));
            }
            entries.push(entry);
        }
        if cases.is_some() && entries.is_empty() {
            return Err(InputError::new(
                "--cases",
                "empty: give case names separated by commas, e.g. --cases 10-C05,edl:15-C05",
            ));
        }
        Ok(Self { entries })
    }

    /// Whether the sweep runs this point now.
    pub fn selects(&self, point: &Point) -> bool {
        self.entries.is_empty()
            || self.entries.iter().any(|(series, case)| {
                series.as_ref().is_none_or(|s| *s == point.series)
                    && (*case == case_of(point) || *case == point.id())
            })
    }

    /// Whether it selects everything.
    pub fn is_all(&self) -> bool {
        self.entries.is_empty()
    }
}

/// A point's case: the stem of its preset (`06-C05`, or a user preset file's stem).
pub fn case_of(point: &Point) -> String {
    std::path::Path::new(&point.preset).file_stem().map_or_else(
        || point.preset.clone(),
        |s| s.to_string_lossy().into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            name: "all".into(),
            duration_s: 1.0,
            paper_duration: true,
            seeds: vec![1],
            points: super::super::series::builtin("all").unwrap(),
        }
    }

    #[test]
    fn a_case_selects_its_points_in_every_series_and_series_case_in_one() {
        let plan = plan();
        let s = Selection::parse(Some(&["15-C05".into()]), &plan).unwrap();
        let mut series: Vec<&str> = plan
            .points
            .iter()
            .filter(|p| s.selects(p))
            .map(|p| p.series.as_str())
            .collect();
        series.dedup();
        assert_eq!(series, ["rst", "edl", "gap"]);
        let s = Selection::parse(Some(&["edl:15-C05".into(), "10-C05".into()]), &plan).unwrap();
        let picked: Vec<String> = plan
            .points
            .iter()
            .filter(|p| s.selects(p))
            .map(|p| format!("{}:{}", p.series, case_of(p)))
            .collect();
        assert!(picked.contains(&"rst:10-C05".to_string()), "{picked:?}");
        assert!(picked.iter().any(|p| p == "edl:15-C05"), "{picked:?}");
        assert!(
            !picked
                .iter()
                .any(|p| p == "gap:15-C05" || p == "rst:15-C05")
        );
        assert!(Selection::parse(None, &plan).unwrap().is_all());
        let id = "edl-15-C05-debye_length_nm=3-surface_charge_mC_per_m2=20";
        let s = Selection::parse(Some(&[id.into()]), &plan).unwrap();
        let picked: Vec<String> = plan
            .points
            .iter()
            .filter(|p| s.selects(p))
            .map(|p| p.id())
            .collect();
        assert_eq!(picked, [id]);
    }

    #[test]
    fn a_case_that_matches_nothing_is_refused_with_the_known_cases() {
        let plan = plan();
        let e = Selection::parse(Some(&["10-C5".into()]), &plan)
            .unwrap_err()
            .to_string();
        assert!(e.contains("10-C5") && e.contains("10-C05"), "{e}");
        let e = Selection::parse(Some(&["gap:41-C40".into()]), &plan)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gap:41-C40"), "{e}");
    }
}
