"""The Grafana files of deploy/grafana/, checked without Grafana (which cannot run on these
machines): every panel's, annotation's and variable's SQL is read from the dashboard JSON, its
macros are substituted as Grafana and the SQLite plugin (frser-sqlite-datasource) substitute them,
and it is run on a small demo database (fixtures/make-demo-db, 2 passages per crossing per day
over 90 days) in a plain sqlite3 connection, read-only and without the extension, as the plugin
opens it. Each query must name its time column first, give times in Unix seconds or RFC 3339 (in
the dashboard's range where it filters on it), have the columns its panel reads and return rows;
a time-series query must be what the plugin's long-to-wide conversion takes (sorted by time, one
row per time and label). Only the macros the plugin documents are used, and the crossing
variable only as '$crossing'. The data source file must parse and name the plugin and the uid
the panels use.
Before the queries run, a notification channel is added and the open alert acknowledged and
commented (with the extension), so that the acknowledgement and delivery panels have rows as they
would on a database in use. Under the sanitizers the test is skipped (its C++ parts are the demo's
refresh, run there by test_refresh and test_alerts), as test_demo is."""
import datetime
import glob
import json
import os
import re
import shutil
import sqlite3
import subprocess
import tempfile
import time
import unittest
import urllib.parse

import yaml

from railcm_test_util import EXT, SOURCE_DIR

GRAFANA = os.path.join(SOURCE_DIR, "deploy", "grafana")
DASHBOARDS = sorted(glob.glob(os.path.join(GRAFANA, "dashboards", "*.json")))
DATASOURCE = os.path.join(GRAFANA, "provisioning", "datasources", "railcm.yaml")
PROVIDER = os.path.join(GRAFANA, "provisioning", "dashboards", "railcm.yaml")
MAKE_DEMO = os.path.join(SOURCE_DIR, "fixtures", "make-demo-db")
PLUGIN = "frser-sqlite-datasource"
DAY = 86400
T_MIN, T_MAX = 631152000, 4102444800  # railcm_limits(): a time outside is not Unix seconds
SANITIZED = "asan" in os.environ.get("LD_PRELOAD", "")
# What a panel's SQL may contain of Grafana's syntax: the time macros and the crossing variable.
ALLOWED = {"$__unixEpochFrom()", "$__unixEpochTo()", "$__from", "$__to", "${__from:date:seconds}",
           "${__to:date:seconds}", "'$crossing'"}
TOKEN = re.compile(r"'\$crossing'|\$\{[^}]*\}|\$__\w+(?:\(\))?|\$\w+")
RFC3339 = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)$")


def substitute(sql, t_from, t_to, crossing):
    """The query as Grafana runs it for a range [t_from, t_to) in Unix seconds: ${__from:date:seconds}
    (the frontend) and $__unixEpochFrom() give seconds, $__from and $__to milliseconds; a single
    value of $crossing is put in as it is."""
    out = sql.replace("${__from:date:seconds}", "%d" % t_from).replace("${__to:date:seconds}", "%d" % t_to)
    out = out.replace("$__unixEpochFrom()", "%d" % t_from).replace("$__unixEpochTo()", "%d" % t_to)
    out = out.replace("$__from", "%d" % (t_from * 1000)).replace("$__to", "%d" % (t_to * 1000))
    if crossing is not None:
        out = out.replace("$crossing", crossing)
    assert "$" not in out, out
    return out


def is_time(value):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return T_MIN <= value < T_MAX
    if isinstance(value, str) and RFC3339.match(value):
        datetime.datetime.fromisoformat(value.replace("Z", "+00:00"))
        return True
    return False


def seconds(value):
    if isinstance(value, str):
        return datetime.datetime.fromisoformat(value.replace("Z", "+00:00")).timestamp()
    return value


def queries():
    """(dashboard, where, target or None, sql) for every query of every dashboard."""
    out = []
    for path in DASHBOARDS:
        with open(path, encoding="utf-8") as f:
            board = json.load(f)
        name = os.path.basename(path)
        panels = list(board["panels"])
        for p in list(panels):
            panels += p.get("panels", [])  # panels inside rows
        for p in panels:
            for t in p.get("targets", []):
                out.append((name, "panel %r" % p["title"], t, p))
        for a in board.get("annotations", {}).get("list", []):
            if "target" in a:
                out.append((name, "annotation %r" % a["name"], a["target"], a))
        for v in board.get("templating", {}).get("list", []):
            if v.get("type") == "query":
                out.append((name, "variable %r" % v["name"], None, v))
    return out


