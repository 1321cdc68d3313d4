"""v_alert_levels: the levels each rule compares against, per crossing (its primary sensor), rule
and day, computed in plain SQL (read here without the extension) as ext/alert_evaluation.cpp
computes them. Metrics are written directly (method version current) and cm_refresh() evaluates
the rules, so that two things can be checked:
  - every row of the view against an oracle written here from the C++ code's description (the
    day's instant, the last intervention, the window, the baseline period and its median, the
    least-squares line), for level, baseline, trend and saturation rules, on the default X2 rules
    and on rules for other train types (a catalogue reference speed, a crossing's own), a
    crossing's own rule, a disabled one and a silence rule (no rows);
  - the view against what the C++ evaluation itself compared: every opened and closed event of a
    baseline or trend rule, whose value (a ratio to the baseline, a slope per 30 days) must follow
    from the view's levels of that day.
A second sensor on one crossing, with other values, must not change the crossing's levels."""
import math
import os
import random
import shutil
import sqlite3
import subprocess
import tempfile
import time
import unittest

from railcm_test_util import EXT, SOURCE_DIR

DAY = 86400.0
T0 = 1767225600.0  # 2026-01-01T00:00:00Z
LINE_SPEED = 44.4
COLUMNS = ["crossing_id", "rule_id", "metric", "time", "baseline", "opening_level", "closing_level", "trend_level"]
DISPLAY = {"mm_s": (("c_v", "peak_v"), 1e3), "um": (("c_u", "peak_u"), 1e6), "m_s2": (("c_a", "peak_a"), 1.0)}


def method_version():
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        return int(f.read().split("kMethodVersion = ")[1].split(";")[0])


def median(values):
    v = sorted(values)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


class AlertLevelsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-levels-")
        cls.db = os.path.join(cls.tmp, "levels.db")
        subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql")],
                       check=True, capture_output=True)
        conn = sqlite3.connect(cls.db)
        conn.executemany("INSERT INTO crossings (crossing_id, design, line_speed, sensor_range_g) VALUES (?, 'UIC60', ?, 50)",
                         [("HEALTHY", LINE_SPEED), ("DEGRADING", LINE_SPEED), ("SATURATED", LINE_SPEED)])
        conn.execute("INSERT INTO sensors (sensor_id, crossing_id, name, sleeper_offset, range_g, fs) "
                     "VALUES ('DEGRADING/2', 'DEGRADING', 'second sleeper', 1.2, 50, 2000)")
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('DEGRADING', ?, 'grinding')", (T0 + 55.3 * DAY,))
        conn.execute("INSERT INTO crossing_reference_speeds (crossing_id, train_type, speed) VALUES ('DEGRADING', 'Regina', 38)")
        conn.executescript(
            "INSERT INTO alert_rules (rule_id, name, crossing_id, kind, metric, threshold, window_days, min_passages, "
            "hysteresis, baseline_days, severity, train_type, enabled) VALUES "
            "(5, 'C_a level here', 'DEGRADING', 'level', 'c_a', 3.5, 7, 10, 0.9, 14, 'warning', 'X2', 1),"
            "(6, 'freight C_u on its baseline', NULL, 'baseline', 'c_u', 1.3, 7, 5, 0.8, 10, 'info', 'freight-bogie', 1),"
            "(7, 'Regina C_v rising', NULL, 'trend', 'c_v', 0.004, 30, 20, 0.6, 14, 'info', 'Regina', 1),"
            "(8, 'disabled', NULL, 'level', 'c_v', 0.001, 7, 1, 0.9, 14, 'info', 'X2', 0);")
        version = method_version()
        rng = random.Random(11)
        pid = 0
        for day in range(90):
            for k in range(12):
                t = T0 + day * DAY + k * 7000 + rng.uniform(0, 3000)
                kind = "X2" if k < 9 else ("freight-bogie" if k < 11 else "Regina")
                for crossing, sensor in (("HEALTHY", "HEALTHY/1"), ("DEGRADING", "DEGRADING/1"),
                                         ("DEGRADING", "DEGRADING/2"), ("SATURATED", "SATURATED/1")):
                    pid += 1
                    c_v = 5e-3 * (1 + rng.gauss(0, 0.08)) * (2.0 if sensor == "DEGRADING/2" else 1.0)
                    if crossing == "DEGRADING" and 20 <= day < 55:
                        c_v *= 1 + 1.4 * (day - 20) / 35
                    speed = {"X2": LINE_SPEED, "freight-bogie": 25.0, "Regina": 38.0}[kind] * (1 + rng.uniform(-0.03, 0.03))
                    if kind == "X2" and k == 8:
                        speed = 50.0  # outside ±5 %: never comparable
                    saturated = 1 if crossing == "SATURATED" and day >= 40 and rng.random() < 0.8 else 0
                    failed = rng.random() < 0.02
                    conn.execute("INSERT INTO passages (passage_id, crossing_id, sensor_id, t_start, fs, accel) "
                                 "VALUES (?, ?, ?, ?, 2000, x'')", (pid, crossing, sensor, t))
                    if failed:
                        conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, flags, error) "
                                     "VALUES (?, ?, 'unknown', 128, 'test: failed')", (pid, version))
                        continue
                    measured = not saturated
                    conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, speed, "
                                 "c_u, c_v, c_a, peak_u, peak_v, peak_a) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                 (pid, version, kind, saturated, speed,
                                  c_v / 500 if measured else None, c_v if measured else None,
                                  c_v * 600 if measured else None, c_v / 5 if measured else None,
                                  c_v * 4 if measured else None, c_v * 900 if measured else None))
        conn.commit()
        conn.close()
        subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                       check=True, capture_output=True, text=True)
        cls.conn = sqlite3.connect(cls.db)  # no extension: the view is core SQL
        start = time.time()
        cur = cls.conn.execute("SELECT * FROM v_alert_levels")
        cls.names = [d[0] for d in cur.description]
        cls.rows = [dict(zip(cls.names, r)) for r in cur.fetchall()]
        cls.seconds = time.time() - start
        print("\n  v_alert_levels: %d rows in %.2f s" % (len(cls.rows), cls.seconds))

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    # The oracle: ext/alert_evaluation.cpp's evaluation, restated.
    def comparable(self, sensor, train_type, metric, reference, t0, t1):
        if reference is None or reference <= 0:
            return []
        return self.conn.execute(
            "SELECT p.t_start, m.%s FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
            "WHERE p.sensor_id = ? AND p.t_start > ? AND p.t_start <= ? AND m.saturated = 0 AND m.train_type = ? "
            "AND m.%s IS NOT NULL AND abs(m.speed / ? - 1) <= 0.05 ORDER BY p.t_start" % (metric, metric),
            (sensor, t0, t1, train_type, reference)).fetchall()

    def reference_speed(self, crossing, train_type):
        own = self.conn.execute("SELECT speed FROM crossing_reference_speeds WHERE crossing_id = ? AND train_type = ?",
                                (crossing, train_type)).fetchone()
        if own:
            return own[0]
        line = self.conn.execute("SELECT line_speed FROM crossings WHERE crossing_id = ?", (crossing,)).fetchone()[0]
        if train_type == "X2":
            return line
        catalogue = self.conn.execute("SELECT reference_speed FROM train_types WHERE train_type_id = ?",
                                      (train_type,)).fetchone()
        return None if catalogue is None or line is None else min(line, catalogue[0])

    def expected(self):
        c = self.conn
        last = c.execute("SELECT max(t_start) FROM passages WHERE t_start >= 631152000 AND t_start < 4102444800").fetchone()[0]
        rules = [dict(zip(("rule_id", "crossing_id", "kind", "metric", "threshold", "window_days", "min_passages",
                           "hysteresis", "baseline_days", "train_type"), r))
                 for r in c.execute("SELECT rule_id, crossing_id, kind, metric, threshold, window_days, min_passages, "
                                    "hysteresis, baseline_days, train_type FROM alert_rules WHERE enabled "
                                    "AND kind <> 'silence'")]
        out = {}
        for crossing, sensor in c.execute("SELECT crossing_id, primary_sensor_id FROM crossings").fetchall():
            first = c.execute("SELECT min(t_start) FROM passages WHERE sensor_id = ?", (sensor,)).fetchone()[0]
            days = [r[0] for r in c.execute("SELECT DISTINCT day FROM crossing_daily WHERE sensor_id = ? ORDER BY day",
                                            (sensor,))]
            for rule in rules:
                if rule["crossing_id"] not in (None, crossing):
                    continue
                reference = self.reference_speed(crossing, rule["train_type"]) if rule["train_type"] else None
                for day in days:
                    t = min(day + DAY, last)
                    since = c.execute("SELECT max(t) FROM maintenance_log WHERE crossing_id = ? AND t <= ?",
                                      (crossing, t)).fetchone()[0]
                    window_start = t - rule["window_days"] * DAY
                    if since is not None:
                        window_start = max(window_start, since)
                    thr, hys = rule["threshold"], rule["hysteresis"]
                    row = {"baseline": None, "trend_level": None, "metric": rule["metric"]}
                    if rule["kind"] in ("level", "saturation"):
                        row.update(opening_level=thr, closing_level=thr * hys)
                        if rule["kind"] == "saturation":
                            row["metric"] = "saturated_share"
                    elif rule["kind"] == "baseline":
                        base_start = since if since is not None else first
                        base_end = base_start + rule["baseline_days"] * DAY
                        if window_start < base_end:
                            continue
                        values = [v for _, v in self.comparable(sensor, rule["train_type"], rule["metric"], reference,
                                                                base_start, base_end)]
                        if len(values) < rule["min_passages"] or median(values) <= 0:
                            continue
                        base = median(values)
                        row.update(baseline=base, opening_level=thr * base, closing_level=thr * hys * base)
                    else:  # trend, as the C++: means, then centred sums
                        points = self.comparable(sensor, rule["train_type"], rule["metric"], reference, window_start, t)
                        n = len(points)
                        if n < rule["min_passages"]:
                            continue
                        mt = sum(p[0] / n for p in points)
                        mv = sum(p[1] / n for p in points)
                        stt = sum((p[0] - mt) ** 2 for p in points)
                        stv = sum((p[0] - mt) * (p[1] - mv) for p in points)
                        if stt <= 0:
                            continue
                        slope = stv / stt
                        row.update(trend_level=mv + slope * (t - mt), opening_level=mv + thr / (30 * DAY) * (t - mt),
                                   closing_level=mv + thr * hys / (30 * DAY) * (t - mt))
                    out[(crossing, rule["rule_id"], day)] = row
        return out

    def view(self):
        return {(r["crossing_id"], r["rule_id"], r["time"]): r for r in self.rows}

    def test_columns(self):
        self.assertEqual(self.names[:8], COLUMNS)
        extra = self.names[8:]
        self.assertEqual(sorted(extra), sorted("%s_%s" % (c, u) for c in COLUMNS[4:] for u in DISPLAY))

    def test_every_row_is_the_evaluations_level(self):
        expected, view = self.expected(), self.view()
        self.assertEqual(sorted(view), sorted(expected))
        kinds = dict(self.conn.execute("SELECT rule_id, kind FROM alert_rules").fetchall())
        seen = {}
        for key, want in expected.items():
            got = view[key]
            self.assertEqual(got["metric"], want["metric"], key)
            for col in ("baseline", "opening_level", "closing_level", "trend_level"):
                if want[col] is None:
                    self.assertIsNone(got[col], (key, col))
                elif kinds[key[1]] == "trend":
                    # The C++ centres its sums, the view shifts them: the same to rounding.
                    self.assertAlmostEqual(got[col], want[col], delta=1e-9 * abs(want[col]), msg=(key, col))
                else:
                    self.assertEqual(got[col], want[col], (key, col))  # the same median, bit for bit
            seen.setdefault(key[1], set()).add(key[0])
        # Every kind of rule was seen, on the crossings it applies to.
        self.assertEqual(seen[1], {"HEALTHY", "DEGRADING", "SATURATED"})   # X2 C_v baseline
        self.assertEqual(seen[5], {"DEGRADING"})                          # a crossing's own rule
        self.assertIn(6, seen)                                            # freight: catalogue reference speed
        self.assertEqual(seen[7], {"DEGRADING"})                          # Regina: only here a reference speed
        self.assertNotIn(8, seen)                                         # disabled
        self.assertNotIn(4, seen)                                         # silence: no daily level
        for rule in (2, 3):
            self.assertIn(rule, seen)
        self.assertTrue(any(r["trend_level"] is not None for r in self.rows))

    def test_display_columns_are_the_si_ones_in_display_units(self):
        for r in self.rows:
            for unit, (metrics, factor) in DISPLAY.items():
                for col in COLUMNS[4:]:
                    shown = r["%s_%s" % (col, unit)]
                    if r["metric"] in metrics and r[col] is not None:
                        self.assertAlmostEqual(shown, r[col] * factor, delta=1e-12 * abs(r[col] * factor))
                    else:
                        self.assertIsNone(shown)

    def test_the_baseline_restarts_after_the_intervention(self):
        t = self.conn.execute("SELECT t FROM maintenance_log").fetchone()[0]
        rows = sorted((r["time"], r["baseline"]) for r in self.rows if r["crossing_id"] == "DEGRADING" and r["rule_id"] == 1)
        before = {b for day, b in rows if day + DAY <= t}
        after = {b for day, b in rows if day > t}
        self.assertEqual(len(before), 1)
        self.assertEqual(len(after), 1)
        self.assertNotEqual(before, after)
        # Nothing compared while the window overlaps the new baseline period (14 + 7 days).
        self.assertFalse([day for day, _ in rows if t < day + DAY < t + 21 * DAY])

    def window_median(self, alert_id, t):
        sensor, train_type, metric, window_start, crossing = self.conn.execute(
            "SELECT a.sensor_id, r.train_type, r.metric, a.window_start, a.crossing_id FROM alerts AS a "
            "JOIN alert_rules AS r USING (rule_id) WHERE a.alert_id = ?", (alert_id,)).fetchone()
        return median([v for _, v in self.comparable(sensor, train_type, metric, self.reference_speed(crossing, train_type),
                                                      window_start, t)])

    def test_the_evaluations_values_follow_from_the_levels(self):
        """What cm_refresh compared: each opened and closed event of a baseline or trend rule,
        at the instant of one of the view's days."""
        view = self.view()
        last = self.conn.execute("SELECT max(t_start) FROM passages").fetchone()[0]
        events = self.conn.execute(
            "SELECT e.alert_id, e.kind, e.t, e.value, e.threshold, r.kind, r.hysteresis, a.crossing_id, a.rule_id "
            "FROM alert_events AS e JOIN alerts AS a USING (alert_id) JOIN alert_rules AS r ON r.rule_id = a.rule_id "
            "WHERE e.kind IN ('opened', 'closed') AND r.kind IN ('baseline', 'trend') AND a.sensor_id = "
            "(SELECT primary_sensor_id FROM crossings AS c WHERE c.crossing_id = a.crossing_id)").fetchall()
        checked = {"baseline": 0, "trend": 0}
        for alert_id, event, t, value, threshold, kind, hysteresis, crossing, rule_id in events:
            day = math.floor(t / DAY) * DAY if t == last else t - DAY
            row = view[(crossing, rule_id, day)]
            if kind == "baseline":
                if event == "opened":
                    # value = the window's median / the baseline, and it opened above the level.
                    self.assertAlmostEqual(value * row["baseline"], self.window_median(alert_id, t),
                                           delta=1e-12 * row["baseline"])
                    self.assertGreater(value * row["baseline"], row["opening_level"])
                else:
                    self.assertLess(value * row["baseline"], row["closing_level"] * (1 + 1e-12))
            else:
                # The slope from the two lines through the window's mean point: opening - closing =
                # threshold (1 - hysteresis) (t - mt) / 30 d; the line's own slope then follows.
                lever = (row["opening_level"] - row["closing_level"]) * 30 * DAY / (threshold * (1 - hysteresis))
                slope = threshold + (row["trend_level"] - row["opening_level"]) * 30 * DAY / lever
                self.assertAlmostEqual(slope, value, delta=1e-6 * abs(value))
                if event == "opened":
                    self.assertGreater(row["trend_level"], row["opening_level"])
                else:
                    self.assertLess(row["trend_level"], row["closing_level"])
            checked[kind] += 1
        self.assertGreaterEqual(checked["baseline"], 2, events)  # DEGRADING: opened in the wear, closed after
        self.assertGreaterEqual(checked["trend"], 2, events)

    def test_one_crossings_range_reads_only_its_days(self):
        plan = " ".join(r[3] for r in self.conn.execute(
            "EXPLAIN QUERY PLAN SELECT * FROM v_alert_levels WHERE crossing_id = 'DEGRADING' "
            "AND time >= ? AND time < ?", (T0 + 30 * DAY, T0 + 40 * DAY)))
        self.assertIn("(crossing_id=? AND sensor_id=? AND day>? AND day<?)", plan)
        rows = self.conn.execute("SELECT crossing_id, rule_id, time, opening_level FROM v_alert_levels "
                                 "WHERE crossing_id = 'DEGRADING' AND time >= ? AND time < ?",
                                 (T0 + 30 * DAY, T0 + 40 * DAY)).fetchall()
        view = self.view()
        self.assertTrue(rows)
        for crossing, rule_id, day, level in rows:
            self.assertEqual(level, view[(crossing, rule_id, day)]["opening_level"])
        self.assertEqual(len(rows), sum(1 for k in view if k[0] == "DEGRADING" and T0 + 30 * DAY <= k[2] < T0 + 40 * DAY))


if __name__ == "__main__":
    unittest.main()
