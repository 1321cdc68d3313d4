"""cmake --install into a temporary prefix, and the demo run from there (docs/install.md):
  - the prefix holds the extension, its reader and the demo's programs in lib/railcm, the
    scripts in bin, the SQL files in share/railcm/sql, the Python package in
    lib/python3/dist-packages and the docs in share/doc/railcm, and no test program;
  - one version: VERSION, CMake's project version, the installed railcm_version(), the first
    section of CHANGELOG.md;
  - the installed scripts find the installed package and extension with no variable naming
    either, run from a folder outside the checkout;
  - railcm-demo from the prefix at 1 passage per crossing and day makes the database (540
    passages, all with metrics), prints the ranking with VAD 131 worst, and writes the report.
Release build only (tests/CMakeLists.txt: not under the sanitizers)."""
import os
import re
import shutil
import sqlite3
import subprocess
import tempfile
import time
import unittest

SOURCE_DIR = os.environ["RAILCM_SOURCE_DIR"]
BUILD_DIR = os.environ["RAILCM_BUILD_DIR"]
VERSION = open(os.path.join(SOURCE_DIR, "VERSION"), encoding="utf-8").read().strip()
PYTHON = "/usr/bin/python3"


def clean_env(**extra):
    """No variable that names railcm's build, extension or sources."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAILCM_") and k != "PYTHONPATH"}
    env.update(extra)
    return env


def cmake_project_version():
    with open(os.path.join(BUILD_DIR, "CMakeCache.txt"), encoding="utf-8") as f:
        for line in f:
            if line.startswith("CMAKE_PROJECT_VERSION:"):
                return line.split("=", 1)[1].strip()
    raise AssertionError("no CMAKE_PROJECT_VERSION in %s/CMakeCache.txt" % BUILD_DIR)


class CmakeInstall(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-install-")
        cls.prefix = os.path.join(cls.tmp, "prefix")
        start = time.time()
        done = subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", cls.prefix], capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, done.stdout + done.stderr
        print("cmake --install took %.1f s" % (time.time() - start))
        cls.files = sorted(os.path.relpath(os.path.join(d, f), cls.prefix)
                           for d, _, names in os.walk(cls.prefix) for f in names)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_tree(self):
        expected = ["lib/railcm/railcm.so", "lib/railcm/railcm-read", "lib/railcm/railcm-synth",
                    "lib/railcm/railcm-geometry", "bin/railcm-ingest", "bin/railcm-report", "bin/railcm-notify",
                    "bin/railcm-worker", "bin/railcm-demo", "share/railcm/sql/schema.sql",
                    "share/railcm/sql/alert_rules.sql", "share/railcm/sql/views.sql",
                    "share/railcm/fixtures/crossings.csv", "share/railcm/fixtures/make-demo-db",
                    "share/railcm/fixtures/synth/demo_schedule.csv",
                    "share/railcm/fixtures/synth/crossing_condition.csv",
                    "share/railcm/fixtures/geometry/load-geometry",
                    "lib/python3/dist-packages/railcm/__init__.py", "share/doc/railcm/README.md",
                    "share/doc/railcm/CHANGELOG.md", "share/doc/railcm/LICENSE", "share/doc/railcm/docs/install.md",
                    "share/doc/railcm/docs/python.md", "share/doc/railcm/docs/functions.md"]
        missing = [f for f in expected if f not in self.files]
        self.assertEqual(missing, [], "\n".join(self.files))
        migrations = sorted(f for f in os.listdir(os.path.join(SOURCE_DIR, "sql", "migrations")) if f.endswith(".sql"))
        self.assertTrue(migrations)
        self.assertEqual(sorted(f[len("share/railcm/sql/migrations/"):] for f in self.files
                                if f.startswith("share/railcm/sql/migrations/")), migrations)
        for program in ("bin/railcm-ingest", "bin/railcm-demo", "lib/railcm/railcm-read",
                        "share/railcm/fixtures/make-demo-db", "share/railcm/fixtures/geometry/load-geometry"):
            self.assertTrue(os.access(os.path.join(self.prefix, program), os.X_OK), program)
        tests = [f for f in self.files if re.search(r"_tests$|^bin/bench|railcm-test-", f)]
        self.assertEqual(tests, [], "test or benchmark programs installed")
        self.assertFalse([f for f in self.files if "__pycache__" in f or f.endswith(".pyc")])

    def test_one_version(self):
        self.assertRegex(VERSION, r"^\d+\.\d+\.\d+$")
        self.assertEqual(cmake_project_version(), VERSION)
        done = subprocess.run(["sqlite3", ":memory:", ".load %s/lib/railcm/railcm" % self.prefix,
                               "SELECT railcm_version()"], capture_output=True, text=True, timeout=60)
        self.assertEqual((done.returncode, done.stdout.strip()), (0, VERSION), done.stderr)
        with open(os.path.join(self.prefix, "share/doc/railcm/CHANGELOG.md"), encoding="utf-8") as f:
            headings = re.findall(r"^## (\S+)", f.read(), re.M)
        self.assertEqual(headings[:1], [VERSION], "CHANGELOG.md's first section is not this version's")

    def test_the_license_is_apache_2(self):
        with open(os.path.join(self.prefix, "share/doc/railcm/LICENSE"), encoding="utf-8") as f:
            text = f.read()
        self.assertIn("Apache License\n                           Version 2.0, January 2004", text)
        self.assertIn("END OF TERMS AND CONDITIONS", text)
        debian = "/usr/share/common-licenses/Apache-2.0"  # base-files' copy of the same text
        if os.path.isfile(debian):
            with open(debian, encoding="utf-8") as f:
                self.assertEqual(text, f.read())

    def test_the_scripts_find_the_installed_package_and_extension(self):
        code = ("import sys; sys.path.insert(0, %r); import railcm; print(railcm.__file__); "
                "print(railcm.default_extension())" % os.path.join(self.prefix, "lib/python3/dist-packages"))
        done = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60, cwd=self.tmp,
                              env=clean_env())
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(done.stdout.split("\n")[:2],
                         [os.path.join(self.prefix, "lib/python3/dist-packages/railcm/__init__.py"),
                          os.path.join(self.prefix, "lib/railcm/railcm.so")])
        for script in ("railcm-ingest", "railcm-report", "railcm-notify", "railcm-worker", "railcm-demo"):
            shown = subprocess.run([os.path.join(self.prefix, "bin", script), "--help"], capture_output=True,
                                   text=True, timeout=60, cwd=self.tmp, env=clean_env())
            self.assertEqual(shown.returncode, 0, script + ": " + shown.stderr)
            self.assertIn("usage", shown.stdout.lower(), script)
        missing = os.path.join(self.tmp, "none.db")
        done = subprocess.run([os.path.join(self.prefix, "bin", "railcm-report"), missing, missing + ".html"],
                              capture_output=True, text=True, timeout=60, cwd=self.tmp, env=clean_env())
        self.assertEqual((done.returncode, done.stderr.count("\n")), (2, 1), done.stderr)
        self.assertIn("no such database", done.stderr)

    def test_the_demo_runs_from_the_prefix(self):
        work = os.path.join(self.tmp, "work")
        os.makedirs(work)
        start = time.time()
        done = subprocess.run([os.path.join(self.prefix, "bin", "railcm-demo"), "demo.db", "1", "1"],
                              capture_output=True, text=True, timeout=600, cwd=work,
                              env=clean_env(PATH=os.path.join(self.prefix, "bin") + os.pathsep + os.environ["PATH"]))
        print("railcm-demo at 1 passage per crossing and day took %.1f s" % (time.time() - start))
        self.assertEqual(done.returncode, 0, done.stdout[-3000:] + done.stderr[-3000:])
        self.assertNotIn(SOURCE_DIR, done.stdout + done.stderr, "the demo used the checkout")
        self.assertIn("Ranking, worst first", done.stdout)
        ranking = done.stdout.split("Ranking, worst first", 1)[1].split("\n")
        first = next(line for line in ranking if re.match(r"^1\s", line))
        self.assertIn("VAD 131", first)
        self.assertRegex(done.stdout, r"540 passages, \d+ with a cabin-car window")
        conn = sqlite3.connect(os.path.join(work, "demo.db"))
        self.assertEqual(conn.execute("SELECT count(*) FROM passages").fetchone()[0], 540)
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0], 540)
        self.assertEqual(conn.execute("SELECT count(*) FROM crossing_scans").fetchone()[0], 7)
        conn.close()
        with open(os.path.join(work, "demo.html"), encoding="utf-8") as f:
            self.assertIn("VAD 131", f.read())


if __name__ == "__main__":
    unittest.main()
