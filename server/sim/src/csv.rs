//! Telemetry CSV: the header of docs/TELEMETRY.md, one row per control tick, unknown values
//! (NaN) as empty fields, numbers in their shortest exact form so a value read back is
//! the value written. Rows are formatted and written on a thread of their own, so the
//! simulation does not wait for the disk.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;
use feedtrack_control::telemetry::{COLUMN_COUNT, COLUMNS};

use super::rows_thread::RowThread;

/// One CSV row's values, in column units.
pub type Row = [f64; COLUMN_COUNT];

/// Writes the header line.
pub fn write_header(out: &mut impl Write) -> std::io::Result<()> {
    out.write_all(COLUMNS.join(",").as_bytes())?;
    out.write_all(b"\n")
}

/// Appends one row, formatted, to `line`.
pub fn format_row(row: &Row, line: &mut Vec<u8>, buffer: &mut ryu::Buffer) {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        if v.is_finite() {
            line.extend_from_slice(buffer.format_finite(*v).as_bytes());
        }
    }
    line.push(b'\n');
}

/// A CSV file written by a background thread.
pub struct CsvWriter(RowThread);

impl CsvWriter {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write_header(&mut out)?;
        let thread = RowThread::spawn("csv-writer", "telemetry CSV", move |receiver| {
            let mut rows = 0u64;
            let mut line = Vec::with_capacity(1024 * 1200);
            let mut buffer = ryu::Buffer::new();
            for chunk in receiver {
                line.clear();
                for row in &chunk {
                    format_row(row, &mut line, &mut buffer);
                }
                out.write_all(&line)?;
                rows += chunk.len() as u64;
            }
            out.flush()?;
            out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
            Ok(rows)
        })?;
        Ok(CsvWriter(thread))
    }

    /// Queues one row.
    pub fn push(&mut self, row: Row) -> anyhow::Result<()> {
        self.0.push(row)
    }

    /// Writes what is queued, flushes and syncs the file; returns the rows written.
    pub fn finish(self) -> anyhow::Result<u64> {
        self.0.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_nan_is_empty() {
        let mut row = [0.0; COLUMN_COUNT];
        row[0] = 0.1 + 0.2;
        row[1] = f64::NAN;
        row[2] = -1.234_567_890_123_456_7e-7;
        let mut line = Vec::new();
        format_row(&row, &mut line, &mut ryu::Buffer::new());
        let text = String::from_utf8(line).unwrap();
        let fields: Vec<&str> = text.trim_end().split(',').collect();
        assert_eq!(fields.len(), COLUMN_COUNT);
        assert_eq!(fields[0].parse::<f64>().unwrap(), 0.1 + 0.2);
        assert_eq!(fields[1], "");
        assert_eq!(fields[2].parse::<f64>().unwrap(), row[2]);
    }
}
