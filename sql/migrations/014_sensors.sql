-- Migration 14: more than one sensor per crossing, and every train type compared with its own.
-- A crossing has sensors (each on a sleeper, with its own range and rate); one of them, the
-- crossing's primary sensor, is the one crossing-level views read. A passage is one sensor's
-- recording of one train: unique per (sensor, start time), since two sensors record the same
-- train. Rollups and alert episodes are kept per crossing, sensor and train type; the comparable
-- passages of a type are those within ±5 % of the type's reference speed at the crossing.
-- Units are SI: m, m/s, Hz.

-- One row per accelerometer. sleeper_offset: m, x of its sleeper from the nose tip.
CREATE TABLE IF NOT EXISTS sensors (
  sensor_id      TEXT PRIMARY KEY,            -- e.g. 'VAD 131/1'
  crossing_id    TEXT NOT NULL REFERENCES crossings (crossing_id),
  name           TEXT,
  sleeper_offset REAL,                        -- m from the nose tip
  range_g        REAL NOT NULL DEFAULT 100 CHECK (range_g > 0),  -- ± range in g
  fs             REAL NOT NULL DEFAULT 2000 CHECK (fs > 0)       -- Hz
);
CREATE INDEX IF NOT EXISTS sensors_by_crossing ON sensors (crossing_id);

-- Every crossing's sensor so far is its primary sensor, '<crossing_id>/1', from the crossing's
-- sensor columns (which go on describing the primary sensor: the triggers below copy them).
INSERT OR IGNORE INTO sensors (sensor_id, crossing_id, sleeper_offset, range_g, fs)
SELECT crossing_id || '/1', crossing_id, sensor_offset, sensor_range_g, fs FROM crossings;
ALTER TABLE crossings ADD COLUMN primary_sensor_id TEXT REFERENCES sensors (sensor_id);
UPDATE crossings SET primary_sensor_id = crossing_id || '/1';

-- A new crossing gets its primary sensor unless it names one (made beforehand).
CREATE TRIGGER IF NOT EXISTS crossing_primary_sensor AFTER INSERT ON crossings
WHEN NEW.primary_sensor_id IS NULL BEGIN
  INSERT INTO sensors (sensor_id, crossing_id, sleeper_offset, range_g, fs)
  VALUES (NEW.crossing_id || '/1', NEW.crossing_id, NEW.sensor_offset, NEW.sensor_range_g, NEW.fs);
  UPDATE crossings SET primary_sensor_id = NEW.crossing_id || '/1' WHERE crossing_id = NEW.crossing_id;
END;
CREATE TRIGGER IF NOT EXISTS crossing_sensor_columns AFTER UPDATE OF sensor_range_g, fs, sensor_offset ON crossings
BEGIN
  UPDATE sensors SET range_g = NEW.sensor_range_g, fs = NEW.fs, sleeper_offset = NEW.sensor_offset
   WHERE sensor_id = NEW.primary_sensor_id;
END;
CREATE TRIGGER IF NOT EXISTS crossing_primary_sensor_known BEFORE UPDATE OF primary_sensor_id ON crossings
WHEN NEW.primary_sensor_id IS NOT NULL
 AND NOT EXISTS (SELECT 1 FROM sensors WHERE sensor_id = NEW.primary_sensor_id AND crossing_id = NEW.crossing_id) BEGIN
  SELECT RAISE(ABORT, 'crossings.primary_sensor_id must name a sensor of the same crossing');
END;
CREATE TRIGGER IF NOT EXISTS sensor_in_use BEFORE DELETE ON sensors
WHEN EXISTS (SELECT 1 FROM passages WHERE sensor_id = OLD.sensor_id)
  OR EXISTS (SELECT 1 FROM crossings WHERE primary_sensor_id = OLD.sensor_id) BEGIN
  SELECT RAISE(ABORT, 'sensors: a passage or a crossing (primary_sensor_id) still names this sensor');
END;
CREATE TRIGGER IF NOT EXISTS sensor_crossing_fixed BEFORE UPDATE OF sensor_id, crossing_id ON sensors
WHEN (OLD.sensor_id IS NOT NEW.sensor_id OR OLD.crossing_id IS NOT NEW.crossing_id)
 AND (EXISTS (SELECT 1 FROM passages WHERE sensor_id = OLD.sensor_id)
   OR EXISTS (SELECT 1 FROM crossings WHERE primary_sensor_id = OLD.sensor_id)) BEGIN
  SELECT RAISE(ABORT, 'sensors: sensor_id and crossing_id cannot change while a passage or a crossing names the sensor');
END;

