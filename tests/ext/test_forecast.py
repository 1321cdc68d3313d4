"""The forecast in the database: cm_refresh() writes crossing_forecasts for every sensor and level
or baseline rule, and v_crossing_forecast reads it without the extension. Crossings whose truth is
known: one wearing linearly towards a level rule's threshold (forecast, and its interval holds the
day), one past it (reached), one repaired and flat since (fitted from the intervention on, its trend
about 0), one with ten days of data (too little data). Metrics are written directly
(method version current), so that only the refresh's forecast is under test; the model's coverage
over many histories is tests/core/monitor/degradation_forecast_test.cpp's."""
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
DAYS = 60
LEVEL = 8e-3       # m/s: the level rule's threshold
HEALTHY = 5e-3     # m/s
WEAR = 0.008       # share of HEALTHY a day: WEARING reaches LEVEL on day 75 (noise-free)


def method_version():
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        return int(f.read().split("kMethodVersion = ")[1].split(";")[0])


def condition(crossing, day):
    """The noise-free C_v of each crossing on `day`, m/s."""
    if crossing == "WEARING":
        return HEALTHY * (1 + WEAR * day)
    if crossing == "WORN":
        return 1.8 * LEVEL
    if crossing == "REPAIRED":
        return HEALTHY * (1 + 0.02 * day) if day < 30 else HEALTHY
    return HEALTHY


class ForecastTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-forecast-")
        cls.db = os.path.join(cls.tmp, "forecast.db")
        subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql")],
                       check=True, capture_output=True)
        conn = sqlite3.connect(cls.db)
        conn.execute("INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages, "
                     "hysteresis, severity, train_type) VALUES (10, 'C_v above 8 mm/s', 'level', 'c_v', ?, 7, 10, "
                     "0.9, 'warning', 'X2')", (LEVEL,))
        crossings = ["WEARING", "WORN", "REPAIRED", "NEW"]
        conn.executemany("INSERT INTO crossings (crossing_id, design, line_speed, sensor_range_g) "
                         "VALUES (?, 'UIC60', 44.4, 50)", [(c,) for c in crossings])
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('REPAIRED', ?, 'welding')",
                     (T0 + 30 * DAY,))
        version = method_version()
        rng = random.Random(24)
        pid = 0
        for crossing in crossings:
            for day in range(DAYS - 10 if crossing == "NEW" else 0, DAYS):
                for k in range(8):
                    pid += 1
                    t = T0 + day * DAY + k * 9000 + rng.uniform(0, 3000)
                    c_v = condition(crossing, day) * rng.lognormvariate(0, 0.15)
                    speed = 44.4 * (1 + rng.uniform(-0.03, 0.03))
                    if k == 7:
                        speed = 30.0  # not comparable: outside ±5 % of the line speed
                        c_v *= 5
                    conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, fs, accel) "
                                 "VALUES (?, ?, ?, 2000, x'')", (pid, crossing, t))
                    conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, "
                                 "speed, c_u, c_v, c_a) VALUES (?, ?, 'X2', 0, ?, ?, ?, ?)",
                                 (pid, version, speed, c_v / 500, c_v, c_v * 600))
        conn.commit()
        conn.close()
        cls.summary = subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                                     check=True, capture_output=True, text=True).stdout
        conn = sqlite3.connect(cls.db)  # no extension: as a dashboard reads it
        conn.row_factory = sqlite3.Row
        cls.rows = {(r["crossing_id"], r["rule_id"]): dict(r) for r in conn.execute("SELECT * FROM v_crossing_forecast")}
        cls.columns = [d[0] for d in conn.execute("SELECT * FROM v_crossing_forecast LIMIT 0").description]
        conn.close()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_view_has_the_named_columns_and_a_row_per_crossing_and_rule(self):
        self.assertEqual(self.columns[:8], ["crossing_id", "metric", "rule_id", "level", "status", "date",
                                            "date_low", "date_high"])
        self.assertEqual(sorted(self.rows), sorted((c, r) for c in ("NEW", "REPAIRED", "WEARING", "WORN")
                                                   for r in (1, 10)))
        self.assertIn('"forecasts":8', self.summary)
        for row in self.rows.values():
            self.assertEqual(row["unit"], "m/s")
            for column in ("date", "date_low", "date_high", "origin"):
                if row[column] is not None:
                    self.assertEqual(row[column] % DAY, 0, column)  # the start of a UTC day, Unix s
            if row["level"] is not None:
                self.assertAlmostEqual(row["level_mm_s"], row["level"] * 1e3)

    def test_wearing_crossing_is_forecast_in_order(self):
        # One history: whether its interval holds the day is a matter of chance (90 %), which
        # tests/core/monitor's 60 histories measure. Here: the row is the forecast, in order.
        row = self.rows[("WEARING", 10)]
        origin = T0 + (DAYS - 1) * DAY
        self.assertEqual(row["status"], "forecast")
        self.assertEqual(row["level"], LEVEL)
        self.assertEqual(row["origin"], origin)
        self.assertEqual(row["days"], DAYS)
        self.assertLess(origin, row["date_low"])
        self.assertLessEqual(row["date_low"], row["date"])
        self.assertTrue(row["date_high"] is None or row["date"] <= row["date_high"], row)
        self.assertEqual(row["days_ahead"], (row["date"] - origin) / DAY)
        # The true day is 16 days ahead: the forecast is within the next two months.
        self.assertLess(row["date"], origin + 60 * DAY)
        # The trend, per 30 days: clearly rising, of the order of the true HEALTHY × WEAR a day.
        self.assertLess(row["trend_low"], row["trend"])
        self.assertGreater(row["trend_low"], 0)
        self.assertLess(abs(row["trend"] / (HEALTHY * WEAR * 30) - 1), 0.5)
        self.assertLess(row["value_low"], row["value"])
        self.assertGreater(row["value_high"], row["value"])
        self.assertLess(abs(row["value"] / condition("WEARING", DAYS - 1) - 1), 0.1)

    def test_baseline_rule_level_is_its_threshold_times_the_baseline_median(self):
        row = self.rows[("WEARING", 1)]
        conn = sqlite3.connect(self.db)
        (first,) = conn.execute("SELECT min(t_start) FROM passages WHERE crossing_id = 'WEARING'").fetchone()
        values = sorted(v for (v,) in conn.execute(
            "SELECT m.c_v FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
            "WHERE p.crossing_id = 'WEARING' AND p.t_start > ?1 AND p.t_start <= ?1 + 14 * 86400 "
            "AND abs(m.speed / 44.4 - 1) <= 0.05", (first,)))
        conn.close()
        n = len(values)
        median = values[n // 2] if n % 2 else 0.5 * (values[n // 2 - 1] + values[n // 2])
        self.assertAlmostEqual(row["level"], 1.5 * median, places=12)
        self.assertIn(row["status"], ("forecast", "not within a year"))

    def test_worn_crossing_has_reached_the_level(self):
        row = self.rows[("WORN", 10)]
        self.assertEqual(row["status"], "reached")
        self.assertGreaterEqual(row["date"], T0)
        self.assertLessEqual(row["date"], T0 + (DAYS - 1) * DAY)

    def test_repaired_crossing_is_fitted_from_its_intervention_and_flat(self):
        row = self.rows[("REPAIRED", 10)]
        self.assertEqual(row["since"], T0 + 30 * DAY)
        self.assertEqual(row["days"], DAYS - 30)
        self.assertNotEqual(row["status"], "reached")
        self.assertLess(row["value_high"], LEVEL)
        self.assertLess(row["trend_low"], 0)
        self.assertGreater(row["trend_high"], 0)

    def test_ten_days_are_too_little_data(self):
        row = self.rows[("NEW", 10)]
        self.assertEqual(row["status"], "too little data")
        self.assertEqual(row["days"], 10)
        self.assertIsNone(row["date"])
        self.assertIsNone(row["value"])
        # The baseline rule: its 14-day baseline period is not over.
        self.assertEqual(self.rows[("NEW", 1)]["status"], "too little data")
        self.assertIsNone(self.rows[("NEW", 1)]["level"])

    def test_a_deleted_rule_leaves_no_forecast(self):
        db = os.path.join(self.tmp, "deleted.db")
        shutil.copy(self.db, db)
        conn = sqlite3.connect(db)
        conn.execute("DELETE FROM alert_rules WHERE rule_id = 10")
        conn.commit()
        self.assertEqual(conn.execute("SELECT count(*) FROM v_crossing_forecast WHERE rule_id = 10").fetchone()[0], 0)
        conn.close()


if __name__ == "__main__":
    unittest.main()
