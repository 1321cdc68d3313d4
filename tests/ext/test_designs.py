"""Crossing designs as a catalogue (migration 11): sql/schema.sql alone creates and fills
`designs` with the paper's two; a crossing names its design by foreign key (refused when the
design is unknown, on any connection); adding a design is an INSERT, and the simulator takes a
crossing's pads from its design row. Migrating a database made at the previous schema version
keeps every column of every view and table it had, with the same rows (and migration 17 adds
the forecasts, which the next refresh writes)."""
import csv
import glob
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import CROSSINGS_CSV, EXT, HERE, SOURCE_DIR, connect, synth_passages

SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
MIGRATIONS = sorted(glob.glob(os.path.join(SOURCE_DIR, "sql", "migrations", "*.sql")))
T0 = 1767225600.0
CHEAP = {"time_step": 1.25e-4, "element_length": 0.3, "wheels": 1, "threads": 1}


def views(conn):
    """Every view's rows, in a fixed order."""
    out = {}
    for (name,) in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view' ORDER BY name").fetchall():
        rows = conn.execute('SELECT * FROM "%s"' % name).fetchall()
        out[name] = sorted(rows, key=repr)
    return out


class DesignsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-designs-")
        self.db = os.path.join(self.tmp, "designs.db")
        self.conn = connect(self.db, autocommit=True)
        with open(SCHEMA) as f:
            self.conn.executescript(f.read())
        self.conn.execute("PRAGMA foreign_keys = OFF")  # Python's default: the triggers must hold alone

    def tearDown(self):
        self.conn.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_schema_fills_the_papers_designs(self):
        rows = self.conn.execute("SELECT design_id, fastening, pad_stiffness, pad_damping FROM designs "
                                 "ORDER BY design_id").fetchall()
        self.assertEqual(rows, [("EV-60E", "resilient", 60e6, 6e3), ("UIC60", "direct", 1200e6, 25e3)])

    def test_a_crossing_names_a_known_design(self):
        self.conn.execute("INSERT INTO crossings (crossing_id, design) VALUES ('ONLY', 'UIC60')")
        for sql in ("INSERT INTO crossings (crossing_id, design) VALUES ('BAD', 'NO-SUCH')",
                    "UPDATE crossings SET design = 'NO-SUCH' WHERE crossing_id = 'ONLY'",
                    "DELETE FROM designs WHERE design_id = 'UIC60'"):
            with self.assertRaises(sqlite3.IntegrityError) as refused:
                self.conn.execute(sql)
            self.assertIn("design", str(refused.exception))
        self.assertEqual(self.conn.execute("SELECT design FROM crossings").fetchall(), [("UIC60",)])

    def test_a_new_design_is_an_insert_and_the_simulator_takes_its_pads(self):
        self.conn.execute("INSERT INTO designs (design_id, name, fastening, pad_stiffness, pad_damping, source) "
                          "VALUES ('MY-60', 'a stiffer resilient pad', 'resilient', 90e6, 9e3, 'test')")
        self.conn.execute("INSERT INTO crossings (crossing_id, design, direction, sensor_offset, line_speed) "
                          "VALUES ('MINE', 'MY-60', 'facing', 0.3, 44.4)")
        self.conn.execute("SELECT mbs_reference('MINE', ?)", (json.dumps(CHEAP),)).fetchall()
        params = json.loads(self.conn.execute("SELECT params_json FROM mbs_runs WHERE crossing_id = 'MINE'").fetchone()[0])
        self.assertEqual((params["pad_stiffness"], params["pad_damping"], params["design"]), (90e6, 9e3, "EV-60E"))


def columns(conn, name):
    return [r[1] for r in conn.execute('PRAGMA table_info("%s")' % name)]


def contents(conn, names):
    """Every named table's or view's rows over the given columns, sorted: {name: rows}."""
    return {name: sorted(conn.execute("SELECT %s FROM \"%s\"" % (", ".join('"%s"' % c for c in cols), name))
                         .fetchall(), key=repr)
            for name, cols in names.items()}


