//! What the analysis reads from the adaptive stepper: the hard-sphere bonds with their static
//! loads, and the implicit pairs in a well.

use super::stepper::{AdaptiveStepper, solve};
use crate::integrate::contact_loads::ContactPair;
use crate::integrate::load_groups::LoadGroups;
use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use crate::workers::Workers;
use glam::DVec3;

/// A contact bond after a step: the pair and its load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bond {
    /// Smaller particle index.
    pub i: u32,
    /// Larger particle index.
    pub j: u32,
    /// The deterministic contact load holding the pair together, N.
    pub load_n: f64,
}

/// A pair in the well of the implicit pair law after a step: the pair and the balance gap of its
/// load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WellPair {
    /// Smaller particle index.
    pub i: u32,
    /// Larger particle index.
    pub j: u32,
    /// The gap at which the law's force equals the pair's end-of-step load, m (negative: an
    /// overlap). It differs from the geometric gap by the step's transverse displacement
    /// `s^2 / 2r` (the solve holds the gap along the start normal), 0.007 nm at the Brownian
    /// step limit of 06-C05, which the stiff radial mode relaxes within `gamma / k << dt`.
    pub gap_m: f64,
}

impl AdaptiveStepper {
    /// The bonds at the current positions: the candidate pairs within the bond reach of contact
    /// (by default the drift limit: closer than that, the discrete dynamics cannot tell them from
    /// touching; `hard_sphere_bond_reach_dp` sets it apart from the dynamics) that the forces
    /// `force_n` press together, with the static load that holds them (the load solve with every
    /// such pair at contact, `u_b >= 0`; it does not depend on the step). Call after a step,
    /// with the forces at the new positions.
    pub fn bonds(
        &mut self,
        position_m: &[DVec3],
        force_n: &[DVec3],
        bx: &PeriodicBox,
    ) -> Vec<Bond> {
        let s = self.settings;
        let half = 0.5 * bx.length_m;
        let mut closed: Vec<ContactPair> = self
            .candidates
            .iter()
            .filter_map(|c| {
                let r_vec = wrapped_minimum_image(
                    position_m[c.j as usize] - position_m[c.i as usize],
                    half,
                    bx.length_m,
                );
                let r = r_vec.length();
                (r - s.contact_distance_m < s.bond_reach_m).then_some(ContactPair {
                    normal: r_vec / r,
                    gap_m: 0.0,
                    ..*c
                })
            })
            .collect();
        let mobility = 1.0 / s.friction_kg_per_s;
        // A fresh solver state of its own: sampling never changes the dynamics (the kept loop
        // factorisations decide how a solve converges, to round-off), and the bonds at a sample
        // time are the same whether or not frames were analysed before it.
        solve(
            &mut closed,
            force_n,
            mobility,
            1.0,
            &s,
            &mut LoadGroups::new(Workers::serial()),
            &mut self.scratch,
        );
        closed
            .iter()
            .filter(|c| c.load_n > 0.0)
            .map(|c| Bond {
                i: c.i,
                j: c.j,
                load_n: c.load_n,
            })
            .collect()
    }

    /// The pairs of the implicit law whose thermal motion the last step damped: loaded pairs
    /// with `2 k dt / gamma >= 1` at the balance gap of their load, i.e. whose relative variance
    /// the backward Euler step cut by a third or more. Empty for hard spheres. Call after a step.
    pub fn well_pairs(&self, position_m: &[DVec3], bx: &PeriodicBox) -> Vec<WellPair> {
        let Some((law, _)) = &self.settings.law else {
            return Vec::new();
        };
        let half = 0.5 * bx.length_m;
        let stiff_enough = 0.5 * self.settings.friction_kg_per_s / self.last.dt_s;
        self.candidates
            .iter()
            .filter(|c| c.load_n > 0.0)
            .filter_map(|c| {
                let r_vec = wrapped_minimum_image(
                    position_m[c.j as usize] - position_m[c.i as usize],
                    half,
                    bx.length_m,
                );
                // The geometric gap is the guess of the balance gap's inversion.
                let geometric = r_vec.length() - self.settings.contact_distance_m;
                let gap_m = law.gap_for_load_near_m(c.load_n, geometric);
                (law.stiffness_n_per_m(gap_m) >= stiff_enough).then_some(WellPair {
                    i: c.i,
                    j: c.j,
                    gap_m,
                })
            })
            .collect()
    }
}
