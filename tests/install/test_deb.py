"""The Debian package (docs/install.md): cpack -G DEB on the Release build, then
  - its files (dpkg-deb -c): the extension and its programs in /usr/lib/railcm, the scripts in
    /usr/bin, the SQL files, the Python package, the docs; no test program;
  - its declared dependencies (dpkg-deb -f): python3, python3-numpy, sqlite3, and for every
    library that an ELF file in the package needs (its NEEDED entries), the Debian package that
    owns that library on this machine;
  - its version, VERSION's;
  - dpkg -i, the extension loaded from its installed path by the sqlite3 shell and by
    /usr/bin/python3's `import railcm` with no variable naming it, railcm-ingest --help and the
    demo (1 passage per crossing and day) from /usr/bin, then dpkg -P, after which no file of
    it is left.
Installing needs root (dpkg) and a machine without a railcm package of its own: otherwise that
part is skipped and says why (CI runs as root on a fresh machine). Runs of this test on one
machine take turns (flock). Release build only."""
import fcntl
import glob
import os
import re
import shutil
import subprocess
import tempfile
import time
import unittest

SOURCE_DIR = os.environ["RAILCM_SOURCE_DIR"]
BUILD_DIR = os.environ["RAILCM_BUILD_DIR"]
VERSION = open(os.path.join(SOURCE_DIR, "VERSION"), encoding="utf-8").read().strip()
LOCK = "/tmp/railcm-deb-test.lock"


def run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, timeout=kw.pop("timeout", 300), **kw)


def clean_env():
    return {k: v for k, v in os.environ.items() if not k.startswith("RAILCM_") and k != "PYTHONPATH"}


def depends_names(field):
    """Package names of a Depends field ('a (>= 1), b | c' -> {a, b, c})."""
    names = set()
    for alternative in re.split(r"[,|]", field):
        alternative = alternative.strip()
        if alternative:
            names.add(re.split(r"[\s(:]", alternative, 1)[0])
    return names


def dpkg(*args):
    """dpkg with args, tried again for up to 120 s while another process (an apt-get of
    scripts/install-deps) holds dpkg's lock."""
    deadline = time.time() + 120
    while True:
        done = run(["dpkg", *args])
        if done.returncode == 0 or "lock" not in done.stderr or time.time() > deadline:
            return done
        time.sleep(2)


def installed(package):
    done = run(["dpkg-query", "-W", "-f=${Status}", package])
    return done.returncode == 0 and "install ok installed" in done.stdout


