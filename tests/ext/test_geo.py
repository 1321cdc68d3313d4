"""geo_* functions and the simulator with stored geometry (issue 5), against independent
references: the S1002 sectional definition (EN 13715) written out here, closed forms of the
nominal crossing (fixtures/geometry/nominal_crossing.md), least-squares lines fitted here with
numpy to the trajectory geo_trajectory returns, and the nominal design against its own scan
(railcm-geometry's scanner-like cloud through geo_import_scan)."""
import math
import os
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, connect

GEOMETRY = os.path.join(BUILD_DIR, "railcm-geometry")


def s1002_mm(y):
    """EN 13715's S1002 sections A..H: z in mm at y in mm (flange at negative y)."""
    if y >= 32.15796:
        return 1.364323640 - 0.066666667 * y
    if y >= -26:
        c = [0, -3.358537058e-2, 1.565681624e-3, -2.810427944e-5, 5.844240864e-8, -1.562379023e-8,
             5.309217349e-15, -5.957839843e-12, 2.646656573e-13]
        return sum(ci * y ** i for i, ci in enumerate(c))
    if y >= -35:
        c = [4.320221063e3, 1.038384026e3, 1.065501873e2, 6.051367875, 2.054332446e-1, 4.169739389e-3,
             4.687195829e-5, 2.252755540e-7]
        return -sum(ci * y ** i for i, ci in enumerate(c))
    if y >= -38.426669071:
        return 16.446 - math.sqrt(13 ** 2 - (y + 26.210665) ** 2)
    if y >= -39.764473993:
        return -93.576667419 - 2.747477419 * y
    if y >= -49.662510381:
        return 8.834924130 + math.sqrt(20 ** 2 - (y + 58.558326413) ** 2)
    if y >= -62.764705882:
        return 16 + math.sqrt(12 ** 2 - (y + 55) ** 2)
    return 9.519259302 + math.sqrt(20.5 ** 2 - (y + 49.5) ** 2)


