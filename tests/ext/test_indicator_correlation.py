"""Pearson(C_{1-0.2 m,v}, Q_max) over the nominal reference runs of all six fixture crossings
(issue 6; the paper's Figure 16: 0.98). The six crossings of fixtures/crossings.csv, their scanned
fixture geometry (fixtures/geometry/load-geometry), the 19 wheels, mbs_reference's nominal set at
its default resolution (each crossing's design, dominant speed, move and sensor position), then
v_indicator_correlation, checked against numpy on the stored rows. Release only (114
simulations, about 30 s on two cores, plus the seven scans)."""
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


if __name__ == "__main__":
    unittest.main()
