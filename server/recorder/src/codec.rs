//! Compressed columnar telemetry chunks.
//!
//! A chunk holds the rows of consecutive ticks (one second at 1 kHz). Each column is
//! quantised to its step (`schema`), turned into integer differences of the order
//! (0, 1 or 2) that makes them smallest for that column in that chunk, zig-zag mapped,
//! written at the fewest whole bytes that hold the largest, and byte-shuffled (all low
//! bytes, then all next bytes, …) so that the mostly-zero high bytes form long runs;
//! the whole chunk is then deflated.
//!
//! Unknown values (NaN or infinite: the CSV writes both as empty) are kept in a bitmap
//! and come back as NaN. A column holding a value too large for its grid (beyond 2^53
//! steps) is stored as raw `f64` bits instead, so nothing is ever clipped.
//!
//! Layout before deflate, little-endian:
//! `version u8 = 1, ticks u32, columns u16`, then per column `mode u8`:
//! - 0 quantised: `decimals i8, order u8, width u8, has_mask u8, [mask ceil(ticks/8)],
//!   order × first value i64, (ticks − order) × residual u<width> shuffled`;
//! - 1 every value unknown: nothing more;
//! - 2 raw: `ticks × f64 bits` shuffled.
//!
//! The step's exponent is stored per column, so a chunk decodes the same after the
//! table in `schema` changes; and the column count, so a chunk stored before columns
//! were added (`telemetry::ADDED_COLUMNS`) decodes with them unknown.

use std::io::Write;

use feedtrack_control::telemetry::{ADDED_COLUMNS, COLUMN_COUNT, COLUMNS};
use flate2::Compression;
use flate2::write::{DeflateDecoder, DeflateEncoder};

use super::schema;

/// One row of telemetry in column units (`telemetry::COLUMNS`).
pub type Row = [f64; COLUMN_COUNT];

const VERSION: u8 = 1;
const MODE_QUANTISED: u8 = 0;
const MODE_UNKNOWN: u8 = 1;
const MODE_RAW: u8 = 2;
/// Largest grid index that stays exact as an `f64`, so `q / 10^d` is the nearest
/// double to the grid value.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0; // 2^53

/// Why a chunk could not be decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CodecError {
    /// The deflate stream is damaged.
    #[error("telemetry chunk: damaged compressed data")]
    Inflate,
    /// The chunk was written by a newer format version.
    #[error("telemetry chunk: unknown format version {0}")]
    Version(u8),
    /// The chunk ends early or holds an impossible field.
    #[error("telemetry chunk: malformed at byte {0}")]
    Malformed(usize),
    /// The chunk has a different number of columns than this build knows.
    #[error("telemetry chunk: {0} columns, this build knows {COLUMN_COUNT}")]
    Columns(usize),
}

fn zigzag(v: i64) -> u64 {
    ((v << 1) ^ (v >> 63)) as u64
}

fn unzigzag(u: u64) -> i64 {
    ((u >> 1) as i64) ^ -((u & 1) as i64)
}

fn bytes_for(max: u64) -> u8 {
    (64 - max.leading_zeros()).div_ceil(8) as u8
}

/// The residuals of `q` for a difference order, from index `order` on.
fn residual(q: &[i64], order: usize, i: usize) -> i64 {
    match order {
        0 => q[i],
        1 => q[i].wrapping_sub(q[i - 1]),
        _ => q[i]
            .wrapping_sub(q[i - 1].wrapping_mul(2))
            .wrapping_add(q[i - 2]),
    }
}

fn write_shuffled(out: &mut Vec<u8>, values: impl Iterator<Item = u64> + Clone, width: u8) {
    for b in 0..width {
        out.extend(values.clone().map(|v| (v >> (8 * b)) as u8));
    }
}

/// Encodes rows into one compressed chunk.
pub fn encode(rows: &[Row]) -> Vec<u8> {
    encode_columns(rows, 0..COLUMN_COUNT)
}

