//! The overlap projection after a hard-sphere step, and the largest overlap the stability guard
//! checks.

use super::stepper::AdaptiveStepper;
use crate::model::PeriodicBox;
use crate::model::periodic_box::wrapped_minimum_image;
use glam::DVec3;

/// Most sweeps of the overlap projection (what is left is closed by the next step's drift).
const PROJECTION_SWEEPS: u32 = 8;

/// Overlaps below this (particle diameters) are left alone.
const PROJECTION_TOLERANCE_DP: f64 = 1e-7;

impl AdaptiveStepper {
    /// The largest overlap `2R - r` among this step's candidate pairs at `position_m` (after
    /// the step), and a particle of that pair; (0, 0) when none overlaps. The stability guard
    /// checks it: the contact force of these integrators is in the solve, not in the force pass.
    ///
    /// After a projection that ended on a sweep moving nothing, that sweep's distances are the
    /// answer ([`Self::project`]); they were measured before the periodic wrap, which moves a
    /// particle by a box length and so a distance by no more than round-off. Otherwise (the
    /// implicit pair laws, or a projection that used all its sweeps) the pairs are measured here.
    pub fn largest_overlap(&self, position_m: &[DVec3], bx: &PeriodicBox) -> (f64, usize) {
        self.overlap_after_step
            .unwrap_or_else(|| self.measured_overlap(position_m, bx))
    }

    /// Forgets the overlap the last step's projection found: the positions were edited since,
    /// so [`Self::largest_overlap`] measures them.
    pub fn forget_step_overlap(&mut self) {
        self.overlap_after_step = None;
    }

    /// [`Self::largest_overlap`] measured at `position_m`, pair by pair.
    fn measured_overlap(&self, position_m: &[DVec3], bx: &PeriodicBox) -> (f64, usize) {
        let d = self.settings.contact_distance_m;
        let half = 0.5 * bx.length_m;
        let mut closest = Closest::new(d);
        for c in &self.candidates {
            let (i, j) = (c.i as usize, c.j as usize);
            let r2 = wrapped_minimum_image(position_m[j] - position_m[i], half, bx.length_m)
                .length_squared();
            closest.offer(r2, i);
        }
        closest.overlap()
    }

    /// Removes what overlap the solve left (round-off; loads that ran out of rounds) by moving
    /// each overlapping pair apart along its line of centres (equal mobilities: half each), a
    /// few Gauss-Seidel sweeps (Heyes & Melrose 1993). Returns the largest overlap at the final
    /// positions and a particle of its pair ([`Self::largest_overlap`]), from the sweep that
    /// moved nothing; None when the last sweep still moved a pair. Taking it from that sweep
    /// saves the guard its own pass over the candidates.
    pub(super) fn project(
        &self,
        position_m: &mut [DVec3],
        bx: &PeriodicBox,
    ) -> Option<(f64, usize)> {
        let d = self.settings.contact_distance_m;
        let half = 0.5 * bx.length_m;
        let tolerance = PROJECTION_TOLERANCE_DP * d;
        for _ in 0..PROJECTION_SWEEPS {
            let mut moved = false;
            let mut closest = Closest::new(d);
            for c in &self.candidates {
                let (i, j) = (c.i as usize, c.j as usize);
                let r_vec = wrapped_minimum_image(position_m[j] - position_m[i], half, bx.length_m);
                let r2 = r_vec.length_squared();
                closest.offer(r2, i);
                let r = r2.sqrt();
                let overlap = d - r;
                if overlap > tolerance {
                    let push = r_vec * (0.5 * overlap / r);
                    position_m[j] += push;
                    position_m[i] -= push;
                    moved = true;
                }
            }
            if !moved {
                return Some(closest.overlap());
            }
        }
        None
    }
}

/// The closest of the pairs offered, closer than contact: the first of equals.
struct Closest {
    contact_m: f64,
    distance2: f64,
    particle: Option<usize>,
}

impl Closest {
    fn new(contact_m: f64) -> Self {
        Self {
            contact_m,
            distance2: contact_m * contact_m,
            particle: None,
        }
    }

    /// A pair at squared distance `r2`, m^2, with particle `i`.
    #[inline]
    fn offer(&mut self, r2: f64, i: usize) {
        if r2 < self.distance2 {
            self.distance2 = r2;
            self.particle = Some(i);
        }
    }

