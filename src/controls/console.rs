//! Lines for the presenter on stderr. In raw mode the terminal does no output processing, so a
//! line is `\r`, clear-to-end, text, `\r\n`; a value being typed is kept on the last line and
//! drawn again below every message. Without a terminal (`--controls-from`) lines are plain and
//! nothing is echoed.

use parking_lot::Mutex;
use std::io::Write;
use std::sync::Arc;

/// Every line starts with this.
const PREFIX: &str = "controls: ";

/// Where the controls talk to the presenter. Cheap to clone; clones share the prompt.
#[derive(Clone, Debug, Default)]
pub struct Console {
    raw: bool,
    prompt: Arc<Mutex<String>>,
}

impl Console {
    /// A console for a terminal in raw mode (`raw`), or for plain stderr.
    pub fn new(raw: bool) -> Self {
        Self {
            raw,
            prompt: Arc::default(),
        }
    }

    /// Whether the terminal is in raw mode.
    pub fn is_raw(&self) -> bool {
        self.raw
    }

    /// Prints one line (the prompt, if any, is redrawn below it).
    pub fn line(&self, text: &str) {
        let prompt = self.prompt.lock();
        let mut err = std::io::stderr().lock();
        let _ = if self.raw {
            write!(err, "\r\x1b[K{PREFIX}{text}\r\n{}", prompt.as_str())
        } else {
            writeln!(err, "{PREFIX}{text}")
        };
        let _ = err.flush();
    }

    /// Shows the value being typed on the last line (raw mode; otherwise it is only kept, and
    /// nothing is echoed).
    pub fn prompt(&self, text: &str) {
        let mut prompt = self.prompt.lock();
        *prompt = format!("{PREFIX}sigma (mC/m^2) = {text}");
        if self.raw {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[K{}", prompt.as_str());
            let _ = err.flush();
        }
    }

    /// Removes the prompt line.
    pub fn clear_prompt(&self) {
        let mut prompt = self.prompt.lock();
        prompt.clear();
        if self.raw {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[K");
            let _ = err.flush();
        }
    }
}
