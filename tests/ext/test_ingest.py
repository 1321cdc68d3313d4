"""railcm-ingest: imports csv, f32 and i16 files from a manifest, reports bad files by name and
line and skips them with nothing half-stored, and re-importing changes nothing."""
import os
import shutil
import sqlite3
import struct
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR

INGEST = os.path.join(SOURCE_DIR, "scripts", "railcm-ingest")
T0 = 1767225600  # 2026-01-01T00:00:00Z, Unix s: the manifests' times are T0 + k * 600


class IngestTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-ingest-")
        self.db = os.path.join(self.tmp, "db.sqlite")
        subprocess.run(["sqlite3", "-bail", self.db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"],
                       check=True, capture_output=True)
        self.signal = np.sin(np.arange(400) / 7.0) * 3.0
        with open(os.path.join(self.tmp, "good.csv"), "w") as f:
            f.write("time,acceleration\n" + "".join("%g,%r\n" % (i / 2000, v) for i, v in enumerate(self.signal)))
        np.asarray(self.signal, "<f4").tofile(os.path.join(self.tmp, "good.f32"))
        counts = np.round(self.signal / 0.01).astype("<i2")
        counts.tofile(os.path.join(self.tmp, "good.i16"))
        with open(os.path.join(self.tmp, "bad.csv"), "w") as f:
            f.write("t,a\n0,1\n0.0005,oops\n")
        with open(os.path.join(self.tmp, "odd.f32"), "wb") as f:
            f.write(b"\x00\x00\x80\x3f\x00")
        with open(os.path.join(self.tmp, "manifest.csv"), "w") as f:
            f.write("file,crossing_id,t_start,fs,scale,format\n"
                    + "".join("%s,%s,%d,2000,%s,\n" % (name, crossing, T0 + k * 600, scale) for k, (name, crossing, scale)
                              in enumerate([("good.csv", "X 1", ""), ("good.f32", "X 1", ""), ("good.i16", "X 1", "0.01"),
                                            ("bad.csv", "X 1", ""), ("odd.f32", "X 1", ""), ("good.f32", "NO SUCH", ""),
                                            ("missing.f32", "X 1", "")])))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def ingest(self):
        env = dict(os.environ, RAILCM_EXT=EXT)
        return subprocess.run([INGEST, self.db, os.path.join(self.tmp, "manifest.csv")], capture_output=True,
                              text=True, env=env)

    def test_imports_good_files_and_reports_bad_ones(self):
        done = self.ingest()
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertIn("bad.csv (manifest line 5): ts_from_csv: line 3, column 2: 'oops'", done.stderr)
        self.assertIn("odd.f32 (manifest line 6)", done.stderr)
        self.assertIn("divisible by 4, found 5", done.stderr)
        self.assertIn("unknown crossing 'NO SUCH'", done.stderr)
        self.assertIn("missing.f32 (manifest line 8): no such file", done.stderr)
        self.assertIn("7 rows: 3 imported, 0 already present, 4 refused", done.stderr)
        conn = sqlite3.connect(self.db)
        rows = conn.execute("SELECT t_start, accel FROM passages ORDER BY t_start").fetchall()
        conn.close()
        self.assertEqual([r[0] for r in rows], [T0, T0 + 600, T0 + 1200], "nothing of a bad file stays behind")
        for t, blob in rows:
            values = np.frombuffer(blob, "<f4")
            tolerance = 0.005 + 1e-6 if t == T0 + 1200 else 1e-6  # int16 quantisation at 0.01 m/s² per count
            np.testing.assert_allclose(values, self.signal, atol=tolerance * 3)

    def test_reimport_changes_nothing(self):
        self.ingest()
        conn = sqlite3.connect(self.db)
        before = conn.execute("SELECT count(*), total(length(accel)) FROM passages").fetchone()
        conn.close()
        done = self.ingest()
        self.assertIn("7 rows: 0 imported, 3 already present, 4 refused", done.stderr)
        conn = sqlite3.connect(self.db)
        self.assertEqual(conn.execute("SELECT count(*), total(length(accel)) FROM passages").fetchone(), before)
        conn.close()


if __name__ == "__main__":
    unittest.main()
