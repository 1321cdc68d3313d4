-- Migration 12: history that survives the recordings. A passage may lose its recording (a
-- retention policy, cm_retention()) and keep its row, metrics, rollups and alert evidence:
-- passages.accel may be NULL, with recording_state 'dropped'. Retention policies per crossing
-- or for all.

-- passages again, with accel nullable (SQLite's procedure for a changed constraint; the
-- index and the triggers of migrations 8 and 9 go with the old table and are made again).
CREATE TABLE passages_v12 (
  passage_id      INTEGER PRIMARY KEY,
  crossing_id     TEXT NOT NULL REFERENCES crossings (crossing_id),
  t_start         REAL NOT NULL,                -- Unix s of the first sample
  fs              REAL NOT NULL DEFAULT 2000 CHECK (fs > 0),
  train_type      TEXT,                         -- as reported by the source, if any
  accel           BLOB,                         -- float32 little-endian, m/s², z up; NULL once dropped
  source          TEXT,                         -- file it came from
  known_speed     REAL,                         -- m/s, simulated passages
  known_t0        REAL,                         -- s from the passage start
  known_t1        REAL,
  recording_state TEXT NOT NULL DEFAULT 'stored' CHECK (recording_state IN ('stored', 'dropped')),
  CHECK ((accel IS NULL) = (recording_state = 'dropped')),
  UNIQUE (crossing_id, t_start)
);
INSERT INTO passages_v12 (passage_id, crossing_id, t_start, fs, train_type, accel, source, known_speed, known_t0,
                          known_t1)
SELECT passage_id, crossing_id, t_start, fs, train_type, accel, source, known_speed, known_t0, known_t1 FROM passages;
DROP TABLE passages;
ALTER TABLE passages_v12 RENAME TO passages;
CREATE INDEX IF NOT EXISTS passages_by_crossing_time ON passages (crossing_id, t_start);

-- Migration 8's triggers, but for a recording: only a new recording (not its drop) makes the
-- passage's metrics stale.
CREATE TRIGGER IF NOT EXISTS passage_deleted AFTER DELETE ON passages BEGIN
  DELETE FROM passage_metrics WHERE passage_id = OLD.passage_id;
  DELETE FROM crossing_daily
   WHERE crossing_id = OLD.crossing_id AND day = CAST(OLD.t_start / 86400 AS INTEGER) * 86400;
END;
CREATE TRIGGER IF NOT EXISTS passage_moved AFTER UPDATE OF crossing_id, t_start ON passages
WHEN OLD.crossing_id IS NOT NEW.crossing_id OR OLD.t_start IS NOT NEW.t_start BEGIN
  DELETE FROM crossing_daily
   WHERE (crossing_id = OLD.crossing_id AND day = CAST(OLD.t_start / 86400 AS INTEGER) * 86400)
      OR (crossing_id = NEW.crossing_id AND day = CAST(NEW.t_start / 86400 AS INTEGER) * 86400);
END;
CREATE TRIGGER IF NOT EXISTS passage_inputs_changed
AFTER UPDATE OF accel, fs, known_speed, known_t0, known_t1 ON passages
WHEN (NEW.accel IS NOT NULL AND OLD.accel IS NOT NEW.accel) OR OLD.fs IS NOT NEW.fs
  OR OLD.known_speed IS NOT NEW.known_speed OR OLD.known_t0 IS NOT NEW.known_t0 OR OLD.known_t1 IS NOT NEW.known_t1 BEGIN
  DELETE FROM passage_metrics WHERE passage_id = NEW.passage_id;
END;
-- Migration 9's limits (a dropped recording is NULL, which they let through).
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
WHEN NEW.accel IS NOT NULL AND (typeof(NEW.accel) <> 'blob' OR length(NEW.accel) > 16777216) BEGIN
  SELECT RAISE(ABORT, 'passages.accel must be a BLOB of at most 4194304 float32 samples (16777216 bytes)');
END;

-- What cm_retention() keeps. A crossing's own row overrides the row for all (crossing_id NULL).
--   keep_days: recordings younger than this many days stay (NULL: every recording stays);
--   keep_alert_evidence: those of passages inside an alert episode (window start to close);
--   keep_closest_per_month: per crossing and calendar month (UTC), the N comparable passages
--     closest to the line speed (the paper's selection);
--   keep_around_interventions_days: those within this many days of an intervention.
CREATE TABLE IF NOT EXISTS retention_policies (
  policy_id                      INTEGER PRIMARY KEY,
  crossing_id                    TEXT UNIQUE REFERENCES crossings (crossing_id),
  keep_days                      REAL CHECK (keep_days >= 0),
  keep_alert_evidence            INTEGER NOT NULL DEFAULT 1 CHECK (keep_alert_evidence IN (0, 1)),
  keep_closest_per_month         INTEGER NOT NULL DEFAULT 20 CHECK (keep_closest_per_month >= 0),
  keep_around_interventions_days REAL NOT NULL DEFAULT 7 CHECK (keep_around_interventions_days >= 0)
);
