-- The observing schedule (issue 19 §5). Instants are Unix epoch milliseconds (UTC); the
-- ISO text of an entry's start is kept as given.

CREATE TABLE schedule_entries (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    start_utc TEXT NOT NULL,            -- ISO 8601 UTC, as given
    start_ms INTEGER NOT NULL,          -- the same instant
    end_ms INTEGER NOT NULL,            -- when its observation ends at the latest
    observation TEXT NOT NULL,          -- JSON: a `POST /observations` body without `start_utc`
    state TEXT NOT NULL DEFAULT 'queued'
        CHECK (state IN ('queued', 'started', 'skipped')),
    run_id INTEGER REFERENCES runs (id) ON DELETE SET NULL,
    reason TEXT NOT NULL DEFAULT '',    -- why it was skipped; '' otherwise
    created_by TEXT,                    -- the token's name; NULL with --auth off
    created_at_ms INTEGER NOT NULL,
    updated_at_ms INTEGER NOT NULL
);

CREATE INDEX schedule_by_start ON schedule_entries (state, start_ms);

-- One row: whether the schedule runs entries, and why not.
CREATE TABLE schedule_state (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    paused INTEGER NOT NULL,
    reason TEXT NOT NULL,               -- why it paused; '' when running
    changed_at_ms INTEGER
);

INSERT INTO schedule_state (id, paused, reason, changed_at_ms) VALUES (1, 0, '', NULL);
