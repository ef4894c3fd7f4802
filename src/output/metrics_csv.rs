//! The metrics table: one CSV row per sample interval, written whole and flushed row by row so
//! that a run stopped by a signal or the stability guard keeps every row written so far.
//! Non-finite values are never written: the guard stops the run first, and a missing quantity is
//! an empty cell.
//!
//! A row that cannot be written whole (a full disk) is cut off again, so the file ends with the
//! last complete row, and the error is returned; the run reports it (exit code 4).
//!
//! A resumed run ([`crate::checkpoint`]) continues the file of the interrupted one: the
//! checkpoint holds the length and SHA-256 of the complete rows it had ([`CsvMark`]); the file
//! must begin with exactly those bytes, the rows written after the checkpoint (which the resumed
//! run writes again, the same) are cut off, and new rows are appended. Nothing before the
//! checkpoint is rewritten.

use crate::analysis::Metrics;
use crate::model::Parameters;
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{Read as _, Seek as _, Write as _};
use std::path::Path;

/// Column names, in order.
pub const COLUMNS: [&str; 18] = [
    "time_s",
    "step",
    "dt_s",
    "singlet_ratio",
    "coordination_number",
    "largest_fragment_ratio",
    "min_surface_gap_m",
    "n_contacts",
    "n_chains",
    "mean_chain_size",
    "aligned_singlet_ratio",
    "aligned_coordination_number",
    "aligned_largest_fragment_ratio",
    "aligned_n_chains",
    "surface_charge_mC_per_m2",
    "debye_length_m",
    "field_on",
    "wall_s",
];

/// A metrics CSV being written.
pub struct MetricsCsv {
    file: File,
    /// Bytes of the header and the complete rows.
    complete_bytes: u64,
    rows: u64,
    /// Digest of the complete bytes so far (for checkpoints).
    digest: Sha256,
}

/// Where a CSV stood at a checkpoint: its complete rows, their bytes (header included) and the
/// SHA-256 of those bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvMark {
    /// Rows written.
    pub rows: u64,
    /// Bytes of the header and the rows.
    pub bytes: u64,
    /// SHA-256 of those bytes.
    pub sha256: [u8; 32],
}

impl MetricsCsv {
    /// Creates (truncates) the file and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut csv = Self {
            file: File::create(path)?,
            complete_bytes: 0,
            rows: 0,
            digest: Sha256::new(),
        };
        csv.append(&COLUMNS.map(String::from))?;
        Ok(csv)
    }

    /// Where the file stands now.
    pub fn mark(&self) -> CsvMark {
        CsvMark {
            rows: self.rows,
            bytes: self.complete_bytes,
            sha256: self.digest.clone().finalize().into(),
        }
    }

    /// Checks that `path` begins with the bytes of `mark` and returns their digest state; an
    /// `Err(message)` says why the file is not the one the checkpoint wrote.
    fn check_prefix(path: &Path, mark: &CsvMark) -> std::io::Result<Result<Sha256, String>> {
        let mut file = File::open(path)?;
        let len = file.metadata()?.len();
        if len < mark.bytes {
            return Ok(Err(format!(
                "it has {len} bytes, fewer than the {} it had at the checkpoint ({} rows)",
                mark.bytes, mark.rows
            )));
        }
        let mut digest = Sha256::new();
        let mut left = mark.bytes;
        let mut buf = vec![0u8; 1 << 16];
        while left > 0 {
            let n = file.read(&mut buf[..left.min(1 << 16) as usize])?;
            if n == 0 {
                break;
            }
            digest.update(&buf[..n]);
            left -= n as u64;
        }
        if left > 0 || <[u8; 32]>::from(digest.clone().finalize()) != mark.sha256 {
            return Ok(Err(format!(
                "its first {} bytes ({} rows) are not those of the checkpoint's run",
                mark.bytes, mark.rows
            )));
        }
        Ok(Ok(digest))
    }

    /// Checks, creating and changing nothing, that `path` can be continued from `mark`.
    pub fn check_resumable(path: &Path, mark: &CsvMark) -> Result<(), String> {
        match Self::check_prefix(path, mark) {
            Ok(Ok(_)) => Ok(()),
            Ok(Err(why)) => Err(why),
            Err(e) => Err(format!("cannot read it: {e}")),
        }
    }

    /// Continues the file at `mark`: rows after it are cut off, new ones appended.
    pub fn resume(path: &Path, mark: &CsvMark) -> std::io::Result<Self> {
        let digest = Self::check_prefix(path, mark)?
            .map_err(|why| std::io::Error::new(std::io::ErrorKind::InvalidData, why))?;
        let mut file = std::fs::OpenOptions::new().write(true).open(path)?;
        file.set_len(mark.bytes)?;
        file.seek(std::io::SeekFrom::End(0))?;
        Ok(Self {
            file,
            complete_bytes: mark.bytes,
            rows: mark.rows,
            digest,
        })
    }

    /// Writes one record whole; on an error, cuts off what part of it reached the file (where
    /// the file can be cut: not a device such as `/dev/full`).
    fn append(&mut self, record: &[String]) -> std::io::Result<()> {
        let mut line = csv::Writer::from_writer(Vec::new());
        line.write_record(record)?;
        let bytes = line.into_inner().map_err(|e| e.into_error())?;
        let written = self.file.write_all(&bytes).and_then(|()| self.file.flush());
        if let Err(e) = written {
            let _ = self.file.set_len(self.complete_bytes);
            return Err(e);
        }
        self.complete_bytes += bytes.len() as u64;
        self.digest.update(&bytes);
        Ok(())
    }

    /// Appends one row and flushes it.
    pub fn write_row(
        &mut self,
        time_s: f64,
        step: u64,
        dt_s: f64,
        m: &Metrics,
        p: &Parameters,
        wall_s: f64,
    ) -> std::io::Result<()> {
        let real = |x: f64| {
            if x.is_finite() {
                format!("{x:e}")
            } else {
                String::new()
            }
        };
        let record = [
            real(time_s),
            step.to_string(),
            real(dt_s),
            real(m.singlet_ratio),
            real(m.coordination_number),
            real(m.largest_fragment_ratio),
            real(m.min_surface_gap_m),
            m.n_contacts.to_string(),
            m.n_chains.to_string(),
            real(m.mean_chain_size),
            real(m.aligned_singlet_ratio),
            real(m.aligned_coordination_number),
            real(m.aligned_largest_fragment_ratio),
            m.aligned_n_chains.to_string(),
            real(p.surface_charge_c_per_m2 * 1e3),
            real(p.debye_length_m),
            p.field_on.to_string(),
            format!("{wall_s:.3}"),
        ];
        self.append(&record)?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}
