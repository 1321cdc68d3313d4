"""Jobs stop when asked (mbs_reference, mbs_summary, mbs_process_requests, scripts/railcm-worker):
request options have ceilings, refused with the function, the key and the value; a running
simulation ends within a second of sqlite3_interrupt or of SIGTERM to the worker, leaving its
request resumable and nothing committed lost; a claim whose pid now belongs to an unrelated
process is resumed (pid plus process start time); two workers on one database never run the
same request or the same run twice and store what one worker stores."""
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import tempfile
import threading
import time
import unittest

from railcm_test_util import EXT, SOURCE_DIR
from test_reference import WORKER, connect, make_db, options

# One run of several seconds (70,000 time steps at 10 m/s, 5 s in Release; the default run has
# 4,500) that stays cheap per step: the reference runs' 14 m of travel, coarse rail elements.
# Long enough that finishing the run after the interrupt (what the code did before the stop
# token) misses the 1.5 s and 2 s bounds below by seconds.
# Under the sanitizers a step costs about 5 times more: a quarter of the steps (17,500 at 40 m/s)
# is still a run of several seconds.
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
LONG = {"wheel": "S1002", "time_step": 2e-5, "element_length": 0.3, "speed": 40 if SANITIZED else 10, "threads": 1}
LONG_STEPS = 17500 if SANITIZED else 70000
# mbs_summary is only interrupted, never run to its end: twice as many steps again.
LONGER = dict(LONG, speed=LONG["speed"] / 2)
del LONGER["wheel"], LONGER["threads"]
# The columns of a stored run that do not depend on when or how fast it was computed.
RUN_COLUMNS = ("crossing_id, wheel_id, parameter_set, q_max, peak_u, peak_v, peak_a, c_u, c_v, c_a, dip_angle, "
               "transition, steps, dofs, unconverged_steps, input_hash, params_json")


def stored_runs(conn):
    return conn.execute("SELECT " + RUN_COLUMNS + " FROM mbs_runs ORDER BY crossing_id, wheel_id, parameter_set"
                        ).fetchall()


def proc_start_time(pid):
    """Field 22 of /proc/PID/stat (clock ticks after boot)."""
    with open("/proc/%d/stat" % pid, encoding="utf-8") as f:
        text = f.read()
    return int(text[text.rindex(")") + 2:].split()[19])


