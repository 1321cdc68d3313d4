"""Retention, compression and archives (cm_retention, migration 12; cm_compress, cm_archive,
cm_restore, migration 18): a recording dropped by a policy, re-encoded or moved to an archive
leaves its passage's row, metrics, rollups and alert evidence as they were: every view and alert
episode is the same after a retention run, after the compression (and a retention run on the
compressed recordings) and after archiving and restoring; the recordings the policy keeps
(younger than keep_days, inside an alert episode, the 20 closest to line speed per crossing and
month, around an intervention) are still there, and every recording decodes to its samples bit
for bit; a dry run changes nothing; a rerun does nothing more; SIGKILL during retention,
compression or archiving leaves intact files, nothing half-done, and a rerun finishes the job;
the freed pages go back to the file system; a refresh by a newer method skips the passages whose
recording is gone and says so. Metrics are written directly (method version current), as in
test_alerts, so that only the storage of recordings is under test."""
import json
import os
import random
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, kill_at_seeded_moments

DAY = 86400.0
T0 = 1767225600.0  # 2026-01-01T00:00:00Z
DAYS = 70
PER_DAY = 8
SAMPLES = 2000  # 8 KB recordings: enough for freed pages to show
STEP = 2 * 16 * 9.80665 / 2 ** 16


def method_version():
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        return int(f.read().split("kMethodVersion = ")[1].split(";")[0])


def shell(db, *commands, timeout=300):
    return subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3]] + list(commands), capture_output=True,
                          text=True, timeout=timeout)


def views(db):
    conn = sqlite3.connect(db)
    out = {}
    for (name,) in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view' ORDER BY name").fetchall():
        out[name] = sorted(conn.execute('SELECT * FROM "%s"' % name).fetchall(), key=repr)
    out["alerts"] = conn.execute("SELECT * FROM alerts ORDER BY alert_id").fetchall()
    out["crossing_daily"] = conn.execute("SELECT * FROM crossing_daily ORDER BY crossing_id, day").fetchall()
    out["passage_metrics"] = conn.execute("SELECT * FROM passage_metrics ORDER BY passage_id").fetchall()
    conn.close()
    return out


def recordings(db):
    """Every passage's samples as float32 bytes (NULL when it has none), whatever their coding."""
    conn = sqlite3.connect(db)
    conn.enable_load_extension(True)
    conn.load_extension(EXT)
    out = conn.execute("SELECT passage_id, ts_slice(accel, 1, 0, 1e9) FROM passages ORDER BY passage_id").fetchall()
    conn.close()
    return out


def stored_bytes(db):
    conn = sqlite3.connect(db)
    out = conn.execute("SELECT sum(length(accel)) FROM passages").fetchone()[0]
    conn.close()
    return out


def stored(db):
    conn = sqlite3.connect(db)
    out = conn.execute("SELECT passage_id, recording_state, accel IS NULL FROM passages ORDER BY passage_id").fetchall()
    conn.close()
    return out


class RetentionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-retention-")
        cls.db = os.path.join(cls.tmp, "retention.db")
        done = shell(cls.db, ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                     ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql"))
        assert done.returncode == 0, done.stderr
        conn = sqlite3.connect(cls.db)
        version = method_version()
        rng = random.Random(25)
        noise = np.random.default_rng(25)
        conn.executemany("INSERT INTO crossings (crossing_id, design, line_speed) VALUES (?, 'UIC60', 44.4)",
                         [("HEALTHY",), ("DEGRADING",)])
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('DEGRADING', ?, 'grinding')",
                     (T0 + 45 * DAY,))
        pid = 0
        for day in range(DAYS):
            for k in range(PER_DAY):
                for crossing in ("HEALTHY", "DEGRADING"):
                    pid += 1
                    t = T0 + day * DAY + k * 10800 + rng.uniform(0, 3000)
                    c_v = 5e-3 * (1 + rng.gauss(0, 0.08))
                    if crossing == "DEGRADING" and 15 <= day < 45:
                        c_v *= 1 + 1.4 * (day - 15) / 30
                    # A 16-bit logger's steps over +-16 g, as loggers (and the synthesizer) store them.
                    accel = (np.round(noise.normal(0, 1, SAMPLES) / STEP) * STEP).astype("<f4").tobytes()
                    conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, fs, accel) "
                                 "VALUES (?, ?, ?, 2000, ?)", (pid, crossing, t, accel))
                    conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, "
                                 "speed, c_u, c_v, c_a) VALUES (?, ?, 'X2', 0, ?, ?, ?, ?)",
                                 (pid, version, 44.4 * (1 + rng.uniform(-0.04, 0.04)), c_v / 500, c_v, c_v * 600))
        conn.commit()
        conn.close()
        done = shell(cls.db, "SELECT cm_refresh()")
        assert done.returncode == 0, done.stderr
        cls.passages = pid
        cls.before = views(cls.db)
        cls.now = T0 + DAYS * DAY
        assert any(a[2] == "DEGRADING" for a in cls.before["alerts"]), "the fixture raises an alert episode"

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def copy(self, name):
        db = os.path.join(self.tmp, name)
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(db + suffix):
                os.remove(db + suffix)
        conn = sqlite3.connect(self.db)
        conn.execute("VACUUM INTO ?", (db,))  # keeps auto_vacuum, not the journal mode
        conn.close()
        conn = sqlite3.connect(db)
        conn.execute("PRAGMA journal_mode = WAL")
        conn.close()
        return db

    def retention(self, db, **options):
        options.setdefault("now", self.now)
        return self.procedure(db, "SELECT cm_retention('%s')" % json.dumps(options))

    def procedure(self, db, *commands):
        done = shell(db, *commands)
        self.assertEqual(done.returncode, 0, done.stderr)
        return json.loads(done.stdout.strip().splitlines()[-1])

    def test_views_and_alerts_survive_and_the_policy_keeps_what_explains(self):
        db = self.copy("policy.db")
        conn = sqlite3.connect(db)
        conn.execute("INSERT INTO retention_policies (crossing_id, keep_days) VALUES (NULL, 10)")
        conn.commit()
        pages_before = conn.execute("PRAGMA page_count").fetchone()[0]
        conn.close()
        dry = self.retention(db, dry_run=True)
        self.assertEqual(stored(db), [(p, "stored", 0) for p in range(1, self.passages + 1)])
        summary = self.retention(db)
        self.assertEqual((summary["dropped"], summary["kept"]), (dry["dropped"], dry["kept"]))
        self.assertEqual(summary["dropped"] + summary["kept"], self.passages)
        self.assertGreater(summary["dropped"], self.passages // 3)
        self.assertEqual(summary["vacuum"], "incremental")
        self.assertEqual(views(db), self.before)
        conn = sqlite3.connect(db)
        # Every dropped 8 KB recording held at least one overflow page, given back to the file system.
        self.assertGreaterEqual(summary["freed_pages"], summary["dropped"])
        self.assertEqual(conn.execute("PRAGMA page_count").fetchone()[0], pages_before - summary["freed_pages"])
        kept = {pid for pid, state, gone in stored(db) if not gone}
        # What the policy keeps: the last 10 days, alert evidence, the 20 closest per month, around the grinding.
        young = {pid for (pid,) in conn.execute("SELECT passage_id FROM passages WHERE t_start >= ?",
                                                (self.now - 10 * DAY,))}
        evidence = {pid for (pid,) in conn.execute(
            "SELECT p.passage_id FROM passages AS p JOIN alerts AS a USING (crossing_id) "
            "WHERE p.t_start >= a.window_start AND p.t_start <= coalesce(a.closed_at, ?)", (self.now,))}
        around = {pid for (pid,) in conn.execute(
            "SELECT p.passage_id FROM passages AS p JOIN maintenance_log AS ml USING (crossing_id) "
            "WHERE abs(ml.t - p.t_start) <= 7 * 86400")}
        months = conn.execute("SELECT p.crossing_id, strftime('%Y-%m', p.t_start, 'unixepoch') AS month, "
                              "count(*) FROM passages AS p WHERE accel IS NOT NULL GROUP BY 1, 2").fetchall()
        self.assertTrue(young and evidence and around)
        self.assertLessEqual(young | evidence | around, kept)
        for crossing, month, n in months:
            self.assertGreaterEqual(n, 20, (crossing, month))
        # Kept recordings are readable as they were.
        original = sqlite3.connect(self.db)
        for pid in sorted(kept)[:: max(1, len(kept) // 20)]:
            self.assertEqual(conn.execute("SELECT accel FROM passages WHERE passage_id = ?", (pid,)).fetchone(),
                             original.execute("SELECT accel FROM passages WHERE passage_id = ?", (pid,)).fetchone())
        original.close()
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        conn.close()
        again = self.retention(db)
        self.assertEqual(again["dropped"], 0)
        print("\n  retention keep_days 10: %d dropped, %d kept, %d pages freed; views and alerts unchanged"
              % (summary["dropped"], summary["kept"], summary["freed_pages"]))

    def test_one_off_keep_days_and_options(self):
        db = self.copy("one-off.db")
        summary = self.retention(db, keep_days=30)
        self.assertGreater(summary["dropped"], 0)
        self.assertEqual(views(db), self.before)
        self.assertEqual(self.retention(db, keep_days=30)["dropped"], 0)
        # Without a policy or keep_days, nothing is dropped.
        self.assertEqual(self.retention(self.copy("none.db"))["dropped"], 0)
        for options, message in (('{"keep_days": -1}', "keep_days"), ('{"dry": true}', "unknown key"),
                                 ('{"now": 1e13}', "now"), ("[1]", "options_json")):
            done = shell(db, "SELECT cm_retention('%s')" % options)
            self.assertNotEqual(done.returncode, 0)
            self.assertIn("cm_retention: argument 1 (options_json)", done.stderr)
            self.assertIn(message, done.stderr)

    def test_a_newer_method_skips_dropped_recordings_and_says_so(self):
        db = self.copy("newer.db")
        dropped = self.retention(db, keep_days=30)["dropped"]
        conn = sqlite3.connect(db)
        conn.execute("UPDATE passage_metrics SET method_version = method_version - 1 "
                     "WHERE passage_id IN (SELECT passage_id FROM passages WHERE accel IS NULL)")
        conn.commit()
        conn.close()
        done = shell(db, "SELECT cm_refresh()")
        self.assertEqual(done.returncode, 0, done.stderr)
        summary = json.loads(done.stdout)
        self.assertEqual((summary["done"], summary["skipped_without_recording"]), (0, dropped))
        self.assertEqual(views(db)["crossing_daily"], self.before["crossing_daily"])

    def test_killed_retention_leaves_an_intact_database_that_a_rerun_finishes(self):
        reference = self.copy("uninterrupted.db")
        self.retention(reference, keep_days=5, batch_size=1)
        db = self.copy("killed.db")
        options = json.dumps({"keep_days": 5, "batch_size": 1, "now": self.now})
        start = lambda: subprocess.Popen(["sqlite3", db, ".load " + EXT[:-3], "SELECT cm_retention('%s')" % options],
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        kills, inside = kill_at_seeded_moments(start, db + "-shm", 1225, 8, lambda: 0.15)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        conn.close()
        self.retention(db, keep_days=5, batch_size=1)
        self.assertEqual(stored(db), stored(reference))
        self.assertEqual(views(db), self.before)
        self.assertGreater(kills, 2)
        print("\n  retention SIGKILLs: %d, %d inside a write transaction; rerun equal" % (kills, inside))

    def test_compression_keeps_every_view_alert_and_sample(self):
        db = self.copy("compress.db")
        samples = recordings(self.db)
        raw_bytes = stored_bytes(db)
        dry = self.procedure(db, "SELECT cm_compress('{\"dry_run\": true}')")
        self.assertEqual(stored_bytes(db), raw_bytes)
        summary = self.procedure(db, "SELECT cm_compress('{\"batch_size\": 64}')")
        self.assertEqual((summary["compressed"], summary["already_coded"]), (self.passages, 0))
        self.assertEqual((dry["compressed"], dry["bytes_after"]), (summary["compressed"], summary["bytes_after"]))
        self.assertEqual(stored_bytes(db), summary["bytes_after"])
        self.assertEqual(recordings(db), samples)
        self.assertEqual(views(db), self.before)
        self.assertGreater(summary["freed_pages"], 0)
        ratio = raw_bytes / stored_bytes(db)
        self.assertGreaterEqual(ratio, 2.0)
        again = self.procedure(db, "SELECT cm_compress()")
        self.assertEqual((again["compressed"], again["already_coded"]), (0, self.passages))
        # A retention run on the coded recordings: the views stay, the kept recordings read as before.
        dropped = self.retention(db, keep_days=30)["dropped"]
        self.assertGreater(dropped, 0)
        self.assertEqual(views(db), self.before)
        kept = [row for row in recordings(db) if row[1] is not None]
        self.assertEqual(len(kept), self.passages - dropped)
        self.assertLessEqual(set(kept), set(samples))
        # A new recording (other samples) still makes the passage's metrics stale.
        conn = sqlite3.connect(db)
        pid = kept[-1][0]
        conn.execute("UPDATE passages SET accel = ? WHERE passage_id = ?", (bytes(8000), pid))
        conn.commit()
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics WHERE passage_id = ?", (pid,)).fetchone(),
                         (0,))
        self.assertEqual(conn.execute("SELECT count(*) FROM recording_rewrites").fetchone(), (0,))
        conn.close()
        print("\n  cm_compress: %d recordings %.2f x smaller; views, alerts and samples unchanged, also after "
              "retention" % (summary["compressed"], ratio))

    def test_compression_leaves_unreadable_recordings_as_they_are(self):
        db = self.copy("compress-unreadable.db")
        conn = sqlite3.connect(db)
        odd, nan = bytes(5), np.array([1.0, np.nan, 2.0] * 100, "<f4").tobytes()
        conn.execute("UPDATE passages SET accel = ? WHERE passage_id = 1", (odd,))
        conn.execute("UPDATE passages SET accel = ? WHERE passage_id = 2", (nan,))
        conn.commit()
        conn.close()
        summary = self.procedure(db, "SELECT cm_compress()")
        self.assertEqual((summary["compressed"], summary["unreadable"]), (self.passages - 2, 2))
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("SELECT accel FROM passages WHERE passage_id IN (1, 2) ORDER BY passage_id")
                         .fetchall(), [(odd,), (nan,)])
        conn.close()

    def test_killed_compression_leaves_an_intact_database_that_a_rerun_finishes(self):
        db = self.copy("compress-killed.db")
        samples = recordings(self.db)
        start = lambda: subprocess.Popen(["sqlite3", db, ".load " + EXT[:-3],
                                          "SELECT cm_compress('{\"batch_size\": 5}')"],
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        kills, inside = kill_at_seeded_moments(start, db + "-shm", 2512, 8, lambda: 0.3)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        coded = conn.execute("SELECT count(*) FROM passages WHERE substr(accel, 1, 4) = x'4352C07F'").fetchone()[0]
        self.assertEqual(conn.execute("SELECT count(*) FROM recording_rewrites").fetchone(), (0,))
        conn.close()
        # Nothing half-done: every recording is its samples (raw or coded), every metric is there.
        self.assertEqual(recordings(db), samples)
        self.assertEqual(views(db), self.before)
        summary = self.procedure(db, "SELECT cm_compress()")
        self.assertEqual((summary["compressed"], summary["already_coded"]), (self.passages - coded, coded))
        self.assertEqual(recordings(db), samples)
        self.assertEqual(views(db), self.before)
        self.assertGreater(kills, 2)
        print("\n  cm_compress SIGKILLs: %d, %d inside a write transaction, %d coded before the rerun; rerun equal"
              % (kills, inside, coded))

    def archive_call(self, db, archive, function, **options):
        options.setdefault("archive", "archive")
        return self.procedure(db, "ATTACH '%s' AS archive" % archive, "SELECT %s('%s')" % (function, json.dumps(options)))

    def archived_state(self, db, archive, cut):
        """Per passage before cut: (passage_id, where its recording is, its samples), checked to be
        in exactly one consistent place: stored in the main file, or dropped there with an
        archived_recordings row and the same bytes in the archive."""
        conn = sqlite3.connect(db)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        conn.execute("ATTACH ? AS archive", (archive,))
        has_archive = conn.execute("SELECT count(*) FROM archive.sqlite_schema WHERE name = 'recordings'").fetchone()[0]
        rows = conn.execute(
            "SELECT p.passage_id, p.recording_state, ts_slice(p.accel, 1, 0, 1e9), a.bytes, %s "
            "FROM passages AS p LEFT JOIN archived_recordings AS a USING (passage_id) %s WHERE p.t_start < ? "
            "ORDER BY p.passage_id" % (("ts_slice(r.accel, 1, 0, 1e9), length(r.accel)", "LEFT JOIN archive.recordings "
                                        "AS r USING (passage_id)") if has_archive else ("NULL, NULL", "")),
            (cut,)).fetchall()
        self.assertEqual(conn.execute("PRAGMA archive.integrity_check").fetchone()[0], "ok")
        conn.close()
        out = []
        for pid, state, main, size, copy, copy_bytes in rows:
            if state == "stored":
                self.assertIsNone(size, pid)
                out.append((pid, "main", main))
            else:
                self.assertEqual((state, size), ("dropped", copy_bytes), pid)
                out.append((pid, "archive", copy))
        return out

    def test_archive_moves_a_period_and_restore_brings_it_back(self):
        db = self.copy("archived.db")
        archive = os.path.join(self.tmp, "archive-moved.db")
        cut = T0 + 30 * DAY
        samples = dict(recordings(self.db))
        summary = self.archive_call(db, archive, "cm_archive", to=cut)
        state = self.archived_state(db, archive, cut)
        self.assertEqual(summary["archived"], len(state))
        self.assertEqual({where for _, where, _ in state}, {"archive"})
        self.assertEqual([(pid, copy) for pid, _, copy in state], [(pid, samples[pid]) for pid, _, _ in state])
        self.assertEqual(views(db), self.before)
        # Every moved 8 KB recording held at least one overflow page, given back to the file system,
        # less the pages the archive's bookkeeping in the main file now takes.
        conn = sqlite3.connect(db)
        bookkeeping = conn.execute("SELECT count(*) FROM dbstat WHERE name LIKE 'archived_recordings%'").fetchone()[0]
        conn.close()
        self.assertGreaterEqual(summary["freed_pages"], summary["archived"] - bookkeeping)
        self.assertEqual(self.archive_call(db, archive, "cm_archive", to=cut)["archived"], 0)
        # Reading the archive: ATTACH it beside the main file, whose passages keep their metrics.
        conn = sqlite3.connect(db)
        conn.execute("ATTACH ? AS archive", (archive,))
        joined = conn.execute("SELECT count(*), count(m.c_v) FROM passages AS p JOIN archive.recordings AS r "
                              "USING (passage_id) JOIN passage_metrics AS m USING (passage_id)").fetchone()
        conn.close()
        self.assertEqual(joined, (len(state), len(state)))
        # An archive copy changed since: cm_restore leaves that passage archived, brings back the rest.
        tampered = state[0][0]
        conn = sqlite3.connect(archive)
        conn.execute("UPDATE recordings SET accel = zeroblob(length(accel)) WHERE passage_id = ?", (tampered,))
        conn.commit()
        conn.close()
        restored = self.archive_call(db, archive, "cm_restore")
        self.assertEqual((restored["restored"], restored["mismatched"], restored["missing"]), (len(state) - 1, 1, 0))
        after = self.archived_state(db, archive, cut)
        self.assertEqual([(pid, where) for pid, where, _ in after],
                         [(pid, "archive" if pid == tampered else "main") for pid, _, _ in state])
        self.assertEqual([(pid, main) for pid, where, main in after if where == "main"],
                         [(pid, samples[pid]) for pid, _, _ in state if pid != tampered])
        self.assertEqual(views(db), self.before)
        print("\n  cm_archive: %d recordings moved, %d pages freed, restored %d (1 mismatched copy kept archived)"
              % (summary["archived"], summary["freed_pages"], restored["restored"]))

    def test_killed_archiving_leaves_both_files_whole_and_a_rerun_finishes(self):
        db = self.copy("archive-killed.db")
        archive = os.path.join(self.tmp, "archive-killed-archive.db")
        cut = T0 + 20 * DAY
        samples = dict(recordings(self.db))
        options = json.dumps({"archive": "archive", "to": cut, "batch_size": 4})
        start = lambda: subprocess.Popen(["sqlite3", db, ".load " + EXT[:-3], "ATTACH '%s' AS archive" % archive,
                                          "SELECT cm_archive('%s')" % options],
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        kills, inside = kill_at_seeded_moments(start, db + "-shm", 2025, 8, lambda: 0.3)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        conn.close()
        state = self.archived_state(db, archive, cut)  # each recording whole in one place
        self.assertEqual([(pid, x) for pid, _, x in state], [(pid, samples[pid]) for pid, _, _ in state])
        moved = sum(where == "archive" for _, where, _ in state)
        self.assertEqual(views(db), self.before)
        self.archive_call(db, archive, "cm_archive", to=cut)
        state = self.archived_state(db, archive, cut)
        self.assertEqual({where for _, where, _ in state}, {"archive"})
        self.assertEqual([(pid, x) for pid, _, x in state], [(pid, samples[pid]) for pid, _, _ in state])
        self.assertEqual(views(db), self.before)
        self.assertGreater(kills, 2)
        print("\n  cm_archive SIGKILLs: %d, %d inside a write transaction, %d of %d moved before the rerun"
              % (kills, inside, moved, len(state)))

    def test_refused_from_views_and_triggers(self):
        db = self.copy("direct.db")
        conn = sqlite3.connect(db)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        conn.execute("CREATE VIEW sneaky AS SELECT cm_retention('{\"keep_days\": 0}')")
        with self.assertRaises(sqlite3.OperationalError) as e:
            conn.execute("SELECT * FROM sneaky").fetchall()
        self.assertIn("unsafe use of cm_retention()", str(e.exception))
        conn.execute("BEGIN")
        with self.assertRaises(sqlite3.OperationalError) as e:
            conn.execute("SELECT cm_retention()").fetchall()
        self.assertIn("open transaction", str(e.exception))
        conn.close()


if __name__ == "__main__":
    unittest.main()
