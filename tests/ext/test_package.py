"""The railcm Python package (python/railcm, docs/python.md):
  - connect() loads the extension given, else $RAILCM_EXTENSION, else the installed one (a
    checkout's build/railcm.so, or PREFIX/lib/railcm/railcm.so beside PREFIX/lib/python3/
    dist-packages), and says in one line why not when it cannot, a Python whose sqlite3 has no
    enable_load_extension included;
  - the database is untrusted by default, extension loading is off once railcm is loaded, and
    modes 'rw' and 'ro' neither create nor (ro) write;
  - recording() returns a passage's samples bit for bit, raw float32 or coded (ts_encode);
  - refresh() calls progress(done, total) before the first batch and after each committed one,
    an exception it raises (Ctrl-C too) stops the refresh with the batches committed and is
    raised again; with progress and small batches it writes the output test_output_hashes.py pins;
  - pip install --no-deps --no-build-isolation of the checkout (Debian's pip and setuptools)
    installs the package with the version of VERSION, which railcm_version() gives too.
"""
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import unittest
from unittest import mock

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, synth_database
from test_output_hashes import check_refresh_outputs

sys.path.insert(0, os.path.join(SOURCE_DIR, "python"))
import railcm  # noqa: E402

PYTHON = "/usr/bin/python3"
VERSION = open(os.path.join(SOURCE_DIR, "VERSION"), encoding="utf-8").read().strip()
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
CODED_MAGIC = bytes([0x43, 0x52, 0xC0, 0x7F])  # a float32 NaN: no raw recording starts so


def clean_env(**extra):
    """The environment without the variables that name an extension."""
    env = {k: v for k, v in os.environ.items() if k not in ("RAILCM_EXTENSION", "RAILCM_EXT")}
    env.update(extra)
    return env