def wait_until(predicate, seconds, what, poll=0.01):
    """Polls predicate() until it is true; fails after `seconds`."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(poll)
    raise AssertionError("timed out after %g s waiting for %s" % (seconds, what))


class JobsTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-jobs-")
        self.db = os.path.join(self.tmp, "jobs.db")
        self.conn = make_db(self.db)
        self.children = []

    def tearDown(self):
        for p in self.children:
            if p.poll() is None:
                p.kill()
            try:
                p.communicate(timeout=10)
            except (subprocess.TimeoutExpired, ValueError):
                pass
        self.conn.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def worker(self, db=None):
        p = subprocess.Popen([WORKER, db or self.db, "--extension", EXT, "--once"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.children.append(p)
        return p

    def reader(self, db=None):
        r = sqlite3.connect(db or self.db, timeout=30)
        self.addCleanup(r.close)
        return r

    # ---- ceilings ----

    def test_options_above_their_ceiling_are_refused_naming_function_key_and_value(self):
        for sql, args, fragments in [
                ("SELECT mbs_reference('SG 21A', ?)", (json.dumps({"max_seconds": 1e6}),),
                 ["mbs_reference", "options_json", "max_seconds = 1000000 s", "<= 3600 s"]),
                ("SELECT mbs_reference('SG 21A', ?)", (json.dumps({"max_steps": 1e9}),),
                 ["mbs_reference", "options_json", "max_steps = 1000000000", "<= 10000000"]),
                ("SELECT mbs_summary(?)", (json.dumps({"max_seconds": 3601}),),
                 ["mbs_summary", "params_json", "max_seconds = 3601 s", "<= 3600 s"]),
                ("SELECT mbs_reference('SG 21A', ?)", (json.dumps({"threads": 65}),),
                 ["mbs_reference", "options_json", "\"threads\"", "64", "found 65"]),
                ("SELECT mbs_reference('SG 21A', ?)", (json.dumps({"wheels": 1001}),),
                 ["mbs_reference", "options_json", "\"wheels\"", "found 1001"]),
                ("SELECT mbs_calibrate('SG 21A', ?)", (json.dumps({"threads": 1000}),),
                 ["mbs_calibrate", "options_json", "\"threads\"", "found 1000"]),
                ("SELECT mbs_calibrate('SG 21A', ?)", (json.dumps({"passages": 5000}),),
                 ["mbs_calibrate", "options_json", "\"passages\"", "found 5000"])]:
            with self.assertRaises(sqlite3.OperationalError, msg=sql + str(args)) as e:
                self.conn.execute(sql, args).fetchall()
            for fragment in fragments:
                self.assertIn(fragment, str(e.exception))
        # At the ceiling: accepted (the run itself is cheap).
        summary = json.loads(self.conn.execute("SELECT mbs_reference('SG 21A', ?)",
                                               (options(wheel="S1002", max_seconds=3600, max_steps=1e7),)).fetchone()[0])
        self.assertEqual(summary["computed"], 1)
        # A request above the ceiling fails with the same message; the next request still runs.
        self.conn.executemany("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('reference', ?, ?)",
                              [("SG 21B", json.dumps({"max_seconds": 1e6})), ("SG 21B", options(wheel="S1002"))])
        self.assertEqual(json.loads(self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]),
                         {"processed": 2, "done": 1, "failed": 1})
        error = self.conn.execute("SELECT error FROM mbs_requests WHERE request_id = 1").fetchone()[0]
        self.assertIn("max_seconds = 1000000 s", error)

    # ---- sqlite3_interrupt ----

    def interrupt_after(self, seconds):
        """conn.interrupt() from a timer thread; returns [time of the interrupt] once it fired."""
        fired = []

        def fire():
            fired.append(time.monotonic())
            self.conn.interrupt()

        timer = threading.Timer(seconds, fire)
        timer.start()
        self.addCleanup(timer.cancel)
        return fired

    def test_interrupt_ends_a_long_mbs_summary_within_a_second(self):
        fired = self.interrupt_after(0.5)
        with self.assertRaises(sqlite3.OperationalError) as e:
            self.conn.execute("SELECT mbs_summary(?)", (json.dumps(LONGER),)).fetchall()
        returned = time.monotonic()
        self.assertEqual(len(fired), 1, "mbs_summary finished before the interrupt")
        self.assertLess(returned - fired[0], 1.5)
        self.assertIn("mbs_summary: interrupted", str(e.exception))

    def test_interrupt_ends_a_long_simulation_within_a_second_and_the_rerun_equals_a_clean_run(self):
        self.conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('reference', 'SG 21A', ?)",
                          (json.dumps(LONG),))
        fired = self.interrupt_after(0.3)
        start = time.monotonic()
        with self.assertRaises(sqlite3.OperationalError) as e:
            self.conn.execute("SELECT mbs_process_requests()").fetchall()
        returned = time.monotonic()
        self.assertEqual(len(fired), 1, "the call returned after %.2f s, before the interrupt" % (returned - start))
        self.assertLess(returned - fired[0], 1.5, "returned %.2f s after the interrupt" % (returned - fired[0]))
        print("[jobs] mbs_process_requests returned %.3f s after sqlite3_interrupt" % (returned - fired[0]))
        self.assertIn("mbs_process_requests: interrupted in request 1", str(e.exception))
        self.assertIn("interrupted after 0 of 1 runs", str(e.exception))
        self.assertEqual(stored_runs(self.conn), [], "an interrupted run is not stored")
        # Resumable: still claimed by this process, which no other worker takes over while it
        # lives; the same process's next call resumes it.
        status, attempts, pid = self.conn.execute("SELECT status, attempts, worker_pid FROM mbs_requests").fetchone()
        self.assertEqual((status, attempts, pid), ("running", 1, os.getpid()))
        # The resumed call and an uninterrupted call on another database, side by side (one
        # core each; a connection is used on the thread that made it).
        clean_db = os.path.join(self.tmp, "clean.db")
        make_db(clean_db).close()

        def uninterrupted():
            clean = connect(clean_db)
            clean.execute("SELECT mbs_reference('SG 21A', ?)", (json.dumps(LONG),)).fetchall()
            clean.close()

        thread = threading.Thread(target=uninterrupted)
        thread.start()
        try:
            resumed = self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]
        finally:
            thread.join(timeout=300)
        self.assertFalse(thread.is_alive())
        self.assertEqual(json.loads(resumed), {"processed": 1, "done": 1, "failed": 0})
        status, attempts, done, total, result = self.conn.execute(
            "SELECT status, attempts, done, total, result FROM mbs_requests").fetchone()
        self.assertEqual((status, attempts, done, total), ("done", 2, 1, 1))
        self.assertEqual((json.loads(result)["computed"], json.loads(result)["skipped"]), (1, 0))
        # The run equals the uninterrupted call's.
        clean = self.reader(clean_db)
        self.assertEqual(stored_runs(self.conn), stored_runs(clean))
        self.assertEqual(stored_runs(clean)[0][12], LONG_STEPS)
        # And the interrupted call took a fraction of the run (finishing the run after the
        # interrupt would take about all of it, on any machine).
        run_seconds = clean.execute("SELECT run_seconds FROM mbs_runs").fetchone()[0]
        self.assertLess(returned - start, 0.5 * run_seconds,
                        "interrupted call %.2f s, uninterrupted run %.2f s" % (returned - start, run_seconds))

    # ---- SIGTERM to the worker ----

    def test_sigterm_ends_the_worker_within_two_seconds_and_the_next_worker_finishes(self):
        self.conn.executemany("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('reference', ?, ?)",
                              [("SG 21B", options(wheel="S1002")), ("SG 21A", json.dumps(LONG))])
        proc = self.worker()
        reader = self.reader()
        # The first request done and committed, the second one's simulation running.
        wait_until(lambda: reader.execute("SELECT status FROM mbs_requests WHERE request_id = 2").fetchone()[0] ==
                   "running" or proc.poll() is not None, 120, "the second request to start")
        self.assertIsNone(proc.poll(), "the worker ended before the long request")
        time.sleep(0.2)
        committed = reader.execute("SELECT " + RUN_COLUMNS + ", computed_at FROM mbs_runs").fetchall()
        first = reader.execute("SELECT status, result FROM mbs_requests WHERE request_id = 1").fetchone()
        self.assertEqual((len(committed), first[0]), (1, "done"))
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        try:
            out, err = proc.communicate(timeout=2)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            self.fail("railcm-worker was still running 2 s after SIGTERM")
        ended = time.monotonic() - sent
        print("[jobs] railcm-worker ended %.3f s after SIGTERM" % ended)
        self.assertEqual(proc.returncode, 130, "a signal that cut into a request exits 130: " + err)
        self.assertIn("interrupted in request 2", err)
        status, done, pid, attempts = reader.execute(
            "SELECT status, done, worker_pid, attempts FROM mbs_requests WHERE request_id = 2").fetchone()
        self.assertEqual((status, done, pid, attempts), ("running", 0, proc.pid, 1))
        # The next worker resumes it (the claim's process is gone); nothing committed is lost.
        proc = self.worker()
        out, err = proc.communicate(timeout=300)
        self.assertEqual(proc.returncode, 0, err)
        rows = reader.execute("SELECT status, done, total, attempts FROM mbs_requests ORDER BY request_id").fetchall()
        self.assertEqual(rows, [("done", 1, 1, 1), ("done", 1, 1, 2)])
        self.assertEqual(reader.execute("SELECT status, result FROM mbs_requests WHERE request_id = 1").fetchone(), first)
        runs = reader.execute("SELECT " + RUN_COLUMNS + ", computed_at FROM mbs_runs ORDER BY crossing_id DESC"
                              ).fetchall()
        self.assertEqual(len(runs), 2)
        self.assertEqual(runs[0], committed[0], "the committed run changed")
        # The worker ended in a fraction of the run it cut into (finishing that run would take
        # about all of it, on any machine).
        run_seconds = reader.execute("SELECT run_seconds FROM mbs_runs WHERE crossing_id = 'SG 21A'").fetchone()[0]
        self.assertLess(ended, 0.5 * run_seconds, "ended %.2f s after SIGTERM, the run takes %.2f s" % (
            ended, run_seconds))

    # ---- stale claims ----

    def test_a_claim_whose_pid_is_an_unrelated_live_process_is_resumed(self):
        sleeper = subprocess.Popen(["sleep", "60"])
        self.children.append(sleeper)
        started = proc_start_time(sleeper.pid)
        self.conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options, status, worker_pid, worker_started, "
                          "attempts) VALUES ('reference', 'SG 21A', ?, 'running', ?, ?, 1)",
                          (options(wheel="S1002"), sleeper.pid, started))
        # The pid and its start time match: a live claim, left alone.
        self.assertEqual(json.loads(self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]),
                         {"processed": 0, "done": 0, "failed": 0})
        self.assertEqual(self.conn.execute("SELECT status, attempts FROM mbs_requests").fetchone(), ("running", 1))
        # The same pid with another start time: the claiming worker is gone and its pid reused.
        self.conn.execute("UPDATE mbs_requests SET worker_started = ?", (started - 1,))
        self.assertEqual(json.loads(self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]),
                         {"processed": 1, "done": 1, "failed": 0})
        status, attempts, pid, worker_started = self.conn.execute(
            "SELECT status, attempts, worker_pid, worker_started FROM mbs_requests").fetchone()
        self.assertEqual((status, attempts, pid), ("done", 2, os.getpid()))
        self.assertEqual(worker_started, proc_start_time(os.getpid()))
        self.assertIsNone(sleeper.poll(), "the unrelated process is left alone")

    def test_a_claim_from_before_migration_10_is_judged_by_its_last_write(self):
        sleeper = subprocess.Popen(["sleep", "60"])
        self.children.append(sleeper)
        # No start time stored; the claim's last write a minute before the process started: the
        # pid was reused, the request resumed. A claim written after it started is left alone.
        self.conn.executemany(
            "INSERT INTO mbs_requests (kind, crossing_id, options, status, worker_pid, updated_at, attempts) "
            "VALUES ('reference', ?, ?, 'running', ?, ?, 1)",
            [("SG 21A", options(wheel="S1002"), sleeper.pid, time.time()),
             ("SG 21B", options(wheel="S1002"), sleeper.pid, time.time() - 60)])
        self.assertEqual(json.loads(self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]),
                         {"processed": 1, "done": 1, "failed": 0})
        self.assertEqual(self.conn.execute("SELECT status, attempts FROM mbs_requests ORDER BY request_id").fetchall(),
                         [("running", 1), ("done", 2)])

    def test_a_claim_from_another_boot_is_resumed(self):
        self.conn.execute("INSERT INTO mbs_requests (kind, crossing_id, options, status, worker_pid, worker_started, "
                          "worker_boot, attempts) VALUES ('reference', 'SG 21A', ?, 'running', ?, ?, "
                          "'00000000-0000-0000-0000-000000000000', 1)",
                          (options(wheel="S1002"), os.getppid(), proc_start_time(os.getppid())))
        self.assertEqual(json.loads(self.conn.execute("SELECT mbs_process_requests()").fetchone()[0]),
                         {"processed": 1, "done": 1, "failed": 0})

    # ---- two workers ----

    def test_two_workers_run_each_request_and_each_run_once_and_store_what_one_worker_stores(self):
        requests = [("reference", c, options(wheels=2, threads=1)) for c in ("SG 21A", "SG 21B", "HO 21B", "HO 22A")]
        # The same again, next in the queue: the second worker must not start it beside the first
        # (it would compute the same two runs); run after it, both are skipped.
        requests.insert(1, ("reference", "SG 21A", options(wheels=2, threads=1)))
        requests.append(("reference", "NOPE", None))  # fails, once
        single_db = os.path.join(self.tmp, "single.db")
        single = make_db(single_db)
        self.addCleanup(single.close)
        for conn in (self.conn, single):
            conn.executemany("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES (?, ?, ?)", requests)
        one = self.worker(single_db)
        one.communicate(timeout=300)
        a, b = self.worker(), self.worker()
        for p in (a, b):
            p.communicate(timeout=300)
        self.assertEqual(one.returncode, 1)
        self.assertEqual(sorted([a.returncode, b.returncode]), [0, 1], "the NOPE request fails in one of the two")

        def request_rows(conn):
            rows = conn.execute("SELECT request_id, status, done, total, attempts, error, result, worker_pid "
                                "FROM mbs_requests ORDER BY request_id").fetchall()
            out = []
            for r in rows:
                result = json.loads(r[6]) if r[6] else None
                if result:
                    del result["seconds"]
                out.append((r[0], r[1], r[2], r[3], r[4], r[5], result))
            return out, {r[7] for r in rows}

        got, pids = request_rows(self.conn)
        want, _ = request_rows(single)
        self.assertEqual(got, want)
        self.assertEqual([r[4] for r in got], [1] * len(requests), "a request was claimed twice")
        self.assertEqual([r[1] for r in got], ["done"] * (len(requests) - 1) + ["failed"])
        self.assertEqual(sum(r[6]["computed"] for r in got if r[6]), 8, "a run was computed twice")
        self.assertEqual(got[1][6]["skipped"], 2)
        self.assertEqual(pids, {a.pid, b.pid}, "both workers took requests")
        self.assertEqual(stored_runs(self.conn), stored_runs(single))
        self.assertEqual(len(stored_runs(self.conn)), 8)


if __name__ == "__main__":
    unittest.main()
