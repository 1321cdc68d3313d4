"""Mixed traffic through the refresh (issue 22): railcm-synth's passages of every catalogue type
and of trains in no catalogue, ingested with the type the source reported (the manifest's
truth), refreshed. No passage of another type enters the X2 rows, rollups or alerts; a passage
not recognised has no speed and the unknown_train flag; a recognised type never disagrees with
the reported one (so flag 512 is never set); every X2 rollup counts exactly its recognised X2
passages."""
import json
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

from railcm_test_util import EXT, synth_database

FLAG_UNKNOWN_TRAIN = 256
FLAG_TYPE_DISAGREES = 512


class MixedTrafficTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-mixed-")
        cls.db = synth_database(cls.tmp, 30, 7, 5)
        done = subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            raise AssertionError("cm_refresh failed: " + done.stderr)
        cls.summary = json.loads(done.stdout)
        cls.conn = sqlite3.connect(cls.db)

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def rows(self, sql, *params):
        return self.conn.execute(sql, params).fetchall()

    def test_the_traffic_is_mixed(self):
        reported = dict(self.rows("SELECT train_type, count(*) FROM passages GROUP BY train_type"))
        self.assertGreater(reported.get("X2", 0), 100, reported)
        self.assertGreaterEqual(len(reported), 4, reported)
        self.assertGreater(reported.get("unknown", 0), 0, reported)  # trains in no catalogue

    def test_no_other_train_is_read_as_an_x2(self):
        wrong = self.rows("SELECT p.passage_id, p.train_type FROM passage_metrics AS m JOIN passages AS p USING (passage_id)"
                          " WHERE m.train_type = 'X2' AND p.train_type IS NOT 'X2'")
        self.assertEqual(wrong, [])

    def test_a_recognised_type_is_the_reported_one(self):
        wrong = self.rows("SELECT p.passage_id, p.train_type, m.train_type FROM passage_metrics AS m"
                          " JOIN passages AS p USING (passage_id)"
                          " WHERE m.train_type <> 'unknown' AND m.train_type IS NOT p.train_type")
        self.assertEqual(wrong, [])
        self.assertEqual(self.rows("SELECT count(*) FROM passage_metrics WHERE flags & ?", FLAG_TYPE_DISAGREES),
                         [(0,)])

    def test_an_unknown_train_has_no_speed_and_its_flag(self):
        unknown = self.rows("SELECT speed, flags & ?, note FROM passage_metrics WHERE train_type = 'unknown'",
                            FLAG_UNKNOWN_TRAIN)
        self.assertGreater(len(unknown), 0)
        for speed, flag, note in unknown:
            self.assertIsNone(speed)
            self.assertEqual(flag, FLAG_UNKNOWN_TRAIN, note)
            self.assertTrue(note.startswith("not recognised"), note)
        # Every train of no catalogue type is among them.
        self.assertEqual(self.rows("SELECT count(*) FROM passage_metrics AS m JOIN passages AS p USING (passage_id)"
                                   " WHERE p.train_type = 'unknown' AND m.train_type <> 'unknown'"), [(0,)])

    def test_x2_rollups_count_exactly_the_recognised_x2_passages(self):
        rollup = dict(((c, d), n) for c, d, n in self.rows(
            "SELECT crossing_id, day, sum(passages) FROM crossing_daily WHERE train_type = 'X2' GROUP BY 1, 2"))
        counted = dict(((c, d), n) for c, d, n in self.rows(
            "SELECT p.crossing_id, CAST(p.t_start / 86400 AS INTEGER) * 86400, count(*) FROM passage_metrics AS m"
            " JOIN passages AS p USING (passage_id) WHERE m.train_type = 'X2' GROUP BY 1, 2"))
        self.assertEqual(rollup, counted)
        # Rules of one type are the X2's; silence and saturation rules cover every train (NULL).
        self.assertEqual(self.rows("SELECT count(*) FROM alerts WHERE train_type IS NOT NULL AND train_type <> 'X2'"),
                         [(0,)])


if __name__ == "__main__":
    unittest.main()
