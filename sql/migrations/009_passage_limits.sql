-- Migration 9: bounds on what a passage row may hold, and the reason a passage failed.
-- The bounds are core/recording_limits.hpp's (docs/database.md, "Limits"): t_start in
-- Unix seconds from 1990-01-01 to 2100-01-01 (a time in ms or µs since 1970 lies outside), fs
-- from 100 Hz to 100 kHz, a recording a BLOB of at most 2^22 float32 samples (16 MiB). They are
-- triggers, since a CHECK cannot be added to an existing table; the refresh checks the same
-- bounds again, since a database railcm opens may have been written without them.
CREATE TRIGGER IF NOT EXISTS passage_limits_t_start BEFORE INSERT ON passages
WHEN NOT (NEW.t_start >= 631152000 AND NEW.t_start < 4102444800) BEGIN
  SELECT RAISE(ABORT, 'passages.t_start must be Unix seconds from 1990-01-01 (631152000) to 2100-01-01 (4102444800); a time in milliseconds or microseconds since 1970 lies outside');
END;
CREATE TRIGGER IF NOT EXISTS passage_limits_t_start_update BEFORE UPDATE OF t_start ON passages
WHEN NOT (NEW.t_start >= 631152000 AND NEW.t_start < 4102444800) BEGIN
  SELECT RAISE(ABORT, 'passages.t_start must be Unix seconds from 1990-01-01 (631152000) to 2100-01-01 (4102444800); a time in milliseconds or microseconds since 1970 lies outside');
END;
CREATE TRIGGER IF NOT EXISTS passage_limits_fs BEFORE INSERT ON passages
WHEN NOT (NEW.fs >= 100 AND NEW.fs <= 100000) BEGIN
  SELECT RAISE(ABORT, 'passages.fs must be from 100 to 100000 Hz');
END;
CREATE TRIGGER IF NOT EXISTS passage_limits_fs_update BEFORE UPDATE OF fs ON passages
WHEN NOT (NEW.fs >= 100 AND NEW.fs <= 100000) BEGIN
  SELECT RAISE(ABORT, 'passages.fs must be from 100 to 100000 Hz');
END;
CREATE TRIGGER IF NOT EXISTS passage_limits_accel BEFORE INSERT ON passages
WHEN typeof(NEW.accel) <> 'blob' OR length(NEW.accel) > 16777216 BEGIN
  SELECT RAISE(ABORT, 'passages.accel must be a BLOB of at most 4194304 float32 samples (16777216 bytes)');
END;
CREATE TRIGGER IF NOT EXISTS passage_limits_accel_update BEFORE UPDATE OF accel ON passages
WHEN typeof(NEW.accel) <> 'blob' OR length(NEW.accel) > 16777216 BEGIN
  SELECT RAISE(ABORT, 'passages.accel must be a BLOB of at most 4194304 float32 samples (16777216 bytes)');
END;

-- A passage the chain could not compute (a row outside the bounds above, a recording that is
-- not whole finite float32 samples, memory that could not be had) keeps its metrics row with
-- flags bit 128 ('failed') and the reason here, so that no later refresh computes it again.
ALTER TABLE passage_metrics ADD COLUMN error TEXT;