/// Encodes the `columns` of rows, in that order, into one compressed chunk: all of
/// them, or (in tests) the layout a chunk of an older build had.
fn encode_columns(rows: &[Row], columns: impl ExactSizeIterator<Item = usize>) -> Vec<u8> {
    let n = rows.len();
    let mut raw = Vec::with_capacity(16 + n * COLUMN_COUNT * 3);
    raw.push(VERSION);
    raw.extend_from_slice(&(n as u32).to_le_bytes());
    raw.extend_from_slice(&(columns.len() as u16).to_le_bytes());
    let mut q = vec![0i64; n];
    let mut mask = vec![0u8; n.div_ceil(8)];
    for c in columns {
        encode_column(&mut raw, rows, c, &mut q, &mut mask);
    }
    // Level 6 is within a few per cent of level 9 here at a third of the time.
    let mut z = DeflateEncoder::new(Vec::with_capacity(raw.len() / 4), Compression::new(6));
    z.write_all(&raw).expect("writing to a Vec cannot fail");
    z.finish().expect("writing to a Vec cannot fail")
}

fn encode_column(raw: &mut Vec<u8>, rows: &[Row], c: usize, q: &mut [i64], mask: &mut [u8]) {
    let n = rows.len();
    let decimals = schema::decimals(c);
    let scale = 10f64.powi(i32::from(decimals));
    mask.fill(0);
    let mut unknown = 0usize;
    let mut too_large = false;
    // Unknown samples repeat the last known grid value so differences stay small.
    let mut last = rows
        .iter()
        .map(|r| r[c])
        .find(|v| v.is_finite())
        .map_or(0, |v| (v * scale).round() as i64);
    for (i, row) in rows.iter().enumerate() {
        let v = row[c];
        if v.is_finite() {
            let s = (v * scale).round();
            if s.abs() > MAX_STEPS {
                too_large = true;
                break;
            }
            last = s as i64;
        } else {
            mask[i / 8] |= 1 << (i % 8);
            unknown += 1;
        }
        q[i] = last;
    }
    if n > 0 && unknown == n {
        raw.push(MODE_UNKNOWN);
        return;
    }
    if too_large {
        raw.push(MODE_RAW);
        write_shuffled(raw, rows.iter().map(|r| r[c].to_bits()), 8);
        return;
    }
    // The order whose residuals need the fewest significant bits in all.
    let mut best = (u64::MAX, 0usize, 0u64);
    for order in 0..=2.min(n) {
        let (mut bits, mut max) = (0u64, 0u64);
        for i in order..n {
            let z = zigzag(residual(q, order, i));
            bits += u64::from(64 - z.leading_zeros());
            max = max.max(z);
        }
        if bits < best.0 {
            best = (bits, order, max);
        }
    }
    let (_, order, max) = best;
    let width = bytes_for(max);
    raw.push(MODE_QUANTISED);
    raw.push(decimals as u8);
    raw.push(order as u8);
    raw.push(width);
    raw.push(u8::from(unknown > 0));
    if unknown > 0 {
        raw.extend_from_slice(mask);
    }
    for v in &q[..order] {
        raw.extend_from_slice(&v.to_le_bytes());
    }
    write_shuffled(
        raw,
        (order..n).map(|i| zigzag(residual(q, order, i))),
        width,
    );
}

/// Inflates a chunk's bytes.
fn inflate(blob: &[u8]) -> Result<Vec<u8>, CodecError> {
    let mut z = DeflateDecoder::new(Vec::with_capacity(blob.len() * 4));
    z.write_all(blob).map_err(|_| CodecError::Inflate)?;
    z.finish().map_err(|_| CodecError::Inflate)
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, len: usize) -> Result<&'a [u8], CodecError> {
        let end = self
            .at
            .checked_add(len)
            .ok_or(CodecError::Malformed(self.at))?;
        let s = self
            .data
            .get(self.at..end)
            .ok_or(CodecError::Malformed(self.at))?;
        self.at = end;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, CodecError> {
        Ok(self.take(1)?[0])
    }
}

