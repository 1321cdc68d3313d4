"""Retention (cm_retention, migration 12): a recording dropped by a policy leaves its passage's
row, metrics, rollups and alert evidence as they were: every view and alert episode is the same
after a retention run; the recordings the policy keeps (younger than keep_days, inside an alert
episode, the 20 closest to line speed per crossing and month, around an intervention) are still
there; a dry run changes nothing; a rerun drops nothing more; SIGKILL during the run leaves an
intact database that a rerun finishes to the same state; the freed pages go back to the file
system; a refresh by a newer method skips the passages whose recording is gone and says so.
Metrics are written directly (method version current), as in test_alerts, so that only
retention is under test."""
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
                    accel = noise.normal(0, 1, SAMPLES).astype("<f4").tobytes()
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
        done = shell(db, "SELECT cm_retention('%s')" % json.dumps(options))
        self.assertEqual(done.returncode, 0, done.stderr)
        return json.loads(done.stdout)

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
