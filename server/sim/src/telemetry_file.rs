//! The telemetry file of a batch run in the format asked for: `telemetry.csv`
//! ([`super::csv`]) or `telemetry.parquet` ([`super::parquet`]), the same columns and
//! values either way.

use std::path::Path;

use super::csv::{CsvWriter, Row};
use super::parquet::ParquetWriter;

/// A telemetry file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Text, one line per tick, unknown values empty.
    Csv,
    /// Parquet, unknown values null.
    Parquet,
}

impl Format {
    /// The file's name in a run's output folder.
    pub fn file_name(self) -> &'static str {
        match self {
            Format::Csv => "telemetry.csv",
            Format::Parquet => "telemetry.parquet",
        }
    }
}

/// A telemetry file being written on a thread of its own.
pub enum TelemetryFile {
    /// `telemetry.csv`.
    Csv(CsvWriter),
    /// `telemetry.parquet`.
    Parquet(ParquetWriter),
}

impl TelemetryFile {
    /// Creates `path` in `format`.
    pub fn create(format: Format, path: &Path) -> anyhow::Result<Self> {
        Ok(match format {
            Format::Csv => TelemetryFile::Csv(CsvWriter::create(path)?),
            Format::Parquet => TelemetryFile::Parquet(ParquetWriter::create(path)?),
        })
    }

    /// Queues one row.
    pub fn push(&mut self, row: Row) -> anyhow::Result<()> {
        match self {
            TelemetryFile::Csv(w) => w.push(row),
            TelemetryFile::Parquet(w) => w.push(row),
        }
    }

    /// Writes what is queued and closes the file; returns the rows written.
    pub fn finish(self) -> anyhow::Result<u64> {
        match self {
            TelemetryFile::Csv(w) => w.finish(),
            TelemetryFile::Parquet(w) => w.finish(),
        }
    }
}