/// Where the `stored` columns of a chunk go in a row of this build: all of them in
/// order, or those of an older layout, which lacked the last of
/// [`ADDED_COLUMNS`] (they decode as unknown); `None` for any other count.
fn layout_of(stored: usize) -> Option<Vec<usize>> {
    let missing = COLUMN_COUNT.checked_sub(stored)?;
    let absent = ADDED_COLUMNS.get(ADDED_COLUMNS.len().checked_sub(missing)?..)?;
    Some(
        (0..COLUMN_COUNT)
            .filter(|&c| !absent.contains(&COLUMNS[c]))
            .collect(),
    )
}

/// Decodes a chunk, appending its rows to `out` (which is not cleared).
pub fn decode_into(blob: &[u8], out: &mut Vec<Row>) -> Result<(), CodecError> {
    let data = inflate(blob)?;
    let mut r = Reader { data: &data, at: 0 };
    let version = r.u8()?;
    if version != VERSION {
        return Err(CodecError::Version(version));
    }
    let n = u32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes")) as usize;
    let columns = u16::from_le_bytes(r.take(2)?.try_into().expect("2 bytes")) as usize;
    let layout = layout_of(columns).ok_or(CodecError::Columns(columns))?;
    // A tick count the payload cannot hold is rejected before allocating for it.
    if n > data.len() * 8 + 8 {
        return Err(CodecError::Malformed(1));
    }
    let base = out.len();
    out.resize(base + n, [f64::NAN; COLUMN_COUNT]);
    let rows = &mut out[base..];
    let mut q = vec![0i64; n];
    for c in layout {
        let at = r.at;
        match r.u8()? {
            MODE_UNKNOWN => {
                for row in rows.iter_mut() {
                    row[c] = f64::NAN;
                }
            }
            MODE_RAW => {
                let planes = r.take(8 * n)?;
                for (i, row) in rows.iter_mut().enumerate() {
                    let bits =
                        (0..8).fold(0u64, |a, b| a | u64::from(planes[b * n + i]) << (8 * b));
                    row[c] = f64::from_bits(bits);
                }
            }
            MODE_QUANTISED => decode_column(&mut r, rows, c, &mut q)?,
            _ => return Err(CodecError::Malformed(at)),
        }
    }
    Ok(())
}

fn decode_column(
    r: &mut Reader<'_>,
    rows: &mut [Row],
    c: usize,
    q: &mut [i64],
) -> Result<(), CodecError> {
    let n = rows.len();
    let at = r.at;
    let decimals = r.u8()? as i8;
    let order = usize::from(r.u8()?);
    let width = usize::from(r.u8()?);
    let has_mask = r.u8()?;
    if order > 2 || order > n || width > 8 || has_mask > 1 || decimals.unsigned_abs() > 22 {
        return Err(CodecError::Malformed(at));
    }
    let mask = if has_mask == 1 {
        Some(r.take(n.div_ceil(8))?)
    } else {
        None
    };
    for v in q.iter_mut().take(order) {
        *v = i64::from_le_bytes(r.take(8)?.try_into().expect("8 bytes"));
    }
    let m = n - order;
    let planes = r.take(width * m)?;
    for i in order..n {
        let k = i - order;
        let mut z = 0u64;
        for b in 0..width {
            z |= u64::from(planes[b * m + k]) << (8 * b);
        }
        let d = unzigzag(z);
        q[i] = match order {
            0 => d,
            1 => d.wrapping_add(q[i - 1]),
            _ => d
                .wrapping_add(q[i - 1].wrapping_mul(2))
                .wrapping_sub(q[i - 2]),
        };
    }
    // Dividing by an exact power of ten gives the double nearest the grid value, so
    // the CSV shows it in its short decimal form.
    let scale = 10f64.powi(i32::from(decimals.unsigned_abs()));
    for (i, row) in rows.iter_mut().enumerate() {
        let known = mask.is_none_or(|m| m[i / 8] & (1 << (i % 8)) == 0);
        row[c] = if !known {
            f64::NAN
        } else if decimals >= 0 {
            q[i] as f64 / scale
        } else {
            q[i] as f64 * scale
        };
    }
    Ok(())
}

