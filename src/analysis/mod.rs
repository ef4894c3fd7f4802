//! Read-only observables of a configuration: the paper's contact metrics and chain structure.
//!
//! * contact: overlap `2R - r > 0` (the paper's definition; touching exactly is not a contact);
//! * singlet ratio: particles with no contact / N;
//! * coordination number: 2 x contacts / N;
//! * largest fragment ratio: particles in the largest connected component of the contact graph
//!   (minimum image, so a chain across the periodic boundary is one fragment) / N;
//! * minimum surface distance: smallest `r - 2R` over all pairs, m;
//! * chains: contact clusters of two or more particles (count, mean size, a label per particle);
//! * aligned chains (the paper's future work): the same graph with a bond wherever the surface
//!   gap is below a threshold and the bond is within an angle of the field, touching or not.
//!
//! Dynamics with hard-sphere contacts pass their bonds with sampled Hertz separations
//! ([`analyse_with_bonds`], [`thermal_bond`]): a bond is a contact when its sampled separation is
//! an overlap, the minimum surface distance includes the sampled separations, and other pairs
//! are never closer than touching. The implicit pair law passes its well pairs with gaps drawn
//! from their Boltzmann weight ([`thermal_well`]); its other pairs keep their geometric gap.
//!
//! Nothing here mutates the state; the analysis runs only on its sampling cadence.

pub mod clusters;
pub mod thermal_bond;
pub mod thermal_well;

use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::neighbours::{NeighbourList, brute_force_pairs, pair_key};
use clusters::Clusters;
use glam::DVec3;

/// Criteria of the analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisCriteria {
    /// Particle radius R, m.
    pub radius_m: f64,
    /// Largest surface gap of an aligned bond, m.
    pub aligned_gap_max_m: f64,
    /// Smallest |cos| of the angle between an aligned bond and the field (+z).
    pub aligned_cos_min: f64,
}

impl AnalysisCriteria {
    /// Neighbour-list cut-off the analysis needs, m.
    pub fn required_cutoff_m(&self) -> f64 {
        2.0 * self.radius_m + self.aligned_gap_max_m
    }
}

/// The scalar observables.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    /// Number of contacts (pairs with overlap > 0).
    pub n_contacts: usize,
    /// Particles with no contact / N.
    pub singlet_ratio: f64,
    /// 2 x contacts / N.
    pub coordination_number: f64,
    /// Largest contact cluster / N.
    pub largest_fragment_ratio: f64,
    /// Smallest surface gap over all pairs, m (negative: the largest overlap).
    pub min_surface_gap_m: f64,
    /// Contact clusters of two or more particles.
    pub n_chains: usize,
    /// Mean size of those clusters (0 when there are none).
    pub mean_chain_size: f64,
    /// Singlet ratio of the aligned-bond graph.
    pub aligned_singlet_ratio: f64,
    /// Coordination number of the aligned-bond graph.
    pub aligned_coordination_number: f64,
    /// Largest fragment ratio of the aligned-bond graph.
    pub aligned_largest_fragment_ratio: f64,
    /// Aligned chains of two or more particles.
    pub aligned_n_chains: usize,
}

/// Metrics plus the per-particle contact-cluster and aligned-cluster labels (None for singlets;
/// otherwise the smallest particle index of the cluster).
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The scalar observables.
    pub metrics: Metrics,
    /// Contact-cluster label per particle.
    pub cluster_of: Vec<Option<u32>>,
    /// Aligned-cluster label per particle (None for particles without an aligned bond; labelled
    /// like `cluster_of`).
    pub aligned_cluster_of: Vec<Option<u32>>,
}

/// Analyses a configuration using the pairs of a valid neighbour list whose cut-off is at least
/// [`AnalysisCriteria::required_cutoff_m`].
pub fn analyse(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    nlist: &NeighbourList,
    criteria: &AnalysisCriteria,
) -> Analysis {
    analyse_listed(position_m, bx, nlist, criteria, None)
}

/// Signed surface separations of hard-sphere bonds (gap > 0, minus the overlap < 0), m, keyed by
/// [`pair_key`].
pub type BondSeparations = std::collections::HashMap<u64, f64>;

/// How [`analyse_with_bonds`] reads the pairs it has no sampled separation for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unlisted {
    /// Hard spheres: touching at most (what overlap the projection leaves is solver round-off).
    TouchingAtMost,
    /// Their geometric gap (the implicit pair law, whose Hertz overlaps are real).
    Geometric,
}

