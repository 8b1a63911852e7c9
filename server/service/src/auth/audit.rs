//! The audit log: one row per mutating request, accepted or refused.

use serde::Serialize;
use sqlx::FromRow;
use sqlx::sqlite::SqlitePool;
use utoipa::ToSchema;

use feedtrack_recorder::store::now_ms;

/// The longest body summary kept, in characters.
pub const SUMMARY_CHARS: usize = 240;

/// One audited request.
#[derive(Debug, Clone, Serialize, FromRow, ToSchema)]
pub struct AuditRecord {
    /// Its id, increasing.
    pub id: i64,
    /// When it was answered, Unix ms (UTC).
    pub at_ms: i64,
    /// The token's name, or `anonymous`.
    pub who: String,
    /// The token's role (absent for anonymous requests).
    pub role: Option<String>,
    /// The HTTP method.
    pub method: String,
    /// The path, with its query.
    pub path: String,
    /// The request body, compacted and cut to 240 characters.
    pub summary: String,
    /// The answer's status code.
    pub status: i64,
    /// The refusal's message; empty when accepted.
    pub reason: String,
}

/// A request to record.
#[derive(Debug, Clone)]
pub struct Entry<'a> {
    /// The token's name, or `anonymous`.
    pub who: &'a str,
    /// Its role.
    pub role: Option<&'a str>,
    /// The method.
    pub method: &'a str,
    /// The path and query.
    pub path: &'a str,
    /// The body summary.
    pub summary: &'a str,
    /// The status answered.
    pub status: u16,
    /// Why it was refused, or empty.
    pub reason: &'a str,
}

/// A page of the audit log.
#[derive(Debug, Serialize, ToSchema)]
pub struct AuditPage {
    /// The rows, newest first.
    pub entries: Vec<AuditRecord>,
    /// Rows in the log.
    pub total: i64,
    /// Rows skipped.
    pub offset: i64,
    /// Page size.
    pub limit: i64,
}

/// A body as one short line: JSON compacted (so keys and values read as sent), anything
/// else as its length.
pub fn summarise(body: &[u8]) -> String {
    if body.is_empty() {
        return String::new();
    }
    let text = match serde_json::from_slice::<serde_json::Value>(body) {
        Ok(v) => v.to_string(),
        Err(_) => format!("({} bytes, not JSON)", body.len()),
    };
    if text.chars().count() <= SUMMARY_CHARS {
        text
    } else {
        let mut cut: String = text.chars().take(SUMMARY_CHARS - 1).collect();
        cut.push('…');
        cut
    }
}

/// The audit table.
#[derive(Debug, Clone)]
pub struct Audit {
    pool: SqlitePool,
}

impl Audit {
    /// The audit log in the database behind `pool`.
    pub fn new(pool: SqlitePool) -> Audit {
        Audit { pool }
    }

    /// Appends one row.
    pub async fn record(&self, e: Entry<'_>) -> Result<(), sqlx::Error> {
        sqlx::query(
            "INSERT INTO audit (at_ms, who, role, method, path, summary, status, reason) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(now_ms())
        .bind(e.who)
        .bind(e.role)
        .bind(e.method)
        .bind(e.path)
        .bind(e.summary)
        .bind(i64::from(e.status))
        .bind(e.reason)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Up to `limit` rows after skipping `offset`, newest first.
    pub async fn page(&self, offset: i64, limit: i64) -> Result<AuditPage, sqlx::Error> {
        let entries = sqlx::query_as::<_, AuditRecord>(
            "SELECT id, at_ms, who, role, method, path, summary, status, reason FROM audit \
             ORDER BY id DESC LIMIT ? OFFSET ?",
        )
        .bind(limit)
        .bind(offset)
        .fetch_all(&self.pool)
        .await?;
        let total: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM audit")
            .fetch_one(&self.pool)
            .await?;
        Ok(AuditPage {
            entries,
            total,
            offset,
            limit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::summarise;

    #[test]
    fn bodies_are_compacted_and_cut() {
        assert_eq!(summarise(b""), "");
        assert_eq!(summarise(b"{ \"a\" : 1 }"), "{\"a\":1}");
        assert_eq!(summarise(b"not json"), "(8 bytes, not JSON)");
        let long = format!("{{\"label\":\"{}\"}}", "x".repeat(500));
        let s = summarise(long.as_bytes());
        assert_eq!(s.chars().count(), 240);
        assert!(s.ends_with('…'));
    }
}
