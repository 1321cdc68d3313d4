-- Migration 8: a passage deleted or changed leaves no stale metrics or rollups behind.
-- The refresh rolls up only the days of the passages it computes, and any day with metrics but
-- no rollup; a day whose passages change is neither, so its rollup would keep counting what was
-- deleted or moved. These triggers remove what the change made stale, and the next cm_refresh()
-- computes it again:
--  - a deleted passage: its metrics (also without PRAGMA foreign_keys, which is per connection)
--    and its day's rollup;
--  - a passage moved to another crossing or time: the rollups of the day it left and the day it
--    joined;
--  - a passage whose recording, rate or known speed or window changed: its metrics (its day's
--    rollup is rolled up again when the refresh computes it).
-- Days are UTC days, as the refresh's: CAST(t_start / 86400 AS INTEGER) * 86400.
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
WHEN OLD.accel IS NOT NEW.accel OR OLD.fs IS NOT NEW.fs OR OLD.known_speed IS NOT NEW.known_speed
  OR OLD.known_t0 IS NOT NEW.known_t0 OR OLD.known_t1 IS NOT NEW.known_t1 BEGIN
  DELETE FROM passage_metrics WHERE passage_id = NEW.passage_id;
END;
