"""Crossing designs as a catalogue (migration 11): sql/schema.sql alone creates and fills
`designs` with the paper's two; a crossing names its design by foreign key (refused when the
design is unknown, on any connection); adding a design is an INSERT, and the simulator takes a
crossing's pads from its design row. Migrating a database made at the previous schema version
leaves every view's output and every crossing unchanged."""
import csv
import glob
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

from railcm_test_util import CROSSINGS_CSV, EXT, SOURCE_DIR, connect, synth_passages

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


class MigrationKeepsViewsTest(unittest.TestCase):
    def test_latest_migration_changes_no_view_and_no_crossing(self):
        tmp = tempfile.mkdtemp(prefix="railcm-migrate-")
        self.addCleanup(shutil.rmtree, tmp, ignore_errors=True)
        db = os.path.join(tmp, "previous.db")
        latest = int(os.path.basename(MIGRATIONS[-1]).split("_")[0])
        # The database as the previous version made it: its migrations, its views, its data.
        conn = connect(db, autocommit=True)
        for path in MIGRATIONS[:-1]:
            with open(path) as f:
                conn.executescript(f.read())
        previous = int(os.path.basename(MIGRATIONS[-2]).split("_")[0])
        conn.executescript("CREATE TABLE schema_version (version INTEGER NOT NULL);"
                           "INSERT INTO schema_version VALUES (%d);" % previous)
        with open(os.path.join(SOURCE_DIR, "sql", "views.sql")) as f:
            conn.executescript(f.read())
        with open(os.path.join(SOURCE_DIR, "sql", "alert_rules.sql")) as f:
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
        conn.execute("INSERT INTO maintenance_log (crossing_id, t, kind) VALUES ('HO 21B', ?, 'welding')", (T0 + 86400,))
        conn.execute("SELECT cm_refresh()").fetchall()
        before = views(conn)
        crossings = conn.execute("SELECT * FROM crossings ORDER BY crossing_id").fetchall()
        conn.close()
        self.assertGreater(sum(len(rows) for rows in before.values()), 20)
        done = subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], ".read " + SCHEMA],
                              capture_output=True, text=True, timeout=120)
        self.assertEqual(done.returncode, 0, done.stderr)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("SELECT max(version) FROM schema_version").fetchone()[0], latest)
        self.assertEqual(views(conn), before)
        self.assertEqual(conn.execute("SELECT * FROM crossings ORDER BY crossing_id").fetchall(), crossings)
        self.assertEqual(conn.execute("PRAGMA foreign_key_check").fetchall(), [])
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        conn.close()
        print("\n  migration %d -> %d: %d views, %d rows, unchanged" % (previous, latest, len(before),
                                                                    sum(len(r) for r in before.values())))


if __name__ == "__main__":
    unittest.main()
