"""Shared helpers for the SQL-level tests of railcm.so (run by ctest with Debian's python3).

Environment (set by tests/CMakeLists.txt): RAILCM_EXT (path of railcm.so), RAILCM_SOURCE_DIR,
RAILCM_BUILD_DIR (holds railcm-synth). Without them the defaults point at /work/main/build.
"""
import csv
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("RAILCM_SOURCE_DIR", os.path.normpath(os.path.join(HERE, "..", "..")))
BUILD_DIR = os.environ.get("RAILCM_BUILD_DIR", os.path.join(SOURCE_DIR, "build"))
EXT = os.environ.get("RAILCM_EXT", os.path.join(BUILD_DIR, "railcm.so"))
SYNTH = os.path.join(BUILD_DIR, "railcm-synth")
CROSSINGS_CSV = os.path.join(SOURCE_DIR, "fixtures", "crossings.csv")
G = 9.80665  # m/s² per g
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
OUTPUT_HASHES = os.path.join(HERE, "output_hashes.json")


def connect(path=":memory:", autocommit=False, timeout=5.0):
    """A database (in memory by default) with railcm loaded; autocommit: Python's sqlite3 opens
    no transaction of its own (isolation_level None); timeout: s to wait for another
    connection's lock."""
    conn = sqlite3.connect(path, timeout=timeout, **({"isolation_level": None} if autocommit else {}))
    conn.enable_load_extension(True)
    conn.load_extension(EXT)
    conn.enable_load_extension(False)
    return conn


def f32(samples):
    """numpy/sequence -> little-endian float32 BLOB."""
    return np.asarray(samples, dtype="<f4").tobytes()


def unf32(blob):
    """Little-endian float32 BLOB -> float64 numpy array."""
    assert isinstance(blob, (bytes, bytearray)), "expected a BLOB, found %r" % (type(blob),)
    return np.frombuffer(blob, dtype="<f4").astype(np.float64)


