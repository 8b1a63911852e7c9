//! A run's telemetry decimated for plotting: the ticks split into at most `points`
//! consecutive buckets of (nearly) equal size, and per bucket the smallest and largest
//! value of each asked column, so a plot of a whole run still shows every tick's
//! extremes (one spike of one tick widens its bucket's envelope) without sending
//! 911 000 rows to a browser.
//!
//! Chunks are read through [`Store::chunks`] and decoded with [`codec::decode_into`]
//! on the blocking pool, a page at a time, so a run of an hour never sits in memory.

use super::codec::{self, Row};
use super::store::{RunId, Store, StoreError};
use feedtrack_control::telemetry::COLUMNS;

/// Chunks read and decoded per step.
const CHUNKS_PER_QUERY: i64 = 16;

/// The envelope of one column: per bucket, the smallest and largest known value
/// (`None` when every value in the bucket is unknown).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Envelope {
    /// Smallest value per bucket.
    pub min: Vec<Option<f64>>,
    /// Largest value per bucket.
    pub max: Vec<Option<f64>>,
}

/// A decimated run.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Ticks the buckets cover (the run's stored ticks when reading began).
    pub ticks: u64,
    /// `t_s` of each bucket's first tick, s.
    pub t_s: Vec<f64>,
    /// Index of each bucket's first tick among the run's stored ticks (0 the first).
    pub first_tick: Vec<u64>,
    /// One envelope per asked column, in the order asked.
    pub columns: Vec<(usize, Envelope)>,
}

/// The index of a telemetry column by its CSV name.
pub fn column_index(name: &str) -> Option<usize> {
    COLUMNS.iter().position(|c| *c == name)
}

/// Bucket of tick `i` of `n` in `buckets` buckets: consecutive, sizes differ by ≤ 1.
fn bucket_of(i: u64, n: u64, buckets: u64) -> usize {
    ((u128::from(i) * u128::from(buckets)) / u128::from(n)) as usize
}

/// What the reduction carries from one page of chunks to the next.
struct Reduction {
    columns: Vec<usize>,
    n: u64,
    buckets: u64,
    next_tick: u64,
    t_s: Vec<f64>,
    first_tick: Vec<u64>,
    envelopes: Vec<Envelope>,
    rows: Vec<Row>,
}

impl Reduction {
    fn add_chunks(&mut self, run: RunId, page: &[(i64, Vec<u8>)]) -> Result<(), StoreError> {
        for (seq, blob) in page {
            self.rows.clear();
            codec::decode_into(blob, &mut self.rows).map_err(|source| StoreError::Chunk {
                run,
                seq: *seq,
                source,
            })?;
            for row in &self.rows {
                if self.next_tick >= self.n {
                    return Ok(());
                }
                let b = bucket_of(self.next_tick, self.n, self.buckets);
                if b == self.t_s.len() {
                    self.t_s.push(row[0]);
                    self.first_tick.push(self.next_tick);
                }
                for (env, &c) in self.envelopes.iter_mut().zip(&self.columns) {
                    let v = row[c];
                    if !v.is_finite() {
                        continue;
                    }
                    let lo = &mut env.min[b];
                    *lo = Some(lo.map_or(v, |m| m.min(v)));
                    let hi = &mut env.max[b];
                    *hi = Some(hi.map_or(v, |m| m.max(v)));
                }
                self.next_tick += 1;
            }
        }
        Ok(())
    }
}

/// Reads `run`'s stored ticks into at most `points` buckets of the columns at the
/// indices `columns` (of `telemetry::COLUMNS`). A run still being recorded is read up
/// to the ticks stored when the call began. [`StoreError::NoRun`] if there is none.
pub async fn read_series(
    store: &Store,
    run: RunId,
    columns: &[usize],
    points: usize,
) -> Result<Series, StoreError> {
    let n = store.get_run(run).await?.run.ticks.max(0) as u64;
    let buckets = n.min(points.max(1) as u64);
    let mut state = Reduction {
        columns: columns.to_vec(),
        n,
        buckets,
        next_tick: 0,
        t_s: Vec::with_capacity(buckets as usize),
        first_tick: Vec::with_capacity(buckets as usize),
        envelopes: vec![
            Envelope {
                min: vec![None; buckets as usize],
                max: vec![None; buckets as usize],
            };
            columns.len()
        ],
        rows: Vec::new(),
    };
    let mut next_seq = 0;
    while state.next_tick < n {
        let page = store.chunks(run, next_seq, CHUNKS_PER_QUERY).await?;
        let Some(&(last, _)) = page.last() else {
            break;
        };
        next_seq = last + 1;
        state = tokio::task::spawn_blocking(move || {
            let r = state.add_chunks(run, &page);
            r.map(|()| state)
        })
        .await
        .expect("decoding a chunk does not panic")?;
    }
    // Fewer ticks than counted (a deletion meanwhile): only the buckets reached.
    let reached = state.t_s.len();
    for env in &mut state.envelopes {
        env.min.truncate(reached);
        env.max.truncate(reached);
    }
    Ok(Series {
        ticks: state.next_tick,
        t_s: state.t_s,
        first_tick: state.first_tick,
        columns: state.columns.into_iter().zip(state.envelopes).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_consecutive_and_cover_every_tick() {
        for (n, b) in [
            (10u64, 10u64),
            (11, 10),
            (911_000, 2000),
            (1999, 2000),
            (7, 3),
        ] {
            let b = b.min(n);
            let mut sizes = vec![0u64; b as usize];
            let mut last = 0;
            for i in 0..n {
                let k = bucket_of(i, n, b);
                assert!(k == last || k == last + 1, "n {n}: tick {i} jumps to {k}");
                last = k;
                sizes[k] += 1;
            }
            assert_eq!(last as u64, b - 1);
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "n {n}, {b} buckets: sizes {lo}…{hi}");
        }
    }

    #[test]
    fn column_names_resolve() {
        assert_eq!(column_index("t_s"), Some(0));
        assert!(column_index("feed_meas_pos_err_mm").is_some());
        assert_eq!(column_index("feed_pos_err"), None);
    }
}
