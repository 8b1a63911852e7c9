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

/// The column of the tick's UTC instant: Unix seconds in a row, ISO 8601 in the CSV.
pub const UTC_COLUMN: usize = 1;

/// Appends one row, formatted, to `line`.
pub fn format_row(row: &Row, line: &mut Vec<u8>, buffer: &mut ryu::Buffer) {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        if !v.is_finite() {
            continue;
        }
        if i == UTC_COLUMN {
            write_utc(*v, line);
        } else {
            line.extend_from_slice(buffer.format_finite(*v).as_bytes());
        }
    }
    line.push(b'\n');
}

/// Unix seconds `unix_s` as `YYYY-MM-DDTHH:MM:SS.ffffffZ`, to the microsecond (the
/// stored step of the column). Unix time has no leap seconds: an instant within one
/// reads as the second before the next minute's first, as the system clock counts it.
pub fn write_utc(unix_s: f64, line: &mut Vec<u8>) {
    let us = (unix_s * 1e6).round() as i64;
    let (seconds, micros) = (us.div_euclid(1_000_000), us.rem_euclid(1_000_000));
    let (days, of_day) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    // The civil date of a day count from 1970-01-01 (H. Hinnant's days_from_civil, inverted).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let _ = write!(
        line,
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{micros:06}Z",
        of_day / 3600,
        of_day % 3600 / 60,
        of_day % 60
    );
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

    #[test]
    fn utc_is_written_as_iso_8601_to_the_microsecond() {
        // The expected texts are Python's `datetime` of the same Unix seconds.
        for (unix_s, iso) in [
            (0.0, "1970-01-01T00:00:00.000000Z"),
            (951_782_400.0, "2000-02-29T00:00:00.000000Z"),
            (1_483_228_799.5, "2016-12-31T23:59:59.500000Z"),
            (1_766_399_406.123_456, "2025-12-22T10:30:06.123456Z"),
            (-0.999_999, "1969-12-31T23:59:59.000001Z"),
            (4_102_444_800.0, "2100-01-01T00:00:00.000000Z"),
        ] {
            let mut line = Vec::new();
            write_utc(unix_s, &mut line);
            assert_eq!(String::from_utf8(line).unwrap(), iso, "{unix_s}");
        }
        let mut row = [0.0; COLUMN_COUNT];
        row[UTC_COLUMN] = 951_782_400.25;
        let mut line = Vec::new();
        format_row(&row, &mut line, &mut ryu::Buffer::new());
        let text = String::from_utf8(line).unwrap();
        assert_eq!(
            text.split(',').nth(UTC_COLUMN),
            Some("2000-02-29T00:00:00.250000Z")
        );
        assert_eq!(COLUMNS[UTC_COLUMN], "utc");
    }
}
