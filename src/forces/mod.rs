//! The conservative forces of eq. 1 and the force pass that sums them.
//!
//! One file per law: [`contact`] (Hertz, eq. 2), [`magnetic`] (dipole-dipole, eq. 6), [`edl`]
//! (Debye-Hueckel, eq. 5), [`drag`] (Stokes, eq. 3) and [`brownian`] (eq. 4). Drag and noise
//! depend on the integrator and are applied there; this module sums the position-dependent forces.
//! The short-range pass (contact, EDL) runs over the Verlet list with its kernel chosen at compile
//! time; the dipole pass runs over all pairs. A force that is off is never visited.

pub mod brownian;
pub mod contact;
pub mod drag;
pub mod edl;
pub mod magnetic;

use crate::model::{PairConstants, Parameters, PeriodicBox, Species};
use crate::neighbours::NeighbourList;
use glam::DVec3;

/// Which position-dependent forces act, with their pair constants.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceField {
    /// Pair constants of the species.
    pub pair: PairConstants,
    /// Hertz contact on.
    pub contact: bool,
    /// EDL on (sigma > 0).
    pub edl: bool,
    /// Dipole-dipole on (field on, non-zero moment).
    pub magnetic: bool,
    /// Dipole cut-off distance, m (None: all pairs, minimum image).
    pub dipole_cutoff_m: Option<f64>,
}

/// What the force pass saw, for the stability guard.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceReport {
    /// Largest Hertz overlap, m (0 when nothing touches).
    pub max_overlap_m: f64,
    /// A particle of the pair with the largest overlap.
    pub max_overlap_particle: usize,
}

impl ForceField {
    /// The force field of a parameter set.
    pub fn new(p: &Parameters, s: &Species) -> Self {
        Self {
            pair: PairConstants::new(p, s),
            contact: p.contact_force,
            edl: p.edl_on(),
            magnetic: p.magnetic_on() && s.moment_a_m2 > 0.0,
            dipole_cutoff_m: (p.dipole_cutoff_dp > 0.0)
                .then(|| p.dipole_cutoff_dp * p.particle_diameter_m),
        }
    }

    /// Centre distance the short-range forces need from the neighbour list, m.
    pub fn short_range_m(&self) -> f64 {
        if self.edl {
            self.pair.edl_cutoff_distance_m
        } else {
            self.pair.contact_distance_m
        }
    }

    /// Overwrites `force_n` with the sum of the position-dependent forces.
    pub fn compute(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        force_n: &mut [DVec3],
    ) -> ForceReport {
        force_n.fill(DVec3::ZERO);
        let report = match (self.contact, self.edl) {
            (true, true) => self.short_range::<true, true>(position_m, bx, nlist, force_n),
            (true, false) => self.short_range::<true, false>(position_m, bx, nlist, force_n),
            (false, true) => self.short_range::<false, true>(position_m, bx, nlist, force_n),
            (false, false) => ForceReport::default(),
        };
        if self.magnetic {
            magnetic::add_all_pair_forces(
                self.pair.dipole_prefactor,
                position_m,
                bx,
                self.dipole_cutoff_m,
                force_n,
            );
        }
        report
    }

    fn short_range<const CONTACT: bool, const EDL: bool>(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        force_n: &mut [DVec3],
    ) -> ForceReport {
        let c = &self.pair;
        let d = c.contact_distance_m;
        let edl_cut2 = c.edl_cutoff_distance_m * c.edl_cutoff_distance_m;
        let reach2 = if EDL { edl_cut2.max(d * d) } else { d * d };
        let half = 0.5 * bx.length_m;
        let l = bx.length_m;
        let mut report = ForceReport::default();
        for &[i, j] in nlist.pairs() {
            let (i, j) = (i as usize, j as usize);
            let r_vec = magnetic::wrapped_minimum_image(position_m[j] - position_m[i], half, l);
            let r2 = r_vec.length_squared();
            if r2 >= reach2 {
                continue;
            }
            let r = r2.sqrt();
            let mut f = 0.0;
            if CONTACT && r < d {
                let overlap = d - r;
                f += contact::hertz_force_n(c.hertz_prefactor, overlap);
                if overlap > report.max_overlap_m {
                    report = ForceReport {
                        max_overlap_m: overlap,
                        max_overlap_particle: i,
                    };
                }
            }
            if EDL && r2 < edl_cut2 {
                f += edl::edl_force_n(c.edl_prefactor, c.kappa_per_m, d, r);
            }
            // Repulsive: pushes j along +r_vec, i along -r_vec.
            let fv = r_vec * (f / r);
            force_n[j] += fv;
            force_n[i] -= fv;
        }
        report
    }
}
