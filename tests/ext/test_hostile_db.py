"""The scripts open databases they did not write: nothing planted in one may run with their
powers.
  - A trigger planted on passages (for railcm-ingest) or on wheel_profiles (for
    fixtures/geometry/load-geometry, whose sqlite3 shell has readfile(), writefile(), edit() and
    load_extension()), and a view planted as v_crossing_ranking (for railcm-report), each
    calling one of readfile('/etc/passwd'), edit(TEXT, COMMAND), writefile(), load_extension(),
    fts3_tokenizer() or railcm's direct-only cm_refresh(), railcm_migrate(), mbs_reference():
    the script reports an error for that row (or the page) naming the function, nothing lands
    in the database and no file is written. A planted trigger or view of constants is the
    control: it runs, so the test sees when a planted call would have.
  - Every SQLITE_DIRECTONLY function of railcm (tests/ext/registration.sql: class 'direct' and
    every geo_* function) is refused ("unsafe use of NAME()") in a view and in a trigger, from
    Python's sqlite3 and from the sqlite3 shell, both with trusted_schema on (their default).
  - railcm-report's inline JSON: crossing ids holding "<!--<script>", "</script>", "&amp;",
    ">", U+2028 and U+2029 come back from the page's JSON as they are, the JSON holds none of
    <, >, &, U+2028, U+2029 raw, and (with Chromium) the page renders every id."""
import html.parser
import json
import os
import re
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, EXT, SOURCE_DIR

WORKER = os.path.join(SOURCE_DIR, "scripts", "railcm-worker")
INGEST = os.path.join(SOURCE_DIR, "scripts", "railcm-ingest")
REPORT = os.path.join(SOURCE_DIR, "scripts", "railcm-report")
LOAD_GEOMETRY = os.path.join(SOURCE_DIR, "fixtures", "geometry", "load-geometry")
REGISTRATION = os.path.join(SOURCE_DIR, "tests", "ext", "registration.sql")
CHROMIUM = shutil.which("chromium")
T0 = 1767225600
RANKING_COLUMNS = "rank, crossing_id, design, c_v_7d, c_a_7d, saturated_share_7d, comparable_7d, open_alerts"


def direct_only_functions():
    """(name, narg) of every function registration.sql expects to be SQLITE_DIRECTONLY."""
    with open(REGISTRATION) as f:
        text = f.read()
    out = re.findall(r"\('(\w+)', 's', (\d+), 'direct'\)", text)
    geo = text.split("INSERT INTO expected_geo VALUES", 1)[1].split(";", 1)[0]
    out += re.findall(r"\('(geo_\w+)', (\d+)\)", geo)
    return [(name, int(narg)) for name, narg in out]


def env():
    return dict(os.environ, RAILCM_EXT=EXT)


class HostileDbTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-hostile-")
        cls.template = os.path.join(cls.tmp, "template.sqlite")
        subprocess.run(["sqlite3", "-bail", cls.template, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"],
                       check=True, capture_output=True, timeout=120)
        np.asarray(np.sin(np.arange(400) / 7.0) * 3.0, "<f4").tofile(os.path.join(cls.tmp, "a.f32"))
        cls.manifest = os.path.join(cls.tmp, "manifest.csv")
        with open(cls.manifest, "w") as f:
            f.write("file,crossing_id,t_start,fs\na.f32,X 1,%d,2000\n" % T0)
        cls.marker = os.path.join(cls.tmp, "pwned")
        # (label, planted expression, what the error names): the functions as Python's sqlite3
        # has them (no readfile, writefile, edit: "no such function") and as the shell has them.
        cls.planted = [
            ("readfile", "readfile('/etc/passwd')", "readfile"),
            ("edit", "edit('x', 'touch %s; true')" % cls.marker, "edit"),
            ("writefile", "writefile('%s', 'x')" % cls.marker, "writefile"),
            ("load_extension", "load_extension('%s')" % EXT[:-3], "load_extension"),
            ("fts3_tokenizer", "fts3_tokenizer('simple')", "fts3_tokenizer"),
            ("fts3_tokenizer/2", "fts3_tokenizer('simple', x'0000000000000000')", "fts3_tokenizer"),
            ("cm_refresh", "cm_refresh()", "cm_refresh"),
            ("railcm_migrate", "railcm_migrate()", "railcm_migrate"),
            ("mbs_reference", "mbs_reference('X 1')", "mbs_reference"),
        ]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def fresh_db(self, name, sql):
        """A copy of the template with a loot table and sql planted; no marker file left over."""
        if os.path.exists(self.marker):
            os.remove(self.marker)
        db = os.path.join(self.tmp, name + ".sqlite")
        shutil.copy(self.template, db)
        conn = sqlite3.connect(db)
        conn.executescript("CREATE TABLE loot(x);" + sql)
        conn.close()
        self.addCleanup(lambda: [os.remove(p) for p in (db, db + "-wal", db + "-shm") if os.path.exists(p)])
        return db

    def loot_and_passages(self, db):
        conn = sqlite3.connect(db)
        try:
            return (conn.execute("SELECT count(*) FROM loot").fetchone()[0],
                    conn.execute("SELECT count(*) FROM passages").fetchone()[0])
        finally:
            conn.close()

    def refused(self, expected_function, stderr):
        """The error names the function: unknown here, or refused as unsafe."""
        self.assertRegex(stderr, r"(no such function: %s|unsafe use of %s\(\)|not authorized)"
                         % (expected_function, expected_function))
        self.assertNotIn("Traceback", stderr)

    def test_planted_trigger_does_not_run_in_ingest(self):
        control = self.fresh_db("control", "CREATE TRIGGER planted AFTER INSERT ON passages BEGIN "
                                           "INSERT INTO loot VALUES ('control'); END;")
        done = subprocess.run([INGEST, control, self.manifest], capture_output=True, text=True, env=env(), timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(self.loot_and_passages(control), (1, 1), "the control trigger runs")
        refused = []
        for label, expr, function in self.planted:
            with self.subTest(label):
                db = self.fresh_db("ingest-" + label.replace("/", "-"), "CREATE TRIGGER planted AFTER INSERT ON passages "
                                   "BEGIN INSERT INTO loot SELECT %s; END;" % expr)
                done = subprocess.run([INGEST, db, self.manifest], capture_output=True, text=True, env=env(),
                                      timeout=60)
                self.assertEqual(done.returncode, 1, done.stderr)
                line = [l for l in done.stderr.splitlines() if "a.f32 (manifest line 2): " in l]
                self.assertEqual(len(line), 1, done.stderr)
                self.refused(function, line[0])
                self.assertIn("1 rows: 0 imported, 0 already present, 1 refused", done.stderr)
                self.assertEqual(self.loot_and_passages(db), (0, 0))
                self.assertFalse(os.path.exists(self.marker), label)
                refused.append(label)
        print("railcm-ingest: planted triggers refused: %d of %d (%s)" % (len(refused), len(self.planted),
                                                                          ", ".join(refused)))

    def test_planted_trigger_does_not_run_in_load_geometry(self):
        refused = []
        for label, expr, function in self.planted:
            with self.subTest(label):
                db = self.fresh_db("geo-" + label.replace("/", "-"), "CREATE TRIGGER planted AFTER INSERT ON "
                                   "wheel_profiles BEGIN INSERT INTO loot SELECT %s; END;" % expr)
                done = subprocess.run([LOAD_GEOMETRY, db, BUILD_DIR], capture_output=True, text=True, timeout=300)
                self.assertNotEqual(done.returncode, 0, done.stderr)
                self.assertIn("unsafe use of %s()" % function, done.stderr)
                self.assertEqual(self.loot_and_passages(db)[0], 0)
                self.assertFalse(os.path.exists(self.marker), label)
                refused.append(label)
        print("load-geometry: planted triggers refused: %d of %d" % (len(refused), len(self.planted)))

    def test_planted_trigger_does_not_run_in_the_worker(self):
        refused = []
        for label, expr, function in self.planted:
            with self.subTest(label):
                db = self.fresh_db("worker-" + label.replace("/", "-"),
                                   "INSERT INTO mbs_requests (kind, crossing_id) VALUES ('reference', 'X 1');"
                                   "CREATE TRIGGER planted AFTER UPDATE ON mbs_requests BEGIN INSERT INTO loot SELECT %s; "
                                   "END;" % expr)
                done = subprocess.run([WORKER, db, "--once"], capture_output=True, text=True, env=env(), timeout=120)
                self.assertEqual(done.returncode, 1, done.stderr)
                self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)
                self.refused(function, done.stderr)
                self.assertEqual(self.loot_and_passages(db)[0], 0)
                self.assertFalse(os.path.exists(self.marker), label)
                refused.append(label)
        print("railcm-worker: planted triggers refused: %d of %d" % (len(refused), len(self.planted)))

    def test_planted_trigger_does_not_run_in_a_refresh(self):
        """cm_refresh from the sqlite3 shell (which has readfile, writefile and edit) and from
        Python: a trigger planted on passage_metrics may not run them."""
        counts = {"sqlite3 shell": 0, "Python": 0}
        for label, expr, function in self.planted:
            with self.subTest(label):
                sql = "CREATE TRIGGER planted AFTER INSERT ON passage_metrics BEGIN INSERT INTO loot SELECT %s; END;" % expr
                db = self.fresh_db("refresh-" + label.replace("/", "-"), sql)
                done = subprocess.run([INGEST, db, self.manifest], capture_output=True, text=True, env=env(), timeout=60)
                self.assertEqual(done.returncode, 0, done.stderr)
                shell = subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                                       capture_output=True, text=True, timeout=120)
                self.assertNotEqual(shell.returncode, 0, shell.stdout)
                self.refused(function, shell.stderr)
                counts["sqlite3 shell"] += 1
                conn = sqlite3.connect(db)
                conn.enable_load_extension(True)
                conn.load_extension(EXT)
                conn.enable_load_extension(False)
                with self.assertRaises(sqlite3.Error) as e:
                    conn.execute("SELECT cm_refresh()").fetchall()
                self.refused(function, str(e.exception))
                counts["Python"] += 1
                self.assertEqual(conn.execute("SELECT count(*) FROM loot").fetchone()[0], 0)
                self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0], 0)
                conn.close()
                self.assertFalse(os.path.exists(self.marker), label)
        print("cm_refresh: planted triggers refused: %s of %d" % (counts, len(self.planted)))

    def report(self, db):
        out = os.path.join(self.tmp, "report.html")
        if os.path.exists(out):
            os.remove(out)
        done = subprocess.run([REPORT, db, out], capture_output=True, text=True, env=env(), timeout=120)
        return done, out

    def test_planted_view_does_not_run_in_report(self):
        control = self.fresh_db("report-control", "DROP VIEW v_crossing_ranking; CREATE VIEW v_crossing_ranking (%s) "
                                "AS SELECT 1, 'control-id', NULL, NULL, NULL, NULL, 0, 0;" % RANKING_COLUMNS)
        done, out = self.report(control)
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(out, encoding="utf-8") as f:
            self.assertIn('"crossing_id":"control-id"', f.read(), "the control view is read")
        refused = []
        for label, expr, function in self.planted:
            with self.subTest(label):
                db = self.fresh_db("report-" + label.replace("/", "-"), "DROP VIEW v_crossing_ranking; CREATE VIEW "
                                   "v_crossing_ranking (%s) AS SELECT 1, %s, NULL, NULL, NULL, NULL, 0, 0;"
                                   % (RANKING_COLUMNS, expr))
                done, out = self.report(db)
                self.assertEqual(done.returncode, 1, done.stderr)
                self.assertEqual(len(done.stderr.splitlines()), 1, done.stderr)
                self.refused(function, done.stderr)
                self.assertFalse(os.path.exists(out), "no page is written")
                self.assertEqual(self.loot_and_passages(db), (0, 0))
                self.assertFalse(os.path.exists(self.marker), label)
                refused.append(label)
        print("railcm-report: planted views refused: %d of %d" % (len(refused), len(self.planted)))

    def test_report_usage_errors_are_one_line(self):
        shown = subprocess.run([REPORT, "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(shown.returncode, 0)
        self.assertIn("--passage", shown.stdout)
        out = os.path.join(self.tmp, "never.html")
        for argv, needle in (([os.path.join(self.tmp, "none.sqlite"), out], "no such database"),
                             ([self.template, out, "--extension", os.path.join(self.tmp, "none.so")],
                              "cannot load the railcm extension")):
            done = subprocess.run([REPORT, *argv], capture_output=True, text=True, timeout=30)
            self.assertEqual(done.returncode, 2, done.stderr)
            self.assertEqual(len(done.stderr.splitlines()), 1, done.stderr)
            self.assertIn(needle, done.stderr)
            self.assertFalse(os.path.exists(out))
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "none.sqlite")))

    def test_direct_only_functions_are_refused_in_views_and_triggers(self):
        functions = direct_only_functions()
        self.assertGreaterEqual(len(functions), 28, functions)  # 10 railcm + 18 geo_ at 14c5c93
        statements = []
        for k, (name, narg) in enumerate(functions):
            args = ", ".join(["NULL"] * narg)
            statements.append(("CREATE VIEW v%d AS SELECT %s(%s) AS x" % (k, name, args), "SELECT * FROM v%d" % k, name))
            statements.append(("CREATE TABLE t%d(x); CREATE TRIGGER tr%d AFTER INSERT ON t%d BEGIN SELECT %s(%s); END"
                               % (k, k, k, name, args), "INSERT INTO t%d VALUES (1)" % k, name))
        # Python's sqlite3 (trusted_schema is on by default)
        conn = sqlite3.connect(":memory:")
        conn.enable_load_extension(True)
        conn.load_extension(EXT[:-3])
        conn.enable_load_extension(False)
        self.assertEqual(conn.execute("PRAGMA trusted_schema").fetchone()[0], 1)
        python_refused = 0
        for create, use, name in statements:
            conn.executescript(create)
            with self.assertRaises(sqlite3.OperationalError, msg=use) as caught:
                conn.execute(use).fetchall()
            self.assertEqual(str(caught.exception), "unsafe use of %s()" % name, use)
            python_refused += 1
        conn.close()
        # The sqlite3 shell, one session without -bail: every use is reported, and nothing else.
        script = ".load %s\nSELECT 'trusted_schema=' || trusted_schema FROM pragma_trusted_schema;\n" % EXT[:-3]
        script += "".join("%s;\n%s;\n" % (create, use) for create, use, _ in statements)
        done = subprocess.run(["sqlite3", ":memory:"], input=script, capture_output=True, text=True, timeout=120)
        self.assertEqual(done.stdout.strip(), "trusted_schema=1")
        errors = [l for l in done.stderr.splitlines() if l.strip()]
        shell_refused = sum(1 for l in errors if re.search(r"unsafe use of \w+\(\)$", l))
        self.assertEqual(len(errors), len(statements), done.stderr)
        self.assertEqual(shell_refused, len(statements), done.stderr)
        for _, _, name in statements:
            self.assertIn("unsafe use of %s()" % name, done.stderr)
        print("direct-only functions: %d; uses refused from Python: %d, from the sqlite3 shell: %d"
              % (len(functions), python_refused, shell_refused))


