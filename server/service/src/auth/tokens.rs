//! Access tokens: made from the OS random source, shown once, stored only as a hash.
//!
//! A token is 256 random bits written as `ft_` and 64 hex digits. It is stored as its
//! SHA-256: a fast hash is right here, unlike for passwords, because the input has 256
//! bits of entropy — there is no dictionary to try, so a slow, salted hash would only
//! cost time on every request. Looking a token up by its hash also means the secret is
//! never compared byte by byte, so the lookup's timing says nothing about it.

use sha2::{Digest, Sha256};
use sqlx::sqlite::SqlitePool;
use sqlx::{FromRow, Row as _};

use super::Role;
use feedtrack_recorder::store::now_ms;

/// What every token's text starts with, so a leaked one is recognisable.
const PREFIX: &str = "ft_";

/// How often, at most, a token's `last_used_at_ms` is written: one write per request
/// would put an fsync on every status poll.
const LAST_USED_GRANULARITY_MS: i64 = 60_000;

/// Why a token operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TokenError {
    /// The name is taken (by a live or a revoked token).
    #[error("a token named {0:?} already exists (names stay taken after a revoke)")]
    Duplicate(String),
    /// The name is empty, too long or has characters other than letters, digits, `-_.@`.
    #[error("a token name is 1–64 letters, digits or `-_.@`; {0:?} is not")]
    BadName(String),
    /// No live token has this name.
    #[error("no live token named {0:?}")]
    NoSuchToken(String),
    /// The OS random source failed.
    #[error("the OS random source failed: {0}")]
    Random(String),
    /// The database failed.
    #[error("token database: {0}")]
    Database(#[from] sqlx::Error),
}

/// A token as `feedtrack token list` shows it (never its text or hash).
#[derive(Debug, Clone, PartialEq, Eq, FromRow, serde::Serialize)]
pub struct TokenInfo {
    /// Its name.
    pub name: String,
    /// Its role's name.
    pub role: String,
    /// When it was made, Unix ms.
    pub created_at_ms: i64,
    /// When it was last used (to within a minute), Unix ms.
    pub last_used_at_ms: Option<i64>,
    /// When it was revoked, Unix ms.
    pub revoked_at_ms: Option<i64>,
}

/// Who a token belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Holder {
    /// The token's name.
    pub name: String,
    /// Its role.
    pub role: Role,
}

/// A new token's text: 256 bits from the OS random source.
pub fn generate() -> Result<String, TokenError> {
    let mut bytes = [0u8; 32];
    getrandom::fill(&mut bytes).map_err(|e| TokenError::Random(e.to_string()))?;
    let mut text = String::with_capacity(PREFIX.len() + 64);
    text.push_str(PREFIX);
    for b in bytes {
        text.push(char::from_digit(u32::from(b >> 4), 16).expect("a nibble"));
        text.push(char::from_digit(u32::from(b & 0xf), 16).expect("a nibble"));
    }
    Ok(text)
}

/// The stored form of a token's text.
pub fn hash(text: &str) -> Vec<u8> {
    Sha256::digest(text.as_bytes()).to_vec()
}

fn check_name(name: &str) -> Result<(), TokenError> {
    let ok = (1..=64).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.@".contains(c));
    if ok {
        Ok(())
    } else {
        Err(TokenError::BadName(name.to_string()))
    }
}

/// The tokens table.
#[derive(Debug, Clone)]
pub struct Tokens {
    pool: SqlitePool,
}

impl Tokens {
    /// Tokens in the database behind `pool` (migrated by `Store::open`).
    pub fn new(pool: SqlitePool) -> Tokens {
        Tokens { pool }
    }

    /// Makes a token; its text, which is not kept anywhere.
    pub async fn add(&self, name: &str, role: Role) -> Result<String, TokenError> {
        check_name(name)?;
        let text = generate()?;
        let r =
            sqlx::query("INSERT INTO tokens (name, role, hash, created_at_ms) VALUES (?, ?, ?, ?)")
                .bind(name)
                .bind(role.name())
                .bind(hash(&text))
                .bind(now_ms())
                .execute(&self.pool)
                .await;
        match r {
            Ok(_) => Ok(text),
            Err(e)
                if e.as_database_error()
                    .is_some_and(|d| d.is_unique_violation()) =>
            {
                Err(TokenError::Duplicate(name.to_string()))
            }
            Err(e) => Err(e.into()),
        }
    }

    /// Every token, live and revoked, oldest first.
    pub async fn list(&self) -> Result<Vec<TokenInfo>, TokenError> {
        Ok(sqlx::query_as::<_, TokenInfo>(
            "SELECT name, role, created_at_ms, last_used_at_ms, revoked_at_ms FROM tokens ORDER BY id",
        )
        .fetch_all(&self.pool)
        .await?)
    }

    /// Revokes the live token `name`: it is refused from the next request on.
    pub async fn revoke(&self, name: &str) -> Result<(), TokenError> {
        let done = sqlx::query(
            "UPDATE tokens SET revoked_at_ms = ? WHERE name = ? AND revoked_at_ms IS NULL",
        )
        .bind(now_ms())
        .bind(name)
        .execute(&self.pool)
        .await?;
        if done.rows_affected() == 0 {
            return Err(TokenError::NoSuchToken(name.to_string()));
        }
        Ok(())
    }

    /// How many tokens exist, live or revoked.
    pub async fn count(&self) -> Result<i64, TokenError> {
        Ok(sqlx::query("SELECT COUNT(*) FROM tokens")
            .fetch_one(&self.pool)
            .await?
            .get(0))
    }

    /// The live token whose text is `text`, if any; notes its use.
    pub async fn check(&self, text: &str) -> Result<Option<Holder>, TokenError> {
        let row = sqlx::query(
            "SELECT id, name, role, last_used_at_ms FROM tokens WHERE hash = ? AND revoked_at_ms IS NULL",
        )
        .bind(hash(text))
        .fetch_optional(&self.pool)
        .await?;
        let Some(row) = row else { return Ok(None) };
        let id: i64 = row.get(0);
        let last_used: Option<i64> = row.get(3);
        let now = now_ms();
        if last_used.is_none_or(|t| now - t >= LAST_USED_GRANULARITY_MS) {
            // Best effort: a full or read-only disk must not lock everyone out.
            if let Err(e) = sqlx::query("UPDATE tokens SET last_used_at_ms = ? WHERE id = ?")
                .bind(now)
                .bind(id)
                .execute(&self.pool)
                .await
            {
                tracing::warn!("a token's last use cannot be recorded: {e}");
            }
        }
        let role: String = row.get(2);
        Ok(Role::from_name(&role).map(|role| Holder {
            name: row.get(1),
            role,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_carry_256_random_bits_and_hash_to_32_bytes() {
        let a = generate().unwrap();
        let b = generate().unwrap();
        assert_ne!(a, b);
        assert_eq!(a.len(), 3 + 64);
        assert!(a.starts_with("ft_"));
        assert!(a[3..].chars().all(|c| c.is_ascii_hexdigit()));
        assert_eq!(hash(&a).len(), 32);
        assert_ne!(hash(&a), hash(&b));
    }

    #[test]
    fn names_are_short_and_plain() {
        assert!(check_name("ops-console.1@dome").is_ok());
        assert!(check_name("").is_err());
        assert!(check_name("has space").is_err());
        assert!(check_name(&"x".repeat(65)).is_err());
    }
}
