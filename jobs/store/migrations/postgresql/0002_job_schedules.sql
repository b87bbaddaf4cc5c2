-- dlcc job store, version 2: the schedule that started a job. A job a schedule fired directly,
-- or one of a sweep a schedule fired, carries the schedule's id, so the jobs list tells them
-- apart from jobs submitted by hand (GET /v1/jobs?schedule=ID filters by it). Rows from before
-- this version get it from the schedule's run records and the sweeps they started.

ALTER TABLE jobs ADD COLUMN schedule_id TEXT;
UPDATE jobs SET schedule_id = COALESCE(
  (SELECT r.schedule_id FROM schedule_runs r WHERE r.job_id = jobs.id LIMIT 1),
  (SELECT s.schedule_id FROM sweeps s WHERE s.id = jobs.sweep_id));
CREATE INDEX jobs_schedule ON jobs (schedule_id, seq) WHERE schedule_id IS NOT NULL;