class MigrationKeepsViewsTest(unittest.TestCase):
    """A database made at the previous schema version: its migrations, the views it had
    (tests/ext/previous_version/views.sql, sql/views.sql as that version made it: refresh it when a
    migration changes the views), and data in every table the views read. The derived rows are
    written as that version's refresh wrote them (metrics from cm_metrics, rollups per crossing and
    day over the comparable passages, alert episodes), since the extension under test refreshes
    at the latest version only. The latest migration must keep every earlier column of every table
    and view, with the same rows."""

    def previous_database(self, db):
        conn = connect(db, autocommit=True)
        conn.execute("PRAGMA legacy_alter_table = ON")  # as railcm_migrate() runs them
        for path in MIGRATIONS[:-1]:
            with open(path) as f:
                conn.executescript(f.read())
        previous = int(os.path.basename(MIGRATIONS[-2]).split("_")[0])
        conn.executescript("CREATE TABLE schema_version (version INTEGER NOT NULL);"
                           "INSERT INTO schema_version VALUES (%d);" % previous)
        with open(os.path.join(HERE, "previous_version", "views.sql")) as f:
            conn.executescript(f.read())
        with open(CROSSINGS_CSV, newline="") as f:
            for r in csv.DictReader(f):
                conn.execute("INSERT INTO crossings (crossing_id, location, name, design, direction, radius, "
                             "installed_year, sensor_range_g, fs, sensor_offset, line_speed) VALUES "
                             "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                             (r["crossing_id"], r["location"], r["name"], r["design"], r["direction"],
                              float(r["radius"]), int(r["installed_year"]), float(r["sensor_range_g"]),
                              float(r["fs"]), float(r["sensor_offset"]), float(r["line_speed"])))
        for k, r in enumerate(synth_passages(4, 1111)):
            conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel) VALUES (?, ?, ?, ?)",
                         (r["crossing_id"], T0 + (k // 6) * 43200 + (k % 6) * 600, r["fs"], r["accel"]))
        conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, flags, saturated, speed, t0, "
                     "t1, peak_u, peak_v, peak_a, c_u, c_v, c_a, f_highpass, note, computed_at) "
                     "SELECT passage_id, 1, j ->> 'train_type', j ->> 'flags', j ->> 'saturated', j ->> 'speed', "
                     "j ->> 't0', j ->> 't1', j ->> 'peak_u', j ->> 'peak_v', j ->> 'peak_a', j ->> 'c_u', j ->> 'c_v', "
                     "j ->> 'c_a', j ->> 'f_highpass', j ->> 'note', ? FROM (SELECT p.passage_id, "
                     "cm_metrics(p.accel, p.fs, c.sensor_range_g) AS j FROM passages AS p JOIN crossings AS c "
                     "USING (crossing_id))", (T0,))
        # That version's rollup: per crossing, primary sensor, train type and UTC day, the
        # comparable passages within ±5 % of the line speed (numpy's percentiles, as the
        # refresh's); here every passage is counted as an X2.
        days = {}
        for crossing, t, saturated, speed, c_u, c_v, c_a, peak_u, line_speed in conn.execute(
                "SELECT p.crossing_id, p.t_start, m.saturated, m.speed, m.c_u, m.c_v, m.c_a, m.peak_u, c.line_speed "
                "FROM passages AS p JOIN passage_metrics AS m USING (passage_id) JOIN crossings AS c USING (crossing_id)"):
            day = days.setdefault((crossing, int(t // 86400) * 86400), [0, 0, []])
            day[0] += 1
            day[1] += saturated
            if not saturated and None not in (c_u, c_v, c_a) and abs(speed / line_speed - 1) <= 0.05:
                day[2].append((speed, c_u, c_v, c_a, peak_u))
        for (crossing, day), (n, saturated, comparable) in days.items():
            stats = [None] * 11
            if comparable:
                v = np.array(comparable)
                stats = [v[:, 0].mean()]
                for k in (1, 2, 3):
                    stats += [v[:, k].mean(), np.percentile(v[:, k], 50), np.percentile(v[:, k], 95)]
                stats.append(v[:, 4].mean())
            conn.execute("INSERT INTO crossing_daily VALUES (?, ?, ?, 'X2', ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                         [crossing, crossing + "/1", day, n, saturated, len(comparable)] +
                         [None if x is None else float(x) for x in stats])
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('HO 21B', ?, 'welding')", (T0 + 86400,))
        conn.executescript(
            "INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages) VALUES "
            "(1, 'C_v level', 'level', 'c_v', 0.001, 7, 1);"
            "INSERT INTO alert_rules (rule_id, name, kind, metric, threshold) VALUES (2, 'silent', 'silence', NULL, 86400);"
            "INSERT INTO alerts (rule_id, crossing_id, severity, opened_at, value, threshold, window_start, window_end, "
            "passages, last_value, sensor_id, train_type) SELECT 1, crossing_id, 'warning', %f, 0.01, 0.001, %f, %f, 3, "
            "0.01, primary_sensor_id, 'X2' FROM crossings;"
            "INSERT INTO alerts (rule_id, crossing_id, opened_at, value, threshold, closed_at, sensor_id) "
            "VALUES (2, 'HO 22A', %f, 90000, 86400, %f, 'HO 22A/1');"
            "INSERT INTO alert_state VALUES (%f);" % (T0 + 86400, T0, T0 + 86400, T0, T0 + 86400, T0 + 86400))
        # Migration 15's history and notifications: a channel, an alert's events (the trigger
        # queues them for the channel), one delivered.
        conn.executescript(
            "INSERT INTO notification_channels (channel_id, name, kind, url) "
            "VALUES (1, 'hook', 'webhook', 'http://127.0.0.1:9/hook');"
            "INSERT INTO alert_events (alert_id, kind, t, recorded_at, severity, crossing_id, sensor_id, rule_id, "
            "alert_open, value, threshold, unit) SELECT alert_id, 'opened', opened_at, opened_at, 'warning', "
            "crossing_id, sensor_id, rule_id, 1, value, threshold, 'm/s' FROM alerts WHERE rule_id = 1;"
            "INSERT INTO alert_events (alert_id, kind, t, recorded_at, who, comment, severity, alert_open) "
            "SELECT min(alert_id), 'acknowledged', %f, %f, 'maintainer', 'seen', 'warning', 1 FROM alerts;"
            "UPDATE notification_outbox SET attempts = 1, delivered_at = %f WHERE outbox_id = 1;"
            % (T0 + 2 * 86400, T0 + 2 * 86400, T0 + 2 * 86400))
        for k, (crossing, parameter_set) in enumerate([("HO 21B", "nominal"), ("HO 21B", "calibrated"),
                                                       ("HO 22A", "nominal")]):
            for wheel in range(3):
                conn.execute("INSERT INTO mbs_runs (crossing_id, wheel_id, parameter_set, speed, q_max, peak_u, peak_v, "
                             "peak_a, c_u, c_v, c_a, code_version, input_hash, params_json) "
                             "VALUES (?, ?, ?, 44.4, ?, ?, ?, ?, ?, ?, ?, 'test', 'h', '{}')",
                             (crossing, "w%d" % wheel, parameter_set, 1e5 * (1 + wheel + k), 1e-3 * (1 + wheel),
                              0.02 * (1 + wheel * wheel), 50.0 + wheel, 2e-5 * (2 + wheel), 0.01 * (1 + k + wheel),
                              5.0 + wheel * k))
        # Migration 16's Figure 16 runs: both pad designs, three wheels each.
        for k, pad in enumerate(("UIC60", "EV-60E")):
            for wheel in range(3):
                conn.execute("INSERT INTO figure16_runs (crossing_id, pad_design, wheel_id, speed, direction, q_max, peak_u, "
                             "peak_v, peak_a, c_u, c_v, c_a, excitation, run_seconds, code_version, input_hash, params_json, "
                             "computed_at) VALUES ('HO 21B', ?, ?, 44.4, 'facing', ?, ?, ?, ?, ?, ?, ?, 'geometry', 1.0, "
                             "'test', 'h', '{}', ?)",
                             (pad, "w%d" % wheel, 1e5 * (1 + wheel + k), 1e-3 * (1 + wheel), 0.02 * (1 + wheel * wheel),
                              50.0 + wheel, 2e-5 * (2 + wheel), 0.01 * (1 + k + wheel), 5.0 + wheel * k, T0))
        conn.close()
        return previous

    def test_latest_migration_keeps_every_view_and_table(self):
        tmp = tempfile.mkdtemp(prefix="railcm-migrate-")
        self.addCleanup(shutil.rmtree, tmp, ignore_errors=True)
        db = os.path.join(tmp, "previous.db")
        latest = int(os.path.basename(MIGRATIONS[-1]).split("_")[0])
        previous = self.previous_database(db)
        conn = sqlite3.connect(db)
        names = {name: columns(conn, name) for (name,) in conn.execute(
            "SELECT name FROM sqlite_schema WHERE type IN ('table', 'view') AND name NOT LIKE 'sqlite_%'")}
        views = [n for (n,) in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view'")]
        before = contents(conn, names)
        conn.close()
        empty = [name for name in views if not before[name]]
        self.assertEqual(empty, [], "views without rows on the previous database: nothing to compare")
        self.assertGreater(len(views), 5)
        done = subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], ".read " + SCHEMA],
                              capture_output=True, text=True, timeout=120)
        self.assertEqual(done.returncode, 0, done.stderr)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("SELECT max(version) FROM schema_version").fetchone()[0], latest)
        self.assertEqual(set(conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view'").fetchall()) >=
                         {(v,) for v in views}, True, "a view of the previous version is gone")
        after = contents(conn, {n: c for n, c in names.items() if n != "schema_version"})
        for name in after:
            self.assertEqual(after[name], before[name], "%s changed" % name)
        self.assertEqual(conn.execute("PRAGMA foreign_key_check").fetchall(), [])
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        # Migration 17: the forecasts' table, empty until the next refresh.
        self.assertEqual(conn.execute("SELECT count(*) FROM v_crossing_forecast").fetchone()[0], 0)
        conn.close()
        print("\n  migration %d -> %d: %d views, %d rows of them, %d tables, unchanged" % (
            previous, latest, len(views), sum(len(before[v]) for v in views), len(names) - len(views)))


if __name__ == "__main__":
    unittest.main()
