"""cm_refresh's pipeline (passages read ahead on the connection's thread, computed by a pool of
workers in any order, each batch written in one transaction once all of it is computed) gives
exactly the rows of a refresh one passage per batch, whatever the batch size; each passage's row
is that passage's (cm_metrics on the same recording, one at a time on the connection); the
rollups are those recomputed here from the rows; bad recordings get their row and message."""
import json
import math
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, synth_database

METRIC_COLUMNS = ("passage_id, method_version, train_type, flags, saturated, speed, t0, t1, peak_u, peak_v, "
                  "peak_a, c_u, c_v, c_a, lambda1, lambda2, f_highpass, note, used_known")
DAY = 86400
FLAG_NAMES = {1: "too_short", 2: "no_axles", 4: "no_cabin_car", 8: "speed_out_of_range", 16: "noisy",
              32: "saturated", 64: "no_reconstruction", 256: "unknown_train", 512: "type_disagrees"}


def refresh(db, batch=None):
    """Runs cm_refresh([batch]) in the sqlite3 shell; returns its JSON summary without the seconds."""
    sql = "SELECT cm_refresh(%d)" % batch if batch else "SELECT cm_refresh()"
    done = subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], sql], capture_output=True, text=True,
                          timeout=600)
    if done.returncode != 0:
        raise AssertionError("cm_refresh failed (%d): %s" % (done.returncode, done.stderr))
    summary = json.loads(done.stdout)
    del summary["seconds"]
    return summary


def state(db):
    """Every row the refresh writes (computed_at aside), in a fixed order."""
    conn = sqlite3.connect(db)
    rows = {
        "metrics": conn.execute("SELECT %s FROM passage_metrics ORDER BY passage_id" % METRIC_COLUMNS).fetchall(),
        "daily": conn.execute("SELECT * FROM crossing_daily ORDER BY crossing_id, day").fetchall(),
        "alerts": conn.execute("SELECT * FROM alerts ORDER BY alert_id").fetchall(),
        "alert_state": conn.execute("SELECT * FROM alert_state").fetchall(),
    }
    conn.close()
    return rows


class RefreshPipelineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-pipeline-")
        # 6 fixture crossings x 30 passages over 3 days: X2 sets and other trains, a saturated
        # crossing; more passages than the read-ahead (64), so that batches of 5 are many in flight.
        cls.fresh = synth_database(cls.tmp, 30, 4, 3)
        conn = sqlite3.connect(cls.fresh)
        crossing, t_last = conn.execute("SELECT crossing_id, max(t_start) FROM passages").fetchone()
        # Every 7th passage with a known speed (the refresh then uses it), and three bad recordings.
        conn.execute("UPDATE passages SET known_speed = 44.0 WHERE passage_id % 7 = 0")
        bad = [b"\x00\x00\x00\x00" * 2 + np.array([np.inf], dtype="<f4").tobytes() + b"\x00" * 8,  # sample 2 inf
               b"\x00" * 5,  # not a whole number of float32 samples
               b""]  # no sample at all: too short, not an error
        for k, blob in enumerate(bad):
            conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel) VALUES (?, ?, 2000, ?)",
                         (crossing, t_last + 60 * (k + 1), blob))
        conn.commit()
        cls.passages = conn.execute("SELECT count(*) FROM passages").fetchone()[0]
        conn.close()
        cls.runs = {}
        for batch in (1, None, 5):
            db = os.path.join(cls.tmp, "batch-%s.db" % (batch or "default"))
            shutil.copy(cls.fresh, db)
            cls.runs[batch] = (refresh(db, batch), state(db))
        cls.pipelined = os.path.join(cls.tmp, "batch-default.db")  # 128 a batch: many passages in flight

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_every_batch_size_gives_the_same_rows(self):
        summary_1, rows_1 = self.runs[1]
        self.assertEqual(len(rows_1["metrics"]), self.passages)
        self.assertGreater(len(rows_1["daily"]), 6)
        for batch in (None, 5):
            summary, rows = self.runs[batch]
            for table in rows_1:
                self.assertEqual(rows[table], rows_1[table], "%s: batch %s differs from batch 1" % (table, batch))
            self.assertEqual(summary, summary_1)

    def test_each_row_is_its_own_passage(self):
        # cm_metrics computes one recording at a time on the connection: a row computed for
        # another passage of the batch would differ (cm_metrics prints 10 significant digits).
        conn = sqlite3.connect(self.pipelined)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        rows = conn.execute(
            "SELECT m.passage_id, cm_metrics(p.accel, p.fs, c.sensor_range_g), m.train_type, m.flags, m.saturated, "
            "m.speed, m.t0, m.t1, m.peak_u, m.peak_v, m.peak_a, m.c_u, m.c_v, m.c_a, m.f_highpass, m.note "
            "FROM passage_metrics AS m JOIN passages AS p USING (passage_id) JOIN crossings AS c USING (crossing_id) "
            "WHERE p.known_speed IS NULL AND length(p.accel) >= 4000 ORDER BY m.passage_id").fetchall()
        conn.close()
        self.assertGreater(len(rows), 100)
        kinds = set()
        for row in rows:
            expected = json.loads(row[1])
            actual = dict(zip(("train_type", "flags", "saturated", "speed", "t0", "t1", "peak_u", "peak_v", "peak_a",
                               "c_u", "c_v", "c_a", "f_highpass", "note"), row[2:]))
            kinds.add((actual["train_type"], actual["saturated"]))
            for key, value in actual.items():
                want = expected[key]
                if isinstance(want, float) and value is not None:
                    self.assertTrue(math.isclose(value, want, rel_tol=1e-9),
                                    "passage %d %s: row %r, cm_metrics %r" % (row[0], key, value, want))
                else:
                    self.assertEqual(value, want, "passage %d %s: row %r, cm_metrics %r" % (row[0], key, value, want))
        self.assertIn(("X2", 0), kinds)
        self.assertIn(("X2", 1), kinds, "a saturated X2 passage among them")
        self.assertTrue(any(kind != "X2" for kind, _ in kinds), "another train among them")

    def test_rollups_are_the_rows_rolled_up(self):
        conn = sqlite3.connect(self.pipelined)
        rows = conn.execute(
            "SELECT p.crossing_id, p.sensor_id, m.train_type, p.t_start, m.saturated, m.speed, m.c_u, m.c_v, m.c_a, "
            "m.peak_u, c.line_speed, t.reference_speed "
            "FROM passages AS p JOIN passage_metrics AS m USING (passage_id) JOIN crossings AS c USING (crossing_id) "
            "LEFT JOIN train_types AS t ON t.train_type_id = m.train_type"
        ).fetchall()
        daily = conn.execute("SELECT crossing_id, sensor_id, train_type, day, passages, saturated, comparable, speed_mean, "
                             "c_u_mean, c_u_median, c_u_p95, c_v_mean, c_v_median, c_v_p95, c_a_mean, c_a_median, c_a_p95, "
                             "peak_u_mean FROM crossing_daily").fetchall()
        conn.close()
        # One row per crossing, sensor, train type and day; comparable near the type's reference
        # speed: the line speed for X2, else the lower of it and the catalogue's (none: nothing).
        expected = {}
        for crossing, sensor, train_type, t, saturated, speed, c_u, c_v, c_a, peak_u, line_speed, type_speed in rows:
            day = expected.setdefault((crossing, sensor, train_type, int(t // DAY) * DAY),
                                      {"n": 0, "sat": 0, "comparable": []})
            day["n"] += 1
            day["sat"] += saturated
            reference = line_speed if train_type == "X2" else (min(line_speed, type_speed) if type_speed else None)
            if (not saturated and None not in (c_u, c_v, c_a) and reference
                    and abs(speed / reference - 1) <= 0.05):
                day["comparable"].append((speed, c_u, c_v, c_a, peak_u))
        self.assertEqual(sorted(tuple(r[:4]) for r in daily), sorted(expected))
        self.assertGreater(len({r[2] for r in daily}), 1, "rollups of more than one train type")
        with_values = 0
        for row in daily:
            r = (row[:4],) + tuple(row[4:])  # (crossing, sensor, type, day), passages, saturated, comparable, ...
            day = expected[r[0]]
            self.assertEqual(r[1:4], (day["n"], day["sat"], len(day["comparable"])), "day %r" % (r[0],))
            if not day["comparable"]:
                self.assertEqual(r[4:], (None,) * 11)
                continue
            with_values += 1
            values = np.array(day["comparable"])
            want = [values[:, 0].mean()]
            for k in (1, 2, 3):
                want += [values[:, k].mean(), np.percentile(values[:, k], 50), np.percentile(values[:, k], 95)]
            want.append(values[:, 4].mean())
            np.testing.assert_allclose(r[4:], want, rtol=1e-12, err_msg="day %r" % (r[0],))
        self.assertGreater(with_values, 3)

    def test_bad_recordings_get_their_row_and_message(self):
        conn = sqlite3.connect(self.pipelined)
        rows = conn.execute("SELECT length(p.accel), m.train_type, m.flags, m.error, m.c_v, m.note FROM passages AS p "
                            "JOIN passage_metrics AS m USING (passage_id) WHERE length(p.accel) < 100 "
                            "ORDER BY length(p.accel)").fetchall()
        conn.close()
        self.assertEqual([r[0] for r in rows], [0, 5, 20])
        empty, odd, infinite = rows
        # A recording that is not whole finite float32 samples: flags 128 ('failed'), the reason
        # in error, nothing measured, no note (the note is for values missing from a computed one).
        self.assertEqual(odd[1:3], ("unknown", 128))
        self.assertEqual(odd[3], "accel: invalid float32 BLOB length: must be divisible by 4, found 5")
        self.assertEqual(infinite[1:3], ("unknown", 128))
        self.assertTrue(infinite[3].startswith("accel: sample 2 is not finite"), infinite[3])
        self.assertIsNone(odd[5])
        self.assertEqual(empty[2] & 1, 1, "an empty recording is too short: %r" % (empty,))
        self.assertIsNone(empty[3])
        self.assertIsNone(empty[4])
        summary = self.runs[None][0]
        self.assertEqual(summary["done"], self.passages)
        self.assertEqual(summary["errors"], 2)
        conn = sqlite3.connect(self.pipelined)
        flags = [f for (f,) in conn.execute("SELECT flags FROM passage_metrics WHERE error IS NULL")]
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics WHERE error IS NOT NULL "
                                      "AND flags <> 128").fetchone()[0], 0)
        measured = conn.execute("SELECT count(c_v) FROM passage_metrics").fetchone()[0]
        conn.close()
        counts = {}
        for f in flags:
            for bit, name in FLAG_NAMES.items():
                if f & bit:
                    counts[name] = counts.get(name, 0) + 1
        self.assertEqual(summary["flags"], counts)
        self.assertEqual(summary["measured"], measured)


if __name__ == "__main__":
    unittest.main()
