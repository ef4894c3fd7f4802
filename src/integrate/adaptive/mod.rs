//! The adaptive overdamped stepper: Brownian dynamics with an adaptive step, either with
//! hard-sphere contacts (`hard-sphere`, the fast path for scenes without a double layer) or with
//! the stiff pair law solved implicitly (`overdamped-implicit`, scenes with a double layer)
//! (`docs/model.md`, "12. Integrators" and "11. Time scales and the step").
//!
//! The stepper itself is in `stepper` ([`AdaptiveStepper`]); its settings and what the
//! simulation must allow for are derived from the parameters in `settings` ([`AdaptiveSetup`]);
//! the bonds and well pairs the analysis reads are in `bonds`, the overlap projection and the
//! overlap the stability guard checks in `projection`.
//!
//! A particle moves with its Stokes mobility `1/gamma` under the position-dependent forces (the
//! dipoles; the Hertz force is replaced by the contact constraint) plus the contact forces
//! `lambda_b >= 0` of the pairs `b` that touch or could touch within the step:
//!
//! ```text
//! v_i = (F_i + sum_b lambda_b s_ib n_b) / gamma,     x_i += v_i dt + sqrt(2 kT dt / gamma) xi_i
//! ```
//!
//! The contact forces solve the complementarity problem of speculative contacts: for each pair
//! with surface gap `g_b` (centre distance minus `2R`) below the reach, the normal relative speed
//! `u_b = n_b . (v_j - v_i)` obeys `u_b >= -g_b / dt`, `lambda_b >= 0` and
//! `lambda_b (u_b + g_b/dt) = 0`: a pair never overlaps through the drift, and a pair pulled
//! together is held at contact by exactly the load that balances the pull. The problem is solved
//! exactly ([`super::contact_loads`]: chains and trees by elimination, loops through the Schur
//! complement of their loop-closing pairs), warm-started from the previous step's loads.
//!
//! Each step takes two solves. A deterministic one at the longest allowed step gives the speeds
//! that set the step; the largest speed counts only the loads of pairs already within the drift
//! limit of contact, so a pair that lands from further away is still limited by its free approach.
//! The step is then `min(longest, max_drift / v_max)`, never past the horizon the run loop sets
//! (the next sample or schedule time, or the end; [`crate::run`]). The second solve at that step
//! includes the Brownian displacement `sqrt(2 kT dt/gamma) xi` as the force
//! `gamma sqrt(2 kT dt/gamma) xi / dt`, so the step taken never overlaps two particles and opens a
//! bond only where the noise beats its load (a bond of 06-C05 is held by about 300 kT per
//! Brownian displacement). What overlap round-off leaves is
//! removed by moving the pair apart (Heyes & Melrose 1993). The longest step is set by the
//! Brownian displacement (`hard_sphere_max_noise_dp`, `integrate::timestep`).
//!
//! The normal draws `xi` are, on hard spheres by default (`hard_sphere_noise = "auto"`), the
//! mean `(xi_n + xi_{n+1}) / 2` of this step's and the next step's draws (Leimkuhler-Matthews),
//! which samples the stiff rolling and bending modes of bonded clusters with their Boltzmann
//! variance at any stable step; fresh each step (Euler-Maruyama, `"euler"`) that variance is
//! `1 / (1 - a/2)` times too large, `a = k dt / gamma`. With a stiff pair law the default is
//! Euler, closer than Leimkuhler-Matthews for implicit modes ([`crate::model::NoiseIncrement`]).
//!
//! A *bond*, for the analysis, is a pair within the drift limit of contact (or the reach
//! `hard_sphere_bond_reach_dp` sets; the dynamics never read it) that the forces press
//! together: [`AdaptiveStepper::bonds`] solves for its static load (every such pair at contact), and
//! its real Hertz state, picometres from contact, is drawn from the Boltzmann weight of that load
//! ([`crate::analysis::thermal_bond`]) when the paper's contact metrics are computed.
//!
//! With a stiff pair law (`overdamped-implicit`, [`AdaptiveSettings::law`]) the same stepper
//! runs scenes with a double layer: the candidate pairs (every pair within the law's range plus
//! what the step could close) carry the Hertz and EDL forces at the end of the step, solved by
//! backward Euler ([`super::stiff_pairs`]) instead of the complementarity problem, and nothing
//! is projected. The step limits are the same; a pair counts as landing (and so limits the step
//! by its free approach) when the step closes its gap by more than the drift limit. Its
//! *well pairs* ([`AdaptiveStepper::well_pairs`]) get their thermal state from
//! [`crate::analysis::thermal_well`].
//!
//! With inertia ([`AdaptiveSettings::inertia`]: `inertial-hard-sphere`, `inertial-implicit`)
//! the same candidates, load solves and step limits advance Langevin dynamics with inertia: the
//! free motion over the step (drag and noise integrated exactly with the force held) enters the
//! solve as an equivalent force at an effective mobility, and the loads are held over the step
//! as the forces are (`inertia`, [`AdaptiveStepper::advance_inertial`]). Units: SI.

mod bonds;
mod inertia;
mod projection;
mod ringing;
mod settings;
mod stepper;

pub use bonds::{Bond, WellPair};
pub use inertia::{InertiaSettings, LangevinStep};
pub use ringing::{RINGING_MIN_KT, RingingOrbit};
pub use settings::{AdaptiveSettings, AdaptiveSetup, PREDICTED_DRIFT_OVERSHOOT};
pub use stepper::{AdaptiveStats, AdaptiveStepper, MAX_STEP_HALVINGS};
