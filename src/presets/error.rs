//! Errors in user input (preset files, `--set`, paths): one line that names the source, the key and
//! what is allowed. The binary prints them after `error: ` and exits with code 2.

use std::fmt;

/// A problem with user input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputError {
    /// Where the input came from: a file path, `preset NAME`, or `--set`.
    pub source: String,
    /// What is wrong, naming the key and the allowed values.
    pub message: String,
}

impl InputError {
    /// An error from `source`.
    pub fn new(source: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            source: source.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.source, self.message)
    }
}

impl std::error::Error for InputError {}
