"""Pearson(C_{1-0.2 m,v}, Q_max) over the nominal reference runs of all six fixture crossings
(issue 6; the paper's Figure 16: 0.98). The six crossings of fixtures/crossings.csv, their scanned
fixture geometry (fixtures/geometry/load-geometry), the 19 wheels, mbs_reference's nominal set at
its default resolution (each crossing's design, dominant speed, move and sensor position), then
v_indicator_correlation, checked against numpy on the stored rows. Then the paper's Figure 16
cases (mbs_figure16) for the first FIGURE16_WHEELS wheels over the same crossings and scans, with
both pad designs, into figure16_runs and v_figure16. Release only (114 + 48 simulations, about
45 s on two cores, plus the seven scans)."""
import json
import math
import os
import subprocess
import tempfile
import shutil
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, SOURCE_DIR
from test_reference import make_db

LOAD_GEOMETRY = os.path.join(SOURCE_DIR, "fixtures", "geometry", "load-geometry")
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
INDICATORS = ("c_u", "c_v", "c_a", "peak_u", "peak_v", "peak_a")
FIGURE16_WHEELS = 4


@unittest.skipIf(SANITIZED, "slow: Release only")
class IndicatorCorrelationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-correlation-")
        cls.db = os.path.join(cls.tmp, "ref.db")
        cls.conn = make_db(cls.db)
        subprocess.run([LOAD_GEOMETRY, cls.db, BUILD_DIR], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        cls.conn.execute("SELECT mbs_reference(crossing_id, '{\"parameter_set\": \"nominal\"}') FROM crossings").fetchall()
        cls.reference_rows = cls.conn.execute("SELECT * FROM mbs_runs ORDER BY run_id").fetchall()
        cls.figure16 = json.loads(cls.conn.execute(
            "SELECT mbs_figure16(?)", (json.dumps({"wheels": FIGURE16_WHEELS}),)).fetchone()[0])

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def view(self, scope, crossing):
        rows = self.conn.execute(
            "SELECT indicator, n, pearson FROM v_indicator_correlation WHERE parameter_set = 'nominal' "
            "AND scope = ? AND crossing_id IS ?", (scope, crossing)).fetchall()
        return {r[0]: (r[1], r[2]) for r in rows}

    def test_every_run_is_from_the_scanned_geometry(self):
        n, crossings, geometry = self.conn.execute(
            "SELECT count(*), count(DISTINCT crossing_id), sum(excitation = 'geometry') FROM mbs_runs "
            "WHERE parameter_set = 'nominal'").fetchone()
        self.assertEqual((n, crossings, geometry), (114, 6, 114))

    def test_pearson_cv_qmax_over_all_nominal_runs_at_least_0_9(self):
        rows = np.array(self.conn.execute(
            "SELECT q_max, " + ", ".join(INDICATORS) + " FROM mbs_runs WHERE parameter_set = 'nominal'").fetchall(),
            dtype=float)
        view = self.view("all", None)
        lines = []
        for k, name in enumerate(INDICATORS):
            expected = np.corrcoef(rows[:, 0], rows[:, k + 1])[0, 1]
            n, r = view[name]
            self.assertEqual(n, 114, name)
            self.assertAlmostEqual(r, expected, delta=1e-9, msg=name)
            lines.append("%s %.3f" % (name, r))
        print("\nall six, nominal (114 runs): " + ", ".join(lines))
        for crossing, in self.conn.execute("SELECT DISTINCT crossing_id FROM mbs_runs ORDER BY 1").fetchall():
            v = self.view("crossing", crossing)
            print("  %-8s C_v %.3f, peak v %.3f" % (crossing, v["c_v"][1], v["peak_v"][1]))
            self.assertEqual(v["c_v"][0], 19, crossing)
            self.assertIn("peak_v", v, crossing)
        # The Must show (the paper's Figure 16: 0.98).
        self.assertGreaterEqual(view["c_v"][1], 0.9, "Pearson(C_v, Q_max) over all nominal runs")

    def test_figure16_runs_every_crossing_with_both_pad_designs_at_160_kmh(self):
        self.assertEqual((self.figure16["runs"], self.figure16["computed"]), (6 * 2 * FIGURE16_WHEELS,) * 2,
                         self.figure16)
        rows = self.conn.execute(
            "SELECT pad_design, count(*), count(DISTINCT crossing_id), count(DISTINCT wheel_id), min(speed), "
            "max(speed), sum(excitation = 'geometry') FROM figure16_runs GROUP BY pad_design ORDER BY 1").fetchall()
        n = 6 * FIGURE16_WHEELS
        for design, runs, crossings, wheels, v_min, v_max, geometry in rows:
            self.assertEqual((runs, crossings, wheels, geometry), (n, 6, FIGURE16_WHEELS, n), design)
            self.assertAlmostEqual(v_min, 160 / 3.6, places=9)
            self.assertAlmostEqual(v_max, 160 / 3.6, places=9)
        self.assertEqual([r[0] for r in rows], ["EV-60E", "UIC60"])
        # Each run carries its pad design's pads, whatever the crossing's own design.
        for design, stiffness in self.conn.execute("SELECT design_id, pad_stiffness FROM designs "
                                                   "WHERE design_id IN ('UIC60', 'EV-60E')").fetchall():
            for params, in self.conn.execute("SELECT params_json FROM figure16_runs WHERE pad_design = ?", (design,)):
                self.assertAlmostEqual(json.loads(params)["pad_stiffness"], stiffness, delta=1e-6 * stiffness)
        # The reference sets are not disturbed.
        self.assertEqual(self.conn.execute("SELECT * FROM mbs_runs ORDER BY run_id").fetchall(), self.reference_rows)
        again = json.loads(self.conn.execute(
            "SELECT mbs_figure16(?)", (json.dumps({"wheels": FIGURE16_WHEELS}),)).fetchone()[0])
        self.assertEqual((again["computed"], again["skipped"]), (0, 6 * 2 * FIGURE16_WHEELS), again)

    def test_soft_pads_lower_the_impact_force_of_every_wheel(self):
        # The paper's Figure 16 d-f against a-c: the resilient pad narrows the range of Q_max.
        pairs = self.conn.execute(
            "SELECT s.q_max, f.q_max FROM figure16_runs AS s JOIN figure16_runs AS f USING (crossing_id, wheel_id) "
            "WHERE s.pad_design = 'EV-60E' AND f.pad_design = 'UIC60'").fetchall()
        self.assertEqual(len(pairs), 6 * FIGURE16_WHEELS)
        for soft, stiff in pairs:
            self.assertLess(soft, stiff)
        spans = dict(self.conn.execute("SELECT pad_design, max(q_max) - min(q_max) FROM figure16_runs "
                                       "GROUP BY pad_design").fetchall())
        self.assertLess(spans["EV-60E"], spans["UIC60"])

    def test_figure16_view_against_numpy(self):
        lines = []
        for design in ("UIC60", "EV-60E"):
            rows = np.array(self.conn.execute(
                "SELECT q_max, " + ", ".join(INDICATORS) + " FROM figure16_runs WHERE pad_design = ?",
                (design,)).fetchall(), dtype=float)
            view = {r[0]: r[1:] for r in self.conn.execute(
                "SELECT indicator, n, pearson, linreg_mean_error FROM v_figure16 WHERE pad_design = ?", (design,))}
            self.assertEqual(sorted(view), sorted(INDICATORS))
            for k, name in enumerate(INDICATORS):
                x, y = rows[:, k + 1], rows[:, 0]
                n, r, error = view[name]
                self.assertEqual(n, 6 * FIGURE16_WHEELS)
                self.assertAlmostEqual(r, np.corrcoef(x, y)[0, 1], delta=1e-9, msg=(design, name))
                slope, intercept = np.polyfit(x, y, 1)
                fit = intercept + slope * x
                self.assertAlmostEqual(error, np.mean(np.abs(y - fit) / np.abs(fit)), delta=1e-9, msg=(design, name))
                self.assertTrue(math.isfinite(r))
            lines.append("%s: %s" % (design, ", ".join("%s %.3f" % (name, view[name][1]) for name in INDICATORS)))
        print("\nFigure 16 cases, first %d wheels: %s" % (FIGURE16_WHEELS, "; ".join(lines)))


if __name__ == "__main__":
    unittest.main()
