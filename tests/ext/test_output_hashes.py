"""Outputs pinned by hash (tests/ext/output_hashes.json), so that a refactoring that changes no
behaviour is seen to change no output: the refresh (every column of passage_metrics and
crossing_daily but the time it ran) on railcm-synth's passages of the six fixture crossings, and
a reference set (mbs_runs but its timings), the same on one worker thread and on two. The
calibration's is pinned in test_calibration.py.
A commit that changes behaviour on purpose updates the file (RAILCM_UPDATE_HASHES=1 rewrites
it) and says why. Release only: the sanitized build's floating point may differ in the last bit."""
import os
import shutil
import tempfile
import unittest

from railcm_test_util import SANITIZED, check_output_hash, connect, synth_database
from test_reference import make_db

REFERENCE_OPTIONS = '{"parameter_set": "nominal", "wheels": 3, "time_step": 1.25e-4, "element_length": 0.3}'


def stable_columns(conn, table, leave_out):
    names = [r[1] for r in conn.execute("PRAGMA table_info(%s)" % table)]
    return ", ".join(n for n in names if n not in leave_out)


def check_refresh_outputs(test, conn):
    """The refreshed passages' metrics and rollups against their pinned hashes."""
    metrics = conn.execute("SELECT %s FROM passage_metrics ORDER BY passage_id" %
                           stable_columns(conn, "passage_metrics", {"computed_at"})).fetchall()
    test.assertGreaterEqual(len(metrics), 24)
    check_output_hash(test, "refresh.passage_metrics", metrics)
    daily = conn.execute("SELECT %s FROM crossing_daily ORDER BY crossing_id, sensor_id, day, train_type" %
                         stable_columns(conn, "crossing_daily", set())).fetchall()
    test.assertGreater(len(daily), 0)
    check_output_hash(test, "refresh.crossing_daily", daily)


@unittest.skipIf(SANITIZED, "the pinned hashes are the Release build's")
class OutputHashes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-hashes-")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_refresh(self):
        conn = connect(synth_database(self.tmp, 4, 2024, 2), autocommit=True)
        conn.execute("SELECT cm_refresh()").fetchall()
        check_refresh_outputs(self, conn)
        conn.close()

    def test_reference_set(self):
        conn = make_db(os.path.join(self.tmp, "ref.db"))
        conn.execute("SELECT mbs_reference('SG 21A', ?)", (REFERENCE_OPTIONS,)).fetchall()
        runs = conn.execute("SELECT %s FROM mbs_runs ORDER BY crossing_id, wheel_id, parameter_set" %
                            stable_columns(conn, "mbs_runs", {"run_id", "run_seconds", "computed_at"})).fetchall()
        self.assertEqual(len(runs), 3)
        check_output_hash(self, "reference.mbs_runs", runs)
        conn.close()

    def test_reference_set_does_not_depend_on_the_worker_threads(self):
        rows = []
        for threads in (1, 2):
            conn = make_db(os.path.join(self.tmp, "threads%d.db" % threads))
            options = REFERENCE_OPTIONS[:-1] + ', "threads": %d}' % threads
            conn.execute("SELECT mbs_reference('SG 21A', ?)", (options,)).fetchall()
            rows.append(conn.execute("SELECT %s FROM mbs_runs ORDER BY wheel_id" % stable_columns(
                conn, "mbs_runs", {"run_id", "run_seconds", "computed_at"})).fetchall())
            conn.close()
        self.assertEqual(len(rows[0]), 3)
        self.assertEqual(rows[0], rows[1])


if __name__ == "__main__":
    unittest.main()
