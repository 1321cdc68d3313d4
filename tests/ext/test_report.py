"""The report page (scripts/railcm-report): one self-contained HTML file, rendered in headless
Chromium; the values it plots are read back from the rendered DOM (the data-* attributes of the
drawn SVG elements and, independently, their pixel coordinates through each chart's axis
mapping) and compared with the database:
  - the ranking rows in the order and with the C_v of v_crossing_ranking;
  - per crossing, every daily point = v_crossing_daily's c_v_median, and its drawn position;
  - the baseline rule's opening level = threshold × the median of the comparable passages of
    the baseline period, recomputed here with numpy from passage_metrics, drawn from the first
    day whose rule window (7 days back from the day's end) lies after that period (the report
    reads the levels from v_alert_levels);
  - the alert episodes = the alerts table (opening and closing instants, drawn extent);
  - the interventions = maintenance_log;
  - the passage figure: the acceleration trace = the stored BLOB (decoded with numpy) and the
    displacement trace = cm_displacement of that passage, sample by sample, from the drawn
    polyline.
The page must not refer to anything outside itself. The database is a short demo (2 passages
per crossing per day over 90 days); an alert episode closed by hand is added so that both kinds
of episode are drawn."""
import html.parser
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, unf32

MAKE_DEMO = os.path.join(SOURCE_DIR, "fixtures", "make-demo-db")
REPORT = os.path.join(SOURCE_DIR, "scripts", "railcm-report")
CHROMIUM = shutil.which("chromium")


class DomCollector(html.parser.HTMLParser):
    """Collects every element with its attributes, and which svg it lies in."""

    def __init__(self):
        super().__init__()
        self.elements = []
        self.svg_stack = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        a["_tag"] = tag
        a["_svg"] = self.svg_stack[-1] if self.svg_stack else None
        self.elements.append(a)
        if tag == "svg":
            self.svg_stack.append(a)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag == "svg":
            self.svg_stack.pop()

    def handle_endtag(self, tag):
        if tag == "svg" and self.svg_stack:
            self.svg_stack.pop()


def axis(svg):
    """The chart's mapping, pixel -> data, from its data-* attributes."""
    f = {k: float(svg["data-" + k]) for k in ("tmin", "tmax", "vmin", "vmax", "left", "top", "width", "height")}
    t_of = lambda x: f["tmin"] + (float(x) - f["left"]) / f["width"] * (f["tmax"] - f["tmin"])
    v_of = lambda y: f["vmax"] - (float(y) - f["top"]) / f["height"] * (f["vmax"] - f["vmin"])
    return f, t_of, v_of


