-- dlcc job store, version 1: jobs, their attempts, their last progress snapshot, their results.
-- Times are milliseconds since the Unix epoch (UTC). Applied once, inside one transaction, by
-- SqliteJobStore's migration runner; the version is recorded in schema_migrations.

CREATE TABLE jobs (
  seq              INTEGER PRIMARY KEY AUTOINCREMENT,  -- submission order, never reused
  id               TEXT    NOT NULL UNIQUE,            -- opaque public id
  name             TEXT    NOT NULL DEFAULT '',
  sweep_id         TEXT,                               -- NULL for a single job
  status           TEXT    NOT NULL CHECK (status IN
                     ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
  priority         INTEGER NOT NULL DEFAULT 0,         -- higher runs first
  attempts         INTEGER NOT NULL DEFAULT 0,         -- times a worker started it
  max_attempts     INTEGER NOT NULL,
  time_limit_s     REAL    NOT NULL,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  idempotency_key  TEXT UNIQUE,
  description      TEXT    NOT NULL,                   -- the job JSON as submitted
  error            TEXT,                               -- JSON {code, message, problems?} when failed
  created_ms       INTEGER NOT NULL,
  started_ms       INTEGER,
  finished_ms      INTEGER
);
CREATE INDEX jobs_claim ON jobs (status, priority DESC, seq);
CREATE INDEX jobs_sweep ON jobs (sweep_id, seq);
CREATE INDEX jobs_finished ON jobs (finished_ms) WHERE finished_ms IS NOT NULL;

CREATE TABLE attempts (
  job_id     TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  number     INTEGER NOT NULL,  -- 1, 2, ...
  started_ms INTEGER NOT NULL,
  ended_ms   INTEGER,
  outcome    TEXT,              -- succeeded, failed, cancelled, interrupted, requeued
  PRIMARY KEY (job_id, number)
);

CREATE TABLE progress (
  job_id     TEXT    PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  updated_ms INTEGER NOT NULL,
  snapshot   TEXT    NOT NULL   -- JSON, as GET /v1/jobs/{id} shows it under "progress"
);

CREATE TABLE results (
  job_id      TEXT    PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  directory   TEXT    NOT NULL,  -- relative to the data directory: result.json and CSV series
  summary     TEXT    NOT NULL,  -- JSON: the result's "summary" object, for listings
  bytes       INTEGER NOT NULL,  -- size of the files, for disk usage
  created_ms  INTEGER NOT NULL
);
