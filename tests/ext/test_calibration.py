"""Calibration from SQL (issue 6) on test data with known truth: fixtures/calib/make-calib-db
simulates "measured" passages for two fixture crossings (HO 21B: EV-60E, no voids; SG 21B:
UIC60, voided) from hidden true parameters (half the calibration's time step and element
length, a mix of wheels, speeds within +-5 %, sensor noise), ingests and refreshes them.

- Identifiability, before any search: the objective at the hidden truth is lower than at
  clearly wrong points (ballast stiffness x0.75 and x1.33, one voided sleeper more or fewer, the
  void 0.4 mm deeper, the EV-60E pad x0.6 and x1.67: each at least twice a recovery tolerance
  away).
- A 'calibrate' request through the queue (the optimiser) recovers HO 21B's truth (no voids,
  ballast stiffness within 15 %, pad stiffness within 25 %), keeps its whole trace, becomes the
  chosen calibration, and is what mbs_reference then simulates as the calibrated set.
- A worker SIGKILLed in the middle of the same calibration resumes from its finished
  evaluations and ends with exactly the uninterrupted result.

Reduced for CI (as the issue allows): 10 passages a crossing, 2 wheels per evaluation (1 in
the optimiser's screening) instead of 20 passages and 5 wheels (bench/bench_calibration runs
the full calibration). Heavy (a few hundred simulations): skipped under the sanitizers, as the
slow label would."""
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

from railcm_test_util import (EXT, SOURCE_DIR, check_output_hash, kill_at_seeded_moments, sigkill_when,
                              connect as util_connect)

MAKE = os.path.join(SOURCE_DIR, "fixtures", "calib", "make-calib-db")
WORKER = os.path.join(SOURCE_DIR, "scripts", "railcm-worker")
CI_OPTIONS = {"passages": 10, "wheels": 2, "screening_wheels": 1}
REQUEST = "'%s'" % json.dumps(dict(CI_OPTIONS, method="optimiser"))
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
CROSSING = "HO 21B"
CROSSINGS = ("HO 21B", "SG 21B")
PARAMETER_KEYS = ("ballast_stiffness", "ballast_damping", "pad_stiffness", "pad_damping", "voided_sleepers",
                  "void_depth", "rail_bending_factor")


def connect(path):
    return util_connect(path, autocommit=True, timeout=60)


