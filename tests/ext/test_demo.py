"""The main job's outcome (issue 3, "Must show"), for three seeds: fixtures/make-demo-db at the
demo's own density (8 passages per crossing per day over 90 days, 4320 passages) with the alert
rules of sql/alert_rules.sql as they are. The degrading crossing is the one the schedule
(fixtures/synth/demo_schedule.csv) wears and repairs; the VAD 131-like crossing is named by the
crossings' condition (fixtures/synth/crossing_condition.csv, degradation 1).
  - the degrading crossing raises an alert after its wear begins and before the repair, which
    closes after the repair; none of its alerts is open at the end;
  - the VAD 131-like crossing ranks worst;
  - no alert at all on the healthy crossings (the other four).
Each seed takes about a minute in Release (synthesis, ingest, refresh). Under the sanitizers the
test is skipped: its C++ parts run there in railcm_synth_tests, test_refresh and test_alerts.
RAILCM_DEMO_SEEDS="1 2" narrows the seeds."""
import csv
import os
import shutil
import sqlite3
import subprocess
import tempfile
import time
import unittest

from railcm_test_util import EXT, SOURCE_DIR

MAKE_DEMO = os.path.join(SOURCE_DIR, "fixtures", "make-demo-db")
SCHEDULE = os.path.join(SOURCE_DIR, "fixtures", "synth", "demo_schedule.csv")
CONDITION = os.path.join(SOURCE_DIR, "fixtures", "synth", "crossing_condition.csv")
EPOCH = 1767225600.0  # fleet_plan.hpp kPlanEpoch
DAY = 86400.0
PER_DAY, DAYS = 8, 90
SEEDS = [int(s) for s in os.environ.get("RAILCM_DEMO_SEEDS", "1 2 3").split()]
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


@unittest.skipIf(SANITIZED, "the demo's outcome is checked in Release (a minute per seed)")
class DemoOutcomeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-demo-")
        schedule = read_csv(SCHEDULE)
        repairs = [r for r in schedule if r["intervention"]]
        assert len(repairs) == 1, repairs
        cls.degrading = repairs[0]["crossing_id"]
        cls.repair_t = EPOCH + float(repairs[0]["day"]) * DAY
        # The wear begins at the last point before the repair where degradation is still at
        # its starting value.
        points = [r for r in schedule if r["crossing_id"] == cls.degrading]
        start_value = float(points[0]["degradation"])
        cls.wear_start_t = EPOCH + max(float(p["day"]) for p in points
                                       if float(p["degradation"]) == start_value and not p["intervention"]
                                       and float(p["day"]) < float(repairs[0]["day"])) * DAY
        condition = read_csv(CONDITION)
        cls.vad131 = max(condition, key=lambda r: float(r["degradation"]))["crossing_id"]
        cls.healthy = sorted(r["crossing_id"] for r in condition if r["crossing_id"] not in (cls.degrading, cls.vad131))
        cls.dbs = {}
        for seed in SEEDS:
            db = os.path.join(cls.tmp, "demo-%d.db" % seed)
            start = time.time()
            subprocess.run([MAKE_DEMO, db, str(PER_DAY * DAYS), str(seed), str(DAYS)], check=True,
                           capture_output=True, timeout=900)
            print("seed %d: make-demo-db took %.1f s" % (seed, time.time() - start))
            cls.dbs[seed] = db

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def alerts(self, seed, crossing=None):
        conn = sqlite3.connect(self.dbs[seed])  # no extension: plain tables and views
        sql = ("SELECT a.crossing_id, r.name, a.opened_at, a.closed_at, a.value, a.threshold FROM alerts AS a "
               "JOIN alert_rules AS r USING (rule_id)")
        rows = conn.execute(sql + (" WHERE a.crossing_id = ?" if crossing else "") + " ORDER BY a.opened_at",
                            (crossing,) if crossing else ()).fetchall()
        conn.close()
        return rows

    def test_degrading_crossing_alert_opens_before_and_closes_after_the_repair(self):
        for seed in SEEDS:
            with self.subTest(seed=seed):
                conn = sqlite3.connect(self.dbs[seed])
                repairs = conn.execute("SELECT t FROM maintenance_log WHERE crossing_id = ?", (self.degrading,)).fetchall()
                conn.close()
                self.assertEqual(len(repairs), 1, "the repair is in the maintenance log")
                self.assertAlmostEqual(repairs[0][0], self.repair_t, delta=1e-3)
                rows = self.alerts(seed, self.degrading)
                print("seed %d, %s: %s" % (seed, self.degrading, rows))
                episodes = [r for r in rows if self.wear_start_t < r[2] < self.repair_t and r[3] is not None
                            and r[3] > self.repair_t]
                self.assertTrue(episodes, "an alert opened during the wear (%.0f..%.0f) and closed after the repair: %s"
                                % (self.wear_start_t, self.repair_t, rows))
                for r in rows:
                    self.assertGreater(r[2], self.wear_start_t, "no alert before the wear begins: %s" % (r,))
                    self.assertIsNotNone(r[3], "still open at the end: %s" % (r,))

    def test_stored_recordings_at_least_twice_smaller_than_float32(self):
        """Ingest stores coded recordings: 4 x total samples / total stored bytes >= 2."""
        for seed in SEEDS:
            with self.subTest(seed=seed):
                conn = sqlite3.connect(self.dbs[seed])
                conn.enable_load_extension(True)
                conn.load_extension(EXT)
                samples, stored = conn.execute("SELECT sum(ts_len(accel)), sum(length(accel)) FROM passages").fetchone()
                conn.close()
                print("seed %d: recordings %.2f x smaller than float32 (%d bytes for %d samples)"
                      % (seed, 4 * samples / stored, stored, samples))
                self.assertGreaterEqual(4 * samples / stored, 2.0)

    def test_vad131_like_crossing_ranks_worst(self):
        for seed in SEEDS:
            with self.subTest(seed=seed):
                conn = sqlite3.connect(self.dbs[seed])
                ranking = conn.execute("SELECT crossing_id, saturated_share_7d FROM v_crossing_ranking ORDER BY rank").fetchall()
                share = dict(conn.execute("SELECT crossing_id, saturated_share FROM v_saturation_share").fetchall())
                conn.close()
                print("seed %d ranking: %s" % (seed, ranking))
                self.assertEqual(ranking[0][0], self.vad131, ranking)
                self.assertGreater(share[self.vad131], 0.5, "most of its passages saturate: %s" % share)

    def test_no_alert_on_the_healthy_crossings(self):
        for seed in SEEDS:
            with self.subTest(seed=seed):
                for crossing in self.healthy:
                    self.assertEqual(self.alerts(seed, crossing), [], crossing)


if __name__ == "__main__":
    unittest.main()
