//! Bounded fuzzing of the two ways a user hands the program text: preset files
//! ([`presets::parse`]) and `--set key=value` ([`presets::apply_assignment`]), and of building a
//! simulation from whatever they accept. Arbitrary strings and mutations of every shipped preset
//! must give `Ok` or a clear [`InputError`] (one line, naming its source, of bounded length),
//! never a panic.
//!
//! The cases come from a fixed seed so a failure reproduces; `FUZZ_CASES` (cases per target,
//! default 3000) and `FUZZ_SEED` run it longer or elsewhere. The default runs in a few seconds.

use coreshell_view::presets::{self, EMBEDDED, InputError, Preset, keys};
use coreshell_view::simulation::Simulation;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::panic::{AssertUnwindSafe, catch_unwind};

fn cases() -> usize {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000)
}

fn rng(salt: u64) -> Xoshiro256PlusPlus {
    let seed = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(35u64);
    Xoshiro256PlusPlus::seed_from_u64(seed ^ salt)
}

/// Fragments that TOML and the preset format give meaning to.
const TOKENS: &[&str] = &[
    "=",
    "\n",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    ".",
    "\"",
    "'",
    "'''",
    "\"\"\"",
    "#",
    " ",
    "\t",
    "\r\n",
    "\\",
    "\\u0000",
    "-",
    "+",
    "_",
    "e",
    "E",
    "0",
    "1",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "0x10",
    "0o7",
    "0b1",
    "1_000",
    "99999999999999999999",
    "9223372036854775807",
    "-9223372036854775808",
    "true",
    "false",
    "1979-05-27",
    "\u{e9}",
    "\u{1F600}",
    "\u{0}",
    "format_version",
    "format_version = 1",
    "description",
    "case",
    "\"06-C05\"",
    "\"999-C1\"",
    "[parameters]",
    "[[schedule]]",
    "[initial]",
    "positions_dp",
    "time_s",
    "[[1.0, 1.0, 1.0]]",
];

/// A value a fuzzed line may assign.
const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.5",
    "2",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "true",
    "false",
    "\"euler\"",
    "\"auto\"",
    "\"x\"",
    "[1, 2]",
    "{ a = 1 }",
    "1979-05-27",
    "\"\"",
    "9223372036854775807",
    "0.0",
    "-0.0",
    "1e-30",
    "3",
    "100000",
    "10000000",
];

fn random_text(r: &mut Xoshiro256PlusPlus) -> String {
    let mut s = String::new();
    for _ in 0..r.random_range(0..40) {
        match r.random_range(0..4) {
            0 => s.push_str(TOKENS.choose(r).unwrap()),
            1 => s.push_str(keys::KEYS.choose(r).unwrap().name),
            2 => s.push_str(VALUES.choose(r).unwrap()),
            _ => s.push(char::from_u32(r.random_range(0..0x300)).unwrap_or('?')),
        }
    }
    s
}

/// One mutation of a preset's text: a line dropped, duplicated or swapped, a value replaced by
/// an extreme one, a key or fragment inserted, the text cut, or bytes flipped.
fn mutate(text: &str, r: &mut Xoshiro256PlusPlus) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    for _ in 0..r.random_range(1..4) {
        let n = lines.len();
        let i = r.random_range(0..n);
        match r.random_range(0..8) {
            0 if n > 1 => {
                lines.remove(i);
            }
            1 => {
                let dup = lines[i].clone();
                lines.insert(i, dup);
            }
            2 => lines.swap(i, r.random_range(0..n)),
            3 => {
                if let Some((k, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{k}= {}", VALUES.choose(r).unwrap());
                }
            }
            4 => {
                let key = keys::KEYS.choose(r).unwrap().name;
                lines.insert(i, format!("{key} = {}", VALUES.choose(r).unwrap()));
            }
            5 => lines.insert(i, TOKENS.choose(r).unwrap().to_string()),
            6 => lines.truncate(i.max(1)),
            _ => {
                let mut bytes = lines[i].clone().into_bytes();
                if !bytes.is_empty() {
                    let j = r.random_range(0..bytes.len());
                    bytes[j] = r.random();
                }
                lines[i] = String::from_utf8_lossy(&bytes).into_owned();
            }
        }
    }
    lines.join("\n")
}

