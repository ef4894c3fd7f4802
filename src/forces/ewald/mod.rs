//! The dipole far field of the split sum ([`super::dipole_split`]) by a smooth particle-mesh
//! Ewald sum (SPME), O(N log N) instead of the O(N^2) minimum-image sum.
//!
//! All moments are identical and along +z, so with `P = mu0 m^2 / (4 pi)` (J m^3) the pair energy
//! is `U = P (1 - 3 z^2/r^2) / r^3 = -P d_zz (1/r)`: the dipole sum is the second z-derivative of a
//! Coulomb sum of unit charges, and the Ewald split `1/r = erfc(a r)/r + erf(a r)/r` applies
//! ([`real_space`], [`reciprocal`]). The result is the fully periodic (tin-foil) force: the
//! surface term of the conditionally convergent energy is a constant for parallel moments and
//! exerts no force, so the forces are those the image sums of
//! [`super::magnetic::replica_sum_forces`] converge to.
//!
//! The force pass adds the near part `S(r) F_pair` every step (minimum image, `r < r_out`), so the
//! far field held here is
//!
//! `FAR_j = sum_{|r| < r_c} [F_real(r) - S(r) F_pair(r)] + F_rec,j`,
//!
//! with `r_c >= r_out`: one loop over the pairs within `r_c` (a Verlet list that lasts many
//! updates, [`pair_list`], with a tabulated kernel, [`far_pair_kernel`]) and one mesh pass.
//! Near plus far is then the Ewald sum. The splitting parameter, cut-off, mesh and spline order
//! come from the box, N and the particle diameter ([`tuning`]). The sum runs on one thread: it
//! does not depend on the `threads` parameter. Units: SI (m, N, J).

pub mod bspline;
pub mod far_pair_kernel;
pub mod fft3d;
pub mod pair_list;
pub mod real_space;
pub mod reciprocal;
pub mod tuning;

use super::dipole_switch::Switch;
use crate::model::PeriodicBox;
use far_pair_kernel::FarPairKernel;
use glam::DVec3;
use pair_list::PairList;
use reciprocal::ReciprocalMesh;
pub use tuning::EwaldParameters;

/// The skin of the real-space pair list, in units of the cut-off: the list then holds 9 % more
/// pairs than the cut-off sphere and lasts until a particle has moved 1.5 % of the cut-off
/// (0.18 d_p for 06-C05), many far-field updates.
const PAIR_LIST_SKIN: f64 = 0.03;

/// The scratch of the Ewald far field (pair list, pair table, mesh, FFT plans), kept between
/// updates and rebuilt only when the box, the moments or the parameters change.
#[derive(Clone, Debug, Default)]
pub struct EwaldFarField {
    plan: Option<Plan>,
}

/// What the parameters of one update fix.
#[derive(Clone, Debug)]
struct Plan {
    key: (EwaldParameters, f64, f64, Switch),
    pairs: PairList,
    kernel: FarPairKernel,
    mesh: ReciprocalMesh,
}

impl Plan {
    /// The plan of `key`: parameters, box edge (m), prefactor (J m^3) and switch. Everything but
    /// the pair list's contents follows from the key.
    fn new(key: (EwaldParameters, f64, f64, Switch)) -> Self {
        let (parameters, box_length_m, prefactor, switch) = key;
        Self {
            key,
            pairs: PairList::new(
                parameters.real_cutoff_m,
                PAIR_LIST_SKIN * parameters.real_cutoff_m,
            ),
            kernel: FarPairKernel::new(
                prefactor,
                parameters.alpha_per_m,
                parameters.real_cutoff_m,
                switch,
            ),
            mesh: ReciprocalMesh::new(
                box_length_m,
                parameters.alpha_per_m,
                parameters.mesh_points_per_side,
                parameters.spline_order,
            ),
        }
    }
}

impl EwaldFarField {
    /// Adds the far field `FAR` (module docs) of moments of prefactor `P` (J m^3) to `force_n`,
    /// with the parameters [`EwaldParameters::choose`] picks for this box, N and diameter.
    pub fn add_far_forces(
        &mut self,
        prefactor: f64,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        switch: &Switch,
        diameter_m: f64,
        force_n: &mut [DVec3],
    ) {
        let parameters =
            EwaldParameters::choose(bx.length_m, position_m.len(), diameter_m, switch.outer_m);
        self.add_far_forces_with(&parameters, prefactor, position_m, bx, switch, force_n);
    }

    /// [`Self::add_far_forces`] with given parameters (`real_cutoff_m >= switch.outer_m`).
    pub fn add_far_forces_with(
        &mut self,
        parameters: &EwaldParameters,
        prefactor: f64,
        position_m: &[DVec3],
        bx: &PeriodicBox,
        switch: &Switch,
        force_n: &mut [DVec3],
    ) {
        assert!(
            parameters.real_cutoff_m >= switch.outer_m,
            "the Ewald cut-off must reach the near/far switch"
        );
        let key = (*parameters, bx.length_m, prefactor, *switch);
        if self.plan.as_ref().is_none_or(|p| p.key != key) {
            self.plan = Some(Plan::new(key));
        }
        let plan = self.plan.as_mut().expect("just planned");
        plan.pairs
            .add_pair_forces(position_m, bx, &plan.kernel, force_n);
        plan.mesh.add_forces(prefactor, position_m, force_n);
    }
}

// Checkpoints: the plan's key (the table and the mesh are made from it again, the same) and its
// pair list, whose pairs and order the next real-space sum follows ([`PairList`]'s
// `SavedState`).
impl crate::checkpoint::SavedState for EwaldFarField {
    fn save_state(
        &self,
        w: &mut crate::checkpoint::StateWriter,
    ) -> Result<(), crate::checkpoint::StateError> {
        w.bool(self.plan.is_some());
        if let Some(plan) = &self.plan {
            let (p, box_length_m, prefactor, switch) = plan.key;
            w.f64s(&[
                p.alpha_per_m,
                p.real_cutoff_m,
                box_length_m,
                prefactor,
                switch.inner_m,
                switch.outer_m,
            ]);
            w.usize(p.mesh_points_per_side);
            w.usize(p.spline_order);
            plan.pairs.save_state(w)?;
        }
        Ok(())
    }
    fn load_state(
        &mut self,
        r: &mut crate::checkpoint::StateReader<'_>,
    ) -> Result<(), crate::checkpoint::StateError> {
        self.plan = None;
        if !r.bool()? {
            return Ok(());
        }
        let reals = r.f64s()?;
        let [
            alpha_per_m,
            real_cutoff_m,
            box_length_m,
            prefactor,
            inner_m,
            outer_m,
        ] = reals[..]
        else {
            return Err(crate::checkpoint::StateError::Corrupt(
                "the Ewald plan".into(),
            ));
        };
        let (mesh_points_per_side, spline_order) = (r.usize()?, r.usize()?);
        if !(matches!(spline_order, 4 | 6 | 8) && (1..=4096).contains(&mesh_points_per_side)) {
            return Err(crate::checkpoint::StateError::Corrupt(
                "the Ewald mesh".into(),
            ));
        }
        let parameters = EwaldParameters {
            alpha_per_m,
            real_cutoff_m,
            mesh_points_per_side,
            spline_order,
        };
        let switch = Switch { inner_m, outer_m };
        let mut plan = Plan::new((parameters, box_length_m, prefactor, switch));
        plan.pairs.load_state(r)?;
        self.plan = Some(plan);
        Ok(())
    }
}