/// Decodes a chunk into its rows.
pub fn decode(blob: &[u8]) -> Result<Vec<Row>, CodecError> {
    let mut out = Vec::new();
    decode_into(blob, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(n: usize, f: impl Fn(usize, usize) -> f64) -> Vec<Row> {
        (0..n).map(|i| std::array::from_fn(|c| f(i, c))).collect()
    }

    #[test]
    fn a_chunk_of_the_layout_before_the_added_columns_decodes_with_them_unknown() {
        let data = rows(50, |i, c| i as f64 * 1e-3 + c as f64);
        let before: Vec<usize> = (0..COLUMN_COUNT)
            .filter(|&c| !ADDED_COLUMNS.contains(&COLUMNS[c]))
            .collect();
        assert_eq!(before.len(), 92, "the first layout had 92 columns");
        let back = decode(&encode_columns(&data, before.iter().copied())).unwrap();
        for (a, b) in data.iter().zip(&back) {
            for c in 0..COLUMN_COUNT {
                if ADDED_COLUMNS.contains(&COLUMNS[c]) {
                    assert!(b[c].is_nan(), "{} decoded as {}", COLUMNS[c], b[c]);
                } else {
                    // Each stored column lands in its own column, not its neighbour's.
                    assert!(
                        (a[c] - b[c]).abs() < 1e-6,
                        "{}: {} vs {}",
                        COLUMNS[c],
                        a[c],
                        b[c]
                    );
                }
            }
        }
        // Neither more columns than this build knows, nor a count no layout had.
        let fewer: Vec<usize> = (0..COLUMN_COUNT - 4).collect();
        assert_eq!(
            decode(&encode_columns(&data, fewer.into_iter())),
            Err(CodecError::Columns(COLUMN_COUNT - 4))
        );
    }

    #[test]
    fn zigzag_round_trips_the_extremes() {
        for v in [0, 1, -1, i64::MAX, i64::MIN, 12345, -98765] {
            assert_eq!(unzigzag(zigzag(v)), v);
        }
    }

    #[test]
    fn unknown_huge_and_ordinary_values_survive() {
        let data = rows(1000, |i, c| match c {
            0 => i as f64 * 1e-3,
            3 if i % 7 == 0 => f64::NAN,
            4 => f64::INFINITY,
            5 => 1e300 * (i as f64),
            6 => f64::NAN,
            _ => (i as f64 * 0.01 + c as f64).sin(),
        });
        let back = decode(&encode(&data)).unwrap();
        assert_eq!(back.len(), data.len());
        let steps = schema::steps();
        for (a, b) in data.iter().zip(&back) {
            for c in 0..COLUMN_COUNT {
                if a[c].is_finite() {
                    if c == 5 {
                        assert_eq!(a[c].to_bits(), b[c].to_bits());
                    }
                    assert!((a[c] - b[c]).abs() <= 0.5 * steps[c] * (1.0 + 1e-9));
                } else {
                    assert!(b[c].is_nan(), "column {c}: {} came back as {}", a[c], b[c]);
                }
            }
        }
    }

    #[test]
    fn short_and_empty_chunks() {
        for n in [0, 1, 2, 3] {
            // Values on every grid: they come back bit for bit.
            let data = rows(n, |i, c| (i * c) as f64 / 1000.0);
            assert_eq!(decode(&encode(&data)).unwrap(), data);
        }
    }

    #[test]
    fn damaged_chunks_are_refused() {
        let data = rows(100, |i, c| (i + c) as f64);
        let blob = encode(&data);
        assert!(decode(&blob[..blob.len() / 2]).is_err());
        assert_eq!(decode(b"not a chunk"), Err(CodecError::Inflate));
    }
}
