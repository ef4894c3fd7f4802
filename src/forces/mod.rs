//! The conservative forces of eq. 1 and the force pass that sums them.
//!
//! One file per law: [`contact`] (Hertz, eq. 2), [`magnetic`] (dipole-dipole, eq. 6), [`edl`]
//! (Debye-Hueckel, eq. 5), [`drag`] (Stokes, eq. 3) and [`brownian`] (eq. 4). Drag and noise
//! depend on the integrator and are applied there; this module sums the position-dependent forces.
//! The short-range pass (contact, EDL) runs over the Verlet list with its kernel chosen at compile
//! time; the dipole pass runs over all pairs, or is split into a near part over the Verlet list
//! and a far part held between updates, summed over all pairs or by particle-mesh Ewald
//! ([`ewald`]). A force that is off is never visited.

pub mod brownian;
pub mod contact;
pub mod dipole_split;
pub mod dipole_switch;
pub mod dipole_x4;
pub mod drag;
pub mod edl;
pub mod ewald;
pub mod magnetic;
pub mod pair_law;
pub mod pair_sum;

use crate::model::periodic_box::wrapped_minimum_image;
use crate::model::{PairConstants, Parameters, PeriodicBox, Species};
use crate::neighbours::NeighbourList;
use crate::workers::Workers;
use dipole_switch::Switch;
use glam::DVec3;

/// From this many listed pairs on, the pass over the Verlet list is split between the threads:
/// a shorter pass takes under about 20 us, and a join ([`crate::workers`], about 5 us) would eat
/// most of what the split saves.
pub const PARALLEL_PAIRS: usize = 1024;

/// One thread's share of the pass over the Verlet list: a range of the list, the forces it
/// adds and its largest overlap.
struct ListedPart<'a> {
    pairs: &'a [[u32; 2]],
    force_n: Vec<DVec3>,
    report: ForceReport,
}

/// How the dipole sum is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DipoleSum {
    /// All pairs every step, minimum image, with an optional spherical cut-off (m).
    Direct {
        /// Cut-off distance, m (None: all pairs).
        cutoff_m: Option<f64>,
    },
    /// Multiple time stepping: near part every step over the Verlet list, far part every
    /// `far_every_steps` steps, or sooner once a particle has moved `far_max_drift_m`, over all
    /// pairs ([`dipole_split`]) or by the particle-mesh Ewald sum ([`ewald`]).
    Split {
        /// The near/far switch.
        switch: Switch,
        /// How the far part is summed.
        far_sum: FarSum,
        /// Steps between far-field updates.
        far_every_steps: u32,
        /// Displacement of any particle since the last update that forces one, m (infinite:
        /// no check, for fixed steps).
        far_max_drift_m: f64,
    },
}

/// How the far part of a [`DipoleSum::Split`] is summed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FarSum {
    /// All pairs, minimum image ([`dipole_split::add_far_forces`]), O(N^2).
    MinimumImage,
    /// Smooth particle-mesh Ewald, fully periodic ([`ewald`]), O(N log N).
    Ewald {
        /// The particle diameter that scales the Ewald parameters, m.
        diameter_m: f64,
    },
}

/// The far-field forces of a [`DipoleSum::Split`], kept between updates, with the scratch of the
/// Ewald sum.
#[derive(Clone, Debug, Default)]
pub struct FarFieldCache {
    force_n: Vec<DVec3>,
    position_m: Vec<DVec3>,
    age_steps: u32,
    valid: bool,
    ewald: ewald::EwaldFarField,
}

impl FarFieldCache {
    /// True when some particle has moved more than `limit_m` since the last update.
    fn moved_beyond(&self, position_m: &[DVec3], bx: &PeriodicBox, limit_m: f64) -> bool {
        crate::neighbours::any_moved_beyond(position_m, &self.position_m, bx, limit_m)
    }

    /// Forgets the cached far field (after a change of parameters or of positions by hand).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }
}

