"""The report page (scripts/railcm-report): one self-contained HTML file, rendered in headless
Chromium at 420 px and at 1400 px wide (tests/ext/headless_page.py, the DevTools protocol over a
pipe); the values it plots are read back from the rendered DOM (the data-* attributes of the
drawn SVG elements and, independently, their pixel coordinates through each chart's axis
mapping) and compared with the database, at both widths:
  - nothing is wider than the window (no table either), and each chart is drawn at its width;
  - the ranking rows in the order and with the C_v of v_crossing_ranking;
  - per crossing, every daily point = v_crossing_daily's c_v_median, and its drawn position;
  - the baseline rule's opening level = threshold × the median of the comparable passages of
    the baseline period, recomputed here with numpy from passage_metrics, drawn from the first
    day whose rule window (7 days back from the day's end) lies after that period (the report
    reads the levels from v_alert_levels);
  - a trend rule's least-squares line and opening level = v_alert_levels', vertex by vertex;
  - the saturated share per day = v_crossing_daily's, and the saturation rule's level;
  - the alert episodes = the alerts table (opening and closing instants, drawn extent), one lane
    per rule, in the legend's colour of their severity (three distinct colours);
  - the interventions = maintenance_log;
  - the forecasts = v_crossing_forecast, and a forecast due soon drawn at its day and level;
  - every value axis has ticks 1, 2 or 5 × 10^k apart, every date tick is a UTC midnight, every
    tick label lies inside its chart, every chart names its unit, and every drawn value has a
    tooltip (SVG <title>) with its unit;
  - the passage figure: the acceleration trace = the stored BLOB (decoded with numpy) and the
    displacement trace = cm_displacement of that passage, sample by sample, from the drawn
    polyline.
The page must not refer to anything outside itself. The database is a short demo (2 passages
per crossing per day over 90 days); an alert episode closed by hand is added so that both kinds
of episode are drawn, a trend rule with a minimum count this traffic reaches so that its line
is drawn, and one forecast due a month after the data (the demo's crossings are not wearing at
its end) so that a forecast is drawn."""
import html.parser
import json
import os
import shutil
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

import headless_page
from railcm_test_util import EXT, SOURCE_DIR, unf32

MAKE_DEMO = os.path.join(SOURCE_DIR, "fixtures", "make-demo-db")
REPORT = os.path.join(SOURCE_DIR, "scripts", "railcm-report")
CHROMIUM = shutil.which("chromium")
WIDTHS = (420, 1400)
DAY = 86400
VOID = {"meta", "br", "img", "input", "link", "hr", "col", "wbr", "source", "area", "base", "embed", "track"}
CHAR_PX = 6.4  # the page's estimate of an axis label's character width (11 px sans-serif)


class DomCollector(html.parser.HTMLParser):
    """Collects every element with its attributes, which svg it lies in, its parent, and the text
    of its <title> child (an SVG tooltip) and of its own text."""

    def __init__(self):
        super().__init__()
        self.elements = []
        self.stack = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        a["_tag"] = tag
        svgs = [e for e in self.stack if e["_tag"] == "svg"]
        a["_svg"] = svgs[-1] if svgs else None
        a["_parent"] = self.stack[-1] if self.stack else None
        a["_text"] = ""
        self.elements.append(a)
        if tag not in VOID:
            self.stack.append(a)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in VOID:
            self.stack.pop()

    def handle_endtag(self, tag):
        while self.stack:
            e = self.stack.pop()
            if e["_tag"] == tag:
                break

    def handle_data(self, data):
        if not self.stack:
            return
        e = self.stack[-1]
        e["_text"] += data
        if e["_tag"] == "title" and e["_parent"] is not None:
            e["_parent"]["_title"] = e["_parent"].get("_title", "") + data


def axis(svg):
    """The chart's mapping, pixel -> data, from its data-* attributes."""
    f = {k: float(svg["data-" + k]) for k in ("tmin", "tmax", "vmin", "vmax", "left", "top", "width", "height")}
    t_of = lambda x: f["tmin"] + (float(x) - f["left"]) / f["width"] * (f["tmax"] - f["tmin"])
    v_of = lambda y: f["vmax"] - (float(y) - f["top"]) / f["height"] * (f["vmax"] - f["vmin"])
    return f, t_of, v_of