/// A clear error: one line, naming where the input came from, of bounded length.
fn assert_clear(e: &InputError, source: &str, input: &str) {
    let text = e.to_string();
    let shown = presets::error::cut(input);
    assert!(!e.message.trim().is_empty(), "empty message for {shown:?}");
    assert!(text.starts_with(source), "{text:?} does not name {source}");
    assert!(
        !text.contains('\n'),
        "more than one line for {shown:?}: {text:?}"
    );
    assert!(text.len() < 2000, "{} characters for {shown:?}", text.len());
}

/// Runs `f`, turning a panic into a test failure that shows the input.
fn no_panic<T>(input: &str, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| panic!("panicked on {:?}", presets::error::cut_to(input, 2000)))
}

/// A simulation built from an accepted preset must not panic either (kept small: at most 300
/// particles; larger ones are only parsed).
fn build(preset: &Preset, input: &str) {
    if preset.params.n_particles <= 300 {
        no_panic(input, || {
            let _ = Simulation::new(
                preset.params.clone(),
                preset.initial_positions_dp.as_deref(),
            );
        });
    }
}

#[test]
fn arbitrary_text_as_a_preset_never_panics() {
    let mut r = rng(1);
    for _ in 0..cases() {
        let mut text = random_text(&mut r);
        if r.random_bool(0.5) {
            text = format!("format_version = 1\n{text}");
        }
        match no_panic(&text, || presets::parse(&text, "fuzz.toml", "fuzz")) {
            Ok(p) => build(&p, &text),
            Err(e) => assert_clear(&e, "fuzz.toml", &text),
        }
    }
}

#[test]
fn mutated_shipped_presets_never_panic() {
    let mut r = rng(2);
    let mut accepted = 0;
    for n in 0..cases() {
        let (_, _, original) = EMBEDDED[n % EMBEDDED.len()];
        let text = mutate(original, &mut r);
        match no_panic(&text, || presets::parse(&text, "mutant.toml", "mutant")) {
            Ok(p) => {
                accepted += 1;
                build(&p, &text);
            }
            Err(e) => assert_clear(&e, "mutant.toml", &text),
        }
    }
    // The mutations are small: many must still parse, or the fuzzing only tests the first check.
    assert!(accepted > cases() / 10, "only {accepted} accepted");
}

#[test]
fn arbitrary_set_assignments_never_panic() {
    let mut r = rng(3);
    let base = presets::load("06-C05").unwrap();
    for _ in 0..cases() {
        let assignment = match r.random_range(0..3) {
            0 => random_text(&mut r),
            1 => format!(
                "{}={}",
                keys::KEYS.choose(&mut r).unwrap().name,
                VALUES.choose(&mut r).unwrap()
            ),
            _ => format!(
                "{}={}",
                keys::KEYS.choose(&mut r).unwrap().name,
                random_text(&mut r)
            ),
        };
        let mut preset = base.clone();
        let result = no_panic(&assignment, || {
            presets::apply_assignment(&mut preset, &assignment, "--set")
        });
        match result {
            Ok(()) => build(&preset, &assignment),
            Err(e) => assert_clear(&e, "--set", &assignment),
        }
        let result = no_panic(&assignment, || {
            presets::apply_duration(&mut base.clone(), &assignment, "--duration")
        });
        if let Err(e) = result {
            assert_clear(&e, "--duration", &assignment);
        }
    }
}

#[test]
fn a_newline_in_a_set_value_is_refused_not_cut() {
    let mut preset = presets::load("06-C05").unwrap();
    let e = presets::apply_assignment(&mut preset, "seed=7\nn_particles=3", "--set").unwrap_err();
    assert!(e.message.contains("line break"), "{e}");
    assert!(!e.to_string().contains('\n'), "{e}");
    // What TOML would read past the value is not dropped silently either.
    assert!(presets::apply_assignment(&mut preset, "seed=7 8", "--set").is_err());
    assert_eq!(
        preset.params.seed,
        presets::load("06-C05").unwrap().params.seed
    );
}