@unittest.skipIf(SANITIZED, "slow: Release only")
class CalibrationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-calib-")
        cls.db = os.path.join(cls.tmp, "calib.db")
        subprocess.run([MAKE, cls.db, "--crossings", ",".join(CROSSINGS), "--passages", "10", "--extension", EXT],
                       check=True, capture_output=True, timeout=900)
        cls.kill_db = os.path.join(cls.tmp, "kill.db")
        shutil.copyfile(cls.db, cls.kill_db)  # the same passages, no calibration yet
        cls.conn = connect(cls.db)
        cls.truth = dict(cls.conn.execute("SELECT key, value FROM calib_truth WHERE crossing_id = ?", (CROSSING,)))
        cls.conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('calibrate', ?, %s)" % REQUEST,
                         (CROSSING,))
        cls.summary = json.loads(cls.conn.execute("SELECT mbs_process_requests()").fetchone()[0])

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def objective_at(self, crossing, parameters):
        options = dict(CI_OPTIONS, method="evaluate", **{k: v for k, v in parameters.items() if k in PARAMETER_KEYS})
        out = json.loads(self.conn.execute("SELECT mbs_calibrate(?, ?)", (crossing, json.dumps(options))).fetchone()[0])
        return out["objective"], out["measured_spread"]

    def test_objective_lowest_at_the_hidden_truth(self):
        # Identifiability of what the searches look for: the hidden truth scores below points
        # that are clearly wrong in each recovered parameter. No calibration is stored.
        for crossing in CROSSINGS:
            truth = dict(self.conn.execute("SELECT key, value FROM calib_truth WHERE crossing_id = ?", (crossing,)))
            truth["voided_sleepers"] = int(truth["voided_sleepers"])
            wrong = {"ballast x0.75": {"ballast_stiffness": 0.75 * truth["ballast_stiffness"]},
                     "ballast x1.33": {"ballast_stiffness": 1.33 * truth["ballast_stiffness"]},
                     "one void more": {"voided_sleepers": truth["voided_sleepers"] + 1,
                                       "void_depth": truth.get("void_depth", 1.0e-3)}}
            if truth["voided_sleepers"] > 0:
                wrong["one void fewer"] = {"voided_sleepers": truth["voided_sleepers"] - 1}
                wrong["void 0.4 mm deeper"] = {"void_depth": truth["void_depth"] + 0.4e-3}
            if "pad_stiffness" in truth:
                wrong["pad x0.6"] = {"pad_stiffness": 0.6 * truth["pad_stiffness"]}
                wrong["pad x1.67"] = {"pad_stiffness": 1.67 * truth["pad_stiffness"]}
            at_truth, spread = self.objective_at(crossing, truth)
            scores = {name: self.objective_at(crossing, dict(truth, **change))[0] for name, change in wrong.items()}
            print("[calibration] %s objective at the truth %.4f mm (floor %.4f mm); %s" % (
                crossing, at_truth * 1e3, spread * 1e3,
                ", ".join("%s %.4f" % (name, value * 1e3) for name, value in scores.items())))
            self.assertGreaterEqual(at_truth, spread)
            for name, value in scores.items():
                self.assertLess(at_truth, value, "%s: the truth scores %.5f mm, %s %.5f mm" % (
                    crossing, at_truth * 1e3, name, value * 1e3))

    def test_generated_passages_carry_their_truth(self):
        rows = self.conn.execute("SELECT p.known_speed, m.speed, m.used_known, m.saturated, c.line_speed, m.t1 - m.t0 "
                                 "FROM passages p JOIN passage_metrics m USING (passage_id) "
                                 "JOIN crossings c USING (crossing_id) WHERE crossing_id = ?", (CROSSING,)).fetchall()
        self.assertEqual(len(rows), 10)
        for known, speed, used, saturated, line, window in rows:
            self.assertEqual((known, used), (speed, 1))
            self.assertLessEqual(abs(speed / line - 1), 0.05)
            self.assertAlmostEqual(window * speed, 10.0, places=9)  # 10 m of bogie travel
        self.assertEqual(self.truth["voided_sleepers"], 0, "HO 21B has no voids in the paper's pattern")
        for key, (lo, hi) in {"ballast_stiffness": (10e6, 40e6), "ballast_damping": (40e3, 160e3),
                              "pad_stiffness": (30e6, 120e6), "pad_damping": (3e3, 15e3),
                              "rail_bending_factor": (0.75, 1.0)}.items():
            self.assertTrue(lo <= self.truth[key] <= hi, "%s = %g outside the search bounds" % (key, self.truth[key]))

    def test_request_done_and_truth_recovered(self):
        self.assertEqual(self.summary, {"processed": 1, "done": 1, "failed": 0})
        status, done, total, result = self.conn.execute("SELECT status, done, total, result FROM mbs_requests").fetchone()
        self.assertEqual(status, "done")
        self.assertEqual(done, total)
        result = json.loads(result)
        cal = self.conn.execute("SELECT calibration_id, method, chosen, voided_sleepers, void_depth, ballast_stiffness, "
                                "pad_stiffness, objective, nominal_objective, simulations, passages FROM calibrations"
                                ).fetchall()
        self.assertEqual(len(cal), 1)
        cid, method, chosen, voids, depth, kb, kp, objective, nominal, simulations, passages = cal[0]
        self.assertEqual((method, chosen, passages, result["chosen"]), ("optimiser", 1, 10, cid))
        msg = "found voids %d, ballast %.2f MN/m/m, pad %.1f MN/m; truth %d, %.2f, %.1f" % (
            voids, kb / 1e6, kp / 1e6, self.truth["voided_sleepers"], self.truth["ballast_stiffness"] / 1e6,
            self.truth["pad_stiffness"] / 1e6)
        print("[calibration] %s: %s; objective %.4f mm (nominal %.4f mm), %d simulations" % (
            CROSSING, msg, objective * 1e3, nominal * 1e3, simulations))
        self.assertEqual(voids, self.truth["voided_sleepers"], msg)
        if self.truth["voided_sleepers"] > 0:
            self.assertLessEqual(abs(depth - self.truth["void_depth"]), 0.2e-3, msg)
        self.assertLessEqual(abs(kb / self.truth["ballast_stiffness"] - 1), 0.15, msg)
        self.assertLessEqual(abs(kp / self.truth["pad_stiffness"] - 1), 0.25, msg)
        self.assertLess(objective, nominal)
        # The whole trace is kept: one row per evaluation (2 simulations each, 1 in the
        # screening), the best of the optimiser's own evaluations is the result.
        n, screening, best = self.conn.execute(
            "SELECT count(*), sum(phase = 'screening'), min(CASE WHEN phase = 'optimiser' THEN objective END) "
            "FROM calibration_trace WHERE calibration_id = ?", (cid,)).fetchone()
        self.assertEqual(2 * (n - screening) + screening, simulations)
        self.assertEqual(best, objective)

    def test_objective_does_not_depend_on_the_worker_threads(self):
        truth = {k: v for k, v in self.truth.items() if k in PARAMETER_KEYS}
        outs = []
        for threads in (1, 2):
            options = dict(CI_OPTIONS, method="evaluate", threads=threads, **truth)
            out = json.loads(self.conn.execute("SELECT mbs_calibrate(?, ?)", (CROSSING, json.dumps(options))).fetchone()[0])
            outs.append((out["objective"], out["measured_spread"]))
        self.assertEqual(outs[0], outs[1])

    def test_calibration_output_is_pinned(self):
        # The request's calibration, every column but its timing and the options text.
        rows = self.conn.execute(
            "SELECT crossing_id, method, chosen, ballast_stiffness, ballast_damping, pad_stiffness, pad_damping, "
            "voided_sleepers, void_depth, rail_bending_factor, params_json, objective, nominal_objective, simulations, "
            "passages, passage_ids, speed FROM calibrations ORDER BY calibration_id").fetchall()
        self.assertEqual(len(rows), 1)
        check_output_hash(self, "calibration.%s" % CROSSING, rows)

    def test_killed_calibration_resumes_from_finished_evaluations(self):
        conn = connect(self.kill_db)
        conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('calibrate', ?, %s)" % REQUEST,
                     (CROSSING,))
        conn.close()
        env = dict(os.environ, RAILCM_EXT=EXT)
        proc = subprocess.Popen(["/usr/bin/python3", WORKER, self.kill_db, "--once"], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        reader = sqlite3.connect(self.kill_db, timeout=30)
        sigkill_when(proc, reader, "SELECT count(*) FROM calibration_evaluations", 20, poll=0.01)
        kept = reader.execute("SELECT count(*) FROM calibration_evaluations").fetchone()[0]
        self.assertEqual(reader.execute("SELECT count(*) FROM calibrations").fetchone()[0], 0)
        # Then killed again at seeded moments, every other one while it holds the write lock
        # (an evaluation being committed).
        kills, inside = kill_at_seeded_moments(
            lambda: subprocess.Popen(["/usr/bin/python3", WORKER, self.kill_db, "--once"], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE),
            self.kill_db + "-shm", 6, 4, lambda: 3.0)
        print("\n  calibration SIGKILLs: %d at seeded moments after the first, %d inside a write transaction"
              % (kills, inside))
        proc = subprocess.Popen(["/usr/bin/python3", WORKER, self.kill_db, "--once"], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        out, err = proc.communicate(timeout=900)
        self.assertEqual(proc.returncode, 0, err)
        status, attempts, result = reader.execute("SELECT status, attempts, result FROM mbs_requests").fetchone()
        self.assertEqual(status, "done")
        self.assertTrue(2 <= attempts <= 2 + kills, (attempts, kills))  # a kill before its claim claims nothing
        self.assertGreaterEqual(json.loads(result)["resumed_evaluations"], kept)
        # Exactly the uninterrupted calibration: the search replayed the same evaluations.
        columns = ("voided_sleepers, void_depth, ballast_stiffness, ballast_damping, pad_stiffness, pad_damping, "
                   "rail_bending_factor, objective, simulations")
        resumed = reader.execute("SELECT %s FROM calibrations WHERE chosen = 1" % columns).fetchone()
        reader.close()
        uninterrupted = self.conn.execute("SELECT %s FROM calibrations WHERE chosen = 1" % columns).fetchone()
        self.assertEqual(resumed, uninterrupted)

    def test_calibrated_reference_set(self):
        out = json.loads(self.conn.execute("SELECT mbs_reference(?, '{\"wheel\": \"S1002\", \"time_step\": 1e-4, "
                                           "\"element_length\": 0.3}')", (CROSSING,)).fetchone()[0])
        self.assertEqual(out["computed"], 2)
        rows = dict(self.conn.execute("SELECT parameter_set, params_json FROM mbs_runs WHERE crossing_id = ?",
                                      (CROSSING,)).fetchall())
        calibrated = json.loads(rows["calibrated"])
        voids, kb = self.conn.execute("SELECT voided_sleepers, ballast_stiffness FROM calibrations WHERE chosen = 1"
                                      ).fetchone()
        self.assertEqual(calibrated.get("voided_sleepers", 0), voids)  # only what differs from the defaults
        self.assertAlmostEqual(calibrated["ballast_stiffness"], kb, delta=1e-6 * kb)
        # The comparison view now has both parameter sets beside the measured passages.
        view = self.conn.execute("SELECT parameter_set, measured_passages FROM v_reference_comparison "
                                 "WHERE crossing_id = ? ORDER BY 1", (CROSSING,)).fetchall()
        self.assertEqual(view, [("calibrated", 10), ("nominal", 10)])


if __name__ == "__main__":
    unittest.main()
