//! The report's thermal bond-opening section (`docs/model.md` §14): why the paper's contact
//! metrics depend on the core size at a fixed RST.
//!
//! A chain bond pulled together by a load `F` has the energy `U(h) = F h` on the gap side and
//! `U(delta) = -F delta + (2/5) k delta^(5/2)` on the overlap side (Hertz, eq. 2, 70 GPa), so it is
//! a contact (overlap > 0, the paper's criterion) with the Boltzmann probability
//! `P(a) = Z_overlap / (Z_overlap + Z_gap)`, a function of the reduced load
//! `a = F delta_0 / kT` alone, `delta_0 = (kT / ((2/5) k))^(2/5)`
//! ([`crate::analysis::thermal_bond`]). The figure draws:
//!
//! - the curve `P(a)`;
//! - the faithful inertial path's measured overlapped fraction of a bonded pair (BAOAB at 70 GPa,
//!   two particles, head to tail along the field, load `F_ht`), the time average over
//!   [`PAIR_BATCHES`] batches of 100 momentum times with its standard error;
//! - for every RST point of the study with stored runs, the fraction of its aligned bonds that are
//!   contacts, `CN / CN_aligned` at the end of the run (mean and SE over seeds), at the load of
//!   an inner chain bond, `zeta(3) F_ht` (the pull of a bond in a long chain).
//!
//! The table beside it gives, per point, the singlet ratio and coordination number of the same
//! stored configurations counted as contacts (bond states drawn from the weight) and as aligned
//! chains (surface gap below `aligned_gap_max_dp`): the difference is what thermal opening does to
//! the paper's metrics.

use super::plan::Point;
use super::report::{Study, seconds};
use super::tables::{common_samples, mean_se, reached};
use crate::analysis::thermal_bond::ThermalBond;
use crate::model::{IntegratorKind, PairConstants, Parameters, Species};
use crate::plot::{Axis, Figure, Point as PlotPoint, Scale, Series, Unit};
use crate::presets;
use crate::simulation::Simulation;
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

/// Apery's constant zeta(3): an inner bond of a long head-to-tail chain feels `zeta(3) F_ht`.
pub const ZETA_3: f64 = 1.202_056_903_159_594;
/// Batches of the faithful pair measurement (each 100 momentum times).
pub const PAIR_BATCHES: usize = 40;
/// The pairs the faithful path measures: (case, d_p um, d_c um), loads from mostly closed to
/// mostly open.
pub const PAIRS: [(&str, f64, f64); 4] = [
    ("06-C05", 0.6, 0.5),
    ("08-C05", 0.8, 0.5),
    ("10-C05", 1.0, 0.5),
    ("12-C05", 1.2, 0.5),
];
/// File stem of the figure.
pub const STEM: &str = "thermal-bond-opening";

/// The load, reduced load and Boltzmann contact probability of a bond of `params`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondLoad {
    /// Load pulling the bond together, N.
    pub load_n: f64,
    /// `a = F delta_0 / kT`.
    pub reduced: f64,
    /// Boltzmann probability that the bond is overlapped.
    pub p_contact: f64,
    /// The thermal length kT/F, m.
    pub thermal_length_m: f64,
}

/// The bond of `params` under `factor` times its head-to-tail contact force.
pub fn bond_load(params: &Parameters, factor: f64) -> BondLoad {
    let s = Species::from_parameters(params);
    let c = PairConstants::new(params, &s);
    let load_n = factor * c.head_to_tail_contact_force_n();
    let kt = params.thermal_energy_j();
    let bond = ThermalBond::new(c.hertz_prefactor, kt);
    BondLoad {
        load_n,
        reduced: bond.reduced_load(load_n),
        p_contact: bond.overlap_probability(load_n),
        thermal_length_m: kt / load_n,
    }
}

/// A faithful-path measurement of a bonded pair.
#[derive(Clone, Copy, Debug)]
pub struct PairMeasurement {
    /// The pair's load and Boltzmann prediction.
    pub load: BondLoad,
    /// Measured overlapped fraction of the time.
    pub fraction: f64,
    /// Its standard error over the batches.
    pub se: f64,
}

