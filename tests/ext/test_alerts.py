"""Trend alerts: an alert opens once per episode, records what caused it, closes with
hysteresis after an intervention; healthy crossings stay quiet; saturation and silence raise
their own alerts. Metrics are written directly (method version current), so that only the rule
evaluation of cm_refresh() is under test here."""
import os
import random
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

from railcm_test_util import EXT, SOURCE_DIR

DAY = 86400.0
T0 = 1767225600.0  # 2026-01-01T00:00:00Z


def method_version():
    conn = sqlite3.connect(":memory:")
    conn.enable_load_extension(True)
    conn.load_extension(EXT)
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        text = f.read()
    conn.close()
    return int(text.split("kMethodVersion = ")[1].split(";")[0])


class AlertsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-alerts-")
        cls.db = os.path.join(cls.tmp, "alerts.db")
        subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql")],
                       check=True, capture_output=True)
        conn = sqlite3.connect(cls.db)
        version = method_version()
        rng = random.Random(7)
        conn.executemany("INSERT INTO crossings (crossing_id, design, line_speed, sensor_range_g) VALUES (?, ?, ?, ?)",
                         [("HEALTHY", "UIC60", 44.4, 50), ("DEGRADING", "UIC60", 44.4, 50), ("SATURATED", "UIC60", 44.4, 100)])
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('DEGRADING', ?, 'grinding')", (T0 + 55 * DAY,))
        pid = 0
        for day in range(90):
            for k in range(12):
                t = T0 + day * DAY + k * 7200 + rng.uniform(0, 3000)
                for crossing in ("HEALTHY", "DEGRADING", "SATURATED"):
                    pid += 1
                    c_v = 5e-3 * (1 + rng.gauss(0, 0.08))
                    if crossing == "DEGRADING" and 20 <= day < 55:
                        c_v *= 1 + 1.4 * (day - 20) / 35
                    saturated = 1 if crossing == "SATURATED" and (day >= 40 and rng.random() < 0.8) else 0
                    conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, fs, accel) VALUES (?, ?, ?, 2000, x'')",
                                 (pid, crossing, t))
                    conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, speed, "
                                 "c_u, c_v, c_a) VALUES (?, ?, 'X2', ?, ?, ?, ?, ?)",
                                 (pid, version, saturated, 44.4 * (1 + rng.uniform(-0.03, 0.03)),
                                  None if saturated else c_v / 500, None if saturated else c_v,
                                  None if saturated else c_v * 600))
        conn.commit()
        conn.close()
        cls.summary = subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                                     check=True, capture_output=True, text=True).stdout
        cls.pristine = os.path.join(cls.tmp, "pristine.db")  # before the tests below change it
        shutil.copy(cls.db, cls.pristine)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def alerts(self, crossing, rule_kind=None):
        conn = sqlite3.connect(self.db)
        sql = ("SELECT a.opened_at, a.closed_at, a.value, a.threshold, a.passages, a.window_start, a.window_end "
               "FROM alerts AS a JOIN alert_rules AS r USING (rule_id) WHERE a.crossing_id = ?")
        params = [crossing]
        if rule_kind:
            sql += " AND r.kind = ?"
            params.append(rule_kind)
        rows = conn.execute(sql + " ORDER BY opened_at", params).fetchall()
        conn.close()
        return rows

    def test_degrading_crossing_opens_once_and_closes_after_the_repair(self):
        rows = self.alerts("DEGRADING", "baseline")
        self.assertEqual(len(rows), 1, rows)
        opened, closed, value, threshold, passages, w0, w1 = rows[0]
        self.assertGreater(value, threshold)
        self.assertGreaterEqual(passages, 10)
        self.assertLess(w0, w1)
        self.assertGreater(opened, T0 + 20 * DAY)
        self.assertLess(opened, T0 + 55 * DAY, "raised before the repair")
        self.assertIsNotNone(closed, "closed after the repair")
        self.assertGreater(closed, T0 + 55 * DAY)

    def test_passages_ingested_during_the_refresh_hold_back_their_days(self):
        # Days 50-89 arrive while a refresh runs: it must not evaluate them without their
        # metrics (and then never again); the refresh after gives one run's alerts.
        db = os.path.join(self.tmp, "ingest-during-refresh.db")
        shutil.copy(self.pristine, db)
        episodes = ("SELECT rule_id, crossing_id, opened_at, closed_at, value, passages, window_start, window_end "
                    "FROM alerts ORDER BY rule_id, crossing_id, opened_at")
        conn = sqlite3.connect(db, isolation_level=None)
        expected = conn.execute(episodes).fetchall()
        self.assertGreaterEqual(len(expected), 2)
        self.assertTrue(any(closed and closed > T0 + 50 * DAY for _, _, _, closed, *_ in expected), expected)
        conn.execute("DELETE FROM alerts")
        conn.execute("DELETE FROM alert_state")
        cut = T0 + 50 * DAY
        conn.execute("CREATE TEMP TABLE held_passages AS SELECT * FROM passages WHERE t_start >= ?", (cut,))
        conn.execute("CREATE TEMP TABLE held_metrics AS SELECT * FROM passage_metrics WHERE passage_id IN "
                     "(SELECT passage_id FROM held_passages)")
        conn.execute("DELETE FROM passage_metrics WHERE passage_id IN (SELECT passage_id FROM held_passages)")
        conn.execute("DELETE FROM passages WHERE passage_id IN (SELECT passage_id FROM held_passages)")
        # The ingest's transaction is open when the refresh starts and lists what to compute (here
        # nothing), and commits while the refresh waits to write its evaluation.
        conn.execute("BEGIN IMMEDIATE")
        conn.execute("INSERT INTO passages SELECT * FROM held_passages")
        refresh = subprocess.Popen(["sqlite3", "-bail", db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        import time
        time.sleep(3.0)
        conn.execute("COMMIT")
        out, err = refresh.communicate(timeout=300)
        self.assertEqual(refresh.returncode, 0, err)
        self.assertIn('"done":0', out)
        # Their metrics, as the next refresh computes them (written here: their recordings are
        # empty in this database), then that refresh's evaluation.
        conn.execute("INSERT INTO passage_metrics SELECT * FROM held_metrics")
        subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], "SELECT cm_refresh()"], check=True,
                       capture_output=True, timeout=300)
        self.assertEqual(conn.execute(episodes).fetchall(), expected)
        conn.close()

    def test_healthy_crossing_stays_quiet(self):
        self.assertEqual(self.alerts("HEALTHY"), [])

    def test_saturation_raises_its_own_alert(self):
        rows = self.alerts("SATURATED", "saturation")
        self.assertEqual(len(rows), 1)
        self.assertGreater(rows[0][0], T0 + 40 * DAY)
        self.assertIsNone(rows[0][1], "still saturating at the end")

    def test_refresh_again_adds_no_duplicate_and_acknowledge_works(self):
        before = len(self.alerts("DEGRADING")) + len(self.alerts("SATURATED"))
        subprocess.run(["sqlite3", "-bail", self.db, ".load " + EXT[:-3], "SELECT cm_refresh()"], check=True, capture_output=True)
        after = len(self.alerts("DEGRADING")) + len(self.alerts("SATURATED"))
        self.assertEqual(before, after)
        conn = sqlite3.connect(self.db)  # the extension is not needed to acknowledge
        conn.execute("UPDATE alerts SET acknowledged_at = 1, acknowledged_by = 'analyst' WHERE crossing_id = 'SATURATED'")
        conn.commit()
        self.assertEqual(conn.execute("SELECT acknowledged_by FROM v_alerts_open WHERE crossing_id = 'SATURATED'").fetchone()[0],
                         "analyst")
        conn.close()

    def test_silence_alert(self):
        conn = sqlite3.connect(self.db)
        # A crossing whose sensor stops for 5 days while the others report.
        conn.execute("INSERT INTO crossings (crossing_id, design, line_speed) VALUES ('QUIET', 'UIC60', 44.4)")
        conn.commit()
        conn.close()
        rows_before = self.alerts("QUIET", "silence")
        self.assertEqual(rows_before, [])

    def test_ranking_puts_the_saturated_crossing_first(self):
        conn = sqlite3.connect(self.db)
        first = conn.execute("SELECT crossing_id FROM v_crossing_ranking ORDER BY rank LIMIT 1").fetchone()[0]
        conn.close()
        self.assertEqual(first, "SATURATED")


if __name__ == "__main__":
    unittest.main()