/// [`analyse`] for dynamics that damp the pairs' thermal motion: the listed bonds take their
/// separation from `bonds` instead of the geometry (hard spheres hold them exactly at contact,
/// the implicit step at their force balance); `unlisted` says how to read the other pairs.
pub fn analyse_with_bonds(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    nlist: &NeighbourList,
    criteria: &AnalysisCriteria,
    bonds: &BondSeparations,
    unlisted: Unlisted,
) -> Analysis {
    analyse_listed(position_m, bx, nlist, criteria, Some((bonds, unlisted)))
}

fn analyse_listed(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    nlist: &NeighbourList,
    criteria: &AnalysisCriteria,
    bonds: Option<(&BondSeparations, Unlisted)>,
) -> Analysis {
    debug_assert!(nlist.cutoff_m() >= criteria.required_cutoff_m() * (1.0 - 1e-12));
    analyse_pairs(
        position_m,
        bx,
        nlist.pairs(),
        nlist.cutoff_m(),
        criteria,
        bonds,
    )
}

/// Analyses a configuration by testing every pair: the oracle for [`analyse`].
pub fn analyse_brute_force(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    criteria: &AnalysisCriteria,
) -> Analysis {
    let cutoff = criteria.required_cutoff_m();
    let pairs = brute_force_pairs(position_m, bx, cutoff);
    analyse_pairs(position_m, bx, &pairs, cutoff, criteria, None)
}

fn analyse_pairs(
    position_m: &[DVec3],
    bx: &PeriodicBox,
    pairs: &[[u32; 2]],
    complete_within_m: f64,
    criteria: &AnalysisCriteria,
    bonds: Option<(&BondSeparations, Unlisted)>,
) -> Analysis {
    let n = position_m.len();
    let d = 2.0 * criteria.radius_m;
    let half = 0.5 * bx.length_m;
    let mut contacts = Clusters::new(n);
    let mut aligned = Clusters::new(n);
    let mut min_gap = f64::INFINITY;
    for &[i, j] in pairs {
        let r_vec = wrapped_minimum_image(
            position_m[j as usize] - position_m[i as usize],
            half,
            bx.length_m,
        );
        let r = r_vec.length();
        let geometric_gap = r - d;
        let gap = match bonds {
            None => geometric_gap,
            // Hard spheres touch at most: what overlap the projection leaves is round-off of
            // the solver, not a contact.
            Some((b, unlisted)) => b.get(&pair_key(i, j)).copied().unwrap_or(match unlisted {
                Unlisted::TouchingAtMost => geometric_gap.max(0.0),
                Unlisted::Geometric => geometric_gap,
            }),
        };
        min_gap = min_gap.min(gap);
        if gap < 0.0 {
            contacts.bond(i as usize, j as usize);
        }
        if gap < criteria.aligned_gap_max_m && (r_vec.z / r).abs() >= criteria.aligned_cos_min {
            aligned.bond(i as usize, j as usize);
        }
    }
    // Pairs outside the list are at least `complete_within_m` apart; if no listed pair is closer,
    // the minimum needs every pair.
    if min_gap >= complete_within_m - d && n > 1 {
        min_gap = all_pairs_min_gap(position_m, bx, d);
    }
    let c = contacts.summary();
    let a = aligned.summary();
    let nf = n.max(1) as f64;
    Analysis {
        metrics: Metrics {
            n_contacts: c.bonds,
            singlet_ratio: c.singlets as f64 / nf,
            coordination_number: 2.0 * c.bonds as f64 / nf,
            largest_fragment_ratio: c.largest as f64 / nf,
            min_surface_gap_m: if n > 1 { min_gap } else { f64::NAN },
            n_chains: c.clusters,
            mean_chain_size: if c.clusters > 0 {
                (n - c.singlets) as f64 / c.clusters as f64
            } else {
                0.0
            },
            aligned_singlet_ratio: a.singlets as f64 / nf,
            aligned_coordination_number: 2.0 * a.bonds as f64 / nf,
            aligned_largest_fragment_ratio: a.largest as f64 / nf,
            aligned_n_chains: a.clusters,
        },
        cluster_of: contacts.labels(),
        aligned_cluster_of: aligned.labels(),
    }
}

fn all_pairs_min_gap(position_m: &[DVec3], bx: &PeriodicBox, d: f64) -> f64 {
    let mut min_r2 = f64::INFINITY;
    let half = 0.5 * bx.length_m;
    for i in 0..position_m.len() {
        for j in (i + 1)..position_m.len() {
            let r2 = wrapped_minimum_image(position_m[j] - position_m[i], half, bx.length_m)
                .length_squared();
            min_r2 = min_r2.min(r2);
        }
    }
    min_r2.sqrt() - d
}
