//! The byte layer of a checkpoint: a writer and a reader of little-endian fixed-width numbers,
//! floats as their raw IEEE-754 bits (so every value reads back as the same bits, non-finite ones
//! included), length-prefixed sequences and named sections, and the [`SavedState`] trait through
//! which each stateful part of a run writes and reads its own fields.
//!
//! A reader never trusts a length: a sequence longer than what is left of the input is refused as
//! [`StateError::Truncated`] before anything is allocated, and a section whose name is not the
//! expected one as [`StateError::Corrupt`], so a damaged file is an error, never a panic or a run
//! from wrong state.

use glam::DVec3;

/// Why a checkpoint's state could not be read (or, for [`StateError::Unsupported`], written).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StateError {
    /// The input ended inside a value.
    #[error("the file ends early (truncated): {0}")]
    Truncated(String),
    /// A value is not what the layout allows.
    #[error("the file is damaged: {0}")]
    Corrupt(String),
    /// The state of a part of the run cannot be saved, so it is not resumable.
    #[error("{0}")]
    Unsupported(String),
}

/// Appends values to a checkpoint's bytes.
#[derive(Debug, Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }
    /// The bytes written.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
    /// A section marker: the reader checks it with [`StateReader::section`].
    pub fn section(&mut self, name: &str) {
        self.str(name);
    }
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    /// A boolean as one byte.
    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    /// A 32-bit integer.
    pub fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A 64-bit integer.
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A length or index.
    pub fn usize(&mut self, v: usize) {
        self.u64(v as u64);
    }
    /// A float as its bits.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// An optional float.
    pub fn opt_f64(&mut self, v: Option<f64>) {
        self.bool(v.is_some());
        self.f64(v.unwrap_or(0.0));
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self, v: &[u8]) {
        self.usize(v.len());
        self.bytes.extend_from_slice(v);
    }
    /// A string.
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }
    /// Vectors, m or N or m/s.
    pub fn vec3s(&mut self, v: &[DVec3]) {
        self.usize(v.len());
        for x in v {
            self.f64(x.x);
            self.f64(x.y);
            self.f64(x.z);
        }
    }
    /// Floats.
    pub fn f64s(&mut self, v: &[f64]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
    /// 64-bit integers.
    pub fn u64s(&mut self, v: &[u64]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.u64(x));
    }
    /// 32-bit integers.
    pub fn u32s(&mut self, v: &[u32]) {
        self.usize(v.len());
        v.iter().for_each(|&x| self.u32(x));
    }
    /// Pairs of particle indices.
    pub fn pairs(&mut self, v: &[[u32; 2]]) {
        self.usize(v.len());
        for [i, j] in v {
            self.u32(*i);
            self.u32(*j);
        }
    }
    /// A serde value (for structs with many fields), as its value tree with floats as bits, so
    /// no float goes through text.
    pub fn json<T: serde::Serialize>(&mut self, v: &T) -> Result<(), StateError> {
        let value = serde_json::to_value(v)
            .map_err(|e| StateError::Unsupported(format!("cannot encode the state: {e}")))?;
        self.value(&value);
        Ok(())
    }

    fn value(&mut self, v: &serde_json::Value) {
        use serde_json::Value;
        match v {
            Value::Null => self.u8(0),
            Value::Bool(b) => {
                self.u8(1);
                self.bool(*b);
            }
            Value::Number(n) => {
                if let Some(u) = n.as_u64() {
                    self.u8(2);
                    self.u64(u);
                } else if let Some(i) = n.as_i64() {
                    self.u8(3);
                    self.u64(i as u64);
                } else {
                    self.u8(4);
                    self.f64(n.as_f64().unwrap_or(f64::NAN));
                }
            }
            Value::String(t) => {
                self.u8(5);
                self.str(t);
            }
            Value::Array(items) => {
                self.u8(6);
                self.usize(items.len());
                items.iter().for_each(|x| self.value(x));
            }
            Value::Object(map) => {
                self.u8(7);
                self.usize(map.len());
                for (k, x) in map {
                    self.str(k);
                    self.value(x);
                }
            }
        }
    }
}