def sql_of(target, owner):
    if target is None:
        q = owner["query"]
        return q if isinstance(q, str) else q.get("query") or q.get("rawQueryText")
    texts = {target[k] for k in ("rawSql", "queryText", "rawQueryText") if k in target}
    assert len(texts) == 1, texts  # the template the plugin's editor keeps and the text it sends
    return texts.pop()


class DashboardFilesTest(unittest.TestCase):
    """The files alone: JSON and YAML that parse, the data source they all name, only allowed
    macros."""

    def test_the_datasource_file_names_the_plugin_read_only(self):
        with open(DATASOURCE, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
        self.assertEqual(doc["apiVersion"], 1)
        (ds,) = doc["datasources"]
        self.assertEqual(ds["type"], PLUGIN)
        self.assertEqual(ds["uid"], "railcm")
        self.assertTrue(ds["jsonData"]["path"].endswith(".db"), ds)
        self.assertTrue(os.path.isabs(ds["jsonData"]["path"]))
        self.assertIn("mode=ro", ds["jsonData"]["pathOptions"].split("&"))
        self.assertFalse(ds.get("editable", True))
        with open(PROVIDER, encoding="utf-8") as f:
            provider = yaml.safe_load(f)
        (p,) = provider["providers"]
        self.assertEqual(p["type"], "file")
        self.assertTrue(os.path.isabs(p["options"]["path"]))

    def test_dashboards_are_whole_and_use_the_datasource(self):
        self.assertEqual([os.path.basename(p) for p in DASHBOARDS],
                         ["railcm-alerts.json", "railcm-crossing.json", "railcm-network.json"])
        uids = set()
        for path in DASHBOARDS:
            with open(path, encoding="utf-8") as f:
                board = json.load(f)
            uids.add(board["uid"])
            ids = [p["id"] for p in board["panels"]]
            self.assertEqual(len(ids), len(set(ids)), path)
            for p in board["panels"]:
                g = p["gridPos"]
                self.assertLessEqual(g["x"] + g["w"], 24, (path, p["title"]))
                self.assertEqual(p["datasource"], {"type": PLUGIN, "uid": "railcm"}, (path, p["title"]))
                self.assertTrue(p["targets"], (path, p["title"]))
        self.assertEqual(len(uids), 3)
        with open(os.path.join(GRAFANA, "dashboards", "railcm-crossing.json"), encoding="utf-8") as f:
            (variable,) = json.load(f)["templating"]["list"]
        self.assertEqual((variable["name"], variable["multi"], variable["includeAll"]), ("crossing", False, False))

    def test_only_the_allowed_macros_and_variable(self):
        found = set()
        for board, where, target, owner in queries():
            sql = sql_of(target, owner)
            self.assertTrue(sql and sql.strip(), (board, where))
            if target is not None:
                self.assertEqual(target["datasource"], {"type": PLUGIN, "uid": "railcm"}, (board, where))
                self.assertEqual(target["timeColumns"][0], "time", (board, where))
            for token in TOKEN.findall(sql):
                self.assertIn(token, ALLOWED, (board, where, token))
                found.add(token)
            # A single-valued variable, quoted: '$crossing' and no other use of it.
            self.assertEqual(sql.count("$crossing"), sql.count("'$crossing'"), (board, where))
        self.assertIn("'$crossing'", found)
        self.assertIn("${__from:date:seconds}", found)


@unittest.skipIf(SANITIZED, "the demo database is made in Release (its C++ runs under the sanitizers elsewhere)")
class PanelQueriesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-grafana-")
        cls.db = os.path.join(cls.tmp, "monitoring.db")
        start = time.time()
        subprocess.run([MAKE_DEMO, cls.db, "180", "5", "90"], check=True, capture_output=True, timeout=900)
        cls.demo_seconds = time.time() - start
        # A channel, then an acknowledgement and a comment of the open alert: events that are
        # queued for it (as on a database in use; the demo itself has neither).
        done = subprocess.run(
            ["sqlite3", "-bail", cls.db, ".load " + EXT[:-3],
             "INSERT INTO notification_channels (name, kind, url) VALUES ('ops', 'webhook', 'http://127.0.0.1:9/railcm')",
             "SELECT cm_alert_ack((SELECT max(alert_id) FROM alerts WHERE closed_at IS NULL), 'grafana-test', 'seen')",
             "SELECT cm_alert_comment((SELECT max(alert_id) FROM alerts WHERE closed_at IS NULL), 'grafana-test', 'crew booked')"],
            capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        # As the plugin opens it: read-only, no extension; and trusted_schema off, so that a view
        # calling anything but SQLite's own innocuous functions would fail here.
        cls.conn = sqlite3.connect("file:%s?mode=ro" % urllib.parse.quote(cls.db), uri=True)
        cls.conn.execute("PRAGMA trusted_schema = OFF")
        cls.crossings = [r[0] for r in cls.conn.execute("SELECT crossing_id FROM crossings ORDER BY crossing_id")]
        first, last = cls.conn.execute("SELECT min(t_start), max(t_start) FROM passages").fetchone()
        # The range covers the data and now (acknowledgements and deliveries are wall-clock times).
        cls.t_from = int(first // DAY) * DAY - DAY
        cls.t_to = int(max(last, time.time()) // DAY) * DAY + 2 * DAY
        cls.results = {}
        start = time.time()
        for board, where, target, owner in queries():
            sql = sql_of(target, owner)
            for crossing in (cls.crossings if "$crossing" in sql else [None]):
                cur = cls.conn.execute(substitute(sql, cls.t_from, cls.t_to, crossing))
                cls.results[(board, where, crossing)] = ([d[0] for d in cur.description], cur.fetchall(), target)
        cls.query_seconds = time.time() - start
        print("\n  make-demo-db %.1f s; %d queries (%d with each crossing) in %.2f s" % (
            cls.demo_seconds, len(queries()), len(cls.results), cls.query_seconds))

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_every_query_returns_rows_with_its_time_first(self):
        by_query = {}
        for (board, where, crossing), (names, rows, target) in self.results.items():
            by_query.setdefault((board, where), []).append((crossing, names, rows, target))
        for (board, where), runs in by_query.items():
            self.assertTrue(any(rows for _, _, rows, _ in runs), (board, where, "no rows for any crossing"))
            for crossing, names, rows, target in runs:
                label = (board, where, crossing)
                # Every crossing has rows of every query, but the interventions (only HO 21B has one).
                if target is None or "maintenance_log" not in sql_of(target, None):
                    self.assertTrue(rows, label)
                if target is None:  # a variable: one column of values
                    self.assertEqual(len(names), 1, label)
                    self.assertEqual([r[0] for r in rows], self.crossings, label)
                    continue
                self.assertEqual(names[0], "time", label)
                self.assertEqual(len(names), len(set(names)), label)
                for col in target["timeColumns"]:
                    self.assertIn(col, names, label)
                time_cols = [names.index(c) for c in target["timeColumns"]]
                for row in rows:
                    self.assertTrue(is_time(row[0]), (label, row))
                    for k in time_cols[1:]:
                        self.assertTrue(row[k] is None or is_time(row[k]), (label, names[k], row))

    def test_queries_that_filter_on_the_range_keep_to_it(self):
        """A narrower range (one week inside the data) returns only times inside it; a daily
        bucket may start up to a day before it."""
        t_from = self.t_from + 40 * DAY + 3600
        t_to = t_from + 7 * DAY
        checked = 0
        for board, where, target, owner in queries():
            sql = sql_of(target, owner)
            if target is None or not re.search(r"\btime >= ", sql):
                continue
            for crossing in (self.crossings if "$crossing" in sql else [None]):
                rows = self.conn.execute(substitute(sql, t_from, t_to, crossing)).fetchall()
                full = self.results[(board, where, crossing)][1]
                self.assertLessEqual(len(rows), len(full), (board, where))
                for row in rows:
                    self.assertTrue(t_from - DAY <= seconds(row[0]) < t_to, (board, where, crossing, row[0]))
                checked += 1
        self.assertGreater(checked, 20)

    def test_time_series_queries_are_long_frames_the_plugin_converts(self):
        """queryType 'time series': the plugin turns a long frame (time, label columns, numeric
        columns) into one series per label; it needs rows sorted by time and each (time, labels)
        once, and numbers in the value columns."""
        checked = 0
        for (board, where, crossing), (names, rows, target) in self.results.items():
            if target is None or target.get("queryType") != "time series":
                continue
            text_cols = [k for k in range(1, len(names)) if any(isinstance(r[k], str) for r in rows)]
            value_cols = [k for k in range(1, len(names)) if k not in text_cols]
            self.assertTrue(value_cols, (board, where))
            times = [seconds(r[0]) for r in rows]
            self.assertEqual(times, sorted(times), (board, where, crossing))
            keys = [(r[0],) + tuple(r[k] for k in text_cols) for r in rows]
            self.assertEqual(len(keys), len(set(keys)), (board, where, crossing))
            for r in rows:
                for k in value_cols:
                    self.assertTrue(r[k] is None or isinstance(r[k], (int, float)), (board, where, names[k], r))
            checked += 1
        self.assertGreater(checked, 20)

    def panel(self, board, title, crossing):
        names, rows, _ = self.results[(board, "panel %r" % title, crossing)]
        return [dict(zip(names, r)) for r in rows]

    def test_the_crossing_panels_show_its_levels_and_data(self):
        """The degrading crossing's C_v panel holds the baseline rule's levels, in mm/s, equal to
        v_alert_levels (SI) × 1000; the saturating crossing's saturation panel the rule's level."""
        board = "railcm-crossing.json"
        title = "C_v: daily median and p95 of the comparable X2 passages, alert levels (mm/s)"
        rows = self.panel(board, title, "HO 21B")
        series = {r["series"] for r in rows}
        self.assertTrue({"daily median", "daily p95", "C_v up 50 % on its baseline: opening level",
                         "C_v up 50 % on its baseline: closing level"} <= series, series)
        levels = dict(self.conn.execute("SELECT time, opening_level FROM v_alert_levels WHERE crossing_id = 'HO 21B' "
                                        "AND rule_id = 1 AND time >= ? AND time < ?", (self.t_from, self.t_to)))
        shown = {r["time"]: r["c_v_mm_s"] for r in rows if r["series"] == "C_v up 50 % on its baseline: opening level"}
        self.assertEqual(sorted(shown), sorted(levels))
        for t, v in shown.items():
            self.assertAlmostEqual(v, levels[t] * 1e3, delta=1e-9 * v)
        daily = dict(self.conn.execute("SELECT time, c_v_median FROM v_crossing_daily WHERE crossing_id = 'HO 21B' "
                                       "AND c_v_median IS NOT NULL"))
        medians = {r["time"]: r["c_v_mm_s"] for r in rows if r["series"] == "daily median"}
        self.assertEqual(sorted(medians), sorted(daily))
        for t, v in medians.items():
            self.assertAlmostEqual(v, daily[t] * 1e3, delta=1e-9 * v)
        sat = self.panel(board, "Saturated share and the saturation rule's levels", "VAD 131")
        self.assertEqual({r["saturated_share"] for r in sat if r["series"].endswith(": opening level")}, {0.5})
        speeds = self.panel(board, "Speed distribution by train type (km/h)", "HO 21B")
        self.assertGreater(len(speeds), 150)
        self.assertTrue(all(100 < r["speed_kmh"] < 250 for r in speeds if r["train_type"] == "X2"))
        notes = self.results[(board, "annotation 'Interventions'", "HO 21B")][1]
        self.assertEqual([r[2] for r in notes], ["welding"])

    def test_the_crossing_forecast_panel_shows_the_view(self):
        """Each crossing's forecast panel: one row per level or baseline rule, its status and days
        as v_crossing_forecast has them, the level in mm/s for C_v."""
        board = "railcm-crossing.json"
        title = "Forecast: when each level and baseline rule's level is reached (90 % interval)"
        for crossing in self.crossings:
            rows = self.panel(board, title, crossing)
            expected = self.conn.execute(
                "SELECT rule_id, status, date, date_low, date_high, level FROM v_crossing_forecast "
                "WHERE crossing_id = ? ORDER BY rule_id", (crossing,)).fetchall()
            self.assertTrue(expected, crossing)
            self.assertEqual([(r["rule_id"], r["status"], r["date"], r["date_low"], r["date_high"]) for r in rows],
                             [e[:5] for e in expected], crossing)
            for r, e in zip(rows, expected):
                self.assertIn(r["status"], ("reached", "forecast", "not within a year", "too little data"))
                if e[5] is not None:
                    self.assertAlmostEqual(r["level_display"], e[5] * 1e3, delta=1e-9 * r["level_display"])
                    self.assertEqual(r["display_unit"], "mm/s")

    def test_the_alert_panels_show_the_history(self):
        board = "railcm-alerts.json"
        history = self.panel(board, "Alert history", None)
        kinds = {r["kind"] for r in history}
        self.assertTrue({"opened", "closed", "acknowledged", "commented"} <= kinds, kinds)
        self.assertEqual(len(history), self.conn.execute("SELECT count(*) FROM alert_events").fetchone()[0])
        acks = self.panel(board, "Acknowledgements", None)
        self.assertEqual([(r["who"], r["was_open"]) for r in acks], [("grafana-test", 1)])
        deliveries = self.panel(board, "Notification deliveries", None)
        self.assertEqual({r["state"] for r in deliveries}, {"queued", "waiting"})
        opened = self.panel("railcm-network.json", "Open alerts", None)
        self.assertTrue(opened)
        for r in opened:
            self.assertIsNotNone(r["display_unit"], r)


if __name__ == "__main__":
    unittest.main()