def js_number(v):
    """String(Number(v.toPrecision(3))) as the page's script writes a value: 3 significant digits,
    no trailing zeros."""
    text = repr(float("%.3g" % v))
    return text[:-2] if text.endswith(".0") else text


def path_vertices(d):
    """[(x, y)] of an SVG path written as M/L commands."""
    tokens = d.replace("M", " ").replace("L", " ").split()
    return [(float(tokens[k]), float(tokens[k + 1])) for k in range(0, len(tokens), 2)]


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
        # A trend rule whose minimum count this traffic reaches (the default's 150 it does not).
        conn.execute("INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages, "
                     "hysteresis, severity, train_type) VALUES (9, 'C_v rising (test)', 'trend', 'c_v', 0.005, 42, 20, "
                     "0.5, 'info', 'X2')")
        # A forecast due a month after the data, with its interval (as a wearing crossing has).
        last_day = conn.execute("SELECT max(day) FROM crossing_daily").fetchone()[0]
        conn.execute("UPDATE crossing_forecasts SET status = 'forecast', date = ?1 + 30 * 86400, "
                     "date_low = ?1 + 12 * 86400, date_high = ?1 + 61 * 86400 "
                     "WHERE crossing_id = 'SG 21B' AND rule_id = 1 AND level IS NOT NULL", (last_day,))
        cls.forecast_drawn = conn.execute("SELECT changes()").fetchone()[0]
        conn.commit()
        conn.close()
        cls.page = os.path.join(cls.tmp, "report.html")
        subprocess.run([REPORT, cls.db, cls.page, "--extension", EXT], check=True, capture_output=True, timeout=300)
        cls.doms = {}
        for width in WIDTHS:
            text = headless_page.render(CHROMIUM, "file://" + cls.page, width)
            parser = DomCollector()
            parser.feed(text)
            cls.doms[width] = (text, parser.elements)
        cls.conn = sqlite3.connect(cls.db)
        cls.conn.enable_load_extension(True)
        cls.conn.load_extension(EXT[:-3] if EXT.endswith(".so") else EXT)

    @classmethod
    def tearDownClass(cls):
        cls.conn.close()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def widths(self):
        """Each rendering in turn, as self.elements and self.dom_text (self.width says which)."""
        for width in WIDTHS:
            self.width = width
            self.dom_text, self.elements = self.doms[width]
            yield width

    def find(self, tag, cls=None, **attrs):
        out = []
        for e in self.elements:
            if e["_tag"] != tag or (cls and cls not in e.get("class", "").split()):
                continue
            if all(e.get(k.replace("_", "-")) == v for k, v in attrs.items()):
                out.append(e)
        return out

    def chart_svg(self, kind, crossing):
        svgs = [e for e in self.find("svg", kind) if e.get("data-crossing") == crossing]
        self.assertEqual(len(svgs), 1, (kind, crossing, self.width))
        return svgs[0]

    def trend_svg(self, crossing):
        return self.chart_svg("trend", crossing)

    def crossings(self):
        return [r[0] for r in self.conn.execute("SELECT crossing_id FROM crossings ORDER BY crossing_id")]

    def test_page_is_self_contained_and_rendered(self):
        with open(self.page, encoding="utf-8") as f:
            source = f.read()
        for needle in ("http://", "https://", "src=", "href=", "@import"):
            if needle == "http://":
                # the SVG namespace URI is a name, not a fetch
                self.assertNotIn("http://", source.replace("http://www.w3.org/2000/svg", ""))
            else:
                self.assertNotIn(needle, source)
        for _ in self.widths():
            body = self.find("body")
            self.assertEqual(body[0].get("data-rendered"), "1", "the page's script ran to its end")

    def test_nothing_is_wider_than_the_window(self):
        for width in self.widths():
            body = self.find("body")[0]
            client = int(body["data-client-width"])
            self.assertLessEqual(client, width)
            self.assertGreater(client, width - 30)  # at most a scroll bar less
            self.assertLessEqual(int(body["data-scroll-width"]), client, "the page scrolls sideways")
            self.assertEqual(int(body["data-table-overflow"]), 0, "a table scrolls sideways")
            charts = self.find("svg", "chart")
            self.assertGreater(len(charts), 12)
            for svg in charts:
                self.assertLessEqual(float(svg["width"]), client)
                self.assertGreater(float(svg["width"]), 0.85 * client - 40)  # drawn at the window's width

    def test_ranking_matches_the_view(self):
        expected = self.conn.execute("SELECT rank, crossing_id, c_v_7d FROM v_crossing_ranking ORDER BY rank").fetchall()
        for _ in self.widths():
            rows = [e for e in self.find("tr") if "data-rank" in e]
            self.assertEqual([(int(r["data-rank"]), r["data-crossing"]) for r in rows], [(r[0], r[1]) for r in expected])
            for r, (_, _, c_v) in zip(rows, expected):
                if c_v is None:
                    self.assertEqual(r["data-c-v"], "")
                else:
                    self.assertAlmostEqual(float(r["data-c-v"]), c_v, delta=1e-12 * abs(c_v))
            headers = [e["_text"] for e in self.find("th") if e["_parent"] and e["_parent"]["_parent"] and
                       e["_parent"]["_parent"]["_parent"] and e["_parent"]["_parent"]["_parent"].get("id") == "ranking"]
            for unit in ("(mm/s)", "(m/s²)", "(%)"):
                self.assertTrue(any(unit in h for h in headers), (unit, headers))

    def test_daily_points_match_the_rollups_and_are_drawn_where_they_say(self):
        for _ in self.widths():
            total = 0
            for crossing in self.crossings():
                svg = self.trend_svg(crossing)
                f, t_of, v_of = axis(svg)
                expected = self.conn.execute("SELECT time, c_v_median, comparable FROM v_crossing_daily "
                                             "WHERE crossing_id = ? AND c_v_median IS NOT NULL ORDER BY time",
                                             (crossing,)).fetchall()
                points = [e for e in self.find("circle", "point") if e["_svg"] is svg]
                self.assertEqual(len(points), len(expected), crossing)
                self.assertGreater(len(points), 30, crossing)
                px_v = (f["vmax"] - f["vmin"]) / f["height"]
                px_t = (f["tmax"] - f["tmin"]) / f["width"]
                for e, (day, value, comparable) in zip(points, expected):
                    self.assertEqual(float(e["data-day"]), day)
                    self.assertAlmostEqual(float(e["data-value"]), value, delta=1e-12 * abs(value))
                    # the drawn position, through the chart's own axes (coordinates written to 1e-3 px)
                    self.assertAlmostEqual(v_of(e["cy"]), value, delta=2e-3 * px_v, msg=crossing)
                    self.assertAlmostEqual(t_of(e["cx"]), day + 43200, delta=2e-3 * px_t, msg=crossing)
                    self.assertLessEqual(value, f["vmax"])
                    # the tooltip: the value in mm/s, to 3 significant digits
                    self.assertIn("C_v %s mm/s" % js_number(value * 1e3), e["_title"], (self.width, crossing))
                    self.assertIn("%d comparable" % comparable, e["_title"])
                total += len(points)
            self.assertGreater(total, 150)

    def test_baseline_threshold_is_the_rule_times_the_baseline_median(self):
        threshold, baseline_days, min_passages, window_days = self.conn.execute(
            "SELECT threshold, baseline_days, min_passages, window_days FROM alert_rules "
            "WHERE kind = 'baseline' AND metric = 'c_v'").fetchone()
        last_passage = self.conn.execute("SELECT max(t_start) FROM passages").fetchone()[0]
        expected_by_crossing = {}
        for crossing, first in self.conn.execute("SELECT crossing_id, min(t_start) FROM passages GROUP BY crossing_id").fetchall():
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
            expected_by_crossing[crossing] = expected
        for _ in self.widths():
            checked = 0
            for crossing, expected in expected_by_crossing.items():
                lines = [e for e in self.find("line", "threshold") if e["_svg"] is self.trend_svg(crossing)]
                self.assertEqual(len(lines), len(expected), crossing)
                f, t_of, v_of = axis(self.trend_svg(crossing))
                for e, (t_from, level) in zip(lines, expected):
                    self.assertAlmostEqual(float(e["data-value"]), level, delta=1e-12 * level)
                    self.assertAlmostEqual(v_of(e["y1"]), level, delta=1e-6 * (f["vmax"] - f["vmin"]))
                    self.assertAlmostEqual(float(e["data-from"]), t_from, delta=1e-6)
                    self.assertIn("opening level %s mm/s" % js_number(level * 1e3), e["_title"])
                    checked += 1
            self.assertGreaterEqual(checked, 5)

    def test_trend_rule_line_is_v_alert_levels(self):
        last_passage = self.conn.execute("SELECT max(t_start) FROM passages").fetchone()[0]
        for _ in self.widths():
            checked = 0
            for crossing in self.crossings():
                expected = self.conn.execute("SELECT time, trend_level, opening_level FROM v_alert_levels WHERE crossing_id = ? "
                                             "AND rule_id = 9 AND trend_level IS NOT NULL ORDER BY time", (crossing,)).fetchall()
                svg = self.trend_svg(crossing)
                f, t_of, v_of = axis(svg)
                for cls, column in (("trend-line", 1), ("trend-opening", 2)):
                    paths = [e for e in self.find("path", cls) if e["_svg"] is svg and e["data-rule"] == "9"]
                    if not expected:
                        self.assertEqual(paths, [], crossing)
                        continue
                    self.assertEqual(len(paths), 1, crossing)
                    values = json.loads(paths[0]["data-values"])
                    times = json.loads(paths[0]["data-times"])
                    self.assertEqual(len(values), len(expected))
                    vertices = path_vertices(paths[0]["d"])
                    self.assertEqual(len(vertices), len(expected))
                    for (x, y), t, v, row in zip(vertices, times, values, expected):
                        self.assertAlmostEqual(v, row[column], delta=1e-12 * abs(row[column]))
                        self.assertEqual(t, min(row[0] + DAY, last_passage))  # the day's evaluated instant
                        self.assertAlmostEqual(v_of(y), row[column], delta=2e-3 * (f["vmax"] - f["vmin"]) / f["height"])
                        self.assertAlmostEqual(t_of(x), t, delta=2e-3 * (f["tmax"] - f["tmin"]) / f["width"])
                    self.assertIn("mm/s", paths[0]["_title"])
                    checked += 1
            self.assertGreaterEqual(checked, 6)

    def test_saturated_share_per_day_and_the_rules_level(self):
        for _ in self.widths():
            for crossing in self.crossings():
                svg = self.chart_svg("saturation", crossing)
                f, t_of, v_of = axis(svg)
                expected = self.conn.execute("SELECT time, saturated_share FROM v_crossing_daily WHERE crossing_id = ? "
                                             "ORDER BY time", (crossing,)).fetchall()
                bars = [e for e in self.find("rect", "sat-bar") if e["_svg"] is svg]
                self.assertEqual([(float(b["data-day"]), float(b["data-value"])) for b in bars], expected, crossing)
                for b, (t, share) in zip(bars, expected):
                    self.assertAlmostEqual(v_of(b["y"]), share, delta=1e-6)
                    self.assertAlmostEqual(v_of(float(b["y"]) + float(b["height"])), 0, delta=1e-6)
                    self.assertAlmostEqual(t_of(b["x"]), t, delta=1e-3 * DAY)
                    self.assertIn("%.1f %%" % (share * 100), b["_title"])
                levels = [e for e in self.find("line", "sat-level") if e["_svg"] is svg]
                self.assertEqual([float(e["data-value"]) for e in levels], [0.5], crossing)
                self.assertAlmostEqual(v_of(levels[0]["y1"]), 0.5, delta=1e-6)
            vad = [float(b["data-value"]) for b in self.find("rect", "sat-bar")
                   if b["_svg"] is self.chart_svg("saturation", "VAD 131")]
            self.assertGreater(max(vad), 0.5)  # the saturating crossing shows it

    def test_alert_episodes_match_the_alerts_table_in_lanes_and_legend_colours(self):
        expected = self.conn.execute("SELECT alert_id, crossing_id, opened_at, closed_at, rule_id, severity FROM alerts "
                                     "ORDER BY alert_id").fetchall()
        for _ in self.widths():
            legend = {e["data-key"]: e.get("data-colour") for e in self.find("span", "legend-item")}
            colours = [legend.get(s) for s in ("critical", "warning", "info")]
            self.assertTrue(all(colours) and len(set(colours)) == 3, legend)
            for key in ("median", "opening", "closing", "trend", "trendOpening", "intervention", "forecast", "saturated"):
                self.assertIn(key, legend)
            rects = sorted(self.find("rect", "episode"), key=lambda e: int(e["data-alert-id"]))
            self.assertEqual([int(e["data-alert-id"]) for e in rects], [r[0] for r in expected])
            self.assertTrue(any(r[3] is None for r in expected) and any(r[3] is not None for r in expected), expected)
            lanes = {}
            for e, (alert_id, crossing, opened, closed, rule_id, severity) in zip(rects, expected):
                self.assertIs(e["_svg"], self.trend_svg(crossing))
                self.assertEqual(e["fill"], legend[severity])
                # one lane per rule of the crossing, above the plot box
                lanes.setdefault((crossing, e["data-lane"]), set()).add(rule_id)
                self.assertLess(float(e["y"]) + float(e["height"]), float(e["_svg"]["data-top"]))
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
                self.assertAlmostEqual(t_of(float(e["x"]) + float(e["width"])), end, delta=1.0 * px_t)  # at least 1 px wide
                self.assertIn(severity, e["_title"])
            for key, rules in lanes.items():
                self.assertEqual(len(rules), 1, key)
            table_rows = [e for e in self.find("tr") if "data-alert-id" in e]
            self.assertEqual(sorted(int(e["data-alert-id"]) for e in table_rows), [r[0] for r in expected])
            for e in table_rows:
                self.assertTrue(e["data-display-unit"], e)  # every alert's value has its unit

    def test_interventions_match_the_maintenance_log(self):
        expected = self.conn.execute("SELECT crossing_id, t, kind FROM maintenance_log ORDER BY t").fetchall()
        self.assertTrue(expected, "the demo has its repair")
        for _ in self.widths():
            lines = self.find("line", "intervention")
            self.assertEqual(len(lines), len(expected))
            for e, (crossing, t, kind) in zip(sorted(lines, key=lambda e: float(e["data-t"])), expected):
                self.assertIs(e["_svg"], self.trend_svg(crossing))
                self.assertEqual(float(e["data-t"]), t)
                self.assertEqual(e["data-kind"], kind)
                f, t_of, _ = axis(e["_svg"])
                self.assertAlmostEqual(t_of(e["x1"]), t, delta=1e-6 * (f["tmax"] - f["tmin"]))

    def test_forecasts_match_the_view_and_the_one_due_is_drawn(self):
        self.assertEqual(self.forecast_drawn, 1)
        for _ in self.widths():
            for crossing in self.crossings():
                expected = self.conn.execute("SELECT rule_id, status, date, date_low, date_high, level FROM v_crossing_forecast "
                                             "WHERE crossing_id = ? ORDER BY rule_id", (crossing,)).fetchall()
                self.assertTrue(expected, crossing)
                block = self.trend_svg(crossing)["_parent"]
                rows = [e for e in self.find("tr", "forecast") if e["_parent"]["_parent"]["_parent"] is block]
                as_read = lambda v: None if v == "" else float(v)
                self.assertEqual([(int(r["data-rule"]), r["data-status"], as_read(r["data-date"]), as_read(r["data-date-low"]),
                                   as_read(r["data-date-high"]), as_read(r["data-level"])) for r in rows],
                                 [tuple(e) for e in expected], crossing)
            rule, date, low, high, level = self.conn.execute(
                "SELECT rule_id, date, date_low, date_high, level FROM v_crossing_forecast WHERE status = 'forecast'").fetchone()
            svg = self.trend_svg("SG 21B")
            f, t_of, v_of = axis(svg)
            points = [e for e in self.find("path", "forecast-point") if e["_svg"] is svg]
            self.assertEqual(len(points), 1)
            self.assertEqual((float(points[0]["data-date"]), float(points[0]["data-level"])), (date, level))
            self.assertAlmostEqual(t_of(points[0]["data-x"]), date, delta=1e-3 * DAY)
            self.assertAlmostEqual(v_of(points[0]["data-y"]), level, delta=1e-9)
            self.assertGreaterEqual(f["tmax"], high)  # the axis reaches the interval's end
            interval = [e for e in self.find("line", "forecast-interval") if e["_svg"] is svg][0]
            self.assertAlmostEqual(t_of(interval["x1"]), low, delta=1e-3 * DAY)
            self.assertAlmostEqual(t_of(interval["x2"]), high, delta=1e-3 * DAY)
            self.assertIn("mm/s", points[0]["_title"])
            self.assertEqual(len(self.find("path", "forecast-point")), 1)

    def test_ticks_are_round_inside_and_every_chart_names_its_unit(self):
        counts = {}
        for width in self.widths():
            charts = self.find("svg", "chart")
            for svg in charts:
                ticks = [float(e["data-value"]) for e in self.find("text", "tick-v") if e["_svg"] is svg]
                self.assertGreaterEqual(len(ticks), 2, svg.get("class"))
                step = ticks[1] - ticks[0]
                mantissa = step / 10 ** np.floor(np.log10(step))
                self.assertTrue(any(abs(mantissa - m) < 1e-6 for m in (1, 2, 5)), (svg.get("class"), ticks))
                for k, v in enumerate(ticks):
                    self.assertAlmostEqual(v, ticks[0] + k * step, delta=1e-9 * max(1, abs(v)))
                    self.assertAlmostEqual(v / step, round(v / step), delta=1e-6)
                w = float(svg["width"])
                tt = [e for e in self.find("text", "tick-t") if e["_svg"] is svg]
                self.assertGreaterEqual(len(tt), 2, svg.get("class"))
                for e in tt:
                    x, extent = float(e["x"]), int(e["data-chars"]) * CHAR_PX
                    lo = {"start": x, "middle": x - extent / 2, "end": x - extent}[e["text-anchor"]]
                    self.assertGreaterEqual(lo, 0, e["_text"])
                    self.assertLessEqual(lo + extent, w, e["_text"])
                    if "signal" not in svg["class"]:
                        self.assertEqual(float(e["data-t"]) % DAY, 0)  # a UTC midnight
                        self.assertEqual(e["_text"], e["_text"][:10])
                titles = [e["_text"] for e in self.find("text", "axis-title") if e["_svg"] is svg]
                self.assertTrue(any(u in t for t in titles for u in ("(mm/s)", "(%", "(m/s²)", "(mm)")), titles)
                self.assertTrue(any(t in ("date (UTC)", "time (s)") for t in titles), titles)
                counts.setdefault(width, []).append(len(tt))
        self.assertGreater(sum(counts[1400]), sum(counts[420]))  # a wider chart has more dates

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
        for _ in self.widths():
            pid = self.passage_id()
            # The stored recording (coded by ingest) as float32.
            blob, fs, speed = self.conn.execute("SELECT ts_slice(p.accel, 1, 0, 1e9), p.fs, m.speed FROM passages AS p "
                                                "JOIN passage_metrics AS m USING (passage_id) WHERE passage_id = ?",
                                                (pid,)).fetchone()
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