class DebianPackage(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = open(LOCK, "a")
        fcntl.flock(cls.lock, fcntl.LOCK_EX)  # one run of this test at a time on the machine
        cls.tmp = tempfile.mkdtemp(prefix="railcm-deb-")
        out = os.path.join(cls.tmp, "packages")
        start = time.time()
        done = run(["cpack", "-G", "DEB", "--config", os.path.join(BUILD_DIR, "CPackConfig.cmake"),
                    "-B", out], cwd=cls.tmp, timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr
        print("cpack -G DEB took %.1f s" % (time.time() - start))
        debs = glob.glob(os.path.join(out, "*.deb"))
        assert len(debs) == 1, (debs, done.stdout)
        cls.deb = debs[0]
        cls.contents = run(["dpkg-deb", "-c", cls.deb]).stdout
        cls.files = sorted(line.split()[5][1:] for line in cls.contents.splitlines() if not line.startswith("d"))
        cls.extracted = os.path.join(cls.tmp, "extracted")
        assert run(["dpkg-deb", "-x", cls.deb, cls.extracted]).returncode == 0

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)
        cls.lock.close()

    def field(self, name):
        done = run(["dpkg-deb", "-f", self.deb, name])
        self.assertEqual(done.returncode, 0, done.stderr)
        return done.stdout.strip()

    def test_name_version_and_file_name(self):
        self.assertEqual(self.field("Package"), "railcm")
        self.assertEqual(self.field("Version"), VERSION)
        arch = run(["dpkg", "--print-architecture"]).stdout.strip()
        self.assertEqual(self.field("Architecture"), arch)
        self.assertEqual(os.path.basename(self.deb), "railcm_%s_%s.deb" % (VERSION, arch))

    def test_contents(self):
        for path in ("/usr/lib/railcm/railcm.so", "/usr/lib/railcm/railcm-read", "/usr/lib/railcm/railcm-synth",
                     "/usr/lib/railcm/railcm-geometry", "/usr/bin/railcm-ingest", "/usr/bin/railcm-report",
                     "/usr/bin/railcm-notify", "/usr/bin/railcm-worker", "/usr/bin/railcm-demo",
                     "/usr/share/railcm/sql/schema.sql", "/usr/share/railcm/sql/alert_rules.sql",
                     "/usr/share/railcm/fixtures/make-demo-db", "/usr/lib/python3/dist-packages/railcm/__init__.py",
                     "/usr/share/doc/railcm/LICENSE", "/usr/share/doc/railcm/CHANGELOG.md",
                     "/usr/share/doc/railcm/docs/install.md"):
            self.assertIn(path, self.files, self.contents)
        self.assertFalse([f for f in self.files if not f.startswith("/usr/")], "files outside /usr")
        self.assertFalse([f for f in self.files if re.search(r"_tests$|railcm-test-|/bench_", f)])
        mode = next(line.split()[0] for line in self.contents.splitlines() if line.endswith("./usr/bin/railcm-ingest"))
        self.assertEqual(mode, "-rwxr-xr-x")

    def test_declared_dependencies(self):
        depends = self.field("Depends")
        names = depends_names(depends)
        for name in ("python3", "python3-numpy", "sqlite3", "libsqlite3-0", "libstdc++6", "libc6"):
            self.assertIn(name, names, depends)
        # Every library an ELF file of the package needs is owned by a package it depends on.
        needed = {}
        for relative in self.files:
            path = self.extracted + relative
            with open(path, "rb") as f:
                if f.read(4) != b"\x7fELF":
                    continue
            dynamic = run(["objdump", "-p", path]).stdout
            for library in re.findall(r"^\s+NEEDED\s+(\S+)", dynamic, re.M):
                needed.setdefault(library, []).append(relative)
        self.assertIn("libsqlite3.so.0", needed)
        self.assertTrue({"libhdf5_serial.so.103", "libsndfile.so.1"} <= set(needed), sorted(needed))
        self.assertTrue(any(lib.startswith("libfftw3") for lib in needed), sorted(needed))
        self.assertTrue(any(lib.startswith("libcholmod") for lib in needed), sorted(needed))
        unowned = []
        for library, users in sorted(needed.items()):
            resolved = run(["ldconfig", "-p"]).stdout
            match = re.search(r"^\s+%s \(.*\) => (\S+)$" % re.escape(library), resolved, re.M)
            self.assertIsNotNone(match, "%s (needed by %s) is not on this machine" % (library, users))
            owner = run(["dpkg", "-S", os.path.realpath(match.group(1))])
            if owner.returncode != 0:
                owner = run(["dpkg", "-S", match.group(1)])
            self.assertEqual(owner.returncode, 0, owner.stderr)
            packages = {p.split(":")[0].strip() for p in owner.stdout.split(": ", 1)[0].split(",")}
            if not packages & names:
                unowned.append("%s (%s) by %s" % (library, ", ".join(sorted(packages)), users[0]))
        self.assertEqual(unowned, [], "needed but not in Depends: " + depends)
        print("Depends: %s" % depends)

    def test_install_load_and_remove(self):
        if os.geteuid() != 0:
            self.skipTest("dpkg -i needs root (CI runs as root)")
        if installed("railcm"):
            self.skipTest("a railcm package is already installed on this machine; not replacing it")
        missing = sorted(n for n in depends_names(self.field("Depends")) if not installed(n))
        self.assertEqual(missing, [], "dependencies not installed here (scripts/install-deps installs them)")
        done = dpkg("-i", self.deb)
        try:
            self.assertEqual(done.returncode, 0, done.stdout + done.stderr)
            self.assertTrue(installed("railcm"))
            self.assertTrue(os.path.isfile("/usr/lib/railcm/railcm.so"))
            shell = run(["sqlite3", ":memory:", ".load /usr/lib/railcm/railcm", "SELECT railcm_version()"],
                        cwd=self.tmp)
            self.assertEqual((shell.returncode, shell.stdout.strip()), (0, VERSION), shell.stderr)
            code = ("import railcm; conn = railcm.connect(':memory:'); print(railcm.__file__); "
                    "print(railcm.default_extension()); print(railcm.version(conn))")
            python = run(["/usr/bin/python3", "-c", code], cwd=self.tmp, env=clean_env())
            self.assertEqual(python.returncode, 0, python.stderr)
            self.assertEqual(python.stdout.split("\n")[:3], ["/usr/lib/python3/dist-packages/railcm/__init__.py",
                                                             "/usr/lib/railcm/railcm.so", VERSION])
            helped = run(["/usr/bin/railcm-ingest", "--help"], cwd=self.tmp, env=clean_env())
            self.assertEqual(helped.returncode, 0, helped.stderr)
            self.assertIn("MANIFEST", helped.stdout)
            # The demo from the installed files, at 1 passage per crossing and day.
            start = time.time()
            demo = run(["railcm-demo", "demo.db", "1", "3"], cwd=self.tmp, timeout=600,
                       env=dict(clean_env(), PATH="/usr/bin:/bin"))
            print("railcm-demo from the package took %.1f s" % (time.time() - start))
            self.assertEqual(demo.returncode, 0, demo.stdout[-2000:] + demo.stderr[-2000:])
            self.assertRegex(demo.stdout, r"540 passages, \d+ with a cabin-car window")
            self.assertTrue(os.path.isfile(os.path.join(self.tmp, "demo.html")))
        finally:
            removed = dpkg("-P", "railcm")
        self.assertEqual(removed.returncode, 0, removed.stdout + removed.stderr)
        self.assertFalse(installed("railcm"))
        left = [f for f in self.files if os.path.lexists(f)]
        self.assertEqual(left, [], "files left after dpkg -P")
        # Python wrote byte code there when railcm was imported above; prerm removes it.
        for folder in ("/usr/lib/python3/dist-packages/railcm", "/usr/lib/railcm", "/usr/share/railcm"):
            self.assertFalse(os.path.exists(folder), folder + " left after dpkg -P")


if __name__ == "__main__":
    unittest.main()
