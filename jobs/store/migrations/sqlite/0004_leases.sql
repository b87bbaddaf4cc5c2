-- dlcc job store, version 4: leases. A running job belongs to the instance that claimed it
-- until lease_expires_ms; the holder renews it while it works (see job_store.h).

ALTER TABLE jobs ADD COLUMN lease_owner TEXT;
ALTER TABLE jobs ADD COLUMN lease_expires_ms INTEGER;
CREATE INDEX jobs_lease ON jobs (lease_owner) WHERE status = 'running';
