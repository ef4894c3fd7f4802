//! The input thread: reads keys from the terminal in raw mode (crossterm), or from a file or a
//! pipe given with `--controls-from`, runs them through the [`KeyParser`] and hands the commands
//! to the [`ControlState`].
//!
//! Raw mode is entered by [`start`] and left when the returned [`InputHandle`] is dropped, which
//! the session does on every way a run ends (completed, quit, signal, blow-up); a panic hook
//! leaves it first on a panic, so the panic message is readable and the shell usable. Ctrl-C
//! arrives as byte 0x03 in raw mode (the terminal sends no SIGINT then) and is turned into what
//! SIGINT does: the stop flag is set to 2, and the run ends with exit code 130.
//!
//! The thread blocks in `read`; it is not joined. It ends at the end of its input, and with the
//! process otherwise.

use std::io::{IsTerminal, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::Once;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::console::Console;
use super::parser::{Input, KeyParser};
use super::state::ControlState;

/// Signal number stored in the stop flag for Ctrl-C.
const SIGINT: usize = 2;

/// Where the keys come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// The terminal on standard input, in raw mode.
    Terminal,
    /// A file, FIFO or pipe, read byte by byte as it arrives (`-` is standard input); no raw
    /// mode, nothing echoed.
    Stream(PathBuf),
}

/// Which source to use: `--controls-from` if given, else the terminal when [`terminal_usable`],
/// else none (the controls are off and the run behaves as without them).
pub fn choose(controls_from: Option<&Path>, disabled: bool) -> Option<Source> {
    if disabled {
        return None;
    }
    match controls_from {
        Some(path) => Some(Source::Stream(path.to_path_buf())),
        None => terminal_usable().then_some(Source::Terminal),
    }
}

/// Whether a presenter is at the terminal: standard input and standard error are both a
/// terminal (the keys come in on one, the answers go out on the other; a run whose stderr is
/// captured keeps its terminal untouched), and the process is not a background job of it (which
/// SIGTTOU would stop as soon as it switched to raw mode).
pub fn terminal_usable() -> bool {
    std::io::stdin().is_terminal() && std::io::stderr().is_terminal() && !in_background()
}

/// Whether standard input is the controlling terminal and another process group is in its
/// foreground.
#[cfg(unix)]
fn in_background() -> bool {
    // SAFETY: both calls only read the process and terminal state; an invalid descriptor or a
    // terminal that is not the controlling one makes tcgetpgrp return -1.
    let (foreground, own) = unsafe { (libc::tcgetpgrp(0), libc::getpgrp()) };
    foreground >= 0 && foreground != own
}

/// Whether the process is a background job of its terminal (never known here).
#[cfg(not(unix))]
fn in_background() -> bool {
    false
}

/// Keeps the input running and the terminal in raw mode; dropping it restores the terminal.
#[derive(Debug)]
pub struct InputHandle {
    console: Console,
    /// Held for its `Drop`.
    _raw: Option<RawMode>,
}

impl InputHandle {
    /// The console matching the terminal's mode.
    pub fn console(&self) -> Console {
        self.console.clone()
    }
}

/// Raw mode, left on drop.
#[derive(Debug)]
struct RawMode;

impl Drop for RawMode {
    fn drop(&mut self) {
        let _ = crossterm::terminal::disable_raw_mode();
    }
}

/// Starts reading `source`: enters raw mode for the terminal, then spawns the input thread.
/// Ctrl-C stores SIGINT in `stop_signal`. An error means the controls could not start (the run
/// can go on without them).
pub fn start(
    source: Source,
    state: Arc<ControlState>,
    stop_signal: Arc<AtomicUsize>,
) -> std::io::Result<InputHandle> {
    let raw = match source {
        Source::Terminal => {
            install_panic_hook();
            crossterm::terminal::enable_raw_mode()?;
            Some(RawMode)
        }
        Source::Stream(_) => None,
    };
    let console = Console::new(raw.is_some());
    let thread_console = console.clone();
    std::thread::Builder::new()
        .name("controls-input".into())
        .spawn(move || {
            let reader: std::io::Result<Box<dyn Read>> = match &source {
                Source::Terminal => Ok(Box::new(std::io::stdin())),
                Source::Stream(path) if path.as_os_str() == "-" => Ok(Box::new(std::io::stdin())),
                Source::Stream(path) => {
                    std::fs::File::open(path).map(|f| Box::new(f) as Box<dyn Read>)
                }
            };
            match reader {
                Ok(reader) => read_keys(reader, &state, &stop_signal, &thread_console),
                Err(e) => {
                    let shown = match &source {
                        Source::Stream(p) => p.display().to_string(),
                        Source::Terminal => "the terminal".into(),
                    };
                    thread_console.line(&format!(
                        "cannot read keys from {shown}: {e}; the controls are off"
                    ));
                }
            }
        })?;
    Ok(InputHandle { console, _raw: raw })
}

/// Reads until the end of the input, acting on every key.
fn read_keys(
    mut reader: Box<dyn Read>,
    state: &ControlState,
    stop_signal: &AtomicUsize,
    console: &Console,
) {
    let mut parser = KeyParser::new();
    let mut buf = [0u8; 64];
    loop {
        let n = match reader.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                console.line(&format!("reading keys failed: {e}; the controls are off"));
                return;
            }
        };
        for input in parser.feed(&buf[..n]) {
            match input {
                Input::Command(command) => {
                    if matches!(command, super::Command::SetSurfaceCharge(_)) {
                        console.clear_prompt();
                    }
                    state.send(command);
                }
                Input::Interrupt => {
                    console.clear_prompt();
                    console.line("Ctrl-C: stopping as for SIGINT");
                    stop_signal.store(SIGINT, Ordering::Relaxed);
                    state.wake();
                }
                Input::Prompt(text) => console.prompt(&text),
                Input::Cancelled => {
                    console.clear_prompt();
                    console.line("typing cancelled");
                }
                Input::Unknown(key) => {
                    console.line(&format!("key '{key}' does nothing; ? shows the keys"))
                }
            }
        }
    }
}

/// Leaves raw mode before the default panic message is printed (once per process).
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let _ = crossterm::terminal::disable_raw_mode();
            previous(info);
        }));
    });
}