/// Runs two particles of diameters `dp_um`/`dc_um` head to tail on the faithful path (Langevin
/// BAOAB, 70 GPa, every force of the model) and measures the fraction of the time they overlap,
/// sampled every 5 steps after 20 momentum times of settling.
pub fn measure_pair(dp_um: f64, dc_um: f64, seed: u64) -> Result<PairMeasurement, String> {
    let params = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        n_particles: 2,
        volume_fraction: 1e-5,
        dipole_far_every_steps: 1,
        integrator: IntegratorKind::Langevin,
        seed,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let load = bond_load(&params, 1.0);
    let start = [DVec3::new(20.0, 20.0, 20.0), DVec3::new(20.0, 20.0, 21.0)];
    let mut sim = Simulation::new(params, Some(&start)).map_err(|e| e.to_string())?;
    let d = c.contact_distance_m;
    let tau_steps = (s.momentum_time_s() / sim.dt_s()).ceil() as usize;
    for _ in 0..20 * tau_steps {
        sim.step().map_err(|e| e.to_string())?;
    }
    let mut fractions = Vec::with_capacity(PAIR_BATCHES);
    for _ in 0..PAIR_BATCHES {
        let (mut inside, mut samples) = (0usize, 0usize);
        for k in 0..100 * tau_steps {
            sim.step().map_err(|e| e.to_string())?;
            if k % 5 == 0 {
                let r = sim
                    .periodic_box()
                    .minimum_image(sim.state().position_m[1] - sim.state().position_m[0])
                    .length();
                inside += usize::from(r < d);
                samples += 1;
            }
        }
        fractions.push(inside as f64 / samples as f64);
    }
    let (fraction, se) = mean_se(&fractions);
    Ok(PairMeasurement { load, fraction, se })
}

/// One RST point of a study, with what its stored runs say about its bonds.
struct RstPoint<'a> {
    point: &'a Point,
    load: BondLoad,
    /// CN / aligned CN over seeds (mean, SE), if any seed has aligned bonds.
    closed: Option<(f64, f64)>,
    /// (contact, aligned) singlet ratio and CN, mean and SE over seeds.
    singlets: ((f64, f64), (f64, f64)),
    cn: ((f64, f64), (f64, f64)),
    seeds: usize,
    /// The sample time the values are taken at when a run budget stopped a seed short of the
    /// plan's duration.
    short_at_s: Option<f64>,
}

fn rst_points(study: &Study) -> Vec<RstPoint<'_>> {
    let mut out = Vec::new();
    let reached = reached(&study.plan, &study.runs, &study.results);
    for (k, point) in study.plan.points.iter().enumerate() {
        if point.series != "rst" {
            continue;
        }
        let Ok(preset) = presets::load(&point.preset) else {
            continue;
        };
        // At the last sample all the point's seeds reached (the end, unless a run budget
        // stopped one).
        let Some(samples) = common_samples(k, &study.runs, &study.results).filter(|&n| n > 0)
        else {
            continue;
        };
        let finals: Vec<_> = study
            .runs
            .iter()
            .zip(&study.results)
            .filter(|(r, _)| r.point == k)
            .filter_map(|(_, t)| t.as_ref().and_then(|t| t.metrics.get(samples - 1)))
            .collect();
        if finals.is_empty() {
            continue;
        }
        let short_at_s = reached[k].filter(|r| r.short).map(|r| r.time_s);
        let ratios: Vec<f64> = finals
            .iter()
            .filter(|m| m.aligned_coordination_number > 0.0)
            .map(|m| m.coordination_number / m.aligned_coordination_number)
            .collect();
        let ms = |f: &dyn Fn(&crate::analysis::Metrics) -> f64| {
            mean_se(&finals.iter().map(|m| f(m)).collect::<Vec<_>>())
        };
        out.push(RstPoint {
            point,
            load: bond_load(&preset.params, ZETA_3),
            closed: (!ratios.is_empty()).then(|| mean_se(&ratios)),
            singlets: (ms(&|m| m.singlet_ratio), ms(&|m| m.aligned_singlet_ratio)),
            cn: (
                ms(&|m| m.coordination_number),
                ms(&|m| m.aligned_coordination_number),
            ),
            seeds: finals.len(),
            short_at_s,
        });
    }
    out
}

