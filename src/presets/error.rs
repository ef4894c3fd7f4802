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
    /// An error from `source` (cut to [`MAX_SOURCE_CHARS`] characters, see [`cut`]).
    pub fn new(source: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            source: cut_to(&source.into(), MAX_SOURCE_CHARS),
            message: message.into(),
        }
    }
}

/// The longest user text an error message echoes whole, characters.
pub const MAX_ECHO_CHARS: usize = 80;

/// The longest source (a path or a preset name) an error message echoes whole, characters.
pub const MAX_SOURCE_CHARS: usize = 400;

/// `text` as echoed in a message: whole up to [`MAX_ECHO_CHARS`] characters, else its start, an
/// ellipsis and how long it was, so a 100 KB bad value costs one line.
pub fn cut(text: &str) -> String {
    cut_to(text, MAX_ECHO_CHARS)
}

/// [`cut`] with a given limit.
pub fn cut_to(text: &str, max_chars: usize) -> String {
    let total = text.chars().count();
    if total <= max_chars {
        return text.to_string();
    }
    let start: String = text.chars().take(max_chars).collect();
    format!("{start}... ({total} characters in all)")
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.source, self.message)
    }
}

impl std::error::Error for InputError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_echoes_are_cut_and_say_how_long_they_were() {
        assert_eq!(cut("short"), "short");
        let long = "x".repeat(100_000);
        let shown = cut(&long);
        assert!(shown.len() < 200, "{shown}");
        assert!(shown.ends_with("... (100000 characters in all)"), "{shown}");
        // Characters, not bytes: a multi-byte text is cut on a character boundary.
        let wide = "\u{e9}".repeat(1000);
        assert!(cut(&wide).starts_with(&"\u{e9}".repeat(MAX_ECHO_CHARS)));
        assert!(InputError::new(long, "m").source.len() < 500);
    }
}
