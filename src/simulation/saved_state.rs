//! A simulation's state in a checkpoint: everything that affects its future steps.
//!
//! Saved: the parameters in force (schedule and live changes included) with the step in force,
//! the step counter, the time and the horizon, the particles (positions, velocities, image
//! counters), the forces of the current positions and the positions before the last step, the
//! noise stream, the neighbour list (its pairs fix the order of the force sums; its reference
//! positions and build count fix when it is next rebuilt), the held far field and its age, and
//! the stepper's own state ([`SavedState`] per stepper). Everything else is derived from the
//! parameters ([`super::Derived`]) or is scratch of one step; the analysis draws from a stream of
//! its own per step and keeps nothing.
//!
//! A resumed simulation is made from the parameters the run started with ([`Simulation::new`]),
//! then [`Simulation::load_state`] re-derives from the saved parameters and overwrites the state,
//! so the next step is the one the interrupted run would have taken, bit for bit (same thread
//! count). Each stepper writes a tag and its fields: a stepper without checkpoint support is
//! refused at the first checkpoint ([`Simulation::checkpoint_blocker`]), never resumed wrong.

use super::{Simulation, Stepper};
use crate::checkpoint::{SavedState, StateError, StateReader, StateWriter};
use crate::model::Parameters;

impl Stepper {
    /// The tag of the stepper in a checkpoint.
    fn tag(&self) -> &'static str {
        match self {
            // The fixed-step integrators keep nothing between steps: their coefficients are
            // derived from the parameters.
            Self::Fixed(_) => "fixed",
            Self::Adaptive(..) => "adaptive",
        }
    }
}

impl Simulation {
    /// Why this run can never be checkpointed (None: it can). Every integrator and far-field
    /// sum saves its state; this stays the one place a refusal of a kind of run would go.
    pub fn checkpoint_unsupported(&self) -> Option<String> {
        None
    }

    /// Why the state cannot be checkpointed now (None: it can). Every state of a supported run
    /// can be saved, kept factorisations of the load solve included; this stays the one place a
    /// state-dependent refusal would go.
    pub fn checkpoint_blocker(&self) -> Option<String> {
        self.checkpoint_unsupported()
    }

    /// Whether the adaptive stepper's load solve holds a kept factorisation now (the case a
    /// checkpoint must carry for the next step to be the same: tests and diagnostics).
    pub fn holds_kept_factorisation(&self) -> bool {
        match &self.stepper {
            Stepper::Fixed(_) => false,
            Stepper::Adaptive(stepper, _) => stepper.holds_kept_factorisation(),
        }
    }

    /// How many captured landings the inertial path records as still ringing now (0 on the other
    /// paths; tests and diagnostics).
    pub fn ringing_landings(&self) -> usize {
        match &self.stepper {
            Stepper::Fixed(_) => 0,
            Stepper::Adaptive(stepper, _) => stepper.ringing_landings(),
        }
    }
}

impl SavedState for Simulation {
    fn save_state(&self, w: &mut StateWriter) -> Result<(), StateError> {
        if let Some(why) = self.checkpoint_blocker() {
            return Err(StateError::Unsupported(why));
        }
        w.section("simulation");
        w.json(&self.params)?;
        w.f64(self.stepper.step_in_force_s());
        w.u64(self.step);
        w.f64(self.time_s);
        w.f64(self.horizon_s);
        w.u64(self.bond_seed);
        w.section("particles");
        w.vec3s(&self.state.position_m);
        w.vec3s(&self.state.velocity_m_per_s);
        let images: Vec<u32> = self
            .state
            .image
            .iter()
            .flat_map(|i| i.map(|k| k as u32))
            .collect();
        w.u32s(&images);
        w.vec3s(&self.force_n);
        w.vec3s(&self.previous_m);
        w.f64(self.report.max_overlap_m);
        w.usize(self.report.max_overlap_particle);
        w.section("noise");
        self.noise.save_state(w)?;
        w.section("neighbours");
        self.nlist.save_state(w)?;
        w.section("far field");
        self.far_field.save_state(w)?;
        w.section("stepper");
        w.str(self.stepper.tag());
        match &self.stepper {
            Stepper::Fixed(_) => Ok(()),
            Stepper::Adaptive(stepper, _) => stepper.save_state(w),
        }
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        r.section("simulation")?;
        let params: Parameters = r.json()?;
        let in_force_s = r.f64()?;
        self.step = r.u64()?;
        self.params = params;
        self.derive_with_step_in_force(Some(in_force_s));
        if self.stepper.step_in_force_s().to_bits() != in_force_s.to_bits() {
            return Err(StateError::Corrupt(format!(
                "the step in force re-derives as {:e} s, the checkpoint has {in_force_s:e} s",
                self.stepper.step_in_force_s()
            )));
        }
        self.time_s = r.f64()?;
        self.horizon_s = r.f64()?;
        self.bond_seed = r.u64()?;
        r.section("particles")?;
        let n = self.state.len();
        self.state.position_m = StateReader::expect_len(r.vec3s()?, n, "positions")?;
        self.state.velocity_m_per_s = StateReader::expect_len(r.vec3s()?, n, "velocities")?;
        let images = StateReader::expect_len(r.u32s()?, 3 * n, "image counters")?;
        self.state.image = images
            .chunks_exact(3)
            .map(|c| [c[0] as i32, c[1] as i32, c[2] as i32])
            .collect();
        self.force_n = StateReader::expect_len(r.vec3s()?, n, "forces")?;
        self.previous_m = StateReader::expect_len(r.vec3s()?, n, "previous positions")?;
        self.report.max_overlap_m = r.f64()?;
        self.report.max_overlap_particle = r.usize()?;
        r.section("noise")?;
        self.noise.load_state(r)?;
        r.section("neighbours")?;
        self.nlist.load_state(r)?;
        r.section("far field")?;
        self.far_field.load_state(r)?;
        r.section("stepper")?;
        let tag = r.str()?;
        if tag != self.stepper.tag() {
            return Err(StateError::Corrupt(format!(
                "the checkpoint's stepper is '{}', the parameters give '{}'",
                crate::presets::error::cut(&tag),
                self.stepper.tag()
            )));
        }
        match &mut self.stepper {
            Stepper::Fixed(_) => Ok(()),
            Stepper::Adaptive(stepper, _) => stepper.load_state(r),
        }
    }
}
