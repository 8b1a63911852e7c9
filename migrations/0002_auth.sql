-- Access tokens and the audit log (issue 6 §3). Times are Unix epoch milliseconds (UTC).

-- A token is stored only as the SHA-256 of its text: the text is shown once, when made.
CREATE TABLE tokens (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    role TEXT NOT NULL CHECK (role IN ('viewer', 'operator', 'admin')),
    hash BLOB NOT NULL UNIQUE,          -- SHA-256 of the token's text, 32 bytes
    created_at_ms INTEGER NOT NULL,
    last_used_at_ms INTEGER,
    revoked_at_ms INTEGER
);

-- One row per mutating request under /api/v1, accepted or refused.
CREATE TABLE audit (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    at_ms INTEGER NOT NULL,
    who TEXT NOT NULL,                  -- a token's name, or 'anonymous'
    role TEXT,                          -- the token's role; NULL for anonymous
    method TEXT NOT NULL,
    path TEXT NOT NULL,
    summary TEXT NOT NULL,              -- the request body, compacted and cut short
    status INTEGER NOT NULL,
    reason TEXT NOT NULL                -- the refusal's message; '' when accepted
);