/// Reads values back in the order they were written.
#[derive(Debug)]
pub struct StateReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> StateReader<'a> {
    /// A reader of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], StateError> {
        if n > self.remaining() {
            return Err(StateError::Truncated(format!(
                "{what} needs {n} bytes at offset {}, {} left",
                self.at,
                self.remaining()
            )));
        }
        let out = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(out)
    }
    /// Checks the section marker `name`.
    pub fn section(&mut self, name: &str) -> Result<(), StateError> {
        let found = self.str()?;
        if found == name {
            Ok(())
        } else {
            Err(StateError::Corrupt(format!(
                "expected the section '{name}', found '{}'",
                crate::presets::error::cut(&found)
            )))
        }
    }
    /// One byte.
    pub fn u8(&mut self) -> Result<u8, StateError> {
        Ok(self.take(1, "a byte")?[0])
    }
    /// A boolean.
    pub fn bool(&mut self) -> Result<bool, StateError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(StateError::Corrupt(format!("a boolean reads {b}"))),
        }
    }
    /// A 32-bit integer.
    pub fn u32(&mut self) -> Result<u32, StateError> {
        let b = self.take(4, "an integer")?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    /// A 64-bit integer.
    pub fn u64(&mut self) -> Result<u64, StateError> {
        let b = self.take(8, "an integer")?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    /// A length or index.
    pub fn usize(&mut self) -> Result<usize, StateError> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| StateError::Corrupt(format!("a length reads {v}")))
    }
    /// A float.
    pub fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// An optional float.
    pub fn opt_f64(&mut self) -> Result<Option<f64>, StateError> {
        let some = self.bool()?;
        let v = self.f64()?;
        Ok(some.then_some(v))
    }
    /// A length of `elem` bytes per item, checked against what is left.
    fn len(&mut self, elem: usize, what: &str) -> Result<usize, StateError> {
        let n = self.usize()?;
        if n.saturating_mul(elem) > self.remaining() {
            return Err(StateError::Truncated(format!(
                "{what}: {n} items of {elem} bytes at offset {}, {} bytes left",
                self.at,
                self.remaining()
            )));
        }
        Ok(n)
    }
    /// Length-prefixed bytes.
    pub fn bytes(&mut self) -> Result<&'a [u8], StateError> {
        let n = self.len(1, "bytes")?;
        self.take(n, "bytes")
    }
    /// A string.
    pub fn str(&mut self) -> Result<String, StateError> {
        let b = self.bytes()?;
        String::from_utf8(b.to_vec()).map_err(|_| StateError::Corrupt("a text is not UTF-8".into()))
    }
    /// Vectors.
    pub fn vec3s(&mut self) -> Result<Vec<DVec3>, StateError> {
        let n = self.len(24, "vectors")?;
        (0..n)
            .map(|_| Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
    /// Floats.
    pub fn f64s(&mut self) -> Result<Vec<f64>, StateError> {
        let n = self.len(8, "floats")?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// 64-bit integers.
    pub fn u64s(&mut self) -> Result<Vec<u64>, StateError> {
        let n = self.len(8, "integers")?;
        (0..n).map(|_| self.u64()).collect()
    }
    /// 32-bit integers.
    pub fn u32s(&mut self) -> Result<Vec<u32>, StateError> {
        let n = self.len(4, "integers")?;
        (0..n).map(|_| self.u32()).collect()
    }
    /// Pairs of particle indices.
    pub fn pairs(&mut self) -> Result<Vec<[u32; 2]>, StateError> {
        let n = self.len(8, "pairs")?;
        (0..n).map(|_| Ok([self.u32()?, self.u32()?])).collect()
    }
    /// A serde value written by [`StateWriter::json`].
    pub fn json<T: serde::de::DeserializeOwned>(&mut self) -> Result<T, StateError> {
        let value = self.value(0)?;
        serde_json::from_value(value).map_err(|e| StateError::Corrupt(format!("{e}")))
    }

    fn value(&mut self, depth: usize) -> Result<serde_json::Value, StateError> {
        use serde_json::{Number, Value};
        if depth > 32 {
            return Err(StateError::Corrupt("a value nested too deep".into()));
        }
        Ok(match self.u8()? {
            0 => Value::Null,
            1 => Value::Bool(self.bool()?),
            2 => Value::Number(self.u64()?.into()),
            3 => Value::Number((self.u64()? as i64).into()),
            4 => {
                let x = self.f64()?;
                Value::Number(Number::from_f64(x).ok_or_else(|| {
                    StateError::Corrupt(format!("a non-finite number {x} in a value"))
                })?)
            }
            5 => Value::String(self.str()?),
            6 => {
                let n = self.len(1, "a list")?;
                Value::Array(
                    (0..n)
                        .map(|_| self.value(depth + 1))
                        .collect::<Result<_, _>>()?,
                )
            }
            7 => {
                let n = self.len(2, "a table")?;
                let mut map = serde_json::Map::new();
                for _ in 0..n {
                    let k = self.str()?;
                    map.insert(k, self.value(depth + 1)?);
                }
                Value::Object(map)
            }
            tag => return Err(StateError::Corrupt(format!("a value of kind {tag}"))),
        })
    }
    /// A count of particles that must be `n`.
    pub fn expect_len<T>(v: Vec<T>, n: usize, what: &str) -> Result<Vec<T>, StateError> {
        if v.len() == n {
            Ok(v)
        } else {
            Err(StateError::Corrupt(format!(
                "{what}: {} values for {n} particles",
                v.len()
            )))
        }
    }
}

/// A part of a run whose fields affect what comes after it (positions, RNG streams, warm
/// starts, lists whose order fixes a float sum). Each part writes and reads its own fields, in
/// one order; a part whose state cannot be saved returns [`StateError::Unsupported`] from
/// [`Self::save_state`] with a message naming it, so such a run refuses to checkpoint instead of
/// resuming wrong.
pub trait SavedState {
    /// Writes the fields.
    fn save_state(&self, w: &mut StateWriter) -> Result<(), StateError>;
    /// Reads them back into a part made from the same parameters.
    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_reads_back_as_the_same_bits() {
        let floats = [
            0.0,
            -0.0,
            1e-300,
            f64::MIN_POSITIVE / 3.0,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut w = StateWriter::new();
        w.section("s");
        w.f64s(&floats);
        w.vec3s(&[DVec3::new(1.0 / 3.0, -2.5e-7, 7.0)]);
        w.pairs(&[[1, 2], [3, u32::MAX]]);
        w.opt_f64(None);
        w.u64(u64::MAX);
        let bytes = w.into_bytes();
        let mut r = StateReader::new(&bytes);
        r.section("s").unwrap();
        let back = r.f64s().unwrap();
        assert_eq!(
            back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            floats.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(
            r.vec3s().unwrap(),
            vec![DVec3::new(1.0 / 3.0, -2.5e-7, 7.0)]
        );
        assert_eq!(r.pairs().unwrap(), vec![[1, 2], [3, u32::MAX]]);
        assert_eq!(r.opt_f64().unwrap(), None);
        assert_eq!(r.u64().unwrap(), u64::MAX);
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn the_parameters_read_back_equal() {
        let p = crate::model::Parameters {
            seed: u64::MAX - 3,
            surface_charge_c_per_m2: 0.1 * 1e-3 / 3.0,
            ..Default::default()
        };
        let mut w = StateWriter::new();
        w.json(&p).unwrap();
        let bytes = w.into_bytes();
        let back: crate::model::Parameters = StateReader::new(&bytes).json().unwrap();
        assert_eq!(
            format!("{back:?}"),
            format!("{p:?}"),
            "every float and integer the same"
        );
        assert_eq!(back, p);
    }

    #[test]
    fn a_length_past_the_end_is_refused_before_allocating() {
        let mut w = StateWriter::new();
        w.u64(u64::MAX / 2);
        let bytes = w.into_bytes();
        let err = StateReader::new(&bytes).vec3s().unwrap_err();
        assert!(matches!(err, StateError::Truncated(_)), "{err}");
        let err = StateReader::new(&bytes[..3]).u64().unwrap_err();
        assert!(matches!(err, StateError::Truncated(_)), "{err}");
    }

    #[test]
    fn a_wrong_section_is_named() {
        let mut w = StateWriter::new();
        w.section("particles");
        let bytes = w.into_bytes();
        let err = StateReader::new(&bytes).section("clock").unwrap_err();
        assert!(err.to_string().contains("'clock'"), "{err}");
    }
}
