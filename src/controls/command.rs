//! What a presenter can ask of a running simulation. A [`Command`] is produced by the key parser
//! (input thread) and applied by the simulation thread between two steps.

/// Factor of one step of the surface charge density and of the Debye length: sqrt(2), so two
/// presses double or halve the value.
pub const STEP_FACTOR: f64 = std::f64::consts::SQRT_2;

/// Direction of a stepped change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Larger value (for the frame cadence: more frames per simulated second).
    Up,
    /// Smaller value (for the frame cadence: fewer frames per simulated second).
    Down,
}

/// One live command.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Stop stepping, or go on (the run stays responsive while paused).
    TogglePause,
    /// Double layer off (sigma = 0, the last sigma is remembered) or back on (the remembered one).
    ToggleEdl,
    /// Surface charge density sigma times or divided by [`STEP_FACTOR`]; from 0 going up it
    /// starts at [`crate::controls::parameter::FIRST_SURFACE_CHARGE_MC_PER_M2`].
    SurfaceCharge(Step),
    /// Surface charge density set to a typed value, in mC/m^2, exactly as typed (checked like a
    /// preset value when applied).
    SetSurfaceCharge(String),
    /// Debye length times or divided by [`STEP_FACTOR`].
    DebyeLength(Step),
    /// Applied field on or off.
    ToggleField,
    /// Frame cadence: [`Step::Up`] halves the simulated time between frames, [`Step::Down`]
    /// doubles it.
    FrameCadence(Step),
    /// Write a checkpoint (a loadable preset) and log the current positions as a static entity.
    Snapshot,
    /// Colour the particles by the next chain kind: contact, aligned, both (the viewer's
    /// colouring only; the simulation is untouched).
    NextColouring,
    /// Show the keys and the current values.
    Help,
    /// End the run cleanly, with the guarantees of Ctrl-C (exit code 130).
    Quit,
}