@unittest.skipIf(CHROMIUM is None, "chromium is not installed (scripts/install-deps installs Debian's chromium)")
class ReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-report-")
        cls.db = os.path.join(cls.tmp, "demo.db")
        subprocess.run([MAKE_DEMO, cls.db, "180", "5", "90"], check=True, capture_output=True, timeout=900)
        conn = sqlite3.connect(cls.db)
        # A closed episode beside whatever the rules raised (a report must draw both kinds).
        conn.execute("INSERT INTO alerts (rule_id, crossing_id, severity, opened_at, value, threshold, passages, closed_at) "
                     "VALUES (1, 'SG 21A', 'warning', 1767225600 + 20 * 86400, 1.6, 1.5, 12, 1767225600 + 31.5 * 86400)")
        conn.commit()
        conn.close()
        cls.page = os.path.join(cls.tmp, "report.html")
        subprocess.run([REPORT, cls.db, cls.page, "--extension", EXT], check=True, capture_output=True, timeout=300)
        env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
        # --no-sandbox: Chromium's sandbox refuses to run as root, which this test machine is.
        done = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom",
                               "file://" + cls.page], capture_output=True, text=True, timeout=300, env=env)
        if done.returncode != 0:
            raise AssertionError("chromium failed (%d): %s" % (done.returncode, done.stderr[-2000:]))
        cls.dom_text = done.stdout
        parser = DomCollector()
        parser.feed(cls.dom_text)
        cls.elements = parser.elements
        cls.conn = sqlite3.connect(cls.db)
        cls.conn.enable_load_extension(True)
        cls.conn.load_extension(EXT[:-3] if EXT.endswith(".so") else EXT)

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def find(self, tag, cls=None, **attrs):
        out = []
        for e in self.elements:
            if e["_tag"] != tag or (cls and e.get("class") != cls):
                continue
            if all(e.get(k.replace("_", "-")) == v for k, v in attrs.items()):
                out.append(e)
        return out

    def trend_svg(self, crossing):
        svgs = [e for e in self.find("svg", "trend") if e.get("data-crossing") == crossing]
        self.assertEqual(len(svgs), 1, crossing)
        return svgs[0]

    def test_page_is_self_contained_and_rendered(self):
        with open(self.page, encoding="utf-8") as f:
            source = f.read()
        for needle in ("http://", "https://", "src=", "href=", "@import"):
            if needle == "http://":
                # the SVG namespace URI is a name, not a fetch
                self.assertNotIn("http://", source.replace("http://www.w3.org/2000/svg", ""))
            else:
                self.assertNotIn(needle, source)
        body = self.find("body")
        self.assertEqual(body[0].get("data-rendered"), "1", "the page's script ran to its end")

    def test_ranking_matches_the_view(self):
        expected = self.conn.execute("SELECT rank, crossing_id, c_v_7d FROM v_crossing_ranking ORDER BY rank").fetchall()
        rows = [e for e in self.find("tr") if "data-rank" in e]
        self.assertEqual([(int(r["data-rank"]), r["data-crossing"]) for r in rows], [(r[0], r[1]) for r in expected])
        for r, (_, _, c_v) in zip(rows, expected):
            if c_v is None:
                self.assertEqual(r["data-c-v"], "")
            else:
                self.assertAlmostEqual(float(r["data-c-v"]), c_v, delta=1e-12 * abs(c_v))

    def test_daily_points_match_the_rollups_and_are_drawn_where_they_say(self):
        crossings = [r[0] for r in self.conn.execute("SELECT crossing_id FROM crossings ORDER BY crossing_id")]
        total = 0
        for crossing in crossings:
            svg = self.trend_svg(crossing)
            f, t_of, v_of = axis(svg)
            expected = self.conn.execute("SELECT time, c_v_median FROM v_crossing_daily WHERE crossing_id = ? "
                                         "AND c_v_median IS NOT NULL ORDER BY time", (crossing,)).fetchall()
            points = [e for e in self.find("circle", "point") if e["_svg"] is svg]
            self.assertEqual(len(points), len(expected), crossing)
            self.assertGreater(len(points), 30, crossing)
            px_v = (f["vmax"] - f["vmin"]) / f["height"]
            px_t = (f["tmax"] - f["tmin"]) / f["width"]
            for e, (day, value) in zip(points, expected):
                self.assertEqual(float(e["data-day"]), day)
                self.assertAlmostEqual(float(e["data-value"]), value, delta=1e-12 * abs(value))
                # the drawn position, through the chart's own axes (coordinates written to 1e-3 px)
                self.assertAlmostEqual(v_of(e["cy"]), value, delta=2e-3 * px_v, msg=crossing)
                self.assertAlmostEqual(t_of(e["cx"]), day + 43200, delta=2e-3 * px_t, msg=crossing)
                self.assertLessEqual(value, f["vmax"])
            total += len(points)
        self.assertGreater(total, 150)

    def test_baseline_threshold_is_the_rule_times_the_baseline_median(self):
        threshold, baseline_days, min_passages, window_days = self.conn.execute(
            "SELECT threshold, baseline_days, min_passages, window_days FROM alert_rules "
            "WHERE kind = 'baseline' AND metric = 'c_v'").fetchone()
        last_passage = self.conn.execute("SELECT max(t_start) FROM passages").fetchone()[0]
        checked = 0
        for crossing, first in self.conn.execute("SELECT crossing_id, min(t_start) FROM passages GROUP BY crossing_id").fetchall():
            lines = [e for e in self.find("line", "threshold") if e["_svg"] is self.trend_svg(crossing)]
            starts = [first] + [r[0] for r in self.conn.execute(
                "SELECT t FROM maintenance_log WHERE crossing_id = ? ORDER BY t", (crossing,))]
            days = [r[0] for r in self.conn.execute("SELECT time FROM v_crossing_daily WHERE crossing_id = ? ORDER BY time",
                                                    (crossing,))]
            expected = []
            for k, start in enumerate(starts):
                # The days whose evaluation instant (the day's end; the last passage for the last
                # day) falls in this period and whose window starts after its baseline period.
                end = starts[k + 1] if k + 1 < len(starts) else float("inf")
                compared = [d for d in days if start <= min(d + 86400, last_passage) < end
                            and min(d + 86400, last_passage) - window_days * 86400 >= start + baseline_days * 86400]
                if not compared:
                    continue
                values = np.array([r[0] for r in self.conn.execute(
                    "SELECT m.c_v FROM passages AS p JOIN passage_metrics AS m USING (passage_id) JOIN crossings AS c "
                    "USING (crossing_id) WHERE p.crossing_id = ? AND p.t_start > ? AND p.t_start <= ? AND m.saturated = 0 "
                    "AND m.train_type = 'X2' AND m.c_v IS NOT NULL AND abs(m.speed / c.line_speed - 1) <= 0.05",
                    (crossing, start, start + baseline_days * 86400))])
                if len(values) >= min_passages:
                    expected.append((compared[0], threshold * float(np.median(values))))
            self.assertEqual(len(lines), len(expected), crossing)
            f, t_of, v_of = axis(self.trend_svg(crossing))
            for e, (t_from, level) in zip(lines, expected):
                self.assertAlmostEqual(float(e["data-value"]), level, delta=1e-12 * level)
                self.assertAlmostEqual(v_of(e["y1"]), level, delta=1e-6 * (f["vmax"] - f["vmin"]))
                self.assertAlmostEqual(float(e["data-from"]), t_from, delta=1e-6)
                checked += 1
        self.assertGreaterEqual(checked, 5)

    def test_alert_episodes_match_the_alerts_table(self):
        expected = self.conn.execute("SELECT alert_id, crossing_id, opened_at, closed_at FROM alerts ORDER BY alert_id").fetchall()
        rects = sorted(self.find("rect", "episode"), key=lambda e: int(e["data-alert-id"]))
        self.assertEqual([int(e["data-alert-id"]) for e in rects], [r[0] for r in expected])
        self.assertTrue(any(r[3] is None for r in expected) and any(r[3] is not None for r in expected), expected)
        for e, (alert_id, crossing, opened, closed) in zip(rects, expected):
            self.assertIs(e["_svg"], self.trend_svg(crossing))
            f, t_of, _ = axis(e["_svg"])
            self.assertEqual(float(e["data-opened"]), opened)
            if closed is None:
                self.assertEqual(e["data-closed"], "")
                end = f["tmax"]
            else:
                self.assertEqual(float(e["data-closed"]), closed)
                end = closed
            px_t = (f["tmax"] - f["tmin"]) / f["width"]
            self.assertAlmostEqual(t_of(e["x"]), opened, delta=1e-6 * px_t)
            self.assertAlmostEqual(t_of(float(e["x"]) + float(e["width"])), end, delta=1.0 * px_t)  # drawn at least 1 px wide
        table_rows = [e for e in self.find("tr") if "data-alert-id" in e]
        self.assertEqual(sorted(int(e["data-alert-id"]) for e in table_rows), [r[0] for r in expected])

    def test_interventions_match_the_maintenance_log(self):
        expected = self.conn.execute("SELECT crossing_id, t, kind FROM maintenance_log ORDER BY t").fetchall()
        self.assertTrue(expected, "the demo has its repair")
        lines = self.find("line", "intervention")
        self.assertEqual(len(lines), len(expected))
        for e, (crossing, t, kind) in zip(sorted(lines, key=lambda e: float(e["data-t"])), expected):
            self.assertIs(e["_svg"], self.trend_svg(crossing))
            self.assertEqual(float(e["data-t"]), t)
            self.assertEqual(e["data-kind"], kind)
            f, t_of, _ = axis(e["_svg"])
            self.assertAlmostEqual(t_of(e["x1"]), t, delta=1e-6 * (f["tmax"] - f["tmin"]))

    def traces(self):
        out = {}
        for svg in self.find("svg", "signal"):
            polylines = [e for e in self.find("polyline", "trace") if e["_svg"] is svg]
            self.assertEqual(len(polylines), 1)
            f, t_of, v_of = axis(svg)
            pts = np.array([[float(c) for c in p.split(",")] for p in polylines[0]["points"].split()])
            out[svg["data-signal"]] = (svg, f, np.array([t_of(x) for x in pts[:, 0]]), np.array([v_of(y) for y in pts[:, 1]]))
        return out

    def passage_id(self):
        # "One passage: <crossing>, <time> UTC (passage N)"
        title = self.dom_text.split('id="passage-title">')[1].split("<")[0]
        return int(title.rsplit("passage ", 1)[1].rstrip(")"))

    def test_passage_traces_are_the_stored_acceleration_and_its_displacement(self):
        pid = self.passage_id()
        # The stored recording (coded by ingest) as float32.
        blob, fs, speed = self.conn.execute("SELECT ts_slice(p.accel, 1, 0, 1e9), p.fs, m.speed FROM passages AS p "
                                            "JOIN passage_metrics AS m "
                                            "USING (passage_id) WHERE passage_id = ?", (pid,)).fetchone()
        accel = unf32(blob)
        disp = unf32(self.conn.execute("SELECT cm_displacement(?, ?, ?)", (blob, fs, speed)).fetchone()[0])
        traces = self.traces()
        self.assertEqual(sorted(traces), ["acceleration", "displacement"])
        for name, truth in (("acceleration", accel), ("displacement", disp)):
            svg, f, t, v = traces[name]
            self.assertEqual(len(v), len(truth), name)
            self.assertEqual(int(svg["data-samples"]), len(truth))
            px_t = (f["tmax"] - f["tmin"]) / f["width"]
            np.testing.assert_allclose(t, np.arange(len(truth)) / fs, atol=6e-3 * px_t, rtol=0, err_msg=name)
            # y is written to 1e-3 px; the data are rounded to 6 significant digits in the page
            tol = 6e-4 * (f["vmax"] - f["vmin"]) / f["height"] + 1e-5 * np.max(np.abs(truth))
            err = np.max(np.abs(v - truth))
            self.assertLess(err, tol, "%s: max |drawn - database| = %g, tolerance %g" % (name, err, tol))
        # The displacement is the sleeper's: it goes down under the axles (z up), by 0.5-1.5 mm.
        self.assertLess(disp.min(), -0.4e-3)
        self.assertGreater(disp.min(), -2e-3)


if __name__ == "__main__":
    unittest.main()
