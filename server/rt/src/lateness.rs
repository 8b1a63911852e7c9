//! Lateness of every tick against its deadline: a preallocated histogram on the
//! real-time thread, copied now and then into a triple buffer the rest of the program
//! reads without ever making the loop wait.

use hdrhistogram::Histogram;

/// Largest lateness the histogram resolves, ns (10 s); longer ones count as this.
const MAX_LATENESS_NS: u64 = 10_000_000_000;
/// Two significant digits (1 % resolution) keep the counts array small enough (about
/// 3000 entries) that the periodic copy costs a few microseconds.
const SIGNIFICANT_DIGITS: u8 = 2;

/// An empty lateness histogram in nanoseconds. Allocates; call at start-up.
pub fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, MAX_LATENESS_NS, SIGNIFICANT_DIGITS)
        .expect("constant histogram bounds are valid")
}

/// The loop's side: records and publishes.
pub struct LatenessRecorder {
    histogram: Histogram<u64>,
    publisher: triple_buffer::Input<Histogram<u64>>,
}

/// The reader's side.
pub struct LatenessReader {
    output: triple_buffer::Output<Histogram<u64>>,
}

/// A pair sharing one triple buffer. Allocates; call at start-up.
pub fn lateness_channel() -> (LatenessRecorder, LatenessReader) {
    let (publisher, output) = triple_buffer::triple_buffer(&new_histogram());
    (
        LatenessRecorder {
            histogram: new_histogram(),
            publisher,
        },
        LatenessReader { output },
    )
}

impl LatenessRecorder {
    /// Records one tick's lateness, ns (negative, i.e. early, counts as 0). Does not
    /// allocate: the value is clamped into the preallocated range.
    pub fn record(&mut self, late_ns: i64) {
        self.histogram.saturating_record(late_ns.max(0) as u64);
    }

    /// Copies the histogram into the triple buffer for readers. The buffers have the
    /// same configuration, so the copy is a memory copy and allocates nothing.
    pub fn publish(&mut self) {
        let slot = self.publisher.input_buffer_mut();
        slot.reset();
        // Same bounds and precision: `add` cannot fail or resize.
        let _ = slot.add(&self.histogram);
        self.publisher.publish();
    }

    /// The histogram so far.
    pub fn histogram(&self) -> &Histogram<u64> {
        &self.histogram
    }
}

/// Lateness percentiles, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LatenessSummary {
    /// Ticks recorded.
    pub ticks: u64,
    /// Median, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// Largest, µs.
    pub max_us: f64,
}

/// The percentiles of a lateness histogram in ns.
pub fn summarise(h: &Histogram<u64>) -> LatenessSummary {
    let us = |ns: u64| ns as f64 / 1e3;
    LatenessSummary {
        ticks: h.len(),
        p50_us: us(h.value_at_quantile(0.5)),
        p99_us: us(h.value_at_quantile(0.99)),
        p999_us: us(h.value_at_quantile(0.999)),
        max_us: us(h.max()),
    }
}

impl LatenessReader {
    /// The newest published histogram's percentiles.
    pub fn summary(&mut self) -> LatenessSummary {
        summarise(self.output.read())
    }

    /// The newest published histogram (ns), e.g. for a Prometheus export.
    pub fn histogram(&mut self) -> &Histogram<u64> {
        self.output.read()
    }
}