def rel_rms(actual, expected):
    """RMS of the difference relative to the RMS of the expected signal."""
    actual = np.asarray(actual, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    if actual.shape != expected.shape:
        return np.inf
    scale = np.sqrt(np.mean(expected ** 2))
    err = np.sqrt(np.mean((actual - expected) ** 2))
    return err / scale if scale > 0 else err


def one(conn, sql, *params):
    """The single value of a one-row, one-column query."""
    rows = conn.execute(sql, params).fetchall()
    assert len(rows) == 1 and len(rows[0]) == 1, "expected one value from %s, got %r" % (sql, rows)
    return rows[0][0]


class SqlTestCase(unittest.TestCase):
    """A TestCase with a railcm connection and an assertion for SQL errors."""

    conn = None

    @classmethod
    def setUpClass(cls):
        cls.conn = connect()

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()

    def one(self, sql, *params):
        return one(self.conn, sql, *params)

    def assertSqlError(self, sql, params, *fragments):
        """sql raises sqlite3.OperationalError whose message contains every fragment."""
        try:
            rows = self.conn.execute(sql, params).fetchall()
        except sqlite3.OperationalError as e:
            message = str(e)
            for fragment in fragments:
                self.assertIn(fragment, message,
                              "message of %s lacks %r:\n  %s" % (sql, fragment, message))
            return message
        self.fail("%s did not fail; it returned %r" % (sql, rows[:3]))


_passage_cache = {}


def synth_passages(n_per_crossing, seed):
    """Runs railcm-synth once per (n, seed) per process and returns the manifest's rows: dicts
    of its columns (numbers parsed, empty cabin_t0/t1 as None) plus 'accel' (the float32 BLOB),
    'samples' (float64 numpy array) and 'range_g' (the crossing's sensor range)."""
    key = (n_per_crossing, seed)
    if key in _passage_cache:
        return _passage_cache[key]
    out = tempfile.mkdtemp(prefix="railcm_synth_")
    proc = subprocess.run([SYNTH, "--crossings", CROSSINGS_CSV, "--out", out,
                           "--passages", str(n_per_crossing), "--seed", str(seed)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError("railcm-synth failed (%d): %s" % (proc.returncode, proc.stderr))
    with open(CROSSINGS_CSV, newline="", encoding="utf-8") as f:
        ranges = {r["crossing_id"]: float(r["sensor_range_g"]) for r in csv.DictReader(f)}
    rows = []
    with open(os.path.join(out, "manifest.csv"), newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            with open(os.path.join(out, r["file"]), "rb") as g:
                r["accel"] = g.read()
            r["samples"] = unf32(r["accel"])
            r["range_g"] = ranges[r["crossing_id"]]
            r["fs"] = float(r["fs"])
            r["true_speed"] = float(r["true_speed"])
            r["clipped"] = int(r["clipped"])
            r["cabin_t0"] = float(r["cabin_t0"]) if r["cabin_t0"] else None
            r["cabin_t1"] = float(r["cabin_t1"]) if r["cabin_t1"] else None
            rows.append(r)
    shutil.rmtree(out, ignore_errors=True)
    _passage_cache[key] = rows
    return rows


def synth_database(tmp, passages_per_crossing, seed, days, raw=False):
    """A monitoring database made as the README makes one, in the folder tmp: railcm-synth's
    recordings of the fixture crossings (passages_per_crossing over days, seed), sql/schema.sql,
    the default alert rules, the crossings imported and the manifest ingested (coded, or float32
    with raw). Returns its path."""
    db = os.path.join(tmp, "synth.db")
    out = os.path.join(tmp, "recordings")
    subprocess.run([SYNTH, "--crossings", CROSSINGS_CSV, "--out", out, "--passages", str(passages_per_crossing),
                    "--seed", str(seed), "--days", str(days)], check=True, capture_output=True, timeout=600)
    subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3],
                    ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                    ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql"),
                    ".import --csv --skip 1 " + CROSSINGS_CSV + " crossings"], check=True, capture_output=True,
                   timeout=120)
    subprocess.run([os.path.join(SOURCE_DIR, "scripts", "railcm-ingest"), db, os.path.join(out, "manifest.csv")]
                   + (["--raw"] if raw else []), check=True, capture_output=True, timeout=300, env=dict(os.environ, RAILCM_EXT=EXT))
    return db


def load_passages(conn, rows, table="passages"):
    """Stores manifest rows in a table (file, crossing_id, train_type, fs, range_g, true_speed,
    cabin_t0, cabin_t1, clipped, accel) so that tests run the chain through SQL."""
    conn.execute("DROP TABLE IF EXISTS %s" % table)
    conn.execute("CREATE TABLE %s (file TEXT PRIMARY KEY, crossing_id TEXT, train_type TEXT, fs REAL,"
                 " range_g REAL, true_speed REAL, cabin_t0 REAL, cabin_t1 REAL, clipped INTEGER,"
                 " accel BLOB)" % table)
    conn.executemany("INSERT INTO %s VALUES (?,?,?,?,?,?,?,?,?,?)" % table,
                     [(r["file"], r["crossing_id"], r["train_type"], r["fs"], r["range_g"], r["true_speed"],
                       r["cabin_t0"], r["cabin_t1"], r["clipped"], r["accel"]) for r in rows])


def sigkill_when(proc, reader, count_sql, at_least, poll=0.005):
    """SIGKILLs the worker proc as soon as count_sql (on the connection reader) counts at least
    at_least rows; fails if the worker ends before."""
    while reader.execute(count_sql).fetchone()[0] < at_least:
        if proc.poll() is not None:
            raise AssertionError("the worker finished before it could be killed")
        time.sleep(poll)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()


def holds_write_lock(pid, shm):
    """True when process pid holds the WAL write lock of the database whose -shm file is shm
    (SQLite's unix VFS: a POSIX lock on byte 120 of the -shm file, /proc/locks)."""
    try:
        inode = os.stat(shm).st_ino
    except FileNotFoundError:
        return False
    with open("/proc/locks") as f:
        for line in f:
            fields = line.split()
            # "1: POSIX  ADVISORY  WRITE 1234 08:01:5678 120 120"
            if len(fields) >= 8 and fields[1] == "POSIX" and fields[3] == "WRITE" and fields[4] == str(pid):
                if int(fields[5].split(":")[2]) == inode and int(fields[6]) <= 120 <= int(
                        fields[7] if fields[7] != "EOF" else 1 << 62):
                    return True
    return False


def stop_and_kill(proc, shm):
    """SIGSTOPs proc, tells whether it held the write lock, then SIGKILLs it."""
    os.kill(proc.pid, signal.SIGSTOP)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        with open("/proc/%d/stat" % proc.pid) as f:
            if f.read().rsplit(")", 1)[1].split()[0] in ("T", "t", "Z"):
                break
        time.sleep(0.001)
    inside = holds_write_lock(proc.pid, shm)
    proc.kill()
    proc.communicate(timeout=60)
    return inside


def kill_at_seeded_moments(start, shm, seed, attempts, longest):
    """Starts a process with start() `attempts` times and SIGKILLs each run: the even ones at a
    moment drawn (seeded) from [0, longest()) s after its start, the odd ones the moment it holds
    the write lock of the database whose -shm file is shm (waiting at most 10 s). A run that ends
    by itself first is left to end. Returns (kills, kills made inside a write transaction)."""
    rng = random.Random(seed)
    kills = inside = 0
    for attempt in range(attempts):
        proc = start()
        if attempt % 2 == 0:
            time.sleep(rng.uniform(0.0, longest()))
        else:
            deadline = time.monotonic() + 10
            while proc.poll() is None and time.monotonic() < deadline and not holds_write_lock(proc.pid, shm):
                time.sleep(0.0002)
        if proc.poll() is not None:
            proc.communicate()
            continue
        inside += stop_and_kill(proc, shm)
        kills += 1
    return kills, inside


# ---- fuzz runs in a child process (test_bad_input.py, test_geo_fuzz.py) ----

def classify_sql_error(name, message):
    """What is wrong with an SQL error of function `name`, or None: its message must start with
    the function's name and must not be an internal error (an escaped C++ exception)."""
    if not message.startswith(name + ":"):
        return ("message does not start with the function name", message)
    if "internal error" in message:
        return ("internal error", message)
    return None


class FuzzCalls:
    """A fuzz child's calls on one connection: each prints its case before it runs (so that the
    parent can name the input of a crash), counts values and SQL errors, and keeps the first
    case of each kind of unexpected outcome per function. report() ends the child. show_text:
    how many characters of each text value the case line also quotes (0: only its length)."""

    def __init__(self, conn, verbose=False, show_text=0):
        self.conn, self.verbose, self.show_text = conn, verbose, show_text
        self.values = self.errors = 0
        self.anomalies = {}  # (function, kind of anomaly) -> first case

    def call(self, label, name, sql, values, after_error=None, after_value=None):
        """Runs sql with values as a call of function `name`. after_error(message) and
        after_value() may return (kind, detail) for a state the outcome must not leave."""
        described = ", ".join("%s(%d)" % (type(v).__name__, len(v)) if isinstance(v, (bytes, str)) else repr(v)
                              for v in values)
        if self.show_text:
            described += " " + "; ".join(v[:self.show_text] for v in values if isinstance(v, str))
        print("case %s: %s(%s)" % (label, name, described), flush=True)
        problem = None
        try:
            self.conn.execute(sql, values).fetchall()
            self.values += 1
            if after_value:
                problem = after_value()
        except sqlite3.OperationalError as e:
            self.errors += 1
            message = str(e)
            if self.verbose:
                print("ERROR " + message[:140], flush=True)
            problem = classify_sql_error(name, message)
            if not problem and after_error:
                problem = after_error(message)
        except Exception as e:  # anything but an SQL error is a failure
            problem = (type(e).__name__, str(e))
        if problem and (name, problem[0]) not in self.anomalies:
            self.anomalies[(name, problem[0])] = "case %s %s(%s): %s" % (label, name, described, problem[1])

    def report(self):
        fuzz_report(self.values, self.errors, self.anomalies)

    @staticmethod
    def nothing_stored(stored):
        """An after_error check: the failed call must have left no row of what it named
        (stored() is true if it did)."""
        return lambda message: ("rows stored beside the error", message) if stored() else None


def fuzz_report(values, errors, anomalies):
    """The end of a fuzz child: each kind of unexpected outcome (anomalies: (function, kind) ->
    first case), then the DONE line the parent reads; exit status 1 if there was any."""
    for (name, what), where in sorted(anomalies.items()):
        print("UNEXPECTED %s: %s" % (what, where), flush=True)
    print("DONE %d values, %d errors, %d kinds of unexpected outcome" % (values, errors, len(anomalies)), flush=True)
    sys.exit(1 if anomalies else 0)


def run_fuzz_child(test, code):
    """Runs `code` (which calls a fuzz child's main) in python3 from tests/ext, so that a crash
    kills only the child; fails `test` naming the last input a crashed child printed, or the
    unexpected outcomes; returns (values, errors, DONE line)."""
    here = os.path.dirname(os.path.abspath(__file__))
    proc = subprocess.run([sys.executable, "-c", code], cwd=here, capture_output=True, text=True,
                          env=os.environ.copy())
    lines = proc.stdout.strip().splitlines()
    last = lines[-1] if lines else "(no output)"
    test.assertTrue(last.startswith("DONE"), "fuzz child died (exit %d, signal %s) at:\n  %s\nstderr:\n%s"
                    % (proc.returncode, -proc.returncode if proc.returncode < 0 else "-", last, proc.stderr[-3000:]))
    unexpected = [line for line in lines if line.startswith("UNEXPECTED")]
    test.assertEqual(proc.returncode, 0, "fuzz: %s\n  %s" % (last, "\n  ".join(unexpected)))
    values, errors = (int(w) for w in last.split()[1:5:2])
    return values, errors, last


def check_output_hash(test, name, rows):
    """Asserts that the SHA-256 of rows (as Python writes them: floats to the last bit) is the one
    pinned under name in tests/ext/output_hashes.json; RAILCM_UPDATE_HASHES=1 pins it instead."""
    import hashlib
    import json
    digest = hashlib.sha256(repr([tuple(r) for r in rows]).encode()).hexdigest()
    pinned = {}
    if os.path.exists(OUTPUT_HASHES):
        with open(OUTPUT_HASHES, encoding="utf-8") as f:
            pinned = json.load(f)
    if os.environ.get("RAILCM_UPDATE_HASHES") == "1":
        pinned[name] = digest
        with open(OUTPUT_HASHES, "w", encoding="utf-8") as f:
            json.dump(pinned, f, indent=2, sort_keys=True)
            f.write("\n")
        return
    test.assertIn(name, pinned, "no pinned hash for %s (RAILCM_UPDATE_HASHES=1 pins it)" % name)
    test.assertEqual(digest, pinned[name], "%s changed (%d rows): a behaviour change updates "
                     "tests/ext/output_hashes.json with RAILCM_UPDATE_HASHES=1 and says why" % (name, len(rows)))
