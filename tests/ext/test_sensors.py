"""Sensors (migration 14): every crossing has a primary sensor, made from its sensor columns; a
passage names its sensor or gets the primary one; a passage is unique per (sensor, t_start), so two
sensors recording one train both store it. Rollups are per crossing, sensor, train type and day,
each type compared near its own reference speed; alert rules compare one train type, and their
alerts name the sensor and the type."""
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, connect, f32, one, synth_passages

SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
T0 = 1767225600.0  # 2026-01-01T00:00:00Z
DAY = 86400.0
LINE_SPEED = 55.5  # m/s: above the Regina's 160 km/h and the freight's 90 km/h


def method_version():
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        return int(f.read().split("kMethodVersion = ")[1].split(";")[0])


class Database(unittest.TestCase):
    """A database made by sql/schema.sql, with a connection that does not enforce foreign keys."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-sensors-")
        self.db = os.path.join(self.tmp, "sensors.db")
        self.conn = connect(self.db, autocommit=True)
        with open(SCHEMA) as f:
            self.conn.executescript(f.read())
        self.conn.execute("PRAGMA foreign_keys = OFF")  # the triggers must hold alone

    def tearDown(self):
        self.conn.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def one(self, sql, *params):
        return one(self.conn, sql, *params)

    def crossing(self, crossing_id="S", line_speed=LINE_SPEED):
        self.conn.execute("INSERT INTO crossings (crossing_id, design, sensor_range_g, fs, sensor_offset, line_speed) "
                          "VALUES (?, 'UIC60', 50, 2000, 0.45, ?)", (crossing_id, line_speed))
        self.conn.execute("INSERT INTO sensors (sensor_id, crossing_id, sleeper_offset, range_g, fs) "
                          "VALUES (?, ?, 1.05, 100, 2000)", (crossing_id + "/2", crossing_id))


class SensorsTest(Database):
    def test_a_new_crossing_gets_its_primary_sensor_from_its_columns(self):
        self.conn.execute("INSERT INTO crossings (crossing_id, design, sensor_range_g, fs, sensor_offset) "
                          "VALUES ('NEW', 'UIC60', 50, 4000, 0.3)")
        self.assertEqual(self.conn.execute("SELECT sensor_id, crossing_id, sleeper_offset, range_g, fs FROM sensors")
                         .fetchall(), [("NEW/1", "NEW", 0.3, 50.0, 4000.0)])
        self.assertEqual(self.one("SELECT primary_sensor_id FROM crossings"), "NEW/1")
        # The crossing's columns go on describing its primary sensor.
        self.conn.execute("UPDATE crossings SET sensor_range_g = 200, sensor_offset = 0.5")
        self.assertEqual(self.conn.execute("SELECT range_g, sleeper_offset FROM sensors").fetchall(), [(200.0, 0.5)])
        with self.assertRaises(sqlite3.IntegrityError) as refused:
            self.conn.execute("UPDATE crossings SET primary_sensor_id = 'NO-SUCH'")
        self.assertIn("crossings.primary_sensor_id", str(refused.exception))
        with self.assertRaises(sqlite3.IntegrityError) as refused:
            self.conn.execute("DELETE FROM sensors WHERE sensor_id = 'NEW/1'")
        self.assertIn("still names this sensor", str(refused.exception))

    def test_two_sensors_recording_the_same_train_both_store_and_compute(self):
        r = next(r for r in synth_passages(1, 4242) if r["train_type"] == "X2" and not r["clipped"])
        self.conn.execute("INSERT INTO crossings (crossing_id, design, sensor_range_g, fs, line_speed) "
                          "VALUES (?, 'UIC60', ?, ?, ?)", (r["crossing_id"], r["range_g"], r["fs"], r["true_speed"]))
        self.conn.execute("INSERT INTO sensors (sensor_id, crossing_id, sleeper_offset, range_g, fs) "
                          "VALUES ('second', ?, 1.2, ?, ?)", (r["crossing_id"], r["range_g"], r["fs"]))
        for sensor in (None, "second"):
            self.conn.execute("INSERT INTO passages (crossing_id, sensor_id, t_start, fs, accel) VALUES (?, ?, ?, ?, ?)",
                              (r["crossing_id"], sensor, T0, r["fs"], r["accel"]))
        self.conn.execute("SELECT cm_refresh()").fetchall()
        rows = self.conn.execute("SELECT p.sensor_id, m.train_type, m.c_v IS NOT NULL FROM passages AS p "
                                 "JOIN passage_metrics AS m USING (passage_id) ORDER BY p.sensor_id").fetchall()
        self.assertEqual(rows, [(r["crossing_id"] + "/1", "X2", 1), ("second", "X2", 1)])
        daily = self.conn.execute("SELECT sensor_id, train_type, passages FROM crossing_daily ORDER BY sensor_id").fetchall()
        self.assertEqual(daily, [(r["crossing_id"] + "/1", "X2", 1), ("second", "X2", 1)])
        # The crossing-level view reads the primary sensor only, and says so.
        self.assertEqual(self.conn.execute("SELECT passages, sensor_id, train_type FROM v_crossing_daily").fetchall(),
                         [(1, r["crossing_id"] + "/1", "X2")])

    def test_a_passage_is_unique_per_sensor_and_start_time(self):
        self.crossing()
        insert = "INSERT INTO passages (crossing_id, sensor_id, t_start, accel) VALUES ('S', ?, ?, x'')"
        self.conn.execute(insert, (None, T0))
        self.conn.execute(insert, ("S/2", T0))
        for sensor in (None, "S/1", "S/2"):  # omitted is the primary sensor, S/1
            with self.assertRaises(sqlite3.IntegrityError) as refused:
                self.conn.execute(insert, (sensor, T0))
            self.assertIn("passages.sensor_id, passages.t_start", str(refused.exception))
        for sensor in (None, "S/2"):
            self.conn.execute("INSERT OR IGNORE INTO passages (crossing_id, sensor_id, t_start, accel) "
                              "VALUES ('S', ?, ?, x'')", (sensor, T0))
        self.assertEqual(self.conn.execute("SELECT sensor_id, t_start FROM passages ORDER BY sensor_id").fetchall(),
                         [("S/1", T0), ("S/2", T0)])
        self.crossing("OTHER")
        with self.assertRaises(sqlite3.IntegrityError) as refused:
            self.conn.execute(insert, ("OTHER/2", T0 + 1))
        self.assertIn("passages.sensor_id must name a sensor of the passage's crossing", str(refused.exception))
        self.assertEqual(self.one("SELECT count(*) FROM passages"), 2)

    def test_a_passage_without_a_sensor_gets_the_primary_sensor(self):
        self.crossing()
        self.conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('S', ?, x'')", (T0,))
        self.conn.execute("UPDATE crossings SET primary_sensor_id = 'S/2'")
        self.conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('S', ?, x'')", (T0 + 1,))
        self.assertEqual(self.conn.execute("SELECT t_start, sensor_id FROM passages ORDER BY t_start").fetchall(),
                         [(T0, "S/1"), (T0 + 1, "S/2")])
        self.conn.execute("UPDATE crossings SET primary_sensor_id = NULL")
        with self.assertRaises(sqlite3.IntegrityError) as refused:
            self.conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('S', ?, x'')", (T0 + 2,))
        self.assertIn("primary sensor", str(refused.exception))
        self.assertEqual(self.one("SELECT count(*) FROM passages WHERE sensor_id IS NULL"), 0)

    def test_ingest_takes_a_sensor_per_file(self):
        self.crossing()
        self.conn.close()
        for k in range(3):
            with open(os.path.join(self.tmp, "p%d.f32" % k), "wb") as f:
                f.write(f32([0.1 * k, 0.2, -0.3]))
        rows = ["p0.f32,S,%d,2000," % T0, "p1.f32,S,%d,2000,S/2" % T0, "p2.f32,S,%d,2000,OTHER/1" % (T0 + 600)]
        with open(os.path.join(self.tmp, "manifest.csv"), "w") as f:
            f.write("file,crossing_id,t_start,fs,sensor_id\n" + "\n".join(rows) + "\n")
        ingest = [os.path.join(SOURCE_DIR, "scripts", "railcm-ingest"), self.db, os.path.join(self.tmp, "manifest.csv")]
        done = subprocess.run(ingest, capture_output=True, text=True, env=dict(os.environ, RAILCM_EXT=EXT), timeout=60)
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertIn("'OTHER/1' is not a sensor of crossing 'S'", done.stderr)
        self.assertIn("3 rows: 2 imported, 0 already present, 1 refused", done.stderr)
        again = subprocess.run(ingest, capture_output=True, text=True, env=dict(os.environ, RAILCM_EXT=EXT), timeout=60)
        self.assertIn("3 rows: 0 imported, 2 already present, 1 refused", again.stderr)
        self.conn = connect(self.db, autocommit=True)
        self.assertEqual(self.conn.execute("SELECT source, sensor_id, t_start FROM passages ORDER BY source").fetchall(),
                         [("p0.f32", "S/1", T0), ("p1.f32", "S/2", T0)])


# Per sensor: (train type, speed as a share of the type's reference speed, C_v, saturated); the
# references at a 55.5 m/s line are X2 55.5, Regina min(55.5, 160/3.6), freight-bogie 90/3.6 m/s.
TRAINS = [("X2", -0.04, 0.010, 0), ("X2", -0.02, 0.011, 0), ("X2", 0.0, 0.012, 0), ("X2", 0.02, 0.013, 0),
          ("X2", 0.06, 0.030, 0), ("X2", 0.0, None, 1),
          ("Regina", 0.0, 0.030, 0), ("Regina", 0.03, 0.032, 0), ("Regina", -0.10, 0.050, 0),
          ("freight-bogie", 0.0, 0.040, 0), ("freight-bogie", -0.12, 0.041, 0),
          ("unknown", None, None, 0)]
REFERENCE = {"X2": LINE_SPEED, "Regina": min(LINE_SPEED, 160 / 3.6), "freight-bogie": 90 / 3.6}


class PerTypeTest(Database):
    """Rollups and alerts per sensor and train type, on metrics written directly (method version
    current), so that only the rollups and the rule evaluation of cm_refresh() are under test."""

    def setUp(self):
        super().setUp()
        self.crossing()
        version = method_version()
        for s, sensor in enumerate(("S/1", "S/2")):
            for k, (train_type, share, c_v, saturated) in enumerate(TRAINS):
                t = T0 + 3600 + 60 * k + s
                pid = self.conn.execute("INSERT INTO passages (crossing_id, sensor_id, t_start, accel) "
                                        "VALUES ('S', ?, ?, x'')", (sensor, t)).lastrowid
                speed = None if share is None else REFERENCE[train_type] * (1 + share)
                c_v = None if c_v is None else c_v * (1 + s)  # the second sensor reads twice as high
                self.conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, speed, "
                                  "c_u, c_v, c_a, peak_u) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                  (pid, version, train_type, saturated, speed, None if c_v is None else c_v / 500,
                                   c_v, None if c_v is None else c_v * 600, None if c_v is None else 1e-3))

    def expected(self, sensor, train_type, reference):
        s = 1 if sensor == "S/2" else 0
        rows = [x for x in TRAINS if x[0] == train_type]
        comparable = [c_v * (1 + s) for (_, share, c_v, saturated) in rows
                      if c_v is not None and not saturated
                      and abs(REFERENCE[train_type] * (1 + share) / reference - 1) <= 0.05]
        return (len(rows), sum(x[3] for x in rows), len(comparable),
                float(np.percentile(comparable, 50)) if comparable else None)

    def daily(self):
        return {(r[0], r[1]): r[2:] for r in self.conn.execute(
            "SELECT sensor_id, train_type, passages, saturated, comparable, c_v_median FROM crossing_daily")}

    def test_rollups_per_sensor_and_train_type_near_each_types_reference(self):
        self.conn.execute("SELECT cm_refresh()").fetchall()
        daily = self.daily()
        self.assertEqual(set(daily), {(s, t) for s in ("S/1", "S/2") for t in ("X2", "Regina", "freight-bogie", "unknown")})
        for (sensor, train_type), row in daily.items():
            want = self.expected(sensor, train_type, REFERENCE.get(train_type, 1.0))
            if train_type == "unknown":
                want = (1, 0, 0, None)
            self.assertEqual(row[:3], want[:3], (sensor, train_type))
            if want[3] is None:
                self.assertIsNone(row[3])
            else:
                self.assertAlmostEqual(row[3], want[3], places=12, msg=(sensor, train_type))
        self.assertEqual(daily[("S/1", "X2")][:3], (6, 1, 4))  # 6 % off and saturated are not comparable
        self.assertEqual(daily[("S/1", "Regina")][:3], (3, 0, 2))
        # The crossing-level views: every train's passages of the primary sensor, the X2 indicators.
        self.assertEqual(self.conn.execute("SELECT passages, comparable, c_v_median, sensor_id, train_type "
                                           "FROM v_crossing_daily").fetchall(),
                         [(len(TRAINS), 4, daily[("S/1", "X2")][3], "S/1", "X2")])
        self.assertEqual(self.one("SELECT comparable_7d FROM v_crossing_latest"), 4)
        latest = {(r[0], r[1]): r[2] for r in self.conn.execute(
            "SELECT sensor_id, train_type, comparable_7d FROM v_sensor_latest")}
        self.assertEqual(latest[("S/2", "Regina")], 2)
        closest = self.conn.execute("SELECT sensor_id, train_type, count(*) FROM v_sensor_closest_passages "
                                    "GROUP BY sensor_id, train_type").fetchall()
        self.assertIn(("S/2", "freight-bogie", 1), closest)
        self.assertEqual(self.one("SELECT count(*) FROM v_closest_passages"), 4)
        speeds = {r[0]: r[1:] for r in self.conn.execute(
            "SELECT train_type, speed, source FROM v_reference_speeds WHERE crossing_id = 'S'")}
        self.assertEqual(speeds["X2"], (LINE_SPEED, "line_speed"))
        self.assertEqual(speeds["freight-bogie"], (90 / 3.6, "train_type"))
        self.assertNotIn("unknown", speeds)

    def test_a_crossings_own_reference_speed_rolls_up_again(self):
        self.conn.execute("SELECT cm_refresh()").fetchall()
        slower = REFERENCE["freight-bogie"] * 0.88  # the second freight train's speed
        self.conn.execute("INSERT INTO crossing_reference_speeds (crossing_id, train_type, speed) "
                          "VALUES ('S', 'freight-bogie', ?)", (slower,))
        self.assertEqual(self.one("SELECT count(*) FROM crossing_daily"), 0, "stale rollups left behind")
        self.assertEqual(self.conn.execute("SELECT speed, source FROM v_reference_speeds "
                                           "WHERE train_type = 'freight-bogie'").fetchall(), [(slower, "crossing")])
        self.conn.execute("SELECT cm_refresh()").fetchall()
        daily = self.daily()
        self.assertEqual(daily[("S/1", "freight-bogie")][:3], (2, 0, 1))
        self.assertAlmostEqual(daily[("S/1", "freight-bogie")][3], 0.041, places=12)
        self.assertEqual(daily[("S/1", "X2")][:3], (6, 1, 4))

    def test_alerts_per_sensor_and_train_type(self):
        self.conn.executescript(
            "INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages, train_type) "
            "VALUES (10, 'Regina C_v', 'level', 'c_v', 0.02, 7, 2, 'Regina');"
            "INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages) "
            "VALUES (11, 'X2 C_v', 'level', 'c_v', 0.02, 7, 2);"
            "INSERT INTO alert_rules (rule_id, name, kind, threshold, window_days, min_passages, metric, train_type) "
            "VALUES (12, 'saturated X2', 'saturation', 0.1, 7, 2, NULL, 'X2');")
        self.assertEqual(self.one("SELECT train_type FROM alert_rules WHERE rule_id = 11"), "X2")
        self.conn.execute("SELECT cm_refresh()").fetchall()
        alerts = self.conn.execute("SELECT rule_id, crossing_id, sensor_id, train_type, value, passages FROM alerts "
                                   "ORDER BY rule_id, sensor_id").fetchall()
        # Regina: C_v 30 and 32 mm/s on S/1, twice that on S/2; X2 on S/2 reads 20-26 mm/s (median
        # above 0.02), on S/1 below; 1 of 6 X2 passages saturated on each sensor (over 0.1).
        self.assertEqual([a[:4] for a in alerts],
                         [(10, "S", "S/1", "Regina"), (10, "S", "S/2", "Regina"), (11, "S", "S/2", "X2"),
                          (12, "S", "S/1", "X2"), (12, "S", "S/2", "X2")])
        self.assertAlmostEqual(alerts[0][4], 0.031, places=12)
        self.assertEqual(alerts[0][5], 2)
        self.assertAlmostEqual(alerts[3][4], 1 / 6, places=12)
        self.assertEqual(self.conn.execute("SELECT sensor_id, train_type FROM v_alerts_open WHERE rule = 'X2 C_v'")
                         .fetchall(), [("S/2", "X2")])
        self.assertEqual(self.one("SELECT open_alerts FROM v_crossing_latest"), 1)  # S/1: X2 saturation
        self.conn.execute("INSERT INTO alerts (rule_id, crossing_id, opened_at) VALUES (11, 'S', ?)", (T0,))
        self.assertEqual(self.one("SELECT open_alerts FROM v_crossing_latest"), 2, "an alert naming no sensor")
        with self.assertRaises(sqlite3.IntegrityError):
            self.conn.execute("INSERT INTO alert_rules (name, kind, metric, threshold, train_type) "
                              "VALUES ('mixed', 'level', 'c_v', 1, NULL)")


if __name__ == "__main__":
    unittest.main()
