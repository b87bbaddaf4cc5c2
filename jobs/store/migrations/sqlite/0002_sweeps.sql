-- dlcc job store, version 2: sweeps. A sweep's jobs are ordinary jobs carrying the sweep's id,
-- their position in it and the parameter values that made them.

CREATE TABLE sweeps (
  seq              INTEGER PRIMARY KEY AUTOINCREMENT,
  id               TEXT    NOT NULL UNIQUE,
  name             TEXT    NOT NULL DEFAULT '',
  description      TEXT    NOT NULL,              -- the sweep JSON as submitted
  idempotency_key  TEXT UNIQUE,
  job_count        INTEGER NOT NULL,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  schedule_id      TEXT,                          -- the schedule that started it, if any
  created_ms       INTEGER NOT NULL
);
CREATE INDEX sweeps_schedule ON sweeps (schedule_id, seq);

ALTER TABLE jobs ADD COLUMN sweep_index INTEGER;  -- 0-based position in its sweep
ALTER TABLE jobs ADD COLUMN sweep_values TEXT;    -- JSON {pointer: value}
-- Fair sharing between sweeps and single jobs looks up each group's latest start.
CREATE INDEX jobs_sweep_started ON jobs (sweep_id, started_ms);
