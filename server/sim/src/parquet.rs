//! Telemetry as Parquet: the CSV's columns (docs/TELEMETRY.md), with the CSV header's
//! names in its order, each an optional DOUBLE that is null where the CSV field is
//! empty (an unknown value: NaN or infinite), so a value read back is the value the CSV
//! prints — but `utc`, an optional INT64 timestamp (microseconds since the epoch, UTC),
//! the instant of the CSV's ISO text. Rows go out in row groups of [`ROW_GROUP_ROWS`]; only the rows of the row
//! group being filled are held, so a run of an hour never sits in memory whole. The
//! file's key-value metadata `feedtrack.units` maps each column to its unit.
//!
//! Encoding: byte-stream-split doubles, zstd level 1, no dictionary (the measurements
//! behind the choice are in docs/PERFORMANCE.md).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use ::parquet::basic::{
    Compression, Encoding, LogicalType, Repetition, TimeUnit, Type as PhysicalType, ZstdLevel,
};
use ::parquet::data_type::{DoubleType, Int64Type};
pub use ::parquet::errors::ParquetError;
use ::parquet::file::metadata::KeyValue;
use ::parquet::file::properties::WriterProperties;
use ::parquet::file::writer::SerializedFileWriter;
use ::parquet::schema::types::Type;
use anyhow::Context;
use feedtrack_control::telemetry::{COLUMN_COUNT, COLUMNS};

use super::csv::{Row, UTC_COLUMN};
use super::rows_thread::RowThread;

/// Rows per row group: ten stored chunks of a 1 kHz run (10 s). A row group is written
/// column by column, so its rows are held until it is full (about 7.4 MB of doubles);
/// the footer holds each row group's metadata for all 95 columns, about 10 kB, which a
/// smaller group would multiply (one per 1000-tick chunk: a 10 MB footer for the
/// paper's track).
pub const ROW_GROUP_ROWS: usize = 10_000;

/// The key-value metadata key of the columns' units (a JSON object, column → unit).
pub const UNITS_KEY: &str = "feedtrack.units";

/// The unit of a telemetry column, from its name's suffix (docs/TELEMETRY.md): `1` for
/// the dimensionless quaternion components and proportional gains, `UTC` for the
/// instant `utc`.
pub fn unit(column: &str) -> &'static str {
    if column == "utc" {
        // An instant, not a measure: ISO 8601 in the CSV, a timestamp here.
        return "UTC";
    }
    let suffixes = [
        ("_mm", "mm"),
        ("_m", "m"),
        ("_deg", "deg"),
        ("_us", "us"),
        ("_s", "s"),
    ];
    for (suffix, unit) in suffixes {
        if column.ends_with(suffix) {
            return unit;
        }
    }
    if column.starts_with("ki") {
        "1/s"
    } else if column.starts_with("kd") {
        "s"
    } else {
        "1"
    }
}

fn schema() -> Result<Type, ParquetError> {
    let fields = COLUMNS
        .iter()
        .enumerate()
        .map(|(c, name)| {
            if c == UTC_COLUMN {
                // An instant, as Parquet types one: microseconds since the Unix epoch,
                // UTC (the CSV's ISO text of the same microsecond).
                Type::primitive_type_builder(name, PhysicalType::INT64)
                    .with_logical_type(Some(LogicalType::timestamp(true, TimeUnit::MICROS)))
            } else {
                Type::primitive_type_builder(name, PhysicalType::DOUBLE)
            }
            .with_repetition(Repetition::OPTIONAL)
            .build()
            .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Type::group_type_builder("telemetry")
        .with_fields(fields)
        .build()
}

fn properties() -> Result<WriterProperties, ParquetError> {
    let units: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .map(|c| (c.to_string(), unit(c).into()))
        .collect();
    Ok(WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(1)?))
        .set_dictionary_enabled(false)
        .set_encoding(Encoding::BYTE_STREAM_SPLIT)
        .set_key_value_metadata(Some(vec![KeyValue::new(
            UNITS_KEY.to_string(),
            serde_json::Value::Object(units).to_string(),
        )]))
        .build())
}

/// A Parquet telemetry file being written to `W`, row by row.
pub struct ParquetTelemetry<W: Write + Send> {
    writer: SerializedFileWriter<W>,
    /// The pending rows' known values, column by column.
    values: Vec<Vec<f64>>,
    /// The pending rows' definition levels, column by column: 1 known, 0 null.
    levels: Vec<Vec<i16>>,
    pending: usize,
    rows: u64,
}

