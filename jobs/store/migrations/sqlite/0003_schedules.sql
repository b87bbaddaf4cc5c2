-- dlcc job store, version 3: schedules and their runs. The next fire time is never stored: it
-- derives from the schedule (cron, zone) and last_slot_ms, the latest slot handled, which is
-- advanced in the same transaction that records the run and stores its sweep or job, so a
-- slot is handled exactly once even across a crash at the moment of firing.

CREATE TABLE schedules (
  seq             INTEGER PRIMARY KEY AUTOINCREMENT,
  id              TEXT    NOT NULL UNIQUE,
  name            TEXT    NOT NULL DEFAULT '',
  description     TEXT    NOT NULL,   -- the schedule JSON as it stands (PATCH rewrites it)
  paused          INTEGER NOT NULL DEFAULT 0,
  baseline_ms     INTEGER NOT NULL,   -- slots after this instant are due (creation, cron change)
  last_slot_ms    INTEGER,            -- the latest cron slot handled
  idempotency_key TEXT UNIQUE,
  created_ms      INTEGER NOT NULL,
  updated_ms      INTEGER NOT NULL
);

CREATE TABLE schedule_runs (
  schedule_id TEXT    NOT NULL REFERENCES schedules (id) ON DELETE CASCADE,
  slot_ms     INTEGER NOT NULL,   -- the cron slot; the trigger time for manual runs
  trigger     TEXT    NOT NULL CHECK (trigger IN ('cron', 'missed', 'manual')),
  fired_ms    INTEGER NOT NULL,
  outcome     TEXT    NOT NULL,   -- started, skipped (forbid), missed (skip policy), invalid
  detail      TEXT    NOT NULL DEFAULT '',
  sweep_id    TEXT,
  job_id      TEXT,
  PRIMARY KEY (schedule_id, slot_ms, trigger)
);
CREATE INDEX schedule_runs_recent ON schedule_runs (schedule_id, fired_ms);
