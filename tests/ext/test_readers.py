"""HDF5 and WAV recordings (the issue "Real recordings from real loggers"): railcm-read, run by
scripts/railcm-ingest as a process of its own, on files of known samples written by
recordings/logger_files.py (WAV byte by byte, HDF5 through build/railcm-test-hdf5). Every
accepted file gives exactly the samples it holds, bit for bit, and the rate it states; every
damaged or unsupported file, and a few hundred mutated ones, are refused with a reason naming
the file, and the rows after them are still imported; a reader that hangs or crashes costs
one row."""
import csv
import json
import os
import re
import shutil
import sqlite3
import stat
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, EXT, SOURCE_DIR

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "recordings"))
import logger_files  # noqa: E402  (tests/ext/recordings/logger_files.py)

INGEST = os.path.join(SOURCE_DIR, "scripts", "railcm-ingest")
READER = os.path.join(BUILD_DIR, "railcm-read")
WRITER = os.path.join(BUILD_DIR, "railcm-test-hdf5")
SANITIZED = "libasan" in os.environ.get("LD_PRELOAD", "")


def make_db(folder):
    db = os.path.join(folder, "db.sqlite")
    subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                    "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"], check=True,
                   capture_output=True, timeout=120)
    return db


def ingest(folder, cases, *options, timeout=300):
    """Runs railcm-ingest on a manifest of the cases: (process, {manifest line: (file, reason)},
    {t_start: (fs, accel)}, seconds)."""
    manifest = os.path.join(folder, "manifest.csv")
    logger_files.write_manifest(manifest, cases)
    db = make_db(folder)
    start = time.monotonic()
    done = subprocess.run([INGEST, db, manifest, "--reader", READER] + list(options), capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, RAILCM_EXT=EXT))
    seconds = time.monotonic() - start
    errors = {}
    for line in done.stderr.splitlines():
        m = re.match(r"railcm-ingest: (.*) \(manifest line (\d+)\): (.*)$", line)
        if m:
            errors[int(m.group(2))] = (m.group(1), m.group(3))
    conn = sqlite3.connect(db)
    try:
        conn.enable_load_extension(True)
        conn.load_extension(EXT)  # the stored recordings, coded by ingest, as float32
        stored = {t: (fs, blob) for t, fs, blob in
                  conn.execute("SELECT t_start, fs, ts_slice(accel, 1, 0, 1e9) FROM passages")}
    finally:
        conn.close()
    return done, errors, stored, seconds


