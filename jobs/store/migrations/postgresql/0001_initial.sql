-- dlcc job store on PostgreSQL, version 1: the same tables as SQLite's versions 1 to 4 (jobs and
-- their attempts, progress and results; sweeps; schedules and their runs; leases), in one step.
-- Times are milliseconds since the Unix epoch (UTC). Applied once by PostgresJobStore's migration
-- runner, under an advisory lock, so instances that start together apply it exactly once.

CREATE TABLE jobs (
  seq              BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,  -- submission order
  id               TEXT    NOT NULL UNIQUE,
  name             TEXT    NOT NULL DEFAULT '',
  sweep_id         TEXT,                               -- NULL for a single job
  status           TEXT    NOT NULL CHECK (status IN
                     ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
  priority         INTEGER NOT NULL DEFAULT 0,         -- higher runs first
  attempts         INTEGER NOT NULL DEFAULT 0,
  max_attempts     INTEGER NOT NULL,
  time_limit_s     DOUBLE PRECISION NOT NULL,
  cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
  idempotency_key  TEXT UNIQUE,
  description      TEXT    NOT NULL,
  error            TEXT,
  created_ms       BIGINT  NOT NULL,
  started_ms       BIGINT,
  finished_ms      BIGINT,
  sweep_index      INTEGER,
  sweep_values     TEXT,
  lease_owner      TEXT,                               -- the instance that claimed it last
  lease_expires_ms BIGINT                              -- running: taken back after this
);
CREATE INDEX jobs_claim ON jobs (status, priority DESC, seq);
CREATE INDEX jobs_sweep ON jobs (sweep_id, seq);
CREATE INDEX jobs_finished ON jobs (finished_ms) WHERE finished_ms IS NOT NULL;
CREATE INDEX jobs_sweep_started ON jobs (sweep_id, started_ms);
CREATE INDEX jobs_running ON jobs (lease_owner, lease_expires_ms) WHERE status = 'running';

CREATE TABLE attempts (
  job_id     TEXT    NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  number     INTEGER NOT NULL,
  started_ms BIGINT  NOT NULL,
  ended_ms   BIGINT,
  outcome    TEXT,              -- succeeded, failed, cancelled, interrupted, requeued
  owner      TEXT,              -- the instance that ran it
  PRIMARY KEY (job_id, number)
);

CREATE TABLE progress (
  job_id     TEXT   PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  updated_ms BIGINT NOT NULL,
  snapshot   TEXT   NOT NULL
);

CREATE TABLE results (
  job_id      TEXT   PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  directory   TEXT   NOT NULL,
  summary     TEXT   NOT NULL,
  bytes       BIGINT NOT NULL,
  created_ms  BIGINT NOT NULL
);

CREATE TABLE sweeps (
  seq              BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id               TEXT    NOT NULL UNIQUE,
  name             TEXT    NOT NULL DEFAULT '',
  description      TEXT    NOT NULL,
  idempotency_key  TEXT UNIQUE,
  job_count        INTEGER NOT NULL,
  cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
  schedule_id      TEXT,
  created_ms       BIGINT  NOT NULL
);
CREATE INDEX sweeps_schedule ON sweeps (schedule_id, seq);

CREATE TABLE schedules (
  seq             BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  id              TEXT    NOT NULL UNIQUE,
  name            TEXT    NOT NULL DEFAULT '',
  description     TEXT    NOT NULL,
  paused          BOOLEAN NOT NULL DEFAULT FALSE,
  baseline_ms     BIGINT  NOT NULL,
  last_slot_ms    BIGINT,
  idempotency_key TEXT UNIQUE,
  created_ms      BIGINT  NOT NULL,
  updated_ms      BIGINT  NOT NULL
);

CREATE TABLE schedule_runs (
  schedule_id TEXT   NOT NULL REFERENCES schedules (id) ON DELETE CASCADE,
  slot_ms     BIGINT NOT NULL,
  trigger     TEXT   NOT NULL CHECK (trigger IN ('cron', 'missed', 'manual')),
  fired_ms    BIGINT NOT NULL,
  outcome     TEXT   NOT NULL,
  detail      TEXT   NOT NULL DEFAULT '',
  sweep_id    TEXT,
  job_id      TEXT,
  PRIMARY KEY (schedule_id, slot_ms, trigger)
);
CREATE INDEX schedule_runs_recent ON schedule_runs (schedule_id, fired_ms);
