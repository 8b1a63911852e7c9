//! A run's telemetry as a file: the CSV (`GET /runs/{id}/telemetry.csv`): the header of
//! `telemetry::COLUMNS`, one row per stored tick, the decoded values in their shortest
//! round-trip form, unknown values empty — the format of `sim::csv`, which does the
//! formatting; and the same columns as Parquet (`GET /runs/{id}/telemetry.parquet`),
//! written by `sim::parquet`, unknown values null. Both stream chunk by chunk, so a
//! run of an hour never sits in memory whole.

use std::collections::VecDeque;
use std::io::Write;

use tokio::task::JoinHandle;

use super::codec::{self, CodecError, Row};
use super::store::{RunId, Store, StoreError};
use feedtrack_sim::csv::{format_row, write_header};
use feedtrack_sim::parquet::{ParquetError, ParquetTelemetry};

/// Chunks read from the database per query.
const CHUNKS_PER_QUERY: i64 = 8;

/// Decodes one stored chunk and appends its CSV rows to `out`; returns the rows.
/// `rows` is scratch space, reused between calls.
pub fn format_chunk(
    blob: &[u8],
    rows: &mut Vec<Row>,
    out: &mut Vec<u8>,
    buffer: &mut ryu::Buffer,
) -> Result<usize, CodecError> {
    rows.clear();
    codec::decode_into(blob, rows)?;
    for row in rows.iter() {
        format_row(row, out, buffer);
    }
    Ok(rows.len())
}

/// A chunk being decoded and formatted on the blocking pool: its sequence number and
/// the CSV text with its row count.
type InFlight = (i64, JoinHandle<Result<(Vec<u8>, usize), CodecError>>);

/// A run's stored chunks in order, fetched a page at a time; a run still being recorded
/// ends at its last committed chunk.
struct StoredChunks {
    store: Store,
    run: RunId,
    next_seq: i64,
    queue: VecDeque<(i64, Vec<u8>)>,
    done: bool,
}

impl StoredChunks {
    /// [`StoreError::NoRun`] if there is no such run.
    async fn new(store: &Store, run: RunId) -> Result<StoredChunks, StoreError> {
        if !store.run_exists(run).await? {
            return Err(StoreError::NoRun(run));
        }
        Ok(StoredChunks {
            store: store.clone(),
            run,
            next_seq: 0,
            queue: VecDeque::new(),
            done: false,
        })
    }

    /// The next chunk's sequence number and blob, `None` after the last.
    async fn next(&mut self) -> Result<Option<(i64, Vec<u8>)>, StoreError> {
        if self.queue.is_empty() && !self.done {
            let page = self
                .store
                .chunks(self.run, self.next_seq, CHUNKS_PER_QUERY)
                .await?;
            match page.last() {
                Some(&(last, _)) => self.next_seq = last + 1,
                None => self.done = true,
            }
            self.queue.extend(page);
        }
        Ok(self.queue.pop_front())
    }
}

/// Chunks worked on at once by an export: every core, but at least two (one sent while
/// the next is made) and at most four.
fn parallel_chunks() -> usize {
    std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(2, 4)
}

/// A run's CSV, block by block: the header first, then one block per stored chunk.
///
/// Decoding and formatting cost about 4 µs a row, close to the budget of one core, so
/// the next chunks are formatted on the blocking pool while the current one is sent:
/// the export uses every core and stays in order.
pub struct CsvExport {
    chunks: StoredChunks,
    header_sent: bool,
    in_flight: VecDeque<InFlight>,
    parallel: usize,
    /// Data rows produced so far.
    pub rows_written: u64,
}

impl CsvExport {
    /// Starts the export of a run; [`StoreError::NoRun`] if there is none.
    pub async fn new(store: &Store, run: RunId) -> Result<CsvExport, StoreError> {
        Ok(CsvExport {
            chunks: StoredChunks::new(store, run).await?,
            header_sent: false,
            in_flight: VecDeque::new(),
            parallel: parallel_chunks(),
            rows_written: 0,
        })
    }

    /// The next block of CSV text, `None` at the end. A run still being recorded is
    /// exported up to its last committed chunk.
    pub async fn next_block(&mut self) -> Result<Option<Vec<u8>>, StoreError> {
        if !self.header_sent {
            self.header_sent = true;
            let mut out = Vec::with_capacity(2048);
            write_header(&mut out).expect("writing to a Vec cannot fail");
            return Ok(Some(out));
        }
        while self.in_flight.len() < self.parallel {
            let Some((seq, blob)) = self.chunks.next().await? else {
                break;
            };
            self.in_flight.push_back((
                seq,
                tokio::task::spawn_blocking(move || {
                    // About 1 kB per row: sized once, no regrowth while formatting.
                    let mut out = Vec::with_capacity(1_200_000);
                    let n =
                        format_chunk(&blob, &mut Vec::new(), &mut out, &mut ryu::Buffer::new())?;
                    Ok((out, n))
                }),
            ));
        }
        let Some((seq, job)) = self.in_flight.pop_front() else {
            return Ok(None);
        };
        let (out, n) = job
            .await
            .expect("formatting a chunk does not panic")
            .map_err(|source| StoreError::Chunk {
                run: self.chunks.run,
                seq,
                source,
            })?;
        self.rows_written += n as u64;
        Ok(Some(out))
    }
}