impl<W: Write + Send> ParquetTelemetry<W> {
    /// Starts the file (its magic number) on `out`.
    pub fn new(out: W) -> Result<Self, ParquetError> {
        let writer = SerializedFileWriter::new(out, Arc::new(schema()?), Arc::new(properties()?))?;
        Ok(ParquetTelemetry {
            writer,
            values: (0..COLUMN_COUNT)
                .map(|_| Vec::with_capacity(ROW_GROUP_ROWS))
                .collect(),
            levels: (0..COLUMN_COUNT)
                .map(|_| Vec::with_capacity(ROW_GROUP_ROWS))
                .collect(),
            pending: 0,
            rows: 0,
        })
    }

    /// Adds one row; writes a row group when [`ROW_GROUP_ROWS`] are pending.
    pub fn push(&mut self, row: &Row) -> Result<(), ParquetError> {
        for (c, v) in row.iter().enumerate() {
            if v.is_finite() {
                self.values[c].push(*v);
                self.levels[c].push(1);
            } else {
                self.levels[c].push(0);
            }
        }
        self.pending += 1;
        if self.pending == ROW_GROUP_ROWS {
            self.write_row_group()?;
        }
        Ok(())
    }

    fn write_row_group(&mut self) -> Result<(), ParquetError> {
        let mut group = self.writer.next_row_group()?;
        let mut c = 0;
        while let Some(mut column) = group.next_column()? {
            if c == UTC_COLUMN {
                let micros: Vec<i64> = self.values[c]
                    .iter()
                    .map(|s| (s * 1e6).round() as i64)
                    .collect();
                column
                    .typed::<Int64Type>()
                    .write_batch(&micros, Some(&self.levels[c]), None)?;
            } else {
                column.typed::<DoubleType>().write_batch(
                    &self.values[c],
                    Some(&self.levels[c]),
                    None,
                )?;
            }
            column.close()?;
            self.values[c].clear();
            self.levels[c].clear();
            c += 1;
        }
        group.close()?;
        self.rows += self.pending as u64;
        self.pending = 0;
        Ok(())
    }

    /// Rows written so far, in closed row groups.
    pub fn rows_written(&self) -> u64 {
        self.rows
    }

    /// Writes the pending rows as the last row group and the footer; returns the
    /// output and the rows written.
    pub fn finish(mut self) -> Result<(W, u64), ParquetError> {
        if self.pending > 0 {
            self.write_row_group()?;
        }
        let rows = self.rows;
        Ok((self.writer.into_inner()?, rows))
    }
}

impl ParquetTelemetry<Vec<u8>> {
    /// Takes the bytes written so far (the closed row groups), for a stream.
    pub fn take_output(&mut self) -> Result<Vec<u8>, ParquetError> {
        self.writer.flush()?;
        // The writer counts the bytes it wrote itself: offsets in the footer stay right
        // when the buffer under it is emptied.
        Ok(std::mem::take(self.writer.inner_mut()))
    }
}

/// A Parquet telemetry file written by a background thread, as [`super::csv::CsvWriter`].
pub struct ParquetWriter(RowThread);

