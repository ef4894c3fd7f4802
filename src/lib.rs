//! # coreshell-view
//!
//! A Discrete Element Method (DEM) simulation of suspensions of magnetic core-shell colloids:
//! iron cores with a fixed magnetic moment along the field (+z) inside silica shells, after
//! Neville & Moreno-Atanasio, Front. Chem. 6:201 (2018). Every quantity inside the engine is SI.
//!
//! Equation of motion (paper eq. 1): `m x'' = F_cont + F_mag + F_edl + F_brw + F_drag`, with
//! Hertz contact on the shell ([`forces::contact`], eq. 2), Stokes drag ([`forces::drag`], eq. 3),
//! the Brownian force ([`forces::brownian`], eq. 4), Debye-Hueckel double-layer repulsion
//! ([`forces::edl`], eq. 5) and dipole-dipole attraction ([`forces::magnetic`], eq. 6), in a
//! periodic cube sized for the volume fraction ([`model::PeriodicBox`], eq. 9).
//!
//! One step runs these stages:
//! 1. **integrate** (first half, [`integrate`]): move particles with the forces of the current
//!    positions (explicit Euler, BAOAB Langevin, or overdamped Brownian dynamics);
//! 2. **neighbours** ([`neighbours`]): keep the Verlet list of short-range pairs valid (cell grid,
//!    rebuilt when a particle has moved half the skin);
//! 3. **forces** ([`forces`]): contact and EDL over the list, dipoles over all pairs (minimum
//!    image) or, from 2000 particles on, near pairs plus a particle-mesh Ewald far field;
//! 4. **integrate** (second half) and the stability guard ([`integrate::guard`]);
//! 5. **analysis** ([`analysis`], on its cadence only): contacts, singlets, coordination number,
//!    fragments, minimum surface gap, chains;
//! 6. **frames** out to the logger thread ([`viewer`]), which alone knows Rerun.
#![warn(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod checkpoint;
pub mod cli;
pub mod controls;
pub mod forces;
pub mod initial;
pub mod integrate;
pub mod model;
pub mod neighbours;
pub mod output;
pub mod plot;
pub mod presets;
pub mod run;
pub mod session;
pub mod simulation;
pub mod sweep;
pub mod viewer;
pub mod workers;
