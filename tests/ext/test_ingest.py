"""railcm-ingest: imports csv, f32 and i16 files from a manifest, reports bad files by name and
line and skips them with nothing half-stored, and re-importing changes nothing. t_start as RFC
3339 with an offset or Z, or in ms/us with t_start_unit; a decimal-comma tab file with a time
column read through the manifest's layout columns, its rate checked against fs. Refused, each
with its line and reason and nothing stored: times and rates that are not finite or outside
railcm_limits(); paths outside the manifest's folder, directories, FIFOs, devices, empty files
and header-only CSVs (without hanging). Missing database, manifest or extension: one line, exit
2. On a full disk (a 2 MiB tmpfs, when this machine lets the test mount one) the rows that do
not fit are reported with SQLite's "database or disk is full", the counts are the rows stored,
and a re-run on a larger file system completes the import as one uninterrupted run would."""
import glob
import os
import re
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

    def ingest(self, manifest="manifest.csv", db=None, extra=(), timeout=60):
        env = dict(os.environ, RAILCM_EXT=EXT)
        return subprocess.run([INGEST, db or self.db, os.path.join(self.tmp, manifest), *extra], capture_output=True,
                              text=True, env=env, timeout=timeout)

    def write_manifest(self, name, rows, header="file,crossing_id,t_start,fs"):
        with open(os.path.join(self.tmp, name), "w") as f:
            f.write(header + "\n" + "".join(r + "\n" for r in rows))

    def stored(self, db=None):
        conn = sqlite3.connect(db or self.db)
        try:
            return conn.execute("SELECT count(*) FROM passages").fetchone()[0]
        finally:
            conn.close()

    def assert_refused(self, done, cases, db=None):
        """Every (line, needle) is reported for that manifest line; exit 1; nothing stored."""
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertNotIn("Traceback", done.stderr)
        for line, needle in cases:
            found = [l for l in done.stderr.splitlines() if "(manifest line %d): " % line in l]
            self.assertEqual(len(found), 1, "line %d: %s" % (line, done.stderr))
            self.assertIn(needle, found[0])
        self.assertIn("%d rows: 0 imported, 0 already present, %d refused" % (len(cases), len(cases)), done.stderr)
        self.assertEqual(self.stored(db), 0)

    def test_times_and_rates_outside_the_limits_are_refused(self):
        bad = [("fs", "-5", "is outside [100, 100000] Hz"), ("fs", "0", "is outside [100, 100000] Hz"),
               ("fs", "nan", "is not a finite number"), ("fs", "1e9", "is outside [100, 100000] Hz"),
               ("fs", "inf", "is not a finite number"), ("fs", "fast", "is not a number"),
               ("t_start", "nan", "is not a finite number"),
               ("t_start", "1767225600000", "is outside [631152000, 4102444800) Unix s (milliseconds?)"),
               ("t_start", "1767225600000000", "is outside [631152000, 4102444800) Unix s (microseconds?)"), ("t_start", "1e308", "is outside"),
               ("t_start", "-1767225600", "is outside"), ("t_start", "", "column t_start is empty")]
        rows, cases = [], []
        for k, (column, value, needle) in enumerate(bad):
            t, fs = (value, "2000") if column == "t_start" else (str(T0 + k), value)
            rows.append("good.f32,X 1,%s,%s" % (t, fs))
            cases.append((k + 2, "column %s = %s %s" % (column, value, needle) if value else needle))
        self.write_manifest("limits.csv", rows)
        self.assert_refused(self.ingest("limits.csv"), cases)
        print("times and rates refused: %d" % len(cases))

    def test_hostile_paths_and_empty_recordings_are_refused_without_hanging(self):
        # The manifest lies in a folder of its own; secret.f32 beside that folder is a valid recording.
        folder = os.path.join(self.tmp, "m")
        os.mkdir(folder)
        os.mkdir(os.path.join(folder, "subdir"))
        secret = os.path.join(self.tmp, "secret.f32")
        shutil.copy(os.path.join(self.tmp, "good.f32"), secret)
        os.symlink(secret, os.path.join(folder, "link.f32"))
        os.mkfifo(os.path.join(folder, "fifo.f32"))
        open(os.path.join(folder, "empty.f32"), "wb").close()
        with open(os.path.join(folder, "header.csv"), "w") as f:
            f.write("time,acceleration\n")
        names = [("../secret.f32", "outside the manifest's folder"), (secret, "outside the manifest's folder"),
                 ("link.f32", "outside the manifest's folder"), ("subdir", "is a directory, not a regular file"),
                 ("fifo.f32", "is a FIFO, not a regular file"), ("/dev/zero", "outside the manifest's folder"),
                 ("empty.f32", "no samples"), ("header.csv", "no samples")]
        self.write_manifest("m/hostile.csv", ["%s,X 1,%d,2000" % (n, T0 + 600 * k) for k, (n, _) in enumerate(names)])
        self.assert_refused(self.ingest("m/hostile.csv", timeout=30), [(k + 2, r) for k, (_, r) in enumerate(names)])
        # --allow-outside: the outside recordings are imported; a device or FIFO still is not.
        done = self.ingest("m/hostile.csv", extra=["--allow-outside"], timeout=30)
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertRegex(done.stderr, r"/dev/zero \(manifest line 7\): /dev/zero is a character device, not a regular file")
        self.assertRegex(done.stderr, r"fifo.f32 \(manifest line 6\): .* is a FIFO")
        self.assertIn("8 rows: 3 imported, 0 already present, 5 refused", done.stderr)
        self.assertEqual(self.stored(), 3)
        print("hostile paths and empty recordings refused: %d; with --allow-outside: 5" % len(names))

    def test_a_row_already_stored_is_already_present(self):
        self.write_manifest("one.csv", ["good.f32,X 1,%d,2000" % T0])
        first = self.ingest("one.csv")
        self.assertEqual(first.returncode, 0, first.stderr)
        self.assertIn("1 rows: 1 imported, 0 already present, 0 refused", first.stderr)
        again = self.ingest("one.csv")
        self.assertEqual(again.returncode, 0, again.stderr)
        self.assertIn("1 rows: 0 imported, 1 already present, 0 refused", again.stderr)
        self.assertEqual(self.stored(), 1)

    def test_usage_errors_are_one_line(self):
        shown = subprocess.run([INGEST, "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(shown.returncode, 0)
        for needle in ("crossing_id", "t_start", "fs", "format", "scale", "--allow-outside", "4194304", "1990-01-01"):
            self.assertIn(needle, shown.stdout)
        not_railcm = os.path.join(self.tmp, "plain.sqlite")
        sqlite3.connect(not_railcm).execute("CREATE TABLE t(x)").connection.close()
        manifest = os.path.join(self.tmp, "manifest.csv")
        for argv, needle in (([os.path.join(self.tmp, "none.sqlite"), manifest], "no such database"),
                             ([self.db, os.path.join(self.tmp, "none.csv")], "no such file"),
                             ([self.db, self.tmp], "is a directory"),
                             ([not_railcm, manifest], "not a railcm database"),
                             ([self.db, manifest, "--extension", os.path.join(self.tmp, "none.so")],
                              "cannot load the railcm extension")):
            done = subprocess.run([INGEST, *argv], capture_output=True, text=True, timeout=30)
            self.assertEqual(done.returncode, 2, done.stderr)
            self.assertEqual(len(done.stderr.splitlines()), 1, done.stderr)
            self.assertIn(needle, done.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "none.sqlite")), "a missing database is not created")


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
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        rows = conn.execute("SELECT t_start, ts_slice(accel, 1, 0, 1e9), substr(accel, 1, 4) = x'4352C07F', "
                            "length(accel) FROM passages ORDER BY t_start").fetchall()
        conn.close()
        self.assertEqual([r[0] for r in rows], [T0, T0 + 600, T0 + 1200], "nothing of a bad file stays behind")
        for t, blob, coded, size in rows:
            values = np.frombuffer(blob, "<f4")
            tolerance = 0.005 + 1e-6 if t == T0 + 1200 else 1e-6  # int16 quantisation at 0.01 m/s² per count
            np.testing.assert_allclose(values, self.signal, atol=tolerance * 3)
        # The int16 file's counts are stored coded, smaller, the same samples bit for bit.
        self.assertEqual(rows[2][2], 1)
        self.assertLess(rows[2][3] * 2, len(rows[2][1]))
        raw = os.path.join(self.tmp, "raw.db")
        subprocess.run(["sqlite3", "-bail", raw, ".load " + EXT[:-3], ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"],
                       check=True, capture_output=True)
        self.assertEqual(self.ingest(db=raw, extra=("--raw",)).returncode, 1)
        conn = sqlite3.connect(raw)
        stored = conn.execute("SELECT accel FROM passages ORDER BY t_start").fetchall()
        conn.close()
        self.assertEqual([b for (b,) in stored], [b for _, b, _, _ in rows])  # float32, the same bytes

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

    def test_start_times_rfc3339_and_stated_units(self):
        """t_start as RFC 3339 with Z or an offset, or as ms/us with t_start_unit, gives Unix
        seconds; a local time, an unknown unit and a unit on a text time are refused."""
        good = [("2026-01-01T00:00:00Z", T0), ("2026-01-01T01:10:00+01:00", T0 + 600),
                ("2026-01-01T00:20:00.500Z", T0 + 1200.5), ("20260101T003000Z", T0 + 1800),
                ("1767228000000|ms", T0 + 2400), ("1767228600000000|us", T0 + 3000), ("1767229200|s", T0 + 3600)]
        bad = [("2026-01-01T00:00:00", "is a local time without an offset"),
               ("2026-01-01", "is a local time without an offset"),
               ("yesterday", "is neither Unix seconds nor an RFC 3339 time"),
               ("1767225600000|min", "column t_start_unit = min is not s, ms or us"),
               ("2026-01-01T00:00:00Z|ms", "applies to a numeric t_start"),
               ("1767225600|ms", "is outside [631152000, 4102444800) Unix s")]
        rows = []
        for value in [v for v, _ in good] + [v for v, _ in bad]:
            t, _, unit = value.partition("|")
            rows.append("good.f32,X 1,%s,%s,2000" % (t, unit))
        self.write_manifest("times.csv", rows, header="file,crossing_id,t_start,t_start_unit,fs")
        done = self.ingest("times.csv")
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertNotIn("Traceback", done.stderr)
        for k, (value, needle) in enumerate(bad):
            line = [l for l in done.stderr.splitlines() if "(manifest line %d): " % (len(good) + k + 2) in l]
            self.assertEqual(len(line), 1, done.stderr)
            self.assertIn(needle, line[0])
        self.assertIn("%d rows: %d imported, 0 already present, %d refused" % (len(rows), len(good), len(bad)),
                      done.stderr)
        conn = sqlite3.connect(self.db)
        stored = [r[0] for r in conn.execute("SELECT t_start FROM passages ORDER BY t_start")]
        conn.close()
        self.assertEqual(stored, [t for _, t in good])
        print("start times: %d accepted, %d refused" % (len(good), len(bad)))

    def test_csv_layout_columns_and_rate_check(self):
        """A decimal-comma file with a time column through the manifest's columns, and one whose
        columns are named by their headers: the samples as written (in g: times 9.80665); a
        manifest fs the times contradict and a name the header lacks are refused."""
        with open(os.path.join(self.tmp, "comma.txt"), "w") as f:
            f.write("0\t1,5\n0,0005\t-2,25\n0,001\t0,125\n0,0015\t4\n")
        with open(os.path.join(self.tmp, "named.csv"), "w") as f:
            f.write("Zeit [ms];Temperatur;Beschleunigung [g]\n0;21;1\n0,5;21;-0,5\n1;21;0,25\n")
        rows = ["comma.txt,X 1,%d,2000,csv,tab,comma,1," % T0, "comma.txt,X 1,%d,1000,csv,tab,comma,1," % (T0 + 600),
                "comma.txt,X 1,%d,2000,csv,tab,comma,3," % (T0 + 1200), "comma.txt,X 1,%d,2000,csv,pipe,,,," % (T0 + 1800),
                "named.csv,X 1,%d,2000,,,,Zeit,Beschleunigung" % (T0 + 2400),
                "named.csv,X 1,%d,2000,,,,Zeit,Accel" % (T0 + 3000)]
        self.write_manifest("layout.csv", rows,
                            header="file,crossing_id,t_start,fs,format,delimiter,decimal,time_column,column")
        done = self.ingest("layout.csv")
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertIn("(manifest line 3): ts_from_csv: the time column gives fs = 2000 Hz (lines 1 to 4), not the "
                      "fs = 1000 Hz stated", done.stderr)
        self.assertIn("(manifest line 4): ts_from_csv: line 1 has 2 fields, fewer than time_column 3", done.stderr)
        self.assertIn("(manifest line 5): column delimiter = pipe is not one of", done.stderr)
        self.assertIn("(manifest line 7): ts_from_csv: line 1, the header, has no column named 'Accel'", done.stderr)
        self.assertIn("6 rows: 2 imported, 0 already present, 4 refused", done.stderr)
        conn = sqlite3.connect(self.db)
        (comma, named) = [r[0] for r in conn.execute("SELECT accel FROM passages ORDER BY t_start")]
        conn.close()
        np.testing.assert_array_equal(np.frombuffer(comma, "<f4"), np.float32([1.5, -2.25, 0.125, 4]))
        np.testing.assert_array_equal(np.frombuffer(named, "<f4"), (np.array([1, -0.5, 0.25]) * 9.80665).astype("<f4"))


class DiskFullTest(unittest.TestCase):
    """The database on a 2 MiB tmpfs, 12 recordings of 256 KiB each: about half fit."""

    FILES = 12
    SAMPLES = 65536

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-ingest-full-")
        self.addCleanup(shutil.rmtree, self.tmp, ignore_errors=True)
        self.small = os.path.join(self.tmp, "small")
        os.mkdir(self.small)
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", self.small], capture_output=True,
                                 text=True, timeout=30)
        if mounted.returncode != 0:
            self.skipTest("cannot mount a 2 MiB tmpfs here (%s): the disk-full case is not run"
                          % (mounted.stderr.strip() or mounted.returncode))
        self.addCleanup(subprocess.run, ["umount", "-l", self.small], capture_output=True, timeout=30)
        self.template = os.path.join(self.tmp, "template.sqlite")
        subprocess.run(["sqlite3", "-bail", self.template, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"],
                       check=True, capture_output=True, timeout=60)
        rng = np.random.default_rng(5)
        rows = []
        for k in range(self.FILES):
            rng.normal(0, 2, self.SAMPLES).astype("<f4").tofile(os.path.join(self.tmp, "p%02d.f32" % k))
            rows.append("p%02d.f32,X 1,%d,2000" % (k, T0 + 600 * k))
        with open(os.path.join(self.tmp, "manifest.csv"), "w") as f:
            f.write("file,crossing_id,t_start,fs\n" + "".join(r + "\n" for r in rows))

    def ingest(self, db):
        return subprocess.run([INGEST, db, os.path.join(self.tmp, "manifest.csv")], capture_output=True, text=True,
                              env=dict(os.environ, RAILCM_EXT=EXT), timeout=120)

    @staticmethod
    def passages(db):
        conn = sqlite3.connect(db)
        try:
            return conn.execute("SELECT crossing_id, t_start, fs, train_type, accel, source FROM passages "
                                "ORDER BY crossing_id, t_start").fetchall()
        finally:
            conn.close()

    def test_disk_full_reports_sqlite_full_and_counts_what_was_stored(self):
        full = os.path.join(self.small, "db.sqlite")
        shutil.copy(self.template, full)
        done = self.ingest(full)
        self.assertEqual(done.returncode, 1, done.stderr)
        self.assertNotIn("no transaction is active", done.stderr)
        self.assertNotIn("Traceback", done.stderr)
        full_rows = [l for l in done.stderr.splitlines() if "database or disk is full" in l]
        conn = sqlite3.connect(full)
        self.assertEqual(conn.execute("PRAGMA integrity_check").fetchall(), [("ok",)])
        conn.close()
        stored = len(self.passages(full))
        self.assertGreater(stored, 0, done.stderr)
        self.assertLess(stored, self.FILES, done.stderr)
        self.assertEqual(len(full_rows), self.FILES - stored, done.stderr)
        self.assertIn("%d rows: %d imported, 0 already present, %d refused" % (self.FILES, stored, self.FILES - stored),
                      done.stderr)
        # Moved to a large file system (with its WAL, which may hold committed pages), a re-run
        # imports the rest, the same rows as an uninterrupted import.
        moved = os.path.join(self.tmp, "moved.sqlite")
        for suffix in ("", "-wal"):
            if os.path.exists(full + suffix):
                shutil.copy(full + suffix, moved + suffix)
        again = self.ingest(moved)
        self.assertEqual(again.returncode, 0, again.stderr)
        self.assertIn("%d rows: %d imported, %d already present, 0 refused" % (self.FILES, self.FILES - stored, stored),
                      again.stderr)
        whole = os.path.join(self.tmp, "whole.sqlite")
        shutil.copy(self.template, whole)
        self.assertEqual(self.ingest(whole).returncode, 0)
        self.assertEqual(self.passages(moved), self.passages(whole))
        print("disk full: %d of %d rows stored, %d reported 'database or disk is full'; the re-run imported %d"
              % (stored, self.FILES, len(full_rows), self.FILES - stored))


if __name__ == "__main__":
    unittest.main()