impl ParquetWriter {
    /// Creates `path` and starts the file.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = ParquetTelemetry::new(BufWriter::with_capacity(1 << 20, file))?;
        let thread = RowThread::spawn("parquet-writer", "telemetry Parquet", move |receiver| {
            for chunk in receiver {
                for row in &chunk {
                    out.push(row)?;
                }
            }
            let (file, rows) = out.finish()?;
            file.into_inner().map_err(|e| e.into_error())?.sync_all()?;
            Ok(rows)
        })?;
        Ok(ParquetWriter(thread))
    }

    /// Queues one row.
    pub fn push(&mut self, row: Row) -> anyhow::Result<()> {
        self.0.push(row)
    }

    /// Writes what is queued and the footer, syncs the file; returns the rows written.
    pub fn finish(self) -> anyhow::Result<u64> {
        self.0.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::parquet::file::reader::{FileReader, SerializedFileReader};
    use ::parquet::record::Field;

    fn row(i: usize) -> Row {
        let mut r = [0.0; COLUMN_COUNT];
        for (c, v) in r.iter_mut().enumerate() {
            *v = (i * COLUMN_COUNT + c) as f64 * 0.1 - 3.0;
        }
        r[2] = f64::NAN;
        r[3] = f64::INFINITY;
        r
    }

    #[test]
    fn the_file_has_the_csv_columns_row_groups_of_the_fixed_size_and_the_values() {
        let n = ROW_GROUP_ROWS * 2 + 7;
        let mut w = ParquetTelemetry::new(Vec::new()).unwrap();
        let mut streamed = w.take_output().unwrap();
        assert_eq!(&streamed, b"PAR1", "the magic number comes first");
        for i in 0..n {
            w.push(&row(i)).unwrap();
            if i == ROW_GROUP_ROWS - 1 {
                assert_eq!(w.rows_written(), ROW_GROUP_ROWS as u64);
                let first = w.take_output().unwrap();
                assert!(!first.is_empty(), "a full row group is written at once");
                streamed.extend(first);
            }
        }
        let (rest, rows) = w.finish().unwrap();
        assert_eq!(rows, n as u64);
        streamed.extend(rest);

        let reader = SerializedFileReader::new(bytes_of(streamed)).unwrap();
        let meta = reader.metadata();
        assert_eq!(meta.file_metadata().num_rows(), n as i64);
        let sizes: Vec<i64> = meta.row_groups().iter().map(|g| g.num_rows()).collect();
        assert_eq!(sizes, [ROW_GROUP_ROWS as i64, ROW_GROUP_ROWS as i64, 7]);
        let schema = meta.file_metadata().schema_descr();
        let names: Vec<&str> = schema.columns().iter().map(|c| c.name()).collect();
        assert_eq!(names, COLUMNS);
        for c in schema.columns() {
            let want = if c.name() == "utc" {
                PhysicalType::INT64
            } else {
                PhysicalType::DOUBLE
            };
            assert_eq!(c.physical_type(), want, "{}", c.name());
        }
        let units = meta
            .file_metadata()
            .key_value_metadata()
            .unwrap()
            .iter()
            .find(|kv| kv.key == UNITS_KEY)
            .and_then(|kv| kv.value.clone())
            .unwrap();
        let units: serde_json::Value = serde_json::from_str(&units).unwrap();
        assert_eq!(units["t_s"], "s");
        assert_eq!(units["feed_meas_pos_err_mm"], "mm");
        assert_eq!(units["feed_des_qw"], "1");
        assert_eq!(units["ki3"], "1/s");
        assert_eq!(units["kd6"], "s");
        assert_eq!(units.as_object().unwrap().len(), COLUMN_COUNT);

        for (i, record) in reader.get_row_iter(None).unwrap().enumerate() {
            let record = record.unwrap();
            let expected = row(i);
            for (c, (name, field)) in record.get_column_iter().enumerate() {
                assert_eq!(name, COLUMNS[c]);
                match field {
                    Field::Double(v) => assert_eq!(v.to_bits(), expected[c].to_bits()),
                    Field::TimestampMicros(us) => {
                        assert_eq!(c, UTC_COLUMN);
                        assert_eq!(*us, (expected[c] * 1e6).round() as i64);
                    }
                    Field::Null => assert!(!expected[c].is_finite(), "{name} null in row {i}"),
                    other => panic!("{name}: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn an_empty_run_is_a_file_with_no_row_groups() {
        let (out, rows) = ParquetTelemetry::new(Vec::new()).unwrap().finish().unwrap();
        assert_eq!(rows, 0);
        let reader = SerializedFileReader::new(bytes_of(out)).unwrap();
        assert_eq!(reader.metadata().num_row_groups(), 0);
        assert_eq!(
            reader
                .metadata()
                .file_metadata()
                .schema_descr()
                .num_columns(),
            COLUMN_COUNT
        );
    }

    #[test]
    fn every_column_has_the_unit_of_its_name() {
        assert_eq!(unit("hour_angle_deg"), "deg");
        assert_eq!(unit("utc"), "UTC");
        assert_eq!(unit("cabin_meas_point_err_deg"), "deg");
        assert_eq!(unit("leg1_cmd_m"), "m");
        assert_eq!(unit("loop_late_us"), "us");
        assert_eq!(unit("kp1"), "1");
        assert_eq!(unit("cabin_pred_qz"), "1");
    }

    /// The bytes as a file for the crate's reader.
    fn bytes_of(v: Vec<u8>) -> std::fs::File {
        use std::io::{Seek, Write};
        let mut f = tempfile::tempfile().unwrap();
        f.write_all(&v).unwrap();
        f.rewind().unwrap();
        f
    }
}
