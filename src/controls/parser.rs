//! The key parser: turns the bytes typed on the terminal (or read from `--controls-from`) into
//! [`Input`]s. It holds only the state of a half-typed value and of an escape sequence, so the
//! same parser serves the raw terminal and a plain byte stream.
//!
//! | key            | input                                                       |
//! |----------------|-------------------------------------------------------------|
//! | space, `p`     | pause / resume                                              |
//! | `e`            | EDL off / on                                                |
//! | `+` (`=`), `-` | sigma up / down by sqrt 2                                   |
//! | `s` NUMBER ⏎   | sigma set to NUMBER mC/m^2 (Backspace edits, Esc cancels)   |
//! | `d`, `D`       | Debye length down / up by sqrt 2                            |
//! | `f`            | field off / on                                              |
//! | `]`, `[`       | frames faster / slower (x2)                                 |
//! | `c`            | snapshot                                                    |
//! | `a`            | chain colouring: contact / aligned / both                   |
//! | `q`            | quit                                                        |
//! | `?`, `h`       | help                                                        |
//! | Ctrl-C (0x03)  | interrupt, as SIGINT                                        |
//!
//! Escape sequences (arrow and function keys, `ESC [ ... final` or `ESC O final`) are swallowed
//! so that an arrow key never reads as `[`. A lone Esc is recognised when it ends a chunk of
//! input (terminals send a whole sequence in one write, a lone Esc alone): it cancels typing.
//! Enter, Tab and newlines outside typing are ignored, so a file of keys may contain newlines.

use super::command::{Command, Step};

/// What one or more bytes meant.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// A command for the simulation thread.
    Command(Command),
    /// Ctrl-C: stop as if SIGINT had arrived.
    Interrupt,
    /// Typing a value: the text so far (empty right after `s`).
    Prompt(String),
    /// Typing was abandoned (Esc, or Enter on an empty value).
    Cancelled,
    /// A printable key that does nothing.
    Unknown(char),
}

/// Byte that ends the typed value.
const ENTER: [u8; 2] = [b'\r', b'\n'];
/// Bytes that delete the last typed character.
const BACKSPACE: [u8; 2] = [0x7f, 0x08];
/// Ctrl-C in raw mode.
const CTRL_C: u8 = 0x03;
/// Escape.
const ESC: u8 = 0x1b;

#[derive(Clone, Debug, Default, PartialEq)]
enum Mode {
    /// Single keys.
    #[default]
    Keys,
    /// After `s`: collecting a value.
    Typing(String),
    /// After ESC; `typing` is what was being typed, if anything.
    Escape { typing: Option<String> },
    /// Inside `ESC [` or `ESC O`, until the final byte.
    Sequence { typing: Option<String> },
}

/// The parser state.
#[derive(Clone, Debug, Default)]
pub struct KeyParser {
    mode: Mode,
}

impl KeyParser {
    /// A parser waiting for single keys.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether a value is being typed.
    pub fn is_typing(&self) -> bool {
        matches!(
            self.mode,
            Mode::Typing(_) | Mode::Escape { typing: Some(_) } | Mode::Sequence { typing: Some(_) }
        )
    }

    /// Parses one chunk of input (what one `read` returned). A lone Esc at the end of the chunk
    /// counts as the Esc key.
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Input> {
        let mut out = Vec::new();
        for &b in bytes {
            self.byte(b, &mut out);
        }
        if let Mode::Escape { typing } = &self.mode {
            if typing.is_some() {
                out.push(Input::Cancelled);
            }
            self.mode = Mode::Keys;
        }
        out
    }

    fn byte(&mut self, b: u8, out: &mut Vec<Input>) {
        if b == CTRL_C {
            self.mode = Mode::Keys;
            out.push(Input::Interrupt);
            return;
        }
        match std::mem::take(&mut self.mode) {
            Mode::Keys => out.extend(self.key(b)),
            Mode::Typing(mut text) => {
                if ENTER.contains(&b) {
                    let value = text.trim();
                    out.push(if value.is_empty() {
                        Input::Cancelled
                    } else {
                        Input::Command(Command::SetSurfaceCharge(value.to_string()))
                    });
                } else if b == ESC {
                    self.mode = Mode::Escape { typing: Some(text) };
                } else if BACKSPACE.contains(&b) || (0x20..0x7f).contains(&b) {
                    if BACKSPACE.contains(&b) {
                        text.pop();
                    } else {
                        text.push(char::from(b));
                    }
                    out.push(Input::Prompt(text.clone()));
                    self.mode = Mode::Typing(text);
                } else {
                    self.mode = Mode::Typing(text);
                }
            }
            Mode::Escape { typing } => {
                if b == b'[' || b == b'O' {
                    self.mode = Mode::Sequence { typing };
                    return;
                }
                // A lone Esc followed by a key: the Esc cancels typing, then the key counts.
                if typing.is_some() {
                    out.push(Input::Cancelled);
                }
                out.extend(self.key(b));
            }
            Mode::Sequence { typing } => {
                self.mode = if (0x40..=0x7e).contains(&b) {
                    typing.map_or(Mode::Keys, Mode::Typing)
                } else {
                    Mode::Sequence { typing }
                };
            }
        }
    }

