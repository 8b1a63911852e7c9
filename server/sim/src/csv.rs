//! Telemetry CSV: the header of docs/TELEMETRY.md, one row per control tick, unknown values
//! (NaN) as empty fields, numbers in their shortest exact form so a value read back is
//! the value written. Rows are formatted and written on a thread of their own, so the
//! simulation does not wait for the disk.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::Context;
use feedtrack_control::telemetry::{COLUMN_COUNT, COLUMNS};

/// One CSV row's values, in column units.
pub type Row = [f64; COLUMN_COUNT];

/// Rows handed to the writer thread at a time.
const CHUNK: usize = 1024;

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
pub struct CsvWriter {
    pending: Vec<Row>,
    sender: Option<SyncSender<Vec<Row>>>,
    thread: Option<JoinHandle<std::io::Result<u64>>>,
}

impl CsvWriter {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write_header(&mut out)?;
        // A few chunks in flight keep both threads busy without holding much memory.
        let (sender, receiver) = sync_channel::<Vec<Row>>(8);
        let thread = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || {
                let mut rows = 0u64;
                let mut line = Vec::with_capacity(CHUNK * 1200);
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
        Ok(CsvWriter {
            pending: Vec::with_capacity(CHUNK),
            sender: Some(sender),
            thread: Some(thread),
        })
    }

    /// Queues one row.
    pub fn push(&mut self, row: Row) -> anyhow::Result<()> {
        self.pending.push(row);
        if self.pending.len() == CHUNK {
            let chunk = std::mem::replace(&mut self.pending, Vec::with_capacity(CHUNK));
            self.send(chunk)?;
        }
        Ok(())
    }

    fn send(&mut self, chunk: Vec<Row>) -> anyhow::Result<()> {
        let sender = self.sender.as_ref().expect("writer is open");
        if sender.send(chunk).is_err() {
            // The thread stopped early: its error says why.
            return Err(self
                .join()
                .err()
                .unwrap_or_else(|| anyhow::anyhow!("CSV writer stopped")));
        }
        Ok(())
    }

    fn join(&mut self) -> anyhow::Result<u64> {
        self.sender = None;
        match self.thread.take() {
            Some(t) => t
                .join()
                .map_err(|_| anyhow::anyhow!("CSV writer panicked"))?
                .context("writing telemetry CSV"),
            None => Ok(0),
        }
    }

    /// Writes what is queued, flushes and syncs the file; returns the rows written.
    pub fn finish(mut self) -> anyhow::Result<u64> {
        let rest = std::mem::take(&mut self.pending);
        if !rest.is_empty() {
            self.send(rest)?;
        }
        self.join()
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