class Connect(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-package-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_the_argument_loads_the_extension(self):
        conn = railcm.connect(":memory:", EXT)
        self.assertEqual(railcm.version(conn), VERSION)
        self.assertEqual(conn.execute("SELECT ts_len(ts_from_json('[1, 2, 3]'))").fetchone()[0], 3)
        conn.close()

    def test_the_environment_names_it_when_no_argument_does(self):
        with mock.patch.dict(os.environ, {"RAILCM_EXTENSION": EXT}):
            self.assertEqual(railcm.default_extension(), EXT)
            conn = railcm.connect(":memory:")
            self.assertEqual(railcm.version(conn), VERSION)
            conn.close()
        missing = os.path.join(self.tmp, "none.so")
        with mock.patch.dict(os.environ, {"RAILCM_EXTENSION": missing}):
            with self.assertRaises(railcm.ExtensionError) as caught:
                railcm.connect(":memory:")
        self.assertIn("cannot load the railcm extension %s" % missing, str(caught.exception))
        self.assertNotIn("\n", str(caught.exception))

    def test_the_argument_wins_over_the_environment(self):
        with mock.patch.dict(os.environ, {"RAILCM_EXTENSION": os.path.join(self.tmp, "none.so")}):
            conn = railcm.connect(":memory:", EXT)
            self.assertEqual(railcm.version(conn), VERSION)
            conn.close()

    def test_in_a_checkout_the_default_is_its_build(self):
        candidates = railcm.extension_candidates()
        self.assertEqual(candidates[0], os.path.join(SOURCE_DIR, "build", "railcm.so"))
        self.assertIn("/usr/lib/railcm/railcm.so", candidates)

    def test_installed_the_default_is_beside_the_package(self):
        """A prefix laid out as cmake --install lays it: PREFIX/lib/python3/dist-packages/railcm
        and PREFIX/lib/railcm/railcm.so, run with no variable naming an extension."""
        prefix = os.path.join(self.tmp, "prefix")
        package = os.path.join(prefix, "lib", "python3", "dist-packages", "railcm")
        os.makedirs(package)
        shutil.copy(os.path.join(SOURCE_DIR, "python", "railcm", "__init__.py"), package)
        os.makedirs(os.path.join(prefix, "lib", "railcm"))
        shutil.copy(EXT, os.path.join(prefix, "lib", "railcm", "railcm.so"))
        code = ("import sys; sys.path.insert(0, %r); import railcm; conn = railcm.connect(':memory:'); "
                "print(railcm.__file__); print(railcm.default_extension()); print(railcm.version(conn))"
                % os.path.dirname(package))
        done = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60, cwd=self.tmp,
                              env=clean_env())
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(done.stdout.split("\n")[:3],
                         [os.path.join(package, "__init__.py"), os.path.join(prefix, "lib", "railcm", "railcm.so"),
                          VERSION])

    def test_no_extension_found_is_one_line_naming_where_it_looked(self):
        with mock.patch.object(railcm, "extension_candidates", return_value=[os.path.join(self.tmp, "a.so")]), \
                mock.patch.dict(os.environ, clean_env(), clear=True):
            with self.assertRaises(railcm.ExtensionError) as caught:
                railcm.connect(":memory:")
        message = str(caught.exception)
        self.assertIn("no railcm extension found", message)
        self.assertIn(os.path.join(self.tmp, "a.so"), message)
        self.assertIn("RAILCM_EXTENSION", message)
        self.assertNotIn("\n", message)

    def test_a_sqlite3_that_cannot_load_extensions_is_named(self):
        """As a Python built without --enable-loadable-sqlite-extensions: its connections have no
        enable_load_extension."""
        real_connect = sqlite3.connect

        class WithoutLoading:
            def __init__(self, conn):
                self._conn = conn

            def __getattr__(self, name):
                if name in ("enable_load_extension", "load_extension"):
                    raise AttributeError(name)
                return getattr(self._conn, name)

        with mock.patch.object(railcm.sqlite3, "connect", lambda *a, **k: WithoutLoading(real_connect(*a, **k))):
            with self.assertRaises(railcm.ExtensionError) as caught:
                railcm.connect(":memory:", EXT)
        message = str(caught.exception)
        self.assertIn("cannot load extensions", message)
        self.assertIn("enable_load_extension", message)
        self.assertNotIn("\n", message)

    @unittest.skipIf(SANITIZED, "another interpreter under the sanitizer's LD_PRELOAD: Release only")
    def test_a_real_python_without_extension_loading(self):
        """Any python3 on PATH other than Debian's whose sqlite3 cannot load extensions (a
        self-built one, as pyenv builds by default): connect() and a script run with it say so
        in one line."""
        without = None
        for folder in os.environ.get("PATH", "").split(os.pathsep):
            candidate = os.path.join(folder, "python3")
            if not os.access(candidate, os.X_OK) or os.path.realpath(candidate) == os.path.realpath(PYTHON):
                continue
            probe = subprocess.run([candidate, "-c", "import sqlite3; print(hasattr(sqlite3.Connection, "
                                    "'enable_load_extension'))"], capture_output=True, text=True, timeout=60)
            if probe.returncode == 0 and probe.stdout.strip() == "False":
                without = candidate
                break
        if without is None:
            self.skipTest("no python3 on PATH whose sqlite3 lacks extension loading")
        code = ("import sys; sys.path.insert(0, %r); import railcm\ntry:\n    railcm.connect(':memory:', %r)\n"
                "except railcm.ExtensionError as e:\n    print(e)" % (os.path.join(SOURCE_DIR, "python"), EXT))
        done = subprocess.run([without, "-c", code], capture_output=True, text=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("sqlite3 module cannot load extensions", done.stdout)
        db = os.path.join(self.tmp, "any.db")
        sqlite3.connect(db).close()
        report = subprocess.run([without, os.path.join(SOURCE_DIR, "scripts", "railcm-report"), db,
                                 os.path.join(self.tmp, "out.html")], capture_output=True, text=True, timeout=60)
        self.assertEqual(report.returncode, 2, report.stderr)
        self.assertEqual(len(report.stderr.splitlines()), 1, report.stderr)
        self.assertIn("cannot load extensions", report.stderr)
        print("%s: %s" % (without, report.stderr.strip()))

    def test_untrusted_by_default_and_loading_off_afterwards(self):
        conn = railcm.connect(":memory:", EXT)
        self.assertEqual(conn.execute("PRAGMA trusted_schema").fetchone()[0], 0)
        with self.assertRaisesRegex(sqlite3.OperationalError, "not authorized"):
            conn.execute("SELECT load_extension(?)", (EXT,)).fetchone()
        conn.close()
        conn = railcm.connect(":memory:", EXT, trusted_schema=True)
        self.assertEqual(conn.execute("PRAGMA trusted_schema").fetchone()[0], 1)
        conn.close()

    def test_modes(self):
        path = os.path.join(self.tmp, "m.db")
        for mode in ("rw", "ro"):
            with self.assertRaises(railcm.Error) as caught:
                railcm.connect(path, EXT, mode=mode)
            self.assertEqual(str(caught.exception), "no such database: %s (make it with sql/schema.sql)" % path)
            self.assertFalse(os.path.exists(path))
        with self.assertRaisesRegex(railcm.Error, "is not a regular file"):
            railcm.connect(self.tmp, EXT, mode="rw")
        conn = railcm.connect(path, EXT)  # rwc
        conn.execute("CREATE TABLE t (x)")
        conn.close()
        conn = railcm.connect(path, EXT, mode="ro")
        with self.assertRaisesRegex(sqlite3.OperationalError, "readonly"):
            conn.execute("INSERT INTO t VALUES (1)")
        conn.close()
        conn = railcm.connect(path, extension=False, mode="rw")  # no extension
        conn.execute("INSERT INTO t VALUES (1)")
        with self.assertRaisesRegex(sqlite3.OperationalError, "no such function"):
            conn.execute("SELECT railcm_version()")
        conn.close()
        with self.assertRaises(ValueError):
            railcm.connect(path, EXT, mode="w")


class WithDatabase(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-package-db-")
        cls.template = synth_database(cls.tmp, 2, 7, 1, raw=True)  # 12 passages, float32

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def fresh(self, name):
        path = os.path.join(self.tmp, name)
        shutil.copy(self.template, path)
        return railcm.connect(path, EXT, mode="rw")

    def test_recording_raw_and_coded(self):
        conn = self.fresh("recording.db")
        ids = [r[0] for r in conn.execute("SELECT passage_id FROM passages ORDER BY passage_id")]
        self.assertEqual(len(ids), 12)
        raw = {}
        for pid in ids:
            blob = conn.execute("SELECT accel FROM passages WHERE passage_id = ?", (pid,)).fetchone()[0]
            if blob[:4] != CODED_MAGIC:
                raw[pid] = np.frombuffer(blob, dtype="<f4")
        self.assertTrue(raw, "no raw recording to compare with")
        coded = list(raw)[:3]
        conn.executemany("UPDATE passages SET accel = ts_encode(accel) WHERE passage_id = ?", [(p,) for p in coded])
        for pid in coded:
            blob = conn.execute("SELECT accel FROM passages WHERE passage_id = ?", (pid,)).fetchone()[0]
            self.assertEqual(blob[:4], CODED_MAGIC, "passage %d was not coded" % pid)
            self.assertLess(len(blob), raw[pid].nbytes)
        for pid, expected in raw.items():
            got = railcm.recording(conn, pid)
            self.assertEqual(got.dtype, np.dtype("<f4"))
            self.assertEqual(got.tobytes(), expected.tobytes(), "passage %d" % pid)
        with self.assertRaisesRegex(railcm.Error, "no passage 999999"):
            railcm.recording(conn, 999999)
        conn.execute("UPDATE passages SET accel = NULL, recording_state = 'dropped' WHERE passage_id = ?", (ids[-1],))
        with self.assertRaisesRegex(railcm.Error, "has no recording"):
            railcm.recording(conn, ids[-1])
        conn.close()

    def test_refresh_reports_each_committed_batch(self):
        conn = self.fresh("progress.db")
        seen = []

        def progress(done, total):
            committed = sqlite3.connect(os.path.join(self.tmp, "progress.db"))
            seen.append((done, total, committed.execute("SELECT count(*) FROM passage_metrics").fetchone()[0]))
            committed.close()

        summary = railcm.refresh(conn, progress, batch_size=5)
        self.assertEqual(summary["done"], 12)
        # done as committed: another connection counts the same metrics rows.
        self.assertEqual(seen, [(0, 12, 0), (5, 12, 5), (10, 12, 10), (12, 12, 12)])
        self.assertEqual(railcm.refresh(conn, progress)["done"], 0)
        self.assertEqual(seen[-1][:2], (0, 0))
        calls = len(seen)
        with self.assertRaisesRegex(sqlite3.OperationalError, "user-defined function raised exception"):
            conn.execute("SELECT railcm_python_progress(1, 2)").fetchone()  # left calling no progress
        self.assertEqual(len(seen), calls)
        conn.close()

    @unittest.skipIf(SANITIZED, "the pinned hashes are the Release build's")
    def test_refresh_with_progress_gives_the_pinned_output(self):
        """refresh() with a progress function and batches of 5 writes what cm_refresh() alone
        writes: the hashes test_output_hashes.py pins for the same passages."""
        tmp = tempfile.mkdtemp(prefix="railcm-package-hash-", dir=self.tmp)
        conn = railcm.connect(synth_database(tmp, 4, 2024, 2), EXT, mode="rw")
        calls = []
        summary = railcm.refresh(conn, lambda done, total: calls.append(done), batch_size=5)
        self.assertEqual(calls, list(range(0, summary["done"], 5)) + [summary["done"]])
        check_refresh_outputs(self, conn)
        conn.close()

    def test_an_exception_in_progress_stops_the_refresh_and_is_raised(self):
        conn = self.fresh("stop.db")

        class Stop(Exception):
            pass

        def progress(done, total):
            if done >= 4:
                raise Stop("enough at %d" % done)

        with self.assertRaisesRegex(Stop, "enough at 4"):
            railcm.refresh(conn, progress, batch_size=4)
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0], 4)
        self.assertEqual(railcm.refresh(conn)["done"], 8)  # the next call resumes
        conn.close()

    def test_ctrl_c_during_a_refresh_with_progress(self):
        """SIGINT reaches Python at the next progress call: the refresh stops there with
        KeyboardInterrupt, the batches before it committed."""
        path = os.path.join(self.tmp, "sigint.db")
        shutil.copy(self.template, path)
        code = """
import sys, time
sys.path.insert(0, %r)
import railcm
conn = railcm.connect(%r, %r, mode="rw")
def progress(done, total):
    print("progress", done, total, flush=True)
    if done:
        time.sleep(0.5)
try:
    railcm.refresh(conn, progress, batch_size=2)
    print("finished")
except KeyboardInterrupt:
    print("interrupted", conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0])
""" % (os.path.join(SOURCE_DIR, "python"), path, EXT)
        proc = subprocess.Popen([PYTHON, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines = []
        while True:
            line = proc.stdout.readline()
            lines.append(line.strip())
            if line.startswith("progress 2 ") or not line:
                break
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        lines += out.strip().split("\n")
        self.assertEqual(proc.returncode, 0, err)
        self.assertIn("progress 2 12", lines)
        self.assertNotIn("finished", lines)
        interrupted = [line for line in lines if line.startswith("interrupted")]
        self.assertEqual(len(interrupted), 1, lines)
        committed = int(interrupted[0].split()[1])
        self.assertTrue(2 <= committed < 12, lines)
        self.assertEqual(committed % 2, 0, "whole batches only")

    def test_refresh_without_progress_and_a_bad_progress_name(self):
        conn = self.fresh("plain.db")
        with self.assertRaisesRegex(sqlite3.OperationalError,
                                    r"cm_refresh: argument 2 \(progress\) must name an SQL function .*no_such_fn"):
            conn.execute("SELECT cm_refresh(128, 'no_such_fn')").fetchone()
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0], 0)
        summary = railcm.refresh(conn)
        self.assertEqual(summary["done"], 12)
        self.assertEqual(json.loads(json.dumps(summary)), summary)
        conn.close()