/// The faithful pairs' measurements, by case (or why one failed).
pub type PairTable = Vec<(&'static str, Result<PairMeasurement, String>)>;

/// The faithful pairs, measured once per report (four short BAOAB runs): the figure and the
/// section both read this table.
pub fn pairs() -> PairTable {
    PAIRS
        .iter()
        .map(|&(case, dp, dc)| (case, measure_pair(dp, dc, 11)))
        .collect()
}

/// Draws the figure when the first study has an RST series; returns how many figures.
pub fn draw(dir: &Path, studies: &[Study], pairs: &PairTable) -> Result<usize, String> {
    let Some(study) = studies.first().filter(|s| has_rst(s)) else {
        return Ok(0);
    };
    let fig = figure(&rst_points(study), pairs);
    fig.save(&dir.join(STEM)).map_err(|e| e.to_string())?;
    Ok(1)
}

fn has_rst(study: &Study) -> bool {
    study.plan.points.iter().any(|p| p.series == "rst")
}

fn figure(points: &[RstPoint<'_>], pairs: &[(&str, Result<PairMeasurement, String>)]) -> Figure {
    let mut fig = Figure::new(
        "Thermal bond opening: probability that a loaded 70 GPa bond is a contact",
        Axis::new(
            "reduced bond load a = F delta_0 / kT",
            Unit::None,
            Scale::Log,
        ),
        Axis::new("probability of overlap > 0", Unit::None, Scale::Linear),
    );
    fig.caption.push(
        "line: Boltzmann weight of the Hertz well, P(a) = Z_overlap / (Z_overlap + 1/a); \
         black circles: faithful path (BAOAB, two particles, load F_ht), time average with SE; \
         markers per core size: the sweep's hard-sphere runs, CN / aligned CN at t_end over \
         seeds, at an inner chain bond's load zeta(3) F_ht"
            .into(),
    );
    let (lo, hi) = (1e-2_f64, 20.0_f64);
    let curve_bond = ThermalBond::new(1.0, 1.0);
    let unit = curve_bond.length_unit_m();
    fig.series.push(Series {
        name: "Boltzmann weight".into(),
        key: "aligned:hertz-well".into(),
        line: true,
        points: (0..=40)
            .map(|k| {
                let a = lo * (hi / lo).powf(k as f64 / 40.0);
                PlotPoint::new(a, curve_bond.overlap_probability(a / unit))
            })
            .collect(),
    });
    fig.series.push(Series {
        name: "faithful path, bonded pair".into(),
        key: "baoab".into(),
        line: false,
        points: pairs
            .iter()
            .filter_map(|(_, m)| m.as_ref().ok())
            .map(|m| PlotPoint {
                x: m.load.reduced,
                y: m.fraction,
                y_se: Some(m.se),
            })
            .collect(),
    });
    for core in ["C05", "C10", "C20", "C40"] {
        let mut pts: Vec<PlotPoint> = points
            .iter()
            .filter(|p| p.point.curve == core)
            .filter_map(|p| {
                p.closed.map(|(m, se)| PlotPoint {
                    x: p.load.reduced,
                    y: m,
                    y_se: se.is_finite().then_some(se),
                })
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        pts.sort_by(|a, b| a.x.total_cmp(&b.x));
        fig.series.push(Series {
            name: format!("{core}: sweep runs, CN / aligned CN"),
            key: core.into(),
            line: false,
            points: pts,
        });
    }
    fig
}

/// The report's section.
pub fn section(out: &mut String, studies: &[Study], pairs: &PairTable, dir: &Path, to: &Path) {
    let Some(study) = studies.first().filter(|s| has_rst(s)) else {
        return;
    };
    let points = rst_points(study);
    let _ = writeln!(
        out,
        "## Thermal bond opening: why the contact metrics depend on the core size\n\n\
         With the shell's 70 GPa modulus a chain bond's Hertz overlap under its magnetic pull F \
         is picometres, comparable to its thermal length kT/F, so a bond that never leaves its \
         chain has a positive gap part of the time and is then *not a contact* by the paper's \
         criterion (overlap > 0). Its contact probability is the Boltzmann weight of the overlap \
         side of its well, a function of the reduced load a = F delta_0 / kT alone \
         (`docs/model.md` §14). At a fixed RST a smaller core pulls with a smaller F, so its \
         bonds are open more of the time: the paper's metrics see fewer contacts for small cores \
         even where the chains are the same.\n\n\
         The faithful inertial path (BAOAB, 70 GPa, no statistical model of the bond) measures \
         this directly on a bonded pair (load F_ht):\n\n\
         | pair | F (N) | kT/F (pm) | a | Boltzmann P(contact) | measured, faithful path |\n\
         |---|---|---|---|---|---|"
    );
    for (case, m) in pairs {
        match m {
            Ok(m) => {
                let _ = writeln!(
                    out,
                    "| {case} | {:.2e} | {:.1} | {:.3} | {:.3} | {:.3} ± {:.3} |",
                    m.load.load_n,
                    m.load.thermal_length_m * 1e12,
                    m.load.reduced,
                    m.load.p_contact,
                    m.fraction,
                    m.se
                );
            }
            Err(e) => {
                let _ = writeln!(out, "| {case} | | | | | failed: {e} |");
            }
        }
    }
    let _ = writeln!(
        out,
        "\nThe consequence for the paper's metrics, on the stored end configurations of the RST \
         series: each run's bonds counted as contacts (overlap > 0, bond states drawn from the \
         weight at their loads) and as aligned chains (surface gap below 0.05 d_p, within 30° \
         of the field, open or closed). An inner chain bond carries zeta(3) F_ht.\n\n\
         | point | RST | a of a chain bond | P(contact) | CN / aligned CN (runs) | singlets, \
         contact | singlets, aligned | CN, contact | CN, aligned | seeds |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    );
    let f = |(m, se): (f64, f64), d: usize| {
        if se.is_finite() {
            format!("{m:.d$} ± {se:.d$}")
        } else {
            format!("{m:.d$}")
        }
    };
    for p in &points {
        let _ = writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.3} | {} | {} | {} | {} | {} | {} |",
            match p.short_at_s {
                Some(t) => format!("{} (at t = {} s, short)", p.point.preset, seconds(t)),
                None => p.point.preset.clone(),
            },
            p.point.x,
            p.load.reduced,
            p.load.p_contact,
            p.closed.map_or("no aligned bonds".into(), |c| f(c, 3)),
            f(p.singlets.0, 3),
            f(p.singlets.1, 3),
            f(p.cn.0, 2),
            f(p.cn.1, 2),
            p.seeds
        );
    }
    if points.is_empty() {
        let _ = writeln!(
            out,
            "| no RST point has stored runs yet | | | | | | | | | |"
        );
    }
    let rel = to
        .parent()
        .and_then(|p| dir.strip_prefix(p).ok())
        .unwrap_or(dir);
    let _ = writeln!(out, "\n![{STEM}]({}/{STEM}.png)\n", rel.display());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_bond_of_a_thin_shell_is_mostly_closed_and_of_a_thick_one_mostly_open() {
        let thin = bond_load(&presets::load("06-C05").unwrap().params, ZETA_3);
        let thick = bond_load(&presets::load("20-C05").unwrap().params, ZETA_3);
        // docs/model.md §14: 0.92 and 0.01 for a chain bond.
        assert!((thin.p_contact - 0.92).abs() < 0.02, "{thin:?}");
        assert!(thick.p_contact < 0.03, "{thick:?}");
        assert!(thin.reduced > thick.reduced);
    }
}