    /// A single key (the mode is `Keys` and has been taken).
    fn key(&mut self, b: u8) -> Option<Input> {
        let command = match b {
            b' ' | b'p' => Command::TogglePause,
            b'e' => Command::ToggleEdl,
            b'+' | b'=' => Command::SurfaceCharge(Step::Up),
            b'-' => Command::SurfaceCharge(Step::Down),
            b'd' => Command::DebyeLength(Step::Down),
            b'D' => Command::DebyeLength(Step::Up),
            b'f' => Command::ToggleField,
            b']' => Command::FrameCadence(Step::Up),
            b'[' => Command::FrameCadence(Step::Down),
            b'c' => Command::Snapshot,
            b'a' => Command::NextColouring,
            b'q' => Command::Quit,
            b'?' | b'h' => Command::Help,
            b's' => {
                self.mode = Mode::Typing(String::new());
                return Some(Input::Prompt(String::new()));
            }
            ESC => {
                self.mode = Mode::Escape { typing: None };
                return None;
            }
            0x21..=0x7e => return Some(Input::Unknown(char::from(b))),
            _ => return None,
        };
        Some(Input::Command(command))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(bytes: &[u8]) -> Vec<Input> {
        KeyParser::new().feed(bytes)
    }
    fn command(c: Command) -> Input {
        Input::Command(c)
    }

    #[test]
    fn single_keys_map_to_their_commands() {
        use Command::*;
        assert_eq!(
            parse(b" pe+=-dDf][caq?h"),
            [
                TogglePause,
                TogglePause,
                ToggleEdl,
                SurfaceCharge(Step::Up),
                SurfaceCharge(Step::Up),
                SurfaceCharge(Step::Down),
                DebyeLength(Step::Down),
                DebyeLength(Step::Up),
                ToggleField,
                FrameCadence(Step::Up),
                FrameCadence(Step::Down),
                Snapshot,
                NextColouring,
                Quit,
                Help,
                Help,
            ]
            .map(command)
        );
    }

    #[test]
    fn newlines_are_ignored_and_other_keys_are_reported() {
        assert_eq!(
            parse(b"p\n\r\tx"),
            [command(Command::TogglePause), Input::Unknown('x')]
        );
    }

    #[test]
    fn a_typed_value_is_collected_until_enter() {
        let inputs = parse(b"s12.5\r");
        assert_eq!(
            inputs.last(),
            Some(&command(Command::SetSurfaceCharge("12.5".into())))
        );
        let prompts: Vec<_> = inputs
            .iter()
            .filter_map(|i| {
                if let Input::Prompt(t) = i {
                    Some(t.as_str())
                } else {
                    None
                }
            })
            .collect();
        assert_eq!(prompts, ["", "1", "12", "12.", "12.5"]);
        // Newline also ends it; spaces around the value are dropped; keys work again after it.
        assert_eq!(parse(b"s 30 \nq").last(), Some(&command(Command::Quit)));
        assert!(parse(b"s 30 \n").contains(&command(Command::SetSurfaceCharge("30".into()))));
    }

    #[test]
    fn typing_keeps_what_is_typed_even_if_it_is_not_a_number() {
        // The check happens when the value is applied, with the preset loader's rules.
        assert_eq!(
            parse(b"sabc\n").last(),
            Some(&command(Command::SetSurfaceCharge("abc".into())))
        );
        // Letters that are keys elsewhere are text while typing.
        assert_eq!(
            parse(b"sqpe\n").last(),
            Some(&command(Command::SetSurfaceCharge("qpe".into())))
        );
    }

    #[test]
    fn backspace_edits_and_empty_enter_cancels() {
        assert_eq!(
            parse(b"s15\x7f\x7f2\r").last(),
            Some(&command(Command::SetSurfaceCharge("2".into())))
        );
        assert_eq!(
            parse(b"s15\x08\r").last(),
            Some(&command(Command::SetSurfaceCharge("1".into())))
        );
        assert_eq!(parse(b"s\r").last(), Some(&Input::Cancelled));
    }

    #[test]
    fn esc_cancels_typing_and_arrow_keys_are_swallowed() {
        // A lone Esc at the end of a chunk.
        let mut p = KeyParser::new();
        p.feed(b"s12");
        assert!(p.is_typing());
        assert_eq!(p.feed(b"\x1b"), [Input::Cancelled]);
        assert!(!p.is_typing());
        assert_eq!(p.feed(b"q"), [command(Command::Quit)]);
        // Arrow keys (CSI and SS3 forms) and a function key do nothing, not even '['.
        assert_eq!(
            parse(b"\x1b[A\x1b[B\x1bOC\x1b[15~p"),
            [command(Command::TogglePause)]
        );
        // An arrow key while typing leaves the typed text alone.
        assert_eq!(
            parse(b"s1\x1b[D2\r").last(),
            Some(&command(Command::SetSurfaceCharge("12".into())))
        );
        // Esc then a key in the same chunk: typing is cancelled and the key counts.
        assert_eq!(
            parse(b"s12\x1bq"),
            [
                Input::Prompt("".into()),
                Input::Prompt("1".into()),
                Input::Prompt("12".into()),
                Input::Cancelled,
                command(Command::Quit)
            ]
        );
    }

    #[test]
    fn ctrl_c_interrupts_from_any_state() {
        assert_eq!(parse(b"\x03"), [Input::Interrupt]);
        assert_eq!(parse(b"s12\x03").last(), Some(&Input::Interrupt));
        let mut p = KeyParser::new();
        p.feed(b"s1\x03");
        assert!(!p.is_typing(), "Ctrl-C leaves typing");
        assert_eq!(parse(b"\x1b[\x03").last(), Some(&Input::Interrupt));
    }

    #[test]
    fn a_value_may_arrive_in_several_chunks() {
        let mut p = KeyParser::new();
        assert_eq!(
            p.feed(b"s2"),
            [Input::Prompt("".into()), Input::Prompt("2".into())]
        );
        assert_eq!(p.feed(b"5"), [Input::Prompt("25".into())]);
        assert_eq!(
            p.feed(b"\r"),
            [command(Command::SetSurfaceCharge("25".into()))]
        );
    }
}