@unittest.skipIf(SANITIZED, "packaging, not the extension's code: Release only")
class PipInstall(unittest.TestCase):
    def test_pip_installs_the_checkout(self):
        """pip install --no-deps --no-build-isolation, as docs/python.md says, into a target
        folder (pip refuses Debian's own, externally managed, site-packages)."""
        tmp = tempfile.mkdtemp(prefix="railcm-pip-")
        try:
            source = os.path.join(tmp, "source")  # a copy: the build leaves build/ and egg-info behind
            os.makedirs(source)
            for name in ("pyproject.toml", "VERSION", "LICENSE"):
                shutil.copy(os.path.join(SOURCE_DIR, name), source)
            os.makedirs(os.path.join(source, "docs"))
            shutil.copy(os.path.join(SOURCE_DIR, "docs", "python.md"), os.path.join(source, "docs"))
            shutil.copytree(os.path.join(SOURCE_DIR, "python"), os.path.join(source, "python"),
                            ignore=shutil.ignore_patterns("__pycache__"))
            target = os.path.join(tmp, "site")
            done = subprocess.run([PYTHON, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
                                   "--quiet", "--target", target, source], capture_output=True, text=True,
                                  timeout=300, cwd=tmp, env=clean_env(PIP_DISABLE_PIP_VERSION_CHECK="1"))
            self.assertEqual(done.returncode, 0, done.stdout + done.stderr)
            code = ("import sys; sys.path.insert(0, %r); import importlib.metadata as m, railcm; "
                    "print(railcm.__file__); print(m.version('railcm')); "
                    "print(railcm.version(railcm.connect(':memory:', %r)))" % (target, EXT))
            shown = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp,
                                   env=clean_env())
            self.assertEqual(shown.returncode, 0, shown.stderr)
            self.assertEqual(shown.stdout.split("\n")[:3],
                             [os.path.join(target, "railcm", "__init__.py"), VERSION, VERSION])
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
