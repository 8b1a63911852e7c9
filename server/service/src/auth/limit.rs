//! The rate limit on requests without a valid token: a token bucket shared by every
//! such request, checked before the guard looks an unknown token up or writes an audit
//! row. Past it a request is answered 429 and counted, not audited one by one (the audit
//! writer adds one summary row per window), so an anonymous flood can neither fill the
//! database nor contend with the recorder. A request with a token the service knows never
//! meets it: an operator works through the flood.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use super::audit::RefusalCount;

/// Requests without a valid token let through per second, by default.
pub const DEFAULT_PER_S: f64 = 5.0;
/// How many of them may come at once, by default.
pub const DEFAULT_BURST: u32 = 20;

#[derive(Debug)]
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// The shared bucket, and what it refused.
#[derive(Debug)]
pub struct RateLimit {
    per_s: f64,
    burst: u32,
    bucket: Mutex<Bucket>,
    refused_total: AtomicU64,
    refused_unreported: AtomicU64,
}

impl RateLimit {
    /// `per_s` requests a second, `burst` at once (a full bucket to begin with).
    pub fn new(per_s: f64, burst: u32) -> RateLimit {
        RateLimit {
            per_s,
            burst,
            bucket: Mutex::new(Bucket {
                tokens: f64::from(burst),
                at: Instant::now(),
            }),
            refused_total: AtomicU64::new(0),
            refused_unreported: AtomicU64::new(0),
        }
    }

    /// Takes one request's place; `false` (counted) past the limit.
    pub fn admit(&self) -> bool {
        let admitted = {
            let mut b = self.bucket.lock().unwrap_or_else(|e| e.into_inner());
            let now = Instant::now();
            let refill = now.duration_since(b.at).as_secs_f64() * self.per_s;
            b.tokens = (b.tokens + refill).min(f64::from(self.burst));
            b.at = now;
            if b.tokens >= 1.0 {
                b.tokens -= 1.0;
                true
            } else {
                false
            }
        };
        if !admitted {
            self.refused_total.fetch_add(1, Ordering::Relaxed);
            self.refused_unreported.fetch_add(1, Ordering::Relaxed);
        }
        admitted
    }

    /// Requests refused since the start.
    pub fn refused_total(&self) -> u64 {
        self.refused_total.load(Ordering::Relaxed)
    }

    /// The limit in words, for a 429's message.
    pub fn message(&self) -> String {
        format!(
            "too many requests without a valid token: {} a second are let through, {} at once \
             (--unauthenticated-per-s, --unauthenticated-burst); sign in",
            self.per_s, self.burst
        )
    }
}

impl RefusalCount for RateLimit {
    fn take(&self) -> u64 {
        self.refused_unreported.swap(0, Ordering::Relaxed)
    }

    fn describe(&self) -> String {
        format!(
            "rate limit: {} a second, {} at once",
            self.per_s, self.burst
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_passes_then_refusals_are_counted_and_reported_once() {
        let limit = RateLimit::new(0.0, 3);
        let admitted = (0..10).filter(|_| limit.admit()).count();
        assert_eq!(admitted, 3);
        assert_eq!(limit.refused_total(), 7);
        assert_eq!(limit.take(), 7);
        assert_eq!(limit.take(), 0);
        assert_eq!(limit.refused_total(), 7);
    }
}
