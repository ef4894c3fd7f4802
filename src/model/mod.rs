//! State only: the parameters of a run, the species derived from them, the periodic box and the
//! particle arrays. No algorithms and no I/O live here.

pub mod parameters;
pub mod particles;
pub mod periodic_box;
pub mod species;

pub use parameters::{DipoleFarSum, IntegratorKind, NoiseIncrement, Parameters};
pub use particles::Particles;
pub use periodic_box::PeriodicBox;
pub use species::{PairConstants, Species};