-- passages again, with sensor_id and UNIQUE (sensor_id, t_start) (SQLite's procedure for a
-- changed constraint; the index and the triggers of migration 12 go with the old table and are
-- made again).
CREATE TABLE passages_v14 (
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
  sensor_id       TEXT REFERENCES sensors (sensor_id),  -- omitted: the crossing's primary sensor
  CHECK ((accel IS NULL) = (recording_state = 'dropped')),
  UNIQUE (sensor_id, t_start)
);
INSERT INTO passages_v14 (passage_id, crossing_id, t_start, fs, train_type, accel, source, known_speed, known_t0,
                          known_t1, recording_state, sensor_id)
SELECT p.passage_id, p.crossing_id, p.t_start, p.fs, p.train_type, p.accel, p.source, p.known_speed, p.known_t0,
       p.known_t1, p.recording_state, c.primary_sensor_id
  FROM passages AS p LEFT JOIN crossings AS c USING (crossing_id);
DROP TABLE passages;
ALTER TABLE passages_v14 RENAME TO passages;
CREATE INDEX IF NOT EXISTS passages_by_crossing_time ON passages (crossing_id, t_start);

-- The sensor a passage names is one of its crossing's; omitted, it is the crossing's primary
-- sensor, filled in after the insert (a default cannot be a query). A passage without one that
-- duplicates a stored (primary sensor, t_start) fails as the UNIQUE constraint would, or under
-- INSERT OR IGNORE is not kept (the trigger's UPDATE is ignored, and its row removed).
CREATE TRIGGER IF NOT EXISTS passage_sensor_known BEFORE INSERT ON passages
WHEN CASE WHEN NEW.sensor_id IS NULL
          THEN (SELECT primary_sensor_id FROM crossings WHERE crossing_id = NEW.crossing_id) IS NULL
          ELSE NOT EXISTS (SELECT 1 FROM sensors WHERE sensor_id = NEW.sensor_id AND crossing_id = NEW.crossing_id) END
BEGIN
  SELECT RAISE(ABORT, 'passages.sensor_id must name a sensor of the passage''s crossing (sensors), or be omitted for the crossing''s primary sensor');
END;
CREATE TRIGGER IF NOT EXISTS passage_sensor_known_update BEFORE UPDATE OF sensor_id, crossing_id ON passages
WHEN NOT EXISTS (SELECT 1 FROM sensors WHERE sensor_id = NEW.sensor_id AND crossing_id = NEW.crossing_id) BEGIN
  SELECT RAISE(ABORT, 'passages.sensor_id must name a sensor of the passage''s crossing (sensors)');
END;
CREATE TRIGGER IF NOT EXISTS passage_primary_sensor AFTER INSERT ON passages
WHEN NEW.sensor_id IS NULL BEGIN
  UPDATE passages SET sensor_id = (SELECT primary_sensor_id FROM crossings WHERE crossing_id = NEW.crossing_id)
   WHERE passage_id = NEW.passage_id;
  DELETE FROM passages WHERE passage_id = NEW.passage_id AND sensor_id IS NULL;
END;

-- Migration 12's triggers, with the rollups of a sensor's day (every train type).
CREATE TRIGGER IF NOT EXISTS passage_deleted AFTER DELETE ON passages BEGIN
  DELETE FROM passage_metrics WHERE passage_id = OLD.passage_id;
  DELETE FROM crossing_daily
   WHERE crossing_id = OLD.crossing_id AND sensor_id = OLD.sensor_id
     AND day = CAST(OLD.t_start / 86400 AS INTEGER) * 86400;
END;
CREATE TRIGGER IF NOT EXISTS passage_moved AFTER UPDATE OF crossing_id, sensor_id, t_start ON passages
WHEN OLD.crossing_id IS NOT NEW.crossing_id OR OLD.sensor_id IS NOT NEW.sensor_id OR OLD.t_start IS NOT NEW.t_start
BEGIN
  DELETE FROM crossing_daily
   WHERE (crossing_id = OLD.crossing_id AND sensor_id = OLD.sensor_id
          AND day = CAST(OLD.t_start / 86400 AS INTEGER) * 86400)
      OR (crossing_id = NEW.crossing_id AND sensor_id = NEW.sensor_id
          AND day = CAST(NEW.t_start / 86400 AS INTEGER) * 86400);
END;
CREATE TRIGGER IF NOT EXISTS passage_inputs_changed
AFTER UPDATE OF accel, fs, known_speed, known_t0, known_t1 ON passages
WHEN (NEW.accel IS NOT NULL AND OLD.accel IS NOT NEW.accel) OR OLD.fs IS NOT NEW.fs
  OR OLD.known_speed IS NOT NEW.known_speed OR OLD.known_t0 IS NOT NEW.known_t0 OR OLD.known_t1 IS NOT NEW.known_t1 BEGIN
  DELETE FROM passage_metrics WHERE passage_id = NEW.passage_id;
END;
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

-- The speed a train type is compared near at a crossing, where it is not the default: 'X2' the
-- crossing's line_speed, another type min(line_speed, train_types.reference_speed); a type
-- without either has no comparable passages.
CREATE TABLE IF NOT EXISTS crossing_reference_speeds (
  crossing_id TEXT NOT NULL REFERENCES crossings (crossing_id),
  train_type  TEXT NOT NULL,                  -- a passage_metrics.train_type value
  speed       REAL NOT NULL CHECK (speed > 0),  -- m/s
  PRIMARY KEY (crossing_id, train_type)
);
-- Another reference speed makes other passages comparable: the crossing's rollups go, and the
-- next cm_refresh() makes them again.
CREATE TRIGGER IF NOT EXISTS reference_speed_added AFTER INSERT ON crossing_reference_speeds BEGIN
  DELETE FROM crossing_daily WHERE crossing_id = NEW.crossing_id;
END;
CREATE TRIGGER IF NOT EXISTS reference_speed_changed AFTER UPDATE ON crossing_reference_speeds BEGIN
  DELETE FROM crossing_daily WHERE crossing_id IN (OLD.crossing_id, NEW.crossing_id);
END;
CREATE TRIGGER IF NOT EXISTS reference_speed_removed AFTER DELETE ON crossing_reference_speeds BEGIN
  DELETE FROM crossing_daily WHERE crossing_id = OLD.crossing_id;
END;

-- crossing_daily again, one row per crossing, sensor, train type and UTC day with passages of
-- that type on that sensor: passages and saturated count that type's, the statistics are over
-- its comparable passages. A day rolled up before this migration keeps its one row, as the
-- primary sensor's 'X2' row (every passage of the day counted in it), until it is rolled up again.
CREATE TABLE crossing_daily_v14 (
  crossing_id  TEXT NOT NULL REFERENCES crossings (crossing_id),
  sensor_id    TEXT NOT NULL REFERENCES sensors (sensor_id),
  day          INTEGER NOT NULL,          -- Unix s of the UTC midnight
  train_type   TEXT NOT NULL,             -- passage_metrics.train_type ('unknown' for none yet)
  passages     INTEGER NOT NULL,          -- passages of the type on the day
  saturated    INTEGER NOT NULL,
  comparable   INTEGER NOT NULL,          -- passages the statistics are over
  speed_mean   REAL,                      -- m/s, over the comparable passages
  c_u_mean REAL, c_u_median REAL, c_u_p95 REAL,   -- m
  c_v_mean REAL, c_v_median REAL, c_v_p95 REAL,   -- m/s
  c_a_mean REAL, c_a_median REAL, c_a_p95 REAL,   -- m/s²
  peak_u_mean REAL,                                -- m
  PRIMARY KEY (crossing_id, sensor_id, day, train_type)
);
INSERT INTO crossing_daily_v14 (crossing_id, sensor_id, day, train_type, passages, saturated, comparable, speed_mean,
                                c_u_mean, c_u_median, c_u_p95, c_v_mean, c_v_median, c_v_p95, c_a_mean, c_a_median,
                                c_a_p95, peak_u_mean)
SELECT d.crossing_id, c.primary_sensor_id, d.day, 'X2', d.passages, d.saturated, d.comparable, d.speed_mean,
       d.c_u_mean, d.c_u_median, d.c_u_p95, d.c_v_mean, d.c_v_median, d.c_v_p95, d.c_a_mean, d.c_a_median,
       d.c_a_p95, d.peak_u_mean
  FROM crossing_daily AS d JOIN crossings AS c USING (crossing_id);
DROP TABLE crossing_daily;
ALTER TABLE crossing_daily_v14 RENAME TO crossing_daily;

-- An alert rule compares one train type (default the X2 of the paper's figures); a silence or
-- saturation rule may cover every train (train_type NULL). Rules are evaluated per sensor.
ALTER TABLE alert_rules ADD COLUMN train_type TEXT DEFAULT 'X2'
  CHECK (train_type IS NOT NULL OR kind IN ('silence', 'saturation'));
UPDATE alert_rules SET train_type = NULL WHERE kind IN ('silence', 'saturation');

-- An episode is one rule's on one sensor, and names the type it covers (NULL: every train).
ALTER TABLE alerts ADD COLUMN sensor_id TEXT REFERENCES sensors (sensor_id);
ALTER TABLE alerts ADD COLUMN train_type TEXT;
UPDATE alerts SET sensor_id = (SELECT primary_sensor_id FROM crossings AS c WHERE c.crossing_id = alerts.crossing_id),
                  train_type = (SELECT r.train_type FROM alert_rules AS r WHERE r.rule_id = alerts.rule_id);
DROP INDEX IF EXISTS alerts_one_open_episode;
CREATE UNIQUE INDEX IF NOT EXISTS alerts_one_open_episode ON alerts (rule_id, crossing_id, sensor_id) WHERE closed_at IS NULL;