    /// The overlap `2R - r` of the closest pair and its particle; (0, 0) when none overlaps.
    fn overlap(&self) -> (f64, usize) {
        self.particle
            .map_or((0.0, 0), |i| (self.contact_m - self.distance2.sqrt(), i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::adaptive::AdaptiveSettings;
    use crate::integrate::contact_loads::ContactPair;
    use crate::model::NoiseIncrement;
    use crate::workers::Workers;

    /// A stepper with the given candidates (gaps and loads unused here), hard spheres of unit
    /// contact distance.
    fn stepper(pairs: &[[u32; 2]]) -> AdaptiveStepper {
        let settings = AdaptiveSettings {
            contact_distance_m: 1.0,
            friction_kg_per_s: 1.0,
            thermal_energy_j: 0.0,
            max_drift_m: 0.01,
            bond_reach_m: 0.01,
            max_step_s: 1.0,
            reach_m: 0.05,
            load_tolerance_n: 1e-9,
            max_sweeps: 10,
            predict_step: true,
            noise: NoiseIncrement::Euler,
            law: None,
            inertia: None,
        };
        let mut hs = AdaptiveStepper::new(settings, Workers::serial());
        hs.candidates = pairs
            .iter()
            .map(|&[i, j]| ContactPair {
                i,
                j,
                normal: DVec3::Z,
                gap_m: 0.0,
                load_n: 0.0,
                compliance: 0.0,
            })
            .collect();
        hs
    }

    #[test]
    fn the_projections_last_sweep_gives_the_overlap_a_pass_over_the_pairs_measures() {
        let bx = PeriodicBox { length_m: 10.0 };
        let below_tolerance = 0.5 * PROJECTION_TOLERANCE_DP;
        // Pair 0-1 across the periodic boundary in z overlaps by `deep` (the sweeps push it
        // apart), pair 2-3 by `shallow` (below what the projection removes, or a gap when
        // negative); 4 is alone.
        let chain = |deep: f64, shallow: f64| {
            vec![
                DVec3::new(1.0, 1.0, 9.5),
                DVec3::new(1.0, 1.0, 0.5 - deep),
                DVec3::new(5.0, 5.0, 5.0),
                DVec3::new(5.0, 5.0, 6.0 - shallow),
                DVec3::new(1.0, 5.0, 5.0),
            ]
        };
        let pairs = [[0, 1], [1, 4], [2, 3]];
        for (deep, shallow) in [
            (1e-3, below_tolerance),
            (0.0, below_tolerance),
            (0.0, -0.01),
        ] {
            let hs = stepper(&pairs);
            let mut position = chain(deep, shallow);
            let projected = hs
                .project(&mut position, &bx)
                .expect("a sweep moved nothing");
            let measured = hs.measured_overlap(&position, &bx);
            assert_eq!(projected, measured, "deep {deep}, shallow {shallow}");
            if shallow > 0.0 {
                assert_eq!(
                    projected.1, 2,
                    "deep {deep}: the shallow pair is the closest"
                );
                assert!(
                    projected.0 > 0.0,
                    "deep {deep}: an overlap is left, {projected:?}"
                );
            } else {
                assert_eq!(projected, (0.0, 0));
            }
        }
    }

    #[test]
    fn a_projection_that_runs_out_of_sweeps_leaves_the_overlap_to_be_measured() {
        let bx = PeriodicBox { length_m: 10.0 };
        // A line of 40 spheres 0.2 contact distances apart in a box of 10: each sweep pushes the
        // overlaps along the line, which has no room to clear them, so the sweeps run out.
        let mut position: Vec<DVec3> = (0..40)
            .map(|k| DVec3::new(0.0, 0.0, 0.2 * k as f64))
            .collect();
        let pairs: Vec<[u32; 2]> = (0..39).map(|k| [k, k + 1]).collect();
        let mut hs = stepper(&pairs);
        assert_eq!(hs.project(&mut position, &bx), None);
        hs.overlap_after_step = None;
        let measured = hs.measured_overlap(&position, &bx);
        assert!(measured.0 > 0.0);
        assert_eq!(hs.largest_overlap(&position, &bx), measured);
    }
}