/// Writes a run's whole CSV to `out`; returns the data rows written.
pub async fn export_csv(
    store: &Store,
    run: RunId,
    out: &mut impl Write,
) -> Result<u64, StoreError> {
    let mut export = CsvExport::new(store, run).await?;
    while let Some(block) = export.next_block().await? {
        out.write_all(&block).map_err(StoreError::Export)?;
    }
    out.flush().map_err(StoreError::Export)?;
    Ok(export.rows_written)
}

/// A chunk being decoded on the blocking pool: its sequence number and its rows.
type Decoding = (i64, JoinHandle<Result<Vec<Row>, CodecError>>);

fn parquet_error(e: ParquetError) -> StoreError {
    StoreError::Export(std::io::Error::other(e))
}

/// A run's Parquet file, block by block: the magic number first, then each row group as
/// it fills ([`feedtrack_sim::parquet::ROW_GROUP_ROWS`] rows), the footer last.
///
/// As in [`CsvExport`], the next chunks are decoded on the blocking pool while the
/// current one is encoded, which happens in order on the blocking pool too: the file
/// writer holds only the row group being filled.
pub struct ParquetExport {
    chunks: StoredChunks,
    /// `None` once the footer is written (or while a block is being encoded).
    writer: Option<ParquetTelemetry<Vec<u8>>>,
    in_flight: VecDeque<Decoding>,
    parallel: usize,
    /// Data rows produced so far (in the blocks returned).
    pub rows_written: u64,
}

impl ParquetExport {
    /// Starts the export of a run; [`StoreError::NoRun`] if there is none.
    pub async fn new(store: &Store, run: RunId) -> Result<ParquetExport, StoreError> {
        Ok(ParquetExport {
            chunks: StoredChunks::new(store, run).await?,
            writer: Some(ParquetTelemetry::new(Vec::new()).map_err(parquet_error)?),
            in_flight: VecDeque::new(),
            parallel: parallel_chunks(),
            rows_written: 0,
        })
    }

    /// The next block of the file, `None` after the footer. A run still being recorded
    /// is exported up to its last committed chunk.
    pub async fn next_block(&mut self) -> Result<Option<Vec<u8>>, StoreError> {
        loop {
            let Some(mut writer) = self.writer.take() else {
                return Ok(None);
            };
            // The magic number at once, so that a client sees the file begin.
            let out = writer.take_output().map_err(parquet_error)?;
            if !out.is_empty() {
                self.writer = Some(writer);
                return Ok(Some(out));
            }
            self.decode_ahead().await?;
            let Some((seq, job)) = self.in_flight.pop_front() else {
                let (footer, rows) = tokio::task::spawn_blocking(move || writer.finish())
                    .await
                    .expect("encoding a row group does not panic")
                    .map_err(parquet_error)?;
                self.rows_written = rows;
                return Ok(Some(footer));
            };
            let rows = job
                .await
                .expect("decoding a chunk does not panic")
                .map_err(|source| StoreError::Chunk {
                    run: self.chunks.run,
                    seq,
                    source,
                })?;
            let (writer, result) = tokio::task::spawn_blocking(move || {
                let result = rows.iter().try_for_each(|row| writer.push(row));
                (writer, result)
            })
            .await
            .expect("encoding a row group does not panic");
            result.map_err(parquet_error)?;
            self.rows_written = writer.rows_written();
            self.writer = Some(writer);
        }
    }

    /// Keeps up to `parallel` chunks decoding.
    async fn decode_ahead(&mut self) -> Result<(), StoreError> {
        while self.in_flight.len() < self.parallel {
            let Some((seq, blob)) = self.chunks.next().await? else {
                break;
            };
            self.in_flight.push_back((
                seq,
                tokio::task::spawn_blocking(move || {
                    let mut rows = Vec::with_capacity(1000);
                    codec::decode_into(&blob, &mut rows)?;
                    Ok(rows)
                }),
            ));
        }
        Ok(())
    }
}

/// Writes a run's whole Parquet file to `out`; returns the data rows written.
pub async fn export_parquet(
    store: &Store,
    run: RunId,
    out: &mut impl Write,
) -> Result<u64, StoreError> {
    let mut export = ParquetExport::new(store, run).await?;
    while let Some(block) = export.next_block().await? {
        out.write_all(&block).map_err(StoreError::Export)?;
    }
    out.flush().map_err(StoreError::Export)?;
    Ok(export.rows_written)
}
