//! Live controls: steer a running simulation from the terminal while the viewer watches.
//!
//! ```text
//! terminal (raw mode) or --controls-from ──bytes──> input thread: KeyParser -> Command
//!                                                        │ ControlState::send (Mutex + flag)
//!                                                        v
//! simulation thread, between two steps: one atomic load; when set, take the commands and apply
//!   them with the preset loader's checks ──> Console line, ControlRecord ──> logger thread:
//!   TextLog on `events`, `controls/*` series, static `snapshots/step_<N>`
//! ```
//!
//! | key            | action                                                            |
//! |----------------|-------------------------------------------------------------------|
//! | space, `p`     | pause / resume (the run stays responsive: quit works while paused) |
//! | `e`            | EDL off (sigma = 0, the last sigma is remembered) / on again       |
//! | `+`, `-`       | sigma up / down by sqrt 2 (from 0, up starts at 1 mC/m^2)          |
//! | `s` NUMBER ⏎   | sigma set to NUMBER mC/m^2 (checked like a preset value)           |
//! | `d`, `D`       | Debye length down / up by sqrt 2                                  |
//! | `f`            | field off / on                                                    |
//! | `]`, `[`       | frames faster / slower (x2 in simulated time between frames)       |
//! | `c`            | snapshot: checkpoint preset + static entity in the recording      |
//! | `a`            | chain colouring: contact / aligned / both (the legend follows)     |
//! | `q`            | quit cleanly, as Ctrl-C (exit code 130)                            |
//! | `?`            | help and the current values                                       |
//! | Ctrl-C         | as SIGINT (exit code 130)                                         |
//!
//! A change is applied between two steps with the checks of the preset loader
//! ([`parameter`]); a refused value leaves the run going. Every change is an event in the
//! recording (with the new value) and a point in the `controls/*` series, and the metrics CSV
//! carries sigma, the Debye length and the field state in every row. When standard input or
//! standard error is not a terminal, or the run is a background job (and no `--controls-from` is
//! given), the controls are off and nothing changes ([`input::terminal_usable`]).

pub mod checkpoint;
pub mod command;
pub mod console;
pub mod input;
pub mod live;
pub mod parameter;
pub mod parser;
pub mod state;

pub use checkpoint::CheckpointTarget;
pub use command::{Command, Step};
pub use console::Console;
pub use input::{InputHandle, Source};
pub use live::LiveControls;
pub use parser::{Input, KeyParser};
pub use state::ControlState;

/// The one-line help, shown at the start and on `?`.
pub const HELP: &str = "keys: space/p pause | e EDL on/off | +/- sigma up/down x sqrt2 | s<value>Enter set sigma (mC/m^2) | \
                        d/D Debye length down/up | f field | ]/[ frames faster/slower | c snapshot | a colouring | q quit | ? help";
