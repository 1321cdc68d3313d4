"""Reference simulations from SQL (issue 6): mbs_reference writes one mbs_runs row per wheel and
parameter set, reproducible from its stored params_json through mbs_summary, skips unchanged
runs, recomputes changed ones, is interruptible without losing finished runs; the request queue
(mbs_process_requests, scripts/railcm-worker) records progress readable from another connection,
failures with their reason, and resumes after SIGKILL; the comparison views agree with numpy."""
import csv
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

from railcm_test_util import CROSSINGS_CSV, EXT, SOURCE_DIR, sigkill_when, connect as util_connect

SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
WORKER = os.path.join(SOURCE_DIR, "scripts", "railcm-worker")
# Cheap resolution for tests: the reference runs' numbers are not what is checked here.
CHEAP = {"time_step": 1.25e-4, "element_length": 0.3}


def connect(path):
    return util_connect(path, autocommit=True, timeout=30)


def make_db(path):
    """A database by sql/schema.sql with the six fixture crossings."""
    conn = connect(path)
    with open(SCHEMA, encoding="utf-8") as f:
        conn.executescript(f.read())
    with open(CROSSINGS_CSV, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            conn.execute("INSERT INTO crossings (crossing_id, design, direction, sensor_offset, line_speed) "
                         "VALUES (?, ?, ?, ?, ?)", (r["crossing_id"], r["design"], r["direction"],
                                                    float(r["sensor_offset"]), float(r["line_speed"])))
    return conn


def options(**extra):
    o = dict(CHEAP)
    o.update(extra)
    return json.dumps(o)


class ReferenceTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-reference-")
        self.db = os.path.join(self.tmp, "ref.db")
        self.conn = make_db(self.db)

    def tearDown(self):
        self.conn.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def runs(self, crossing="SG 21A"):
        return self.conn.execute("SELECT wheel_id, parameter_set, q_max, peak_u, peak_v, peak_a, c_u, c_v, c_a, "
                                 "params_json, input_hash, code_version, computed_at, calibration_id, speed "
                                 "FROM mbs_runs WHERE crossing_id = ? ORDER BY parameter_set, wheel_id",
                                 (crossing,)).fetchall()

    def test_runs_are_stored_reproducible_and_skipped_when_unchanged(self):
        summary = json.loads(self.conn.execute("SELECT mbs_reference('SG 21A', ?)", (options(wheels=2),)).fetchone()[0])
        self.assertEqual((summary["runs"], summary["computed"], summary["skipped"]), (2, 2, 0), summary)
        runs = self.runs()
        self.assertEqual([r[0] for r in runs], ["S1002", "WORN01"])
        for r in runs:
            # The stored parameters carry the crossing's dominant speed and sensor position ...
            params = json.loads(r[9])
            self.assertAlmostEqual(params["speed"], 44.4444, places=12)
            self.assertAlmostEqual(params["sensor_position"], 0.35, places=12)
            self.assertAlmostEqual(r[14], 44.4444, places=12)
            # ... and reproduce the stored numbers through other SQL paths: Q_max of the run by
            # mbs_summary; C over the 10 m window (bogie centre within 5 m of the sensor) of the
            # run's measured acceleration by cm_indicator, as for a measured passage; the
            # peaks (within the window) by mbs_summary.
            self.assertEqual(params["distance"], 14)
            again = json.loads(self.conn.execute("SELECT mbs_summary(?)", (r[9],)).fetchone()[0])
            self.assertAlmostEqual(r[2], again["q_max"], delta=1e-9 * again["q_max"])
            t0, t1 = 2.0 / r[14], 12.0 / r[14]
            for k, gamma in enumerate("uva"):
                c = self.conn.execute("SELECT cm_indicator(ts_from_json(json_group_array(a)), 2000, ?, 1, 0.2, ?, ?, ?) "
                                      "FROM mbs_simulate(?)", (r[14], gamma, t0, t1, r[9])).fetchone()[0]
                self.assertAlmostEqual(r[6 + k], c, delta=1e-6 * c, msg="C_%s of %s" % (gamma, r[0]))
            # The peaks of the run lie inside the window (the bogie over the sensor), so the
            # windowed peaks equal mbs_summary's whole-run ones.
            for k, key in enumerate(["peak_u", "peak_v", "peak_a"]):
                self.assertAlmostEqual(r[3 + k], again[key], delta=1e-9 * again[key], msg=key)
        # Unchanged inputs: nothing recomputed, rows untouched.
        summary = json.loads(self.conn.execute("SELECT mbs_reference('SG 21A', ?)", (options(wheels=3),)).fetchone()[0])
        self.assertEqual((summary["computed"], summary["skipped"]), (1, 2), summary)
        self.assertEqual([r[12] for r in self.runs()[:2]], [r[12] for r in runs])
        # A changed parameter changes the hash and recomputes.
        summary = json.loads(self.conn.execute("SELECT mbs_reference('SG 21A', ?)",
                                               (options(wheels=2, ballast_stiffness=20e6),)).fetchone()[0])
        self.assertEqual(summary["computed"], 2, summary)
        changed = self.runs()
        self.assertNotEqual(changed[0][10], runs[0][10])
        self.assertGreater(changed[0][3], runs[0][3], "softer ballast must give a larger peak |u|")

    def test_calibrated_set_uses_the_chosen_calibration(self):
        self.conn.execute("INSERT INTO calibrations (crossing_id, method, chosen, params_json) VALUES "
                          "('HO 22A', 'grid', 1, '{\"ballast_stiffness\": 15e6, \"voided_sleepers\": 2}')")
        cid = self.conn.execute("SELECT calibration_id FROM calibrations").fetchone()[0]
        self.conn.execute("SELECT mbs_reference('HO 22A', ?)", (options(wheels=1),))
        runs = self.runs("HO 22A")
        self.assertEqual([(r[0], r[1], r[13]) for r in runs], [("S1002", "calibrated", cid), ("S1002", "nominal", None)])
        calibrated = json.loads(runs[0][9])
        self.assertEqual((calibrated["ballast_stiffness"], calibrated["voided_sleepers"], calibrated["design"]),
                         (15e6, 2, "EV-60E"))
        self.assertNotIn("voided_sleepers", json.loads(runs[1][9]))
        self.assertGreater(abs(runs[0][3]), abs(runs[1][3]), "voids and softer ballast must deepen the sleeper")

    def test_errors_name_the_problem(self):
        for sql, args, fragment in [
                ("SELECT mbs_reference('NOPE')", (), "no crossing 'NOPE'"),
                ("SELECT mbs_reference('SG 21A', '{\"ballast_stifness\": 1}')", (), "ballast_stifness"),
                ("SELECT mbs_reference('SG 21A', '{\"parameter_set\": \"calibrated\"}')", (), "no chosen calibration"),
                ("SELECT mbs_reference('SG 21A', '{\"wheel\": \"W99\"}')", (), "no wheel 'W99'")]:
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.conn.execute(sql, args).fetchall()
            self.assertIn(fragment, str(e.exception))
        self.conn.execute("BEGIN")
        with self.assertRaises(sqlite3.OperationalError) as e:
            self.conn.execute("SELECT mbs_reference('SG 21A')").fetchall()
        self.assertIn("inside an open transaction", str(e.exception))
        self.conn.execute("ROLLBACK")

    def test_figure16_errors_name_the_option(self):
        for options_json, fragment in [
                ('{"crossing": "NOPE"}', "mbs_figure16: options_json: no crossing 'NOPE'"),
                ('{"wheels": -1}', '"wheels" must be'),
                ('{"speed": 0}', '"speed" must be'),
                ('{"time_step": 1e-4}', '"time_step"'),
                ('[1]', "mbs_figure16: argument 1 (options_json)")]:
            with self.subTest(options_json):
                with self.assertRaises(sqlite3.OperationalError) as e:
                    self.conn.execute("SELECT mbs_figure16(?)", (options_json,)).fetchall()
                self.assertIn(fragment, str(e.exception))
        self.assertEqual(self.conn.execute("SELECT count(*) FROM figure16_runs").fetchone()[0], 0)

    def test_interrupt_keeps_finished_runs(self):
        returned = threading.Event()

        def interrupt_after_two():
            watcher = sqlite3.connect(self.db, timeout=30)
            while watcher.execute("SELECT count(*) FROM mbs_runs").fetchone()[0] < 2 and not returned.is_set():
                time.sleep(0.02)
            watcher.close()
            self.conn.interrupt()

        timer = threading.Thread(target=interrupt_after_two)
        timer.start()
        try:
            with self.assertRaises(sqlite3.OperationalError) as e:
                self.conn.execute("SELECT mbs_reference('SG 21A', ?)", (options(wheels=8, threads=1),)).fetchall()
        finally:
            returned.set()
            timer.join()
        self.assertIn("interrupted after", str(e.exception))
        kept = self.conn.execute("SELECT count(*) FROM mbs_runs").fetchone()[0]
        self.assertGreaterEqual(kept, 2)
        self.assertLess(kept, 8)
        summary = json.loads(self.conn.execute("SELECT mbs_reference('SG 21A', ?)", (options(wheels=8),)).fetchone()[0])
        self.assertEqual((summary["skipped"], summary["computed"]), (kept, 8 - kept), summary)


class QueueTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-queue-")
        self.db = os.path.join(self.tmp, "queue.db")
        self.conn = make_db(self.db)

    def tearDown(self):
        self.conn.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def worker(self, *args):
        return subprocess.Popen([WORKER, self.db, "--extension", EXT, "--once"] + list(args),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def test_requests_are_processed_failures_recorded_progress_visible(self):
        self.conn.executemany("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES (?, ?, ?)",
                              [("reference", "NOPE", None), ("reference", "SG 21B", options(wheels=4, threads=1)),
                               ("reference", "HO 21B", "{\"time_step\": -1}")])
        proc = self.worker()
        seen = set()
        reader = sqlite3.connect(self.db, timeout=30)  # without the extension: a dashboard's view
        while proc.poll() is None:
            row = reader.execute("SELECT status, done, total FROM mbs_requests WHERE request_id = 2").fetchone()
            if row[0] == "running":
                seen.add((row[1], row[2]))
            time.sleep(0.01)
        out, err = proc.communicate()
        self.assertEqual(proc.returncode, 1, "one request fails, so the exit status is 1: %s %s" % (out, err))
        rows = reader.execute("SELECT request_id, status, done, total, error, result FROM mbs_requests "
                              "ORDER BY request_id").fetchall()
        reader.close()
        self.assertEqual(rows[0][1], "failed")
        self.assertIn("no crossing 'NOPE'", rows[0][4])
        self.assertEqual(rows[1][1:4], ("done", 4, 4), rows[1])
        self.assertEqual(json.loads(rows[1][5])["computed"], 4)
        self.assertEqual(rows[2][1], "failed")
        self.assertIn("time_step", rows[2][4])
        # Progress was visible from the other connection while it ran, partway.
        self.assertTrue(any(0 < done < 4 and total == 4 for done, total in seen), seen)
        self.assertEqual(self.conn.execute("SELECT count(*) FROM mbs_runs WHERE crossing_id = 'SG 21B'").fetchone()[0], 4)

    def test_killed_worker_resumes_without_losing_finished_runs(self):
        self.conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('reference', 'SG 21A', ?)",
                          (options(wheels=6, threads=1),))
        proc = self.worker()
        reader = sqlite3.connect(self.db, timeout=30)
        sigkill_when(proc, reader, "SELECT count(*) FROM mbs_runs", 2)
        before = dict(reader.execute("SELECT wheel_id, computed_at FROM mbs_runs").fetchall())
        status, done, pid = reader.execute("SELECT status, done, worker_pid FROM mbs_requests").fetchone()
        self.assertEqual(status, "running")
        self.assertEqual(pid, proc.pid)
        self.assertEqual(done, len(before), "done counts exactly the committed runs")
        self.assertLess(len(before), 6)
        proc = self.worker()
        out, err = proc.communicate(timeout=600)
        self.assertEqual(proc.returncode, 0, err)
        status, done, total, attempts, result = reader.execute(
            "SELECT status, done, total, attempts, result FROM mbs_requests").fetchone()
        self.assertEqual((status, done, total, attempts), ("done", 6, 6, 2))
        self.assertEqual(json.loads(result)["skipped"], len(before))
        after = dict(reader.execute("SELECT wheel_id, computed_at FROM mbs_runs").fetchall())
        reader.close()
        self.assertEqual(len(after), 6)
        for wheel, at in before.items():
            self.assertEqual(after[wheel], at, "run %s was recomputed" % wheel)


class ViewTest(unittest.TestCase):
    """The views against numpy, on stored rows (no simulation), read without the extension."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-views-")
        cls.db = os.path.join(cls.tmp, "views.db")
        conn = make_db(cls.db)
        rng = np.random.default_rng(6)
        cls.runs = []
        for crossing in ("SG 21A", "HO 22A"):
            for k in range(19):
                for pset in ("nominal", "calibrated"):
                    c = rng.uniform(0.01, 0.05)
                    row = (crossing, "W%02d" % k, pset, 44.4, 1e5 + 4e6 * c + rng.normal(0, 5e3),
                           rng.uniform(5e-4, 2e-3), rng.uniform(0.05, 0.3), rng.uniform(20, 200),
                           rng.uniform(2e-5, 8e-5), c, rng.uniform(5, 30))
                    conn.execute("INSERT INTO mbs_runs (crossing_id, wheel_id, parameter_set, speed, q_max, peak_u, "
                                 "peak_v, peak_a, c_u, c_v, c_a, code_version, input_hash, params_json) VALUES "
                                 "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 'x', 'x', '{}')", row)
                    cls.runs.append(row)
        # 30 measured passages at SG 21A: the 20 nearest the line speed count.
        cls.measured = []
        for k in range(30):
            speed = 44.4444 * (1 + rng.uniform(-0.15, 0.15))
            values = [rng.uniform(5e-4, 2e-3), rng.uniform(0.05, 0.3), rng.uniform(20, 200),
                      rng.uniform(2e-5, 8e-5), rng.uniform(0.01, 0.05), rng.uniform(5, 30)]
            pid = conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('SG 21A', ?, x'')",
                               (1e9 + k,)).lastrowid
            conn.execute("INSERT INTO passage_metrics (passage_id, train_type, speed, peak_u, peak_v, peak_a, c_u, c_v, "
                         "c_a) VALUES (?, 'X2', ?, ?, ?, ?, ?, ?, ?)", [pid, speed] + values)
            cls.measured.append((abs(speed - 44.4444), values))
        conn.close()
        cls.plain = sqlite3.connect(cls.db)  # no extension

    @classmethod
    def tearDownClass(cls):
        cls.plain.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_reference_comparison(self):
        cur = self.plain.execute("SELECT * FROM v_reference_comparison WHERE crossing_id = 'SG 21A' "
                                 "AND parameter_set = 'nominal'")
        names = [d[0] for d in cur.description]
        row = dict(zip(names, cur.fetchone()))
        nearest = np.array([v for _, v in sorted(self.measured, key=lambda m: m[0])[:20]])
        sim = np.array([r[5:11] for r in self.runs if r[0] == "SG 21A" and r[2] == "nominal"])
        self.assertEqual((row["runs"], row["measured_passages"]), (19, 20))
        for j, q in enumerate(["peak_u", "peak_v", "peak_a", "c_u", "c_v", "c_a"]):
            for stat, f in (("mean", np.mean), ("min", np.min), ("max", np.max)):
                for side, data in (("measured", nearest), ("simulated", sim)):
                    self.assertAlmostEqual(row["%s_%s_%s" % (side, q, stat)], f(data[:, j]),
                                           delta=1e-12 * abs(f(data[:, j])), msg="%s_%s_%s" % (side, q, stat))
        rows = self.plain.execute("SELECT crossing_id, parameter_set, measured_passages FROM v_reference_comparison "
                                  "ORDER BY 1, 2").fetchall()
        self.assertEqual(rows, [("HO 22A", "calibrated", 0), ("HO 22A", "nominal", 0),
                                ("SG 21A", "calibrated", 20), ("SG 21A", "nominal", 20)])

    def test_indicator_correlation_against_numpy(self):
        cur = self.plain.execute("SELECT scope, crossing_id, parameter_set, indicator, n, pearson, linreg_mean_error "
                                 "FROM v_indicator_correlation")
        rows = {(r[0], r[1], r[2], r[3]): r[4:] for r in cur.fetchall()}
        self.assertEqual(len(rows), 3 * 2 * 6)
        columns = {"peak_u": 5, "peak_v": 6, "peak_a": 7, "c_u": 8, "c_v": 9, "c_a": 10}
        for (scope, crossing, pset, indicator), (n, pearson, error) in rows.items():
            sel = [r for r in self.runs if r[2] == pset and (crossing is None or r[0] == crossing)]
            x = np.array([r[columns[indicator]] for r in sel])
            y = np.array([r[4] for r in sel])
            b, a = np.polyfit(x, y, 1)
            expected_error = np.mean(np.abs(y - (a + b * x)) / np.abs(a + b * x))
            self.assertEqual(n, len(sel))
            self.assertAlmostEqual(pearson, np.corrcoef(x, y)[0, 1], delta=1e-10)
            self.assertAlmostEqual(error, expected_error, delta=1e-10 * expected_error)
        # C_v was made to drive Q_max: strongly correlated, the others not.
        self.assertGreater(rows[("all", None, "nominal", "c_v")][1], 0.9)
        self.assertLess(abs(rows[("all", None, "nominal", "peak_a")][1]), 0.5)


if __name__ == "__main__":
    unittest.main()
