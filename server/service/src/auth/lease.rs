//! The command lease: one console (one token) holds command authority at a time.
//!
//! Free → whoever asks gets it. Held → a second console's request is noted as a
//! hand-over request and refused with the holder's name; the holder grants it (or
//! releases); an admin may take it outright. It lapses after [`Lease::timeout`] without
//! a request from its holder (the dashboard renews it every 30 s while it holds it), so a
//! console that died does not lock the machine out. E-stop never needs it.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde::Serialize;
use utoipa::ToSchema;

use super::Role;
use super::tokens::Holder;
use feedtrack_recorder::store::now_ms;

/// How long the lease lasts without a request from its holder, by default.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(120);

/// Why a lease operation was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LeaseError {
    /// Someone else holds it.
    #[error("the command lease is held by {0:?}; a hand-over has been requested")]
    HeldBy(String),
    /// The caller does not hold it.
    #[error("{caller:?} does not hold the command lease ({})", holder.as_deref().map_or("nobody does".to_string(), |h| format!("{h:?} does")))]
    NotHolder {
        /// Who asked.
        caller: String,
        /// Who holds it.
        holder: Option<String>,
    },
    /// There is no hand-over request to grant.
    #[error("nobody has asked for the command lease")]
    NoRequest,
}

/// `GET /lease`: who holds command authority.
#[derive(Debug, Clone, Serialize, ToSchema, PartialEq)]
pub struct LeaseView {
    /// The holder's token name; absent when free.
    pub holder: Option<String>,
    /// The holder's role.
    pub holder_role: Option<&'static str>,
    /// Since when it is held, Unix ms.
    pub since_ms: Option<i64>,
    /// Seconds left before it lapses unless its holder makes a request.
    pub expires_in_s: Option<f64>,
    /// Who asked for a hand-over, if anyone.
    pub requested_by: Option<String>,
    /// How long the lease lasts without a request from its holder, s.
    pub timeout_s: f64,
}

#[derive(Debug)]
struct Held {
    who: Holder,
    since_ms: i64,
    last_seen: Instant,
}

#[derive(Debug, Default)]
struct Inner {
    holder: Option<Held>,
    requested_by: Option<Holder>,
}

/// The one command lease of a running service.
#[derive(Debug)]
pub struct Lease {
    inner: Mutex<Inner>,
    timeout: Duration,
}

impl Lease {
    /// A free lease that lapses after `timeout` without activity.
    pub fn new(timeout: Duration) -> Lease {
        Lease {
            inner: Mutex::default(),
            timeout,
        }
    }

    /// How long the lease lasts without a request from its holder.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        let mut inner = self.inner.lock().expect("no panic holds the lease");
        if inner
            .holder
            .as_ref()
            .is_some_and(|h| h.last_seen.elapsed() > self.timeout)
        {
            inner.holder = None;
        }
        inner
    }

    fn view_of(&self, inner: &Inner) -> LeaseView {
        LeaseView {
            holder: inner.holder.as_ref().map(|h| h.who.name.clone()),
            holder_role: inner.holder.as_ref().map(|h| h.who.role.name()),
            since_ms: inner.holder.as_ref().map(|h| h.since_ms),
            expires_in_s: inner.holder.as_ref().map(|h| {
                self.timeout
                    .saturating_sub(h.last_seen.elapsed())
                    .as_secs_f64()
            }),
            requested_by: inner.requested_by.as_ref().map(|r| r.name.clone()),
            timeout_s: self.timeout.as_secs_f64(),
        }
    }

    /// Who holds it now.
    pub fn view(&self) -> LeaseView {
        let inner = self.lock();
        self.view_of(&inner)
    }

    /// The holder's name, if held.
    pub fn holder(&self) -> Option<String> {
        self.lock().holder.as_ref().map(|h| h.who.name.clone())
    }

    /// A request from `name`: renews the lease if `name` holds it; whether it does.
    pub fn touch(&self, name: &str) -> bool {
        let mut inner = self.lock();
        match inner.holder.as_mut() {
            Some(h) if h.who.name == name => {
                h.last_seen = Instant::now();
                true
            }
            _ => false,
        }
    }

    fn give(inner: &mut Inner, who: &Holder) {
        inner.holder = Some(Held {
            who: who.clone(),
            since_ms: now_ms(),
            last_seen: Instant::now(),
        });
        if inner
            .requested_by
            .as_ref()
            .is_some_and(|r| r.name == who.name)
        {
            inner.requested_by = None;
        }
    }

    /// Takes the lease if it is free (or renews it for its holder); otherwise notes a
    /// hand-over request and says who holds it.
    pub fn acquire(&self, who: &Holder) -> Result<LeaseView, LeaseError> {
        let mut inner = self.lock();
        match inner.holder.as_mut() {
            None => Self::give(&mut inner, who),
            Some(h) if h.who.name == who.name => h.last_seen = Instant::now(),
            Some(h) => {
                let holder = h.who.name.clone();
                inner.requested_by = Some(who.clone());
                return Err(LeaseError::HeldBy(holder));
            }
        }
        Ok(self.view_of(&inner))
    }

    /// Takes the lease from whoever holds it (admins only: the caller checks the role).
    pub fn take(&self, who: &Holder) -> LeaseView {
        debug_assert!(who.role >= Role::Admin);
        let mut inner = self.lock();
        Self::give(&mut inner, who);
        self.view_of(&inner)
    }

    /// Releases the lease `name` holds.
    pub fn release(&self, name: &str) -> Result<LeaseView, LeaseError> {
        let mut inner = self.lock();
        match &inner.holder {
            Some(h) if h.who.name == name => inner.holder = None,
            other => {
                return Err(LeaseError::NotHolder {
                    caller: name.to_string(),
                    holder: other.as_ref().map(|h| h.who.name.clone()),
                });
            }
        }
        Ok(self.view_of(&inner))
    }

    /// The holder `name` hands the lease to whoever asked for it.
    pub fn grant(&self, name: &str) -> Result<LeaseView, LeaseError> {
        let mut inner = self.lock();
        match &inner.holder {
            Some(h) if h.who.name == name => {}
            other => {
                return Err(LeaseError::NotHolder {
                    caller: name.to_string(),
                    holder: other.as_ref().map(|h| h.who.name.clone()),
                });
            }
        }
        let to = inner.requested_by.take().ok_or(LeaseError::NoRequest)?;
        Self::give(&mut inner, &to);
        Ok(self.view_of(&inner))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn who(name: &str, role: Role) -> Holder {
        Holder {
            name: name.into(),
            role,
        }
    }

    #[test]
    fn one_holder_hand_over_and_lapse() {
        let lease = Lease::new(Duration::from_millis(200));
        let a = who("a", Role::Operator);
        let b = who("b", Role::Operator);
        assert_eq!(lease.acquire(&a).unwrap().holder.as_deref(), Some("a"));
        assert_eq!(lease.acquire(&b), Err(LeaseError::HeldBy("a".into())));
        assert_eq!(lease.view().requested_by.as_deref(), Some("b"));
        assert!(lease.grant("b").is_err(), "only the holder grants");
        assert_eq!(lease.grant("a").unwrap().holder.as_deref(), Some("b"));
        assert_eq!(lease.view().requested_by, None);
        assert!(lease.release("a").is_err());
        lease.release("b").unwrap();
        assert_eq!(lease.holder(), None);
        lease.acquire(&a).unwrap();
        assert_eq!(
            lease.take(&who("root", Role::Admin)).holder.as_deref(),
            Some("root")
        );
        std::thread::sleep(Duration::from_millis(250));
        assert_eq!(lease.holder(), None, "it lapses without activity");
    }
}
