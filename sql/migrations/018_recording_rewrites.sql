-- Migration 18: recordings rewritten with the same samples, and recordings moved to archives.
--
-- recording_rewrites: passages whose accel a railcm procedure (cm_compress re-encoding it,
-- cm_restore bringing it back from an archive) replaces, in the same transaction, by bytes it
-- has checked to give the same samples. The trigger below keeps such a passage's metrics and
-- removes the mark; any other new recording makes them stale, as before. Empty outside those
-- transactions.
CREATE TABLE IF NOT EXISTS recording_rewrites (passage_id INTEGER PRIMARY KEY);

DROP TRIGGER IF EXISTS passage_inputs_changed;
CREATE TRIGGER passage_inputs_changed
AFTER UPDATE OF accel, fs, known_speed, known_t0, known_t1 ON passages
WHEN (NEW.accel IS NOT NULL AND OLD.accel IS NOT NEW.accel) OR OLD.fs IS NOT NEW.fs
  OR OLD.known_speed IS NOT NEW.known_speed OR OLD.known_t0 IS NOT NEW.known_t0 OR OLD.known_t1 IS NOT NEW.known_t1 BEGIN
  DELETE FROM passage_metrics WHERE passage_id = NEW.passage_id
     AND (OLD.fs IS NOT NEW.fs OR OLD.known_speed IS NOT NEW.known_speed OR OLD.known_t0 IS NOT NEW.known_t0
          OR OLD.known_t1 IS NOT NEW.known_t1
          OR NOT EXISTS (SELECT 1 FROM recording_rewrites AS w WHERE w.passage_id = NEW.passage_id));
  DELETE FROM recording_rewrites WHERE passage_id = NEW.passage_id;
END;

-- Recordings that cm_archive() moved into an archive database: the passage's accel is NULL and
-- its recording_state 'dropped', as after a retention run, and this row says which archive holds
-- the recording (the archive's archive_info.archive_id) and what it was: its size and checksum
-- (FNV-1a, 64 bits, of the stored bytes), which cm_restore() checks before bringing it back.
CREATE TABLE IF NOT EXISTS archived_recordings (
  passage_id INTEGER PRIMARY KEY REFERENCES passages (passage_id) ON DELETE CASCADE,
  archive_id TEXT NOT NULL,
  bytes      INTEGER NOT NULL CHECK (bytes > 0),
  checksum   INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS archived_recordings_by_archive ON archived_recordings (archive_id);
-- A deleted passage's archive entry goes with it (also without PRAGMA foreign_keys).
CREATE TRIGGER IF NOT EXISTS passage_deleted_archived AFTER DELETE ON passages BEGIN
  DELETE FROM archived_recordings WHERE passage_id = OLD.passage_id;
END;