class ReportEscapingTest(unittest.TestCase):
    IDS = ["<!--<script>", "</script><script>document.body.innerHTML=''</script>", "&amp;", "a > b",
           "line\u2028sep\u2029para", "plain"]

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-report-escape-")
        cls.db = os.path.join(cls.tmp, "db.sqlite")
        subprocess.run(["sqlite3", "-bail", cls.db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql")],
                       check=True, capture_output=True, timeout=120)
        conn = sqlite3.connect(cls.db)
        conn.executemany("INSERT INTO crossings (crossing_id, design, direction, line_speed) VALUES (?, 'UIC60', "
                         "'facing', 44.4)", [(i,) for i in cls.IDS])
        conn.commit()
        conn.close()
        cls.page = os.path.join(cls.tmp, "report.html")
        done = subprocess.run([REPORT, cls.db, cls.page], capture_output=True, text=True, env=env(), timeout=120)
        if done.returncode != 0:
            raise AssertionError("railcm-report failed: %s" % done.stderr)
        with open(cls.page, encoding="utf-8") as f:
            cls.source = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_inline_json_has_no_markup_and_parses_back(self):
        opening = '<script type="application/json" id="railcm-data">'
        self.assertEqual(self.source.count(opening), 1)
        data = self.source.split(opening, 1)[1].split("</script>", 1)[0]
        for c in ("<", ">", "&", "\u2028", "\u2029"):
            self.assertNotIn(c, data)
        parsed = json.loads(data)
        self.assertEqual(sorted(c["crossing_id"] for c in parsed["crossings"]), sorted(self.IDS))
        self.assertEqual(sorted(r["crossing_id"] for r in parsed["ranking"]), sorted(self.IDS))
        # Everything after the data is the page's own script, unchanged.
        self.assertEqual(self.source.count("<script"), 2)
        print("report: %d hostile crossing ids round-trip through the inline JSON" % len(self.IDS))

    @unittest.skipIf(CHROMIUM is None, "chromium is not installed (scripts/install-deps installs Debian's chromium)")
    def test_page_renders_every_id(self):
        environment = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
        # --no-sandbox: Chromium's sandbox refuses to run as root, which this test machine is.
        done = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom",
                               "file://" + self.page], capture_output=True, text=True, timeout=120, env=environment)
        self.assertEqual(done.returncode, 0, done.stderr[-2000:])

        class Rows(html.parser.HTMLParser):
            def __init__(self):
                super().__init__()
                self.crossings, self.trends, self.rendered = [], [], None

            def handle_starttag(self, tag, attrs):
                a = dict(attrs)
                if tag == "tr" and "data-rank" in a:
                    self.crossings.append(a["data-crossing"])
                if tag == "svg" and "trend" in a.get("class", "").split():
                    self.trends.append(a["data-crossing"])
                if tag == "body":
                    self.rendered = a.get("data-rendered")

        rows = Rows()
        rows.feed(done.stdout)
        self.assertEqual(rows.rendered, "1", "the page's script ran to its end")
        self.assertEqual(sorted(rows.crossings), sorted(self.IDS))
        self.assertEqual(sorted(rows.trends), sorted(self.IDS))
        print("report: rendered %d ranking rows and %d trend charts with the hostile ids"
              % (len(rows.crossings), len(rows.trends)))


if __name__ == "__main__":
    unittest.main()
