//! One stage of the machine's chain of computers: a computer that picks up what it is
//! given at its own period and hands it on a fixed delay later (its processing and the
//! network after it).
//!
//! The paper's field model ran its measurement, its main control and its macro and
//! micro tuning on four computers on a LAN (§2), and its Stewart drives behind a SynqNet
//! motion controller; each is a stage here, between the devices and the controller, so
//! the controller's code runs unchanged and only when its inputs arrive changes. A stage
//! with neither period nor delay is not there at all.

use crate::config::StageConfig;

/// Entries a stage holds: its longest delay,
/// [`MAX_STAGE_DELAY_S`](crate::config::MAX_STAGE_DELAY_S), at 1 kHz twice over.
pub(crate) const CAPACITY: usize = 512;

/// A stage holding values of type `T`.
#[derive(Debug, Clone)]
pub(crate) struct Relay<T: Copy> {
    config: StageConfig,
    /// `(release time, value)`, oldest first, in a ring.
    queue: Box<[Option<(f64, T)>; CAPACITY]>,
    head: usize,
    len: usize,
    /// Values dropped because the ring was full (none within the validated delays).
    pub(crate) overflowed: u64,
}

impl<T: Copy> Relay<T> {
    pub(crate) fn new(config: StageConfig) -> Self {
        Relay {
            config,
            queue: Box::new([None; CAPACITY]),
            head: 0,
            len: 0,
            overflowed: 0,
        }
    }

    /// Whether the stage is absent: no period, no delay.
    pub(crate) fn passes_through(&self) -> bool {
        self.config.period_s == 0.0 && self.config.delay_s == 0.0
    }

    /// `value`, given at `t_s`, is picked up at the stage's first tick at or after
    /// `t_s` (its ticks at whole multiples of its period) and handed on its delay
    /// after that. A value picked up at the same tick as the one before replaces it:
    /// the stage takes the newest it has.
    pub(crate) fn push(&mut self, t_s: f64, value: T) {
        let period = self.config.period_s;
        // The slack keeps a value given exactly on a tick, in exact arithmetic, on it.
        let pickup = if period > 0.0 {
            (t_s / period - 1e-9).ceil() * period
        } else {
            t_s
        };
        let release = pickup + self.config.delay_s;
        if self.len > 0 {
            let last = (self.head + self.len - 1) % CAPACITY;
            if let Some((at, queued)) = self.queue[last].as_mut()
                && *at == release
            {
                *queued = value;
                return;
            }
        }
        if self.len == CAPACITY {
            self.head = (self.head + 1) % CAPACITY;
            self.len -= 1;
            self.overflowed += 1;
        }
        self.queue[(self.head + self.len) % CAPACITY] = Some((release, value));
        self.len += 1;
    }

    /// The newest value handed on by `t_s`, with the time it was, dropping older ones.
    pub(crate) fn take(&mut self, t_s: f64) -> Option<(f64, T)> {
        let due = t_s + 1e-9;
        let mut newest = None;
        while self.len > 0 {
            let entry = self.queue[self.head].expect("queued entries are present");
            if entry.0 > due {
                break;
            }
            newest = Some(entry);
            self.queue[self.head] = None;
            self.head = (self.head + 1) % CAPACITY;
            self.len -= 1;
        }
        newest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(period_ms: f64, delay_ms: f64) -> Relay<u32> {
        Relay::new(StageConfig {
            period_s: period_ms / 1e3,
            delay_s: delay_ms / 1e3,
        })
    }

    #[test]
    fn a_value_is_handed_on_its_delay_after_the_tick_that_picks_it_up() {
        let mut r = stage(10.0, 3.0);
        r.push(0.0042, 1);
        r.push(0.0087, 2); // picked up at the same 10 ms tick: replaces 1
        r.push(0.0101, 3); // the 20 ms tick
        assert_eq!(r.take(0.0129), None);
        let (at, v) = r.take(0.013).unwrap();
        assert_eq!(v, 2);
        assert!((at - 0.013).abs() < 1e-12);
        assert_eq!(r.take(0.0229), None);
        assert_eq!(r.take(0.023).map(|e| e.1), Some(3));
    }

    #[test]
    fn without_a_period_every_value_is_delayed_alone_and_the_newest_due_wins() {
        let mut r = stage(0.0, 2.0);
        for k in 0..5u32 {
            r.push(f64::from(k) * 1e-3, k);
        }
        assert_eq!(r.take(0.0019), None);
        assert_eq!(r.take(0.002).map(|e| e.1), Some(0));
        // Three more are due by 4 ms: the newest is taken, the older dropped.
        assert_eq!(r.take(0.0045).map(|e| e.1), Some(2));
        assert_eq!(r.take(0.006).map(|e| e.1), Some(4));
        assert_eq!(r.overflowed, 0);
        assert!(!r.passes_through());
        assert!(stage(0.0, 0.0).passes_through());
    }
}