/// Which position-dependent forces act, with their pair constants.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceField {
    /// Pair constants of the species.
    pub pair: PairConstants,
    /// Hertz contact on.
    pub contact: bool,
    /// EDL on (sigma > 0).
    pub edl: bool,
    /// The contact and EDL forces are the integrator's (implicit per pair): the force pass
    /// leaves them out.
    pub stiff_pairs_implicit: bool,
    /// Dipole-dipole on (field on, non-zero moment).
    pub magnetic: bool,
    /// How the dipole sum is evaluated.
    pub dipole: DipoleSum,
    /// Parts the all-pairs sums are split into (the run's thread count; it fixes the result).
    pub threads: usize,
    /// The dipole pair sums take four pairs at a time where they can ([`dipole_x4`], on a
    /// machine with AVX2: the near pass over the Verlet list when it carries near dipoles alone,
    /// and the minimum-image far field); the same bits as one at a time, which `false` forces
    /// (the reference of the tests).
    pub vector_pairs: bool,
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
        let ewald = p.dipole_far_sum.uses_ewald(p.n_particles);
        let kind = p.integrator_in_use();
        Self {
            pair: PairConstants::new(p, s),
            // The adaptive integrators take the Hertz force out of the pass: hard spheres replace
            // it by their contact loads, the implicit stepper solves it with the EDL.
            contact: p.contact_force && !kind.is_adaptive(),
            edl: p.edl_on(),
            stiff_pairs_implicit: kind.solves_stiff_pairs(),
            magnetic: p.magnetic_on() && s.moment_a_m2 > 0.0,
            threads: p.resolved_threads(),
            vector_pairs: true,
            // The Ewald far field needs the split even when it is updated every step.
            dipole: if p.dipole_far_every_steps > 1 || ewald {
                DipoleSum::Split {
                    switch: Switch {
                        inner_m: p.dipole_near_inner_dp * p.particle_diameter_m,
                        outer_m: p.dipole_near_outer_dp * p.particle_diameter_m,
                    },
                    far_sum: if ewald {
                        FarSum::Ewald {
                            diameter_m: p.particle_diameter_m,
                        }
                    } else {
                        FarSum::MinimumImage
                    },
                    far_every_steps: p.dipole_far_every_steps,
                    // Fixed steps move a particle about 1e-4 d_p per step, so only the adaptive
                    // hard-sphere step (up to 0.01 d_p) needs the displacement check.
                    far_max_drift_m: if kind.is_adaptive() {
                        p.dipole_far_max_drift_dp * p.particle_diameter_m
                    } else {
                        f64::INFINITY
                    },
                }
            } else {
                DipoleSum::Direct {
                    cutoff_m: (p.dipole_cutoff_dp > 0.0)
                        .then_some(p.dipole_cutoff_dp * p.particle_diameter_m),
                }
            },
        }
    }

    /// Centre distance the short-range forces need from the neighbour list, m.
    pub fn short_range_m(&self) -> f64 {
        let mut r = self.pair.contact_distance_m;
        if self.edl {
            r = r.max(self.pair.edl_cutoff_distance_m);
        }
        if let Some(s) = self.near_switch() {
            r = r.max(s.outer_m);
        }
        r
    }

    /// The near/far switch when the dipole sum is split and magnetism is on.
    fn near_switch(&self) -> Option<Switch> {
        match self.dipole {
            DipoleSum::Split { switch, .. } if self.magnetic => Some(switch),
            _ => None,
        }
    }

    /// Overwrites `force_n` with the sum of the position-dependent forces, on the calling thread
    /// alone (the work is still split into `threads` parts, run in turn: the result is that of a
    /// simulation with as many threads). With a split dipole sum, `far` holds the far field
    /// between its updates.
    pub fn compute(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        far: &mut FarFieldCache,
        force_n: &mut [DVec3],
    ) -> ForceReport {
        let workers = Workers::sequential(self.threads);
        self.compute_on(position_m, bx, nlist, far, force_n, &workers)
    }

    /// [`Self::compute`] on `workers` (which must have `threads` threads): the all-pairs sums
    /// split by rows, and the pass over the Verlet list (from [`PARALLEL_PAIRS`] listed pairs
    /// on) in contiguous ranges of the list, each part summed into its own buffer and the buffers
    /// added in order, so the result depends on the thread count only.
    pub fn compute_on(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        far: &mut FarFieldCache,
        force_n: &mut [DVec3],
        workers: &Workers,
    ) -> ForceReport {
        force_n.fill(DVec3::ZERO);
        let report = self.short_range_any(position_m, bx, nlist, force_n, workers);
        if self.magnetic {
            self.add_dipole_forces(position_m, bx, far, force_n, workers);
        }
        report
    }

    /// The pass over the Verlet list with the kernel of the forces it carries (contact, EDL
    /// unless implicit, near dipoles of a split sum), chosen at compile time.
    fn short_range_any(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        force_n: &mut [DVec3],
        workers: &Workers,
    ) -> ForceReport {
        let near = self.near_switch().is_some();
        let edl = self.edl && !self.stiff_pairs_implicit;
        // One monomorphised pass per combination of forces, so the pair loop never tests a flag.
        macro_rules! pass {
            ($contact:literal, $edl:literal, $near:literal) => {
                self.short_range::<$contact, $edl, $near>(position_m, bx, nlist, force_n, workers)
            };
        }
        match (self.contact, edl, near) {
            (true, true, true) => pass!(true, true, true),
            (true, true, false) => pass!(true, true, false),
            (true, false, true) => pass!(true, false, true),
            (true, false, false) => pass!(true, false, false),
            (false, true, true) => pass!(false, true, true),
            (false, true, false) => pass!(false, true, false),
            (false, false, true) => pass!(false, false, true),
            (false, false, false) => ForceReport::default(),
        }
    }

    /// Adds the dipole forces: all pairs every step, or the near part (already in the list pass)
    /// and the far part, recomputed into `far` when it is stale (age, drift, particle count) and
    /// held otherwise.
    fn add_dipole_forces(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        far: &mut FarFieldCache,
        force_n: &mut [DVec3],
        workers: &Workers,
    ) {
        match self.dipole {
            DipoleSum::Direct { cutoff_m } => {
                magnetic::add_all_pair_forces(
                    self.pair.dipole_prefactor,
                    position_m,
                    bx,
                    cutoff_m,
                    workers,
                    force_n,
                );
            }
            DipoleSum::Split {
                switch,
                far_sum,
                far_every_steps,
                far_max_drift_m,
            } => {
                if !far.valid
                    || far.age_steps >= far_every_steps
                    || far.force_n.len() != position_m.len()
                    || (far_max_drift_m.is_finite()
                        && far.moved_beyond(position_m, bx, far_max_drift_m))
                {
                    far.force_n.clear();
                    far.force_n.resize(position_m.len(), DVec3::ZERO);
                    match far_sum {
                        FarSum::MinimumImage => dipole_split::add_far_forces(
                            self.pair.dipole_prefactor,
                            position_m,
                            bx,
                            &switch,
                            workers,
                            &mut far.force_n,
                            self.vector_pairs,
                        ),
                        FarSum::Ewald { diameter_m } => far.ewald.add_far_forces(
                            self.pair.dipole_prefactor,
                            position_m,
                            bx,
                            &switch,
                            diameter_m,
                            &mut far.force_n,
                        ),
                    }
                    far.position_m.clear();
                    if far_max_drift_m.is_finite() {
                        // The reference of the displacement check (fixed steps have none).
                        far.position_m.extend_from_slice(position_m);
                    }
                    far.age_steps = 0;
                    far.valid = true;
                }
                far.age_steps += 1;
                for (f, g) in force_n.iter_mut().zip(&far.force_n) {
                    *f += *g;
                }
            }
        }
    }

    /// The pass over the Verlet list, split between `workers` when it is long enough to pay.
    fn short_range<const CONTACT: bool, const EDL: bool, const NEAR_DIPOLE: bool>(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        nlist: &NeighbourList,
        force_n: &mut [DVec3],
        workers: &Workers,
    ) -> ForceReport {
        let pairs = nlist.pairs();
        if workers.threads() == 1 || pairs.len() < PARALLEL_PAIRS {
            return self.listed_pairs::<CONTACT, EDL, NEAR_DIPOLE>(position_m, bx, pairs, force_n);
        }
        let n = position_m.len();
        let mut parts: Vec<ListedPart> = pairs
            .chunks(pairs.len().div_ceil(workers.threads()))
            .map(|range| ListedPart {
                pairs: range,
                force_n: vec![DVec3::ZERO; n],
                report: ForceReport::default(),
            })
            .collect();
        workers.for_each(&mut parts, &|part: &mut ListedPart| {
            part.report = self.listed_pairs::<CONTACT, EDL, NEAR_DIPOLE>(
                position_m,
                bx,
                part.pairs,
                &mut part.force_n,
            );
        });
        let mut report = ForceReport::default();
        for part in &parts {
            for (f, g) in force_n.iter_mut().zip(&part.force_n) {
                *f += *g;
            }
            if part.report.max_overlap_m > report.max_overlap_m {
                report = part.report;
            }
        }
        report
    }

    /// Contact, EDL and near dipole forces of `pairs` (from the Verlet list), added to
    /// `force_n`, with the largest overlap among them.
    fn listed_pairs<const CONTACT: bool, const EDL: bool, const NEAR_DIPOLE: bool>(
        &self,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        pairs: &[[u32; 2]],
        force_n: &mut [DVec3],
    ) -> ForceReport {
        let c = &self.pair;
        let d = c.contact_distance_m;
        let edl_cut2 = c.edl_cutoff_distance_m * c.edl_cutoff_distance_m;
        let switch = self.near_switch().unwrap_or(Switch {
            inner_m: 0.0,
            outer_m: 0.0,
        });
        let mut reach2 = d * d;
        if EDL {
            reach2 = reach2.max(edl_cut2);
        }
        if NEAR_DIPOLE {
            reach2 = reach2.max(switch.outer_m * switch.outer_m);
        }
        let (inner2, outer2) = (
            switch.inner_m * switch.inner_m,
            switch.outer_m * switch.outer_m,
        );
        let half = 0.5 * bx.length_m;
        let l = bx.length_m;
        let mut report = ForceReport::default();
        // Near dipoles alone (whose reach is the switch's outer radius): four pairs at a time
        // first, where the machine allows, and the rest here.
        let mut pairs = pairs;
        if self.vector_pairs && !CONTACT && !EDL && NEAR_DIPOLE && outer2 >= d * d {
            let lanes = dipole_x4::DipoleLanes {
                prefactor: c.dipole_prefactor,
                switch,
                box_length_m: l,
            };
            let done = lanes.add_near_prefix(position_m, pairs, force_n);
            pairs = &pairs[done..];
        }
        // The list is ordered by `i`: the force on `i` is summed over its run of pairs.
        let mut run = pair_sum::RunSum::new();
        for &[i, j] in pairs {
            let (i, j) = (i as usize, j as usize);
            run.enter(i, force_n);
            let r_vec = wrapped_minimum_image(position_m[j] - position_m[i], half, l);
            let r2 = r_vec.length_squared();
            if r2 >= reach2 {
                continue;
            }
            let mut fv = DVec3::ZERO;
            if CONTACT || EDL {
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
                fv = r_vec * (f / r);
            }
            // Most near pairs are inside the inner radius, where the weight is 1 and no square
            // root is needed.
            if NEAR_DIPOLE && r2 < outer2 {
                let weight = if r2 <= inner2 {
                    1.0
                } else {
                    switch.near_weight(r2.sqrt())
                };
                fv += weight * magnetic::parallel_dipole_force_on_j(c.dipole_prefactor, r_vec);
            }
            force_n[j] += fv;
            run.subtract(fv);
        }
        run.store(force_n);
        report
    }
}

// Checkpoints: the held far field, its reference positions and age, and the Ewald plan with its
// real-space pair list, which orders a float sum by the positions it was built at.
impl crate::checkpoint::SavedState for FarFieldCache {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.vec3s(&self.force_n);
        w.vec3s(&self.position_m);
        w.u32(self.age_steps);
        w.bool(self.valid);
        self.ewald.save_state(w)
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.force_n = r.vec3s()?;
        self.position_m = r.vec3s()?;
        self.age_steps = r.u32()?;
        self.valid = r.bool()?;
        self.ewald.load_state(r)
    }
}
