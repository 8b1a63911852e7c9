-- The recorder's tables (DESIGN.md §6). Times of day are Unix epoch milliseconds (UTC);
-- JSON columns hold text that the application parses.

CREATE TABLE runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    label TEXT NOT NULL,
    parameters TEXT NOT NULL,          -- JSON: the observation as requested
    profile TEXT NOT NULL,             -- the hardware profile's name
    gains TEXT NOT NULL,               -- JSON: gains in force at the start
    started_at_ms INTEGER NOT NULL,
    ended_at_ms INTEGER,
    outcome TEXT NOT NULL DEFAULT 'running'
        CHECK (outcome IN ('running', 'completed', 'stopped', 'faulted', 'aborted')),
    metrics TEXT                       -- JSON: summary metrics, once finished
);

CREATE INDEX runs_by_outcome ON runs (outcome);

-- One row per chunk of consecutive ticks (one second at 1 kHz), compressed columnar.
CREATE TABLE telemetry_chunks (
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    seq INTEGER NOT NULL,              -- 0, 1, 2, … within the run
    first_t_s REAL NOT NULL,           -- run time of the chunk's first tick, s
    ticks INTEGER NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (run_id, seq)
);

CREATE TABLE events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    t_s REAL,                          -- run time, s; NULL when not tied to a tick
    at_ms INTEGER NOT NULL,            -- wall clock
    kind TEXT NOT NULL,                -- e.g. command, alarm, fault
    severity TEXT NOT NULL CHECK (severity IN ('info', 'warning', 'alarm', 'fault')),
    message TEXT NOT NULL,
    details TEXT NOT NULL DEFAULT '{}' -- JSON
);

CREATE INDEX events_by_run ON events (run_id, id);

-- Facts about the database itself. The start-up writes `last_opened_at_ms`, so that a
-- file that cannot be written is found out then, not at the first chunk of a run.
CREATE TABLE store_meta (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