class Geo(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()
        cls.db = os.path.join(cls.tmp, "geo.db")
        cls.conn = connect(cls.db)
        cls.conn.execute("SELECT railcm_migrate()")
        cls.conn.execute("SELECT geo_load_wheel_set()")
        cls.conn.execute("SELECT geo_store_nominal_crossing('DESIGN')")

    def one(self, sql, *params):
        return self.conn.execute(sql, params).fetchone()[0]

    def test_wheel_set_and_s1002(self):
        ids = [r[0] for r in self.conn.execute("SELECT wheel_id FROM wheel_profiles WHERE kind <> 'measured'")]
        self.assertEqual(len(ids), 19)
        self.assertIn("S1002", ids)
        self.assertEqual(self.one("SELECT count(*) FROM wheel_profiles WHERE kind = 'hollow'"), 3)
        self.assertEqual(self.one("SELECT count(*) FROM wheel_profiles WHERE kind = 'worn'"), 15)
        for y_mm in np.linspace(-69.5, 64.5, 97):
            got = self.one("SELECT geo_wheel_z('S1002', ?)", y_mm / 1000)
            self.assertAlmostEqual(got, s1002_mm(y_mm) / 1000, delta=1e-6, msg="y = %g mm" % y_mm)  # linear between 0.1 mm samples
        self.assertIsNone(self.one("SELECT geo_wheel_z('S1002', 0.2)"))
        phi = (s1002_mm(-25) - s1002_mm(55)) / 80
        self.assertAlmostEqual(self.one("SELECT geo_cone_angle('S1002')"), phi, delta=1e-6)
        self.assertAlmostEqual(self.one("SELECT flange_height FROM wheel_profiles WHERE wheel_id = 'S1002'"), 0.028,
                               delta=2e-5)
        # Cone angles of the worn wheels: equal steps from 0.035 to 0.085 rad.
        phis = [self.one("SELECT geo_cone_angle(?)", "WORN%02d" % k) for k in range(1, 16)]
        np.testing.assert_allclose(phis, np.linspace(0.035, 0.085, 15), atol=1e-6)

    def test_import_wheel_csv(self):
        path = os.path.join(self.tmp, "wheel.csv")
        ys = np.linspace(-0.07, 0.065, 271)
        zs = [s1002_mm(1000 * y) / 1000 - 0.0005 for y in ys]  # 0.5 mm uniform wear
        with open(path, "w") as f:
            f.write("y,z\n# a measured profile\n")
            for y, z in zip(ys, zs):
                f.write("%.9f,%.9f\n" % (y, z))
        self.assertEqual(self.one("SELECT geo_import_wheel_csv('MEASURED 1', ?)", path), 271)
        self.assertEqual(self.one("SELECT kind FROM wheel_profiles WHERE wheel_id = 'MEASURED 1'"), "measured")
        self.assertAlmostEqual(self.one("SELECT geo_wheel_z('MEASURED 1', ?)", ys[100]), zs[100], delta=1e-9)
        # Uniform wear leaves the cone angle as it is.
        self.assertAlmostEqual(self.one("SELECT geo_cone_angle('MEASURED 1')"), self.one("SELECT geo_cone_angle('S1002')"),
                               delta=2e-5)
        bad = os.path.join(self.tmp, "bad.csv")
        for text, message in (("y,z\n-70,20\n0,0\n", "mm given?"), ("y,z\n0.01,0\n0.02,x\n", "line 3"),
                              ("0.01,0\n0.01,0.001\n", "must increase")):
            with open(bad, "w") as f:
                f.write(text)
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.one("SELECT geo_import_wheel_csv('BAD', ?)", bad)
            self.assertIn(message, str(e.exception))
            self.assertEqual(self.one("SELECT count(*) FROM wheel_profiles WHERE wheel_id = 'BAD'"), 0)
            self.assertEqual(self.one("SELECT count(*) FROM wheel_profile_points WHERE wheel_id = 'BAD'"), 0)

    def test_storing_again_replaces_every_row(self):
        """A wheel imported again under its id, and a crossing stored again with its scan date,
        keep only the new rows: the old points and profiles are deleted (also without PRAGMA
        foreign_keys, which is per connection and off in this one)."""
        self.assertEqual(self.one("PRAGMA foreign_keys"), 0)
        path = os.path.join(self.tmp, "again.csv")
        for n in (300, 120):
            ys = np.linspace(-0.07, 0.065, n)
            with open(path, "w") as f:
                f.write("y,z\n" + "".join("%.9f,%.9f\n" % (y, s1002_mm(1000 * y) / 1000) for y in ys))
            self.assertEqual(self.one("SELECT geo_import_wheel_csv('AGAIN', ?)", path), n)
            self.assertEqual(self.one("SELECT count(*) FROM wheel_profile_points WHERE wheel_id = 'AGAIN'"), n)
            self.assertEqual(self.one("SELECT points FROM wheel_profiles WHERE wheel_id = 'AGAIN'"), n)
        count = "SELECT (SELECT count(*) FROM crossing_scans WHERE crossing_id = 'TWICE'), " \
                "(SELECT count(*) FROM crossing_profiles WHERE crossing_id = 'TWICE')"
        self.conn.execute("SELECT geo_store_nominal_crossing('TWICE')")
        first = self.conn.execute(count).fetchone()
        self.assertEqual(first[0], 1)
        self.assertGreater(first[1], 100)
        self.conn.execute("SELECT geo_store_nominal_crossing('TWICE')")
        self.assertEqual(self.conn.execute(count).fetchone(), first)

    def test_imports_join_the_callers_transaction(self):
        # Inside a caller's transaction the imports' writes are the caller's to commit or roll
        # back, with the caller's own writes; they used to COMMIT the caller's transaction.
        path = os.path.join(self.tmp, "tx-wheel.csv")
        ys = np.linspace(-0.07, 0.065, 136)
        with open(path, "w") as f:
            f.write("".join("%.9f,%.9f\n" % (y, s1002_mm(1000 * y) / 1000) for y in ys))
        conn = connect()
        conn.isolation_level = None
        conn.execute("SELECT railcm_migrate()").fetchall()
        count = lambda sql: conn.execute(sql).fetchone()[0]
        for end in ("ROLLBACK", "COMMIT"):
            conn.execute("BEGIN")
            conn.execute("INSERT INTO crossings (crossing_id) VALUES ('TX')")
            self.assertEqual(count("SELECT geo_load_wheel_set()"), 19)
            self.assertEqual(count("SELECT geo_import_wheel_csv('TX WHEEL', '%s')" % path), 136)
            self.assertTrue(conn.in_transaction, "an import ended the caller's transaction")
            conn.execute(end)
            kept = 1 if end == "COMMIT" else 0
            self.assertEqual(count("SELECT count(*) FROM crossings WHERE crossing_id = 'TX'"), kept)
            self.assertEqual(count("SELECT count(*) FROM wheel_profiles"), 20 * kept)
            self.assertEqual(count("SELECT count(*) FROM wheel_profile_points WHERE wheel_id = 'TX WHEEL'"), 136 * kept)
        # A failed import inside the caller's transaction leaves the caller's writes as they were.
        conn.execute("BEGIN")
        conn.execute("INSERT INTO crossings (crossing_id) VALUES ('TX2')")
        with self.assertRaises(sqlite3.OperationalError):
            conn.execute("SELECT geo_import_wheel_csv('TX BAD', '%s')" % os.path.join(self.tmp, "missing.csv")).fetchall()
        self.assertTrue(conn.in_transaction)
        self.assertEqual(count("SELECT count(*) FROM crossings WHERE crossing_id = 'TX2'"), 1)
        # ... also when it fails inside its savepoint, after some of its rows were written.
        conn.execute("CREATE TEMP TRIGGER boom BEFORE INSERT ON wheel_profile_points WHEN NEW.wheel_id = 'BOOM' "
                     "AND (SELECT count(*) FROM wheel_profile_points WHERE wheel_id = 'BOOM') >= 100 "
                     "BEGIN SELECT RAISE(ABORT, 'boom'); END")
        with self.assertRaises(sqlite3.OperationalError) as e:
            conn.execute("SELECT geo_import_wheel_csv('BOOM', '%s')" % path).fetchall()
        self.assertIn("boom", str(e.exception))
        self.assertTrue(conn.in_transaction)
        self.assertEqual(count("SELECT count(*) FROM wheel_profile_points WHERE wheel_id = 'BOOM'"), 0)
        self.assertEqual(count("SELECT count(*) FROM wheel_profiles WHERE wheel_id = 'BOOM'"), 0)
        self.assertEqual(count("SELECT count(*) FROM crossings WHERE crossing_id = 'TX2'"), 1)
        conn.execute("ROLLBACK")
        conn.close()

    def test_kinematics_against_its_own_trajectory(self):
        rows = self.conn.execute("SELECT x, z, rail FROM geo_trajectory('DESIGN', 'S1002')").fetchall()
        x = np.array([r[0] for r in rows])
        z = np.array([r[1] for r in rows])
        rail = [r[2] for r in rows]
        self.assertTrue(np.all(np.diff(x) > 0))
        self.assertEqual(rail[0], "wing")
        self.assertEqual(rail[-1], "nose")
        switch = max(i for i in range(1, len(rail)) if rail[i] == "nose" and rail[i - 1] == "wing")
        xt = self.one("SELECT geo_transition('DESIGN', 'S1002')")
        self.assertTrue(x[switch - 1] <= xt <= x[switch], (x[switch - 1], xt, x[switch]))
        self.assertTrue(0.15 <= xt <= 0.50, xt)  # the Must show: 15-50 cm after the nose tip
        before = (x >= xt - 0.15) & (x <= xt)
        after = (x >= xt) & (x <= xt + 0.15)
        s1 = np.polyfit(x[before], z[before], 1)[0]
        s2 = np.polyfit(x[after], z[after], 1)[0]
        self.assertAlmostEqual(self.one("SELECT geo_dip_angle('DESIGN', 'S1002')"), math.atan(s2) - math.atan(s1),
                               delta=2e-5)
        # Hollow-worn wheels pass later; the trailing move gives the same rigid kinematics.
        for k in (1, 2, 3):
            self.assertGreater(self.one("SELECT geo_transition('DESIGN', ?)", "HOLLOW%d" % k), xt)
        self.assertEqual(self.one("SELECT geo_dip_angle('DESIGN', 'S1002', 'trailing')"),
                         self.one("SELECT geo_dip_angle('DESIGN', 'S1002', 'facing')"))

    def test_fatigue_area_over_the_wheel_set(self):
        import json
        wheels = [r[0] for r in self.conn.execute("SELECT wheel_id FROM wheel_profiles")]
        t = sorted(self.one("SELECT geo_transition('DESIGN', ?)", w) for w in wheels)
        for share in (0.5, 0.9):
            a = json.loads(self.one("SELECT geo_fatigue_area('DESIGN', 'facing', ?)", share))
            k = math.ceil(share * len(t) - 1e-9)
            best = min(t[i + k - 1] - t[i] for i in range(len(t) - k + 1))
            self.assertAlmostEqual(a["length"], best, delta=1e-9)
            self.assertEqual(a["wheels"], len(t))
            self.assertGreaterEqual(a["inside"], k)

    def test_height_difference_closed_form(self):
        # Nominal crossing at x = 0.3 m: nose top -6 mm * (1 - 0.3 / X), X = 18.5 * (74.7 - 12) mm
        # where the nose reaches the top of rail (fixtures/geometry/nominal_crossing.md), 7.5 mm
        # from the nose's running edge (y = -32.5 mm) on its 13 mm corner; the wing rail's top at
        # ToR there (y = +55 mm is 18.3 mm from its gauge edge).
        top = -6.0 * (1 - 0.3 / (18.5 * (0.0747 - 0.012)))
        nose = top - (13 - math.sqrt(13 ** 2 - (13 - 7.5) ** 2))
        self.assertAlmostEqual(self.one("SELECT geo_height_difference('DESIGN', 0.3)"), -nose / 1000, delta=2e-7)
        with self.assertRaises(sqlite3.OperationalError) as e:
            self.one("SELECT geo_height_difference('DESIGN', -0.5)")
        self.assertIn("before the nose tip", str(e.exception))

    def test_errors_and_direct_only(self):
        for sql, message in (("SELECT geo_transition('NO SUCH', 'S1002')", "no stored scan"),
                             ("SELECT geo_dip_angle('DESIGN', 'NO SUCH')", "not in wheel_profiles"),
                             ("SELECT geo_dip_angle('DESIGN', 'S1002', 'sideways')", "'facing' or 'trailing'"),
                             ("SELECT geo_cone_angle('NO SUCH')", "not in wheel_profiles")):
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.one(sql)
            self.assertIn(message, str(e.exception))
        self.assertIsNone(self.one("SELECT geo_dip_angle(NULL, 'S1002')"))
        # DIRECTONLY: not from a view.
        self.conn.execute("CREATE VIEW phi AS SELECT geo_cone_angle('S1002') AS phi")
        self.conn.execute("CREATE VIEW traj AS SELECT count(*) AS n FROM geo_trajectory('DESIGN', 'S1002')")
        for view, name in (("phi", "geo_cone_angle"), ("traj", "virtual table \"geo_trajectory\"")):
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.one("SELECT * FROM " + view)
            self.assertIn("unsafe use of " + name, str(e.exception))

    def test_scan_import_all_or_nothing_and_like_the_design(self):
        cloud = os.path.join(self.tmp, "nominal.ply")
        subprocess.run([GEOMETRY, "cloud", "NOMINAL", cloud], check=True, capture_output=True)
        summary = self.one("SELECT geo_import_scan('SCANNED', 1559606400, ?)", cloud)
        self.assertIn('"stations":', summary)
        coverage = self.one("SELECT coverage FROM crossing_scans WHERE crossing_id = 'SCANNED'")
        self.assertTrue(0.85 < coverage < 0.95, coverage)  # the generator leaves >= 7 % in holes
        self.assertEqual(self.one("SELECT count(*) FROM crossing_profiles WHERE crossing_id = 'SCANNED'"),
                         self.one("SELECT stations FROM crossing_scans WHERE crossing_id = 'SCANNED'"))
        # The scanned nominal crossing gives the design's kinematics (holes, noise and all).
        for wheel in ("S1002", "WORN01", "WORN15", "HOLLOW3"):
            self.assertAlmostEqual(self.one("SELECT geo_transition('SCANNED', ?)", wheel),
                                   self.one("SELECT geo_transition('DESIGN', ?)", wheel), delta=0.01, msg=wheel)
            self.assertAlmostEqual(self.one("SELECT geo_dip_angle('SCANNED', ?)", wheel),
                                   self.one("SELECT geo_dip_angle('DESIGN', ?)", wheel), delta=1.0e-3, msg=wheel)
        # Bad files: an error naming the problem, nothing stored.
        junk = os.path.join(self.tmp, "junk.ply")
        with open(junk, "wb") as f:
            f.write(b"ply\nformat binary_big_endian 1.0\nend_header\n")
        plate = os.path.join(self.tmp, "plate.xyz")
        with open(plate, "w") as f:
            for i in range(1000):
                for j in range(200):
                    f.write("%.4f %.5f 0\n" % (i * 1e-3, j * 5e-4))
        empty = os.path.join(self.tmp, "empty.xyz")
        open(empty, "w").close()
        for path, message in ((junk, "binary_big_endian"), (plate, "no recognisable crossing"), (empty, "no points"),
                              (os.path.join(self.tmp, "missing.ply"), "cannot be opened")):
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.one("SELECT geo_import_scan('BAD', 1, ?)", path)
            self.assertIn(message, str(e.exception))
            self.assertEqual(self.one("SELECT count(*) FROM crossing_scans WHERE crossing_id = 'BAD'"), 0)
            self.assertEqual(self.one("SELECT count(*) FROM crossing_profiles WHERE crossing_id = 'BAD'"), 0)

    def test_simulator_with_stored_geometry(self):
        import json
        s = json.loads(self.one("""SELECT mbs_summary('{"crossing_id": "DESIGN", "wheel_id": "S1002"}')"""))
        self.assertAlmostEqual(s["dip_angle"], self.one("SELECT geo_dip_angle('DESIGN', 'S1002')"), delta=1e-9)
        self.assertAlmostEqual(s["transition"], self.one("SELECT geo_transition('DESIGN', 'S1002')"), delta=1e-9)
        self.assertGreater(s["q_max"], 15500 * 9.80665 / 2)  # more than the static wheel load
        for params, message in (('{"crossing_id": "DESIGN"}', "go together"),
                                ('{"crossing_id": "DESIGN", "wheel_id": "S1002", "dip_angle": 0.01}', "cannot be combined"),
                                ('{"crossing_id": "DESIGN", "wheel_id": "S1002", "direction": "trailing", "move": "facing"}',
                                 "contradicts"),
                                ('{"crossing_id": "DESIGN", "wheel_id": "NO SUCH"}', "not in wheel_profiles")):
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.one("SELECT mbs_summary(?)", params)
            self.assertIn(message, str(e.exception))


if __name__ == "__main__":
    unittest.main()