class Readers(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-readers-")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def folder(self, name):
        path = os.path.join(self.tmp, name)
        os.mkdir(path)
        return path

    def test_accepted_files_give_their_samples_bit_for_bit(self):
        folder = self.folder("accepted")
        cases = logger_files.accepted_cases(folder, WRITER, np.random.default_rng(20260307))
        done, errors, stored, seconds = ingest(folder, cases)
        self.assertEqual(errors, {}, done.stderr)
        self.assertEqual(done.returncode, 0, done.stderr)
        for i, case in enumerate(cases):
            with self.subTest(file=case["file"]):
                fs, blob = stored[logger_files.T0 + 600 * i]
                self.assertEqual(blob.hex(), case["expected_hex"], case["file"])
                self.assertEqual(fs, case["rate"], case["file"])
        self.assertIn("%d rows: %d imported" % (len(cases), len(cases)), done.stderr)
        print("%d WAV and HDF5 files imported bit for bit in %.1f s" % (len(cases), seconds))

    def test_refused_files_name_the_file_and_the_reason(self):
        folder = self.folder("refused")
        cases = logger_files.refused_cases(folder, WRITER, np.random.default_rng(7))
        # A good file after each bad one: the bad never stop the next.
        good = np.arange(-50, 50).reshape(-1, 1)
        logger_files.write(folder, "good.wav", logger_files.wav_bytes(good, "i16", 2000))
        rows = []
        for case in cases:
            rows += [case, {"file": "good.wav", "fs": ""}]
        done, errors, stored, _ = ingest(folder, rows)
        self.assertNotIn("Traceback", done.stderr)
        self.assertEqual(done.returncode, 1)
        for i, case in enumerate(rows):
            line = i + 2
            with self.subTest(file=case["file"], line=line):
                if case["file"] == "good.wav":
                    self.assertNotIn(line, errors)
                    self.assertEqual(stored[logger_files.T0 + 600 * i][1], good.astype("<f4").tobytes())
                else:
                    self.assertIn(line, errors, "%s should be refused: %s" % (case["file"], done.stderr))
                    name, reason = errors[line]
                    self.assertEqual(name, case["file"])
                    self.assertIn(case["error"], reason)
                    self.assertNotIn(logger_files.T0 + 600 * i, stored)
        self.assertIn("%d rows: %d imported, 0 already present, %d refused" % (len(rows), len(cases), len(cases)),
                      done.stderr)

    def test_mutated_files_are_refused_or_read_never_hang(self):
        folder = self.folder("fuzz")
        rng = np.random.default_rng(11)
        # Half as many under the sanitizers, whose reader starts about five times slower: the
        # Release run reads all 300, and this keeps the file's CI time near a minute in all.
        cases = logger_files.fuzz_cases(folder, WRITER, rng, n=150 if SANITIZED else 300)
        done, errors, stored, seconds = ingest(folder, cases, "--reader-timeout", "10", timeout=600)
        self.assertIn(done.returncode, (0, 1), done.stderr[-2000:])
        self.assertNotIn("Traceback", done.stderr)
        crashed = {"wav": 0, "h5": 0}
        for i, case in enumerate(cases):
            line, t = i + 2, logger_files.T0 + 600 * i
            with self.subTest(file=case["file"]):
                if line in errors:
                    self.assertEqual(errors[line][0], case["file"])
                    self.assertNotIn(t, stored)
                    self.assertNotIn("did not finish", errors[line][1])
                    if "was ended by" in errors[line][1]:
                        crashed[case["file"].rsplit(".", 1)[1]] += 1
                else:
                    fs, blob = stored[t]
                    self.assertEqual(fs, 2000.0)
                    self.assertTrue(0 < len(blob) and len(blob) % 4 == 0)
                    self.assertTrue(np.all(np.isfinite(np.frombuffer(blob, "<f4"))))
        self.assertIn("%d rows: %d imported, 0 already present, %d refused" % (len(cases), len(stored), len(errors)),
                      done.stderr)
        # libsndfile and railcm-read's own checks never crash; libhdf5 may, which the separate
        # process is for.
        self.assertEqual(crashed["wav"], 0, done.stderr)
        # No hang: every reader finished within its 10 s timeout (no "did not finish" above); the
        # whole run's time depends on the machine's load and is only printed.
        print("%d mutants in %.1f s: %d read, %d refused (%d HDF5 reader crashes)"
              % (len(cases), seconds, len(stored), len(errors), crashed["h5"]))

    def stand_in_reader(self, folder, name, body):
        path = os.path.join(folder, name)
        with open(path, "w") as f:
            f.write("#!/bin/sh\n" + body + "\n")
        os.chmod(path, stat.S_IRWXU)
        return path

    def test_a_hanging_or_crashing_reader_costs_one_row(self):
        folder = self.folder("isolation")
        logger_files.write(folder, "a.wav", logger_files.wav_bytes(np.arange(10).reshape(-1, 1), "i16", 2000))
        with open(os.path.join(folder, "b.csv"), "w") as f:
            f.write("accel\n1.5\n-2\n")
        rows = [{"file": "a.wav", "fs": ""}, {"file": "b.csv", "fs": "2000"}]
        for k, (body, phrase) in enumerate((("exec sleep 30", "did not finish reading this wav file within 1 s"),
                             ("kill -KILL $$", "was ended by SIGKILL"),
                             ("echo 'railcm-read: disk on fire' >&2; exit 1", "wav file disk on fire"))):
            with self.subTest(reader=body):
                sub = os.path.join(folder, "run%d" % k)
                os.mkdir(sub)
                for name in ("a.wav", "b.csv"):
                    shutil.copy(os.path.join(folder, name), sub)
                reader = self.stand_in_reader(folder, "reader%d" % k, body)
                manifest = os.path.join(sub, "manifest.csv")
                logger_files.write_manifest(manifest, rows)
                start = time.monotonic()
                done = subprocess.run([INGEST, make_db(sub), manifest, "--reader", reader, "--reader-timeout", "1"],
                                      capture_output=True, text=True, timeout=120, env=dict(os.environ, RAILCM_EXT=EXT))
                self.assertLess(time.monotonic() - start, 20)
                self.assertIn("a.wav (manifest line 2): ", done.stderr)
                self.assertIn(phrase, done.stderr)
                self.assertIn("2 rows: 1 imported, 0 already present, 1 refused", done.stderr)

    def test_reader_header_and_usage(self):
        folder = self.folder("direct")
        frames = np.array([[1, -2, 3], [-32768, 32767, 0]])
        logger_files.write(folder, "x.wav", logger_files.wav_bytes(frames, "i16", 4000, extensible=True))
        done = subprocess.run([READER, "--channel", "2", os.path.join(folder, "x.wav")], capture_output=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        head, _, body = done.stdout.partition(b"\n")
        self.assertEqual(json.loads(head), {"format": "wav", "type": "int16", "channels": 3, "channel": 2,
                                            "samples": 2, "fs": 4000, "fs_from": "header"})
        self.assertEqual(np.frombuffer(body, "<f8").tolist(), [-2.0, 32767.0])
        logger_files.hdf5(folder, "x.h5", WRITER, ("dataset", "/log/acc", "u16be", np.array([0, 65535, 7])),
                          ("attr", "/log", "SamplingRate", "f64", "2500.25"))
        done = subprocess.run([READER, "--dataset", "/log/acc", "--scale", "0.5", "--offset", "-1",
                               os.path.join(folder, "x.h5")], capture_output=True, timeout=60)
        head, _, body = done.stdout.partition(b"\n")
        self.assertEqual(json.loads(head)["fs_from"], "attribute SamplingRate of /log")
        self.assertEqual(json.loads(head)["fs"], 2500.25)
        self.assertEqual(np.frombuffer(body, "<f8").tolist(), [-1.0, 32766.5, 2.5])
        for argv, phrase in ((["--channel", "0", "x.wav"], "--channel = '0' is not a channel number from 1 to 64"),
                             (["--scale", "inf", "x.wav"], "--scale = 'inf' is not a finite number"),
                             (["--dataset", "/a", "x.wav"], "--dataset applies to hdf5 files only"),
                             (["x.bin"], "'x.bin': --format is needed"),
                             (["--frobnicate", "1", "x.wav"], "unknown option '--frobnicate'")):
            with self.subTest(argv=argv):
                done = subprocess.run([READER] + argv, capture_output=True, text=True, timeout=60, cwd=folder)
                self.assertEqual(done.returncode, 2)
                self.assertIn("railcm-read: " + phrase, done.stderr)
                self.assertEqual(done.stdout, "")


if __name__ == "__main__":
    unittest.main()
