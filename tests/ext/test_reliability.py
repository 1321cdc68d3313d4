"""Reliability of the refresh: no passage, time, length, memory limit, full disk, kill or second
refresh can stop it, stall it, make it repeat work or change what it computes.

- Bad rows (a database written without the schema's limit triggers, as a database railcm opens
  is untrusted): start times in ms, µs, 1e308, negative or 1e10, and a recording one sample over
  the maximum, each fail their own passage (flags 128, the reason in `error`) within seconds;
  the others' metrics are those of a clean database; no alert comes of them; a second refresh
  has nothing to do. The triggers refuse such rows with SQLITE_CONSTRAINT.
- Memory: the refresh of a database holding a maximum-length recording under address-space
  limits from 256 MB to 4 GB (ulimit -v in a child; Release only, since AddressSanitizer cannot
  run under such a limit) finishes, or fails with a clear error, never a signal; so do a
  simulation, a scan import and an ingest under 256 MB, 1 GB and 4 GB.
- Disk full (PRAGMA max_page_count, and a small tmpfs where the machine lets the test mount
  one): SQLITE_FULL with SQLite's message, integrity_check ok, and a resumed refresh (on a
  larger filesystem) equals an uninterrupted one.
- SIGKILL at seeded random moments over the whole refresh, every other one the moment the
  refresh holds the write lock (each kill made while the process is stopped, so the test knows
  whether it held the lock: how many landed inside a transaction is printed): the resumed
  result equals an uninterrupted one.
- SIGKILL at seeded random moments over the whole of an ingest, likewise: the rerun's passages
  equal an uninterrupted import's.
- SIGKILL at seeded random moments over the worker's processing of two reference requests,
  likewise: the resumed runs and requests equal an uninterrupted worker's.
- Two refreshes at once: both succeed, no passage is computed twice (their `done` add up to the
  passages), and the result equals one refresh's.
"""
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import time
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, CROSSINGS_CSV, EXT, SOURCE_DIR, kill_at_seeded_moments, synth_passages

SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
INGEST = os.path.join(SOURCE_DIR, "scripts", "railcm-ingest")
RULES = os.path.join(SOURCE_DIR, "sql", "alert_rules.sql")
T0 = 1767225600.0  # 2026-01-01T00:00:00Z
MAX_SAMPLES = 1 << 22
SQLITE_CONSTRAINT, SQLITE_FULL = 19, 13
RESULT_SQL = ("SELECT passage_id, method_version, train_type, flags, saturated, speed, t0, t1, peak_u, peak_v, "
              "peak_a, c_u, c_v, c_a, f_highpass, note, used_known, error FROM passage_metrics ORDER BY passage_id")
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")


def shell(db, *commands, limit_kb=None, timeout=600):
    """Runs commands in the sqlite3 shell with railcm loaded (under `ulimit -v limit_kb` if given)."""
    args = ["sqlite3", "-bail", db, ".load " + EXT[:-3]] + list(commands)
    if limit_kb:
        args = ["bash", "-c", 'ulimit -v %d && exec "$@"' % limit_kb, "bash"] + args
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout)


def results(db):
    """Everything the refresh writes, but the time it ran."""
    conn = sqlite3.connect(db)
    out = (conn.execute(RESULT_SQL).fetchall(),
           conn.execute("SELECT * FROM crossing_daily ORDER BY crossing_id, sensor_id, day, train_type").fetchall(),
           conn.execute("SELECT rule_id, crossing_id, opened_at, value, closed_at, last_value FROM alerts "
                        "ORDER BY alert_id").fetchall(),
           conn.execute("SELECT evaluated_until FROM alert_state").fetchall())
    conn.close()
    return out


def drop_limit_triggers(conn):
    for (name,) in conn.execute("SELECT name FROM sqlite_schema WHERE name LIKE 'passage_limits%'").fetchall():
        conn.execute('DROP TRIGGER "%s"' % name)


class ReliabilityTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-reliability-")
        cls.clean = os.path.join(cls.tmp, "clean.db")
        done = shell(cls.clean, ".read " + SCHEMA, ".read " + RULES, ".import --csv --skip 1 %s crossings" % CROSSINGS_CSV)
        assert done.returncode == 0, done.stderr
        rows = synth_passages(12, 20261225)
        conn = sqlite3.connect(cls.clean)
        # Four passages a crossing a day, so that rollups and alerts have days.
        for k, r in enumerate(rows):
            conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel) VALUES (?, ?, ?, ?)",
                         (r["crossing_id"], T0 + (k // 24) * 86400 + (k % 24) * 3000, r["fs"], r["accel"]))
        conn.commit()
        cls.passages = conn.execute("SELECT count(*) FROM passages").fetchone()[0]
        conn.close()
        cls.reference = os.path.join(cls.tmp, "reference.db")
        shutil.copy(cls.clean, cls.reference)
        done = shell(cls.reference, "SELECT cm_refresh(4)")
        assert done.returncode == 0, done.stderr
        cls.expected = results(cls.reference)
        cls.real = rows[0]["accel"]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def copy(self, name):
        db = os.path.join(self.tmp, name)
        for suffix in ("", "-wal", "-shm", "-refresh"):
            if os.path.exists(db + suffix):
                os.remove(db + suffix)
        shutil.copy(self.clean, db)
        return db

    def test_bad_rows_fail_alone_and_quickly(self):
        db = self.copy("bad-rows.db")
        conn = sqlite3.connect(db)
        # The triggers refuse each such row, with SQLITE_CONSTRAINT and what the bound is.
        bad_times = [T0 * 1000, T0 * 1e6, 1e308, -T0, 1e10]
        for t in bad_times:
            with self.assertRaises(sqlite3.IntegrityError) as refused:
                conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('SG 21A', ?, ?)", (t, self.real))
            self.assertEqual(refused.exception.sqlite_errorcode & 0xff, SQLITE_CONSTRAINT)
            self.assertIn("passages.t_start must be Unix seconds", str(refused.exception))
        too_long = bytes(4 * (MAX_SAMPLES + 1))
        with self.assertRaises(sqlite3.IntegrityError):
            conn.execute("INSERT INTO passages (crossing_id, t_start, accel) VALUES ('SG 21A', ?, ?)", (T0 + 1, too_long))
        for fs in (-5, 0, 1e9):
            with self.assertRaises(sqlite3.IntegrityError):
                conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel) VALUES ('SG 21A', ?, ?, ?)",
                             (T0 + 2, fs, self.real))
        # A database written without them: each row is its own passage's failure.
        drop_limit_triggers(conn)
        first_bad = 1000000
        for k, t in enumerate(bad_times):
            conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, accel) VALUES (?, 'SG 21A', ?, ?)",
                         (first_bad + k, t, self.real))
        # Beside one of SG 21A's passages: a passage of its day, counted there, nothing measured.
        first_sg = conn.execute("SELECT min(t_start) FROM passages WHERE crossing_id = 'SG 21A' AND passage_id < ?", (first_bad,)).fetchone()[0]
        long_day = first_sg // 86400 * 86400
        conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, accel) VALUES (?, 'SG 21A', ?, ?)",
                     (first_bad + len(bad_times), first_sg + 1, too_long))
        # The recording of 1e8 samples (400 MB): refused by its length, never read.
        conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, accel) VALUES (?, 'SG 21A', ?, "
                     "zeroblob(400000000))", (first_bad + len(bad_times) + 1, first_sg + 2))
        conn.commit()
        conn.close()
        start = time.monotonic()
        done = shell(db, "SELECT cm_refresh(4)", timeout=120)
        seconds = time.monotonic() - start
        self.assertEqual(done.returncode, 0, done.stderr)
        summary = json.loads(done.stdout)
        self.assertEqual(summary["errors"], len(bad_times) + 2)
        self.assertEqual(summary["done"], self.passages + len(bad_times) + 2)
        self.assertLess(seconds, 60)
        rows, daily, alerts, state = results(db)
        bad = [r for r in rows if r[0] >= first_bad]
        for r, t in zip(bad, bad_times):
            self.assertEqual(r[3], 128, r)
            self.assertTrue(r[-1].startswith("t_start = "), r)
            self.assertIn("milliseconds or microseconds", r[-1])
        for r, samples in zip(bad[-2:], (MAX_SAMPLES + 1, 100000000)):
            self.assertEqual(r[3], 128)
            self.assertEqual(r[-1], "accel holds %d samples, above the maximum recording length of 4194304" % samples)
        # The others are exactly a clean database's; no alert, rollup or alert day comes of the bad rows.
        self.assertEqual([r for r in rows if r[0] < first_bad], self.expected[0])
        # The two failed ones: an 'unknown' rollup of their day (train_type, passages, saturated, comparable).
        expected_daily = sorted(self.expected[1] + [("SG 21A", "SG 21A/1", long_day, "unknown", 2, 0, 0) + (None,) * 11])
        self.assertNotEqual(expected_daily, self.expected[1])
        self.assertEqual(daily, expected_daily)
        self.assertEqual(alerts, self.expected[2])
        self.assertEqual(state, self.expected[3])
        again = shell(db, "SELECT cm_refresh()")
        self.assertEqual(json.loads(again.stdout)["done"], 0, again.stdout)
        print("\n  bad rows: %d refused by the triggers, %d failed alone (one a 1e8-sample recording); refresh %.2f s"
              % (len(bad_times) + 4, len(bad), seconds))

    @unittest.skipIf(SANITIZED, "AddressSanitizer cannot run under an address-space limit")
    def test_memory_limits_end_cleanly(self):
        db = self.copy("memory.db")
        conn = sqlite3.connect(db)
        signal_ = np.frombuffer(self.real, "<f4")
        longest = np.resize(signal_, MAX_SAMPLES).astype("<f4").tobytes()
        conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, accel) VALUES (1000000, 'SG 21A', ?, ?)",
                     (T0 + 7, longest))
        # The 2.5e7-sample recording, which aborted the refresh inside FFTW under 2 GB.
        drop_limit_triggers(conn)
        conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, accel) VALUES (1000001, 'SG 21A', ?, "
                     "zeroblob(100000000))", (T0 + 8,))
        conn.commit()
        conn.close()
        outcomes = []
        for limit_mb in (256, 512, 1024, 2048, 4096):
            trial = os.path.join(self.tmp, "memory-%d.db" % limit_mb)
            shutil.copy(db, trial)
            done = shell(trial, "SELECT cm_refresh(4)", limit_kb=limit_mb * 1024, timeout=300)
            self.assertGreaterEqual(done.returncode, 0, "killed by signal %d under %d MB: %s"
                                    % (-done.returncode, limit_mb, done.stderr[-2000:]))
            self.assertNotIn("ssertion", done.stderr)
            if done.returncode == 0:
                summary = json.loads(done.stdout)
                self.assertEqual(summary["done"], self.passages + 2)
                conn = sqlite3.connect(trial)
                self.assertEqual(conn.execute("SELECT error FROM passage_metrics WHERE passage_id = 1000001").fetchone()[0],
                                 "accel holds 25000000 samples, above the maximum recording length of 4194304")
                failed = conn.execute("SELECT error FROM passage_metrics WHERE flags = 128 "
                                      "AND passage_id <> 1000001").fetchall()
                computed = [r for r in conn.execute(RESULT_SQL).fetchall() if r[3] != 128 and r[0] < 1000000]
                conn.close()
                for (error,) in failed:
                    self.assertRegex(error, r"^out of memory computing \d+ samples$")
                # A lack of memory fails a passage; it never changes what is computed.
                self.assertEqual(computed, [r for r in self.expected[0] if r[0] in {c[0] for c in computed}])
                outcomes.append("%d MB: done, %d failed for memory" % (limit_mb, len(failed)))
            else:
                self.assertRegex(done.stderr.strip().splitlines()[-1], r"cm_refresh: .*(out of memory|memory)",
                                 done.stderr[-2000:])
                outcomes.append("%d MB: %s" % (limit_mb, done.stderr.strip().splitlines()[-1][:120]))
            conn = sqlite3.connect(trial)
            self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
            conn.close()
        # With room enough, the longest recording is computed like any other.
        self.assertTrue(outcomes[-1].startswith("4096 MB: done, 0 failed"), outcomes)
        print("\n  memory limits: " + "; ".join(outcomes))

    @unittest.skipIf(SANITIZED, "AddressSanitizer cannot run under an address-space limit")
    def test_memory_limits_end_cleanly_for_simulations_and_imports(self):
        cloud = os.path.join(self.tmp, "nominal.ply")
        subprocess.run([os.path.join(BUILD_DIR, "railcm-geometry"), "cloud", "NOMINAL", cloud], check=True,
                       capture_output=True, timeout=300)
        folder = os.path.join(self.tmp, "few")
        os.makedirs(folder, exist_ok=True)
        conn = sqlite3.connect(self.clean)
        with open(os.path.join(folder, "manifest.csv"), "w") as f:
            f.write("file,crossing_id,t_start,fs\n")
            for pid, crossing, t, fs, accel in conn.execute(
                    "SELECT passage_id, crossing_id, t_start, fs, accel FROM passages LIMIT 6"):
                with open(os.path.join(folder, "p%d.f32" % pid), "wb") as g:
                    g.write(accel)
                f.write("p%d.f32,%s,%r,%r\n" % (pid, crossing, t, fs))
        conn.close()
        jobs = {
            "simulation": lambda db, kb: shell(db, "SELECT json_extract(mbs_summary('{}'), '$.q_max') > 0",
                                               limit_kb=kb, timeout=300),
            "scan import": lambda db, kb: shell(db, "SELECT geo_import_scan('NOMINAL', 1559606400, '%s') IS NOT NULL"
                                                % cloud, limit_kb=kb, timeout=300),
            "ingest": lambda db, kb: subprocess.run(
                ["bash", "-c", 'ulimit -v %d && exec "$@"' % kb, "bash", INGEST, db,
                 os.path.join(folder, "manifest.csv")], capture_output=True, text=True, timeout=300,
                env=dict(os.environ, RAILCM_EXT=EXT)),
        }
        outcomes = []
        for name, job in jobs.items():
            for limit_mb in (256, 1024, 4096):
                db = self.copy("memory-job.db")
                if name == "ingest":
                    conn = sqlite3.connect(db)
                    conn.execute("DELETE FROM passages")
                    conn.commit()
                    conn.close()
                done = job(db, limit_mb * 1024)
                self.assertGreaterEqual(done.returncode, 0, "%s killed by signal %d under %d MB: %s"
                                        % (name, -done.returncode, limit_mb, done.stderr[-2000:]))
                self.assertNotIn("ssertion", done.stderr)
                if done.returncode == 0:
                    outcomes.append("%s %d MB: done" % (name, limit_mb))
                else:
                    last = done.stderr.strip().splitlines()[-1]
                    self.assertRegex(last, r"(mbs_summary|geo_import_scan|railcm-ingest)\b.*memory", done.stderr[-2000:])
                    outcomes.append("%s %d MB: %s" % (name, limit_mb, last[:100]))
                conn = sqlite3.connect(db)
                self.assertEqual(conn.execute("PRAGMA integrity_check").fetchone()[0], "ok")
                conn.close()
            self.assertTrue(outcomes[-1].endswith("4096 MB: done"), outcomes)
        print("\n  memory limits: " + "; ".join(outcomes))

    def test_file_readers_refuse_devices_fifos_directories_and_huge_files(self):
        db = self.copy("readers.db")
        fifo = os.path.join(self.tmp, "a.fifo")
        if not os.path.exists(fifo):
            os.mkfifo(fifo)
        huge = os.path.join(self.tmp, "huge.xyz")
        with open(huge, "wb") as f:  # sparse: 256 MiB + 1 byte, nothing written
            f.truncate((256 << 20) + 1)
        cases = [("/dev/zero", "a device"), (fifo, "a FIFO"), (self.tmp, "a directory"),
                 (huge, "holds 268435457 bytes, more than the 268435456 it may")]
        tried = 0
        for path, reason in cases:
            for call in ("geo_import_scan('X', 1559606400, '%s')" % path,
                         "geo_import_wheel_csv('W', '%s')" % path):
                start = time.monotonic()
                done = shell(db, "SELECT " + call, timeout=60)
                self.assertLess(time.monotonic() - start, 30)
                self.assertNotEqual(done.returncode, 0, done.stdout)
                if "wheel" in call and path == huge:
                    reason = "holds 268435457 bytes, more than the 16777216 it may"
                self.assertIn(reason, done.stderr, call)
                self.assertRegex(done.stderr, r"geo_import_(scan|wheel_csv): ", call)
                tried += 1
        print("\n  file readers: %d devices, FIFOs, directories and huge files refused at once" % tried)

    def test_disk_full_then_resume(self):
        db = self.copy("full.db")
        conn = sqlite3.connect(db, isolation_level=None)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        conn.executescript("PRAGMA incremental_vacuum;")  # no free page left to write the metrics on
        pages = conn.execute("PRAGMA page_count").fetchone()[0]
        conn.execute("PRAGMA max_page_count = %d" % pages)
        with self.assertRaises(sqlite3.Error) as full:
            conn.execute("SELECT cm_refresh(4)").fetchall()
        conn.close()
        self.assertEqual(full.exception.sqlite_errorcode & 0xff, SQLITE_FULL, str(full.exception))
        self.assertIn("database or disk is full", str(full.exception))
        self.assertTrue(str(full.exception).startswith("cm_refresh: "), str(full.exception))
        check = sqlite3.connect(db)
        self.assertEqual(check.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        check.close()
        done = shell(db, "SELECT cm_refresh(4)")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(results(db), self.expected)

    def test_full_filesystem_then_resume(self):
        small = os.path.join(self.tmp, "small")
        os.makedirs(small, exist_ok=True)
        db = os.path.join(small, "full.db")
        size_kb = os.path.getsize(self.clean) // 1024 + 48  # room for the database, not for its metrics
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%dk" % size_kb, "tmpfs", small],
                                 capture_output=True, text=True)
        if mounted.returncode != 0:
            self.skipTest("cannot mount a small tmpfs here (%s): the full-filesystem case is not run"
                          % (mounted.stderr.strip() or mounted.returncode))
        try:
            shutil.copy(self.clean, db)
            done = shell(db, "SELECT cm_refresh(4)")
            self.assertNotEqual(done.returncode, 0, done.stdout)
            self.assertGreater(done.returncode, 0, done.stderr)
            self.assertIn("cm_refresh: ", done.stderr)
            self.assertIn("database or disk is full", done.stderr)
            moved = self.copy("moved.db")
            for suffix in ("", "-wal"):
                if os.path.exists(db + suffix):
                    shutil.copy(db + suffix, moved + suffix)
        finally:
            subprocess.run(["umount", small], capture_output=True)
        check = sqlite3.connect(moved)
        self.assertEqual(check.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        committed = check.execute("SELECT count(*) FROM passage_metrics").fetchone()[0]
        check.close()
        done = shell(moved, "SELECT cm_refresh(4)")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(results(moved), self.expected)
        print("\n  full filesystem (%d KiB): %d of %d passages committed before it filled; resumed equal"
              % (size_kb, committed, self.passages))

    def test_killed_at_random_moments_resumes_to_the_same_result(self):
        db = self.copy("killed.db")
        start = time.monotonic()
        probe = shell(self.copy("timing.db"), "SELECT cm_refresh(2)")
        self.assertEqual(probe.returncode, 0, probe.stderr)
        duration = time.monotonic() - start
        def left():  # what is left of the refresh: each run resumes with less
            conn = sqlite3.connect(db)
            n = conn.execute("SELECT count(*) FROM passages WHERE passage_id NOT IN "
                             "(SELECT passage_id FROM passage_metrics)").fetchone()[0]
            conn.close()
            return duration * max(n, 1) / self.passages

        kills, inside = kill_at_seeded_moments(
            lambda: subprocess.Popen(["sqlite3", db, ".load " + EXT[:-3], "SELECT cm_refresh(2)"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE),
            db + "-shm", 20261225, 12, left)
        done = shell(db, "SELECT cm_refresh(2)")
        self.assertEqual(done.returncode, 0, done.stderr)
        check = sqlite3.connect(db)
        self.assertEqual(check.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        check.close()
        self.assertEqual(results(db), self.expected)
        self.assertGreater(kills, 3)
        print("\n  refresh SIGKILLs: %d, %d of them inside a write transaction (refresh %.2f s)"
              % (kills, inside, duration))

    def killed_run_resumes_to_the_same(self, fresh, start, stored, seed, attempts, timeout, check_whole):
        """Runs start(db) to its end on fresh('<name>-whole.db'), timed; then, on a second fresh
        database, kills runs at seeded moments (kill_at_seeded_moments, over the whole run's
        length), finishes with one more run, and asserts that database intact and stored(db)
        equal to the whole run's. Returns (kills, kills inside a write transaction, seconds)."""
        name = self.id().rsplit(".", 1)[1]
        whole = fresh(name + "-whole.db")
        began = time.monotonic()
        proc = start(whole)
        proc.communicate(timeout=timeout)
        duration = time.monotonic() - began
        self.assertEqual(proc.returncode, 0)
        expected = stored(whole)
        self.assertTrue(check_whole(expected), expected)
        db = fresh(name + "-killed.db")
        kills, inside = kill_at_seeded_moments(lambda: start(db), db + "-shm", seed, attempts, lambda: duration)
        proc = start(db)
        proc.communicate(timeout=timeout)
        self.assertEqual(proc.returncode, 0)
        check = sqlite3.connect(db)
        self.assertEqual(check.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        check.close()
        self.assertEqual(stored(db), expected)
        return kills, inside, duration

    def test_killed_ingest_resumes_to_the_same_passages(self):
        folder = os.path.join(self.tmp, "recordings")
        os.makedirs(folder, exist_ok=True)
        conn = sqlite3.connect(self.clean)
        rows = conn.execute("SELECT passage_id, crossing_id, t_start, fs, accel FROM passages ORDER BY passage_id").fetchall()
        conn.close()
        with open(os.path.join(folder, "manifest.csv"), "w") as f:
            f.write("file,crossing_id,t_start,fs\n")
            for pid, crossing, t, fs, accel in rows:
                with open(os.path.join(folder, "p%d.f32" % pid), "wb") as g:
                    g.write(accel)
                f.write("p%d.f32,%s,%r,%r\n" % (pid, crossing, t, fs))

        def empty(name):
            db = self.copy(name)
            conn = sqlite3.connect(db)
            conn.execute("DELETE FROM passages")
            conn.commit()
            conn.close()
            return db

        def ingest(db):
            return subprocess.Popen([INGEST, db, os.path.join(folder, "manifest.csv")], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, env=dict(os.environ, RAILCM_EXT=EXT))

        def stored(db):
            conn = sqlite3.connect(db)
            out = conn.execute("SELECT crossing_id, t_start, fs, accel, source FROM passages ORDER BY t_start, "
                               "crossing_id").fetchall()
            conn.close()
            return out

        kills, inside, duration = self.killed_run_resumes_to_the_same(
            empty, ingest, stored, seed=1225, attempts=10, timeout=300, check_whole=lambda out: len(out) == len(rows))
        self.assertGreater(kills, 3)
        print("\n  ingest SIGKILLs: %d, %d of them inside a write transaction (ingest %.2f s)" % (kills, inside, duration))

    def test_killed_worker_at_random_moments_resumes_to_the_same_runs(self):
        from test_reference import WORKER, make_db, options

        def queue(name):
            db = os.path.join(self.tmp, name)
            for suffix in ("", "-wal", "-shm"):
                if os.path.exists(db + suffix):
                    os.remove(db + suffix)
            conn = make_db(db)
            conn.executemany("INSERT INTO mbs_requests (kind, crossing_id, options) VALUES ('reference', ?, ?)",
                             [(c, options(wheels=3, threads=2)) for c in ("SG 21A", "HO 22A")])
            conn.close()
            return db

        def worker(db):
            return subprocess.Popen([WORKER, db, "--extension", EXT, "--once"], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE)

        def stored(db):
            conn = sqlite3.connect(db)
            out = (conn.execute("SELECT crossing_id, wheel_id, parameter_set, q_max, peak_u, peak_v, peak_a, c_u, c_v, "
                                "c_a, input_hash FROM mbs_runs ORDER BY crossing_id, wheel_id, parameter_set").fetchall(),
                   conn.execute("SELECT request_id, status, done, total FROM mbs_requests ORDER BY request_id").fetchall())
            conn.close()
            return out

        kills, inside, duration = self.killed_run_resumes_to_the_same(
            queue, worker, stored, seed=2512, attempts=8, timeout=600, check_whole=lambda out: len(out[0]) == 6)
        self.assertGreater(kills, 2)
        print("\n  worker SIGKILLs: %d, %d of them inside a write transaction (requests %.2f s)"
              % (kills, inside, duration))

    def test_two_refreshes_at_once_split_nothing_twice(self):
        rounds = []
        for attempt in range(3):  # three starts at the same moment: each must give the same
            db = self.copy("concurrent.db")
            procs = [subprocess.Popen(["sqlite3", db, ".load " + EXT[:-3], "SELECT cm_refresh(4)"],
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
            outs = [p.communicate(timeout=600) for p in procs]
            for p, (out, err) in zip(procs, outs):
                self.assertEqual(p.returncode, 0, err)
            done = [json.loads(out)["done"] for out, _ in outs]
            self.assertEqual(sum(done), self.passages, done)
            self.assertEqual(results(db), self.expected)
            rounds.append(done)
        print("\n  two refreshes at once, three times: done %s of %d passages" % (rounds, self.passages))

if __name__ == "__main__":
    unittest.main()
