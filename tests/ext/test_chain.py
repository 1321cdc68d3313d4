"""The per-passage chain through SQL, on railcm-synth passages whose truth is known (manifest:
true_speed, cabin_t0/t1, clipped), and on signals with a closed-form answer:
- cm_speed within 1% of the true mean speed for every X2 passage (clipped and partial too);
- cm_cabin_bogie's window within 0.5 m of travel of the true one when the recording holds the
  cabin-car bogie, NULL when it does not;
- cm_saturated equal to the manifest's clipped flag;
- cm_metrics' JSON consistent with the individual functions;
- cm_indicator on a sum of sinusoids equal to the RMS of the in-band components (for u and v
  divided by (2 pi f)^2 and 2 pi f) within 2% (issue 2, "Must show");
- stats_pearson and stats_linreg_error against numpy / scipy.stats.
"""
import json
import math
import unittest

import numpy as np
import scipy.signal as ss
import scipy.stats

from railcm_test_util import SqlTestCase, f32, load_passages, synth_passages, unf32

PASSAGES_PER_CROSSING = 20  # 120 passages over the six fixture crossings, ~90% X2
SEED = 2024
SPEED_TOLERANCE = 0.01      # relative (issue 2: within 1% of the true mean speed)
WINDOW_TOLERANCE = 0.5      # m of travel
INDICATOR_TOLERANCE = 0.02  # relative (issue 2: within 2%)


class SyntheticPassages(SqlTestCase):

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.rows = synth_passages(PASSAGES_PER_CROSSING, SEED)
        load_passages(cls.conn, cls.rows)
        cls.n_x2 = cls.one_static("SELECT count(*) FROM passages WHERE train_type = 'X2'")

    @classmethod
    def one_static(cls, sql, *params):
        return cls.conn.execute(sql, params).fetchone()[0]

    def speeds(self):
        """file -> (true_speed, clipped, cm_speed or the error message), for every X2 passage."""
        out = {}
        for file, true_speed, clipped, accel, fs in self.conn.execute(
                "SELECT file, true_speed, clipped, accel, fs FROM passages WHERE train_type = 'X2' ORDER BY file"):
            try:
                out[file] = (true_speed, clipped, self.one("SELECT cm_speed(?, ?)", accel, fs))
            except Exception as e:  # reported as a miss below
                out[file] = (true_speed, clipped, str(e))
        return out

    def test_passage_mix(self):
        """The data set holds what the checks below need: X2, other trains, clipped, partial."""
        counts = dict(self.conn.execute("SELECT train_type, count(*) FROM passages GROUP BY train_type"))
        self.assertGreater(counts.get("X2", 0), 80, counts)
        self.assertGreater(self.one("SELECT count(*) FROM passages WHERE clipped"), 3)
        self.assertGreater(self.one("SELECT count(*) FROM passages WHERE train_type = 'X2' AND cabin_t0 IS NULL"), 0)
        self.assertGreater(len(counts), 1, counts)

    def test_speed_within_1_percent(self):
        """cm_speed(accel, fs) on the X2 passages: within 1% of the truth or NULL (not recognised),
        never a wrong speed; every unclipped passage recognised, and three in four of the clipped
        ones (VAD 131's violent impacts garble pulses; train_recognition_test states the same)."""
        wrong, unknown, errors = [], [], []
        clipped_x2 = 0
        for file, (true_speed, clipped, got) in self.speeds().items():
            clipped_x2 += clipped
            if got is None and clipped:
                unknown.append(file)
                continue
            if isinstance(got, str) or got is None:
                wrong.append("%s (clipped %d): true %.3f m/s, %s" % (file, clipped, true_speed,
                                                                    "not recognised" if got is None else "error: " + got))
                continue
            err = got / true_speed - 1
            if abs(err) > SPEED_TOLERANCE:
                wrong.append("%s (clipped %d): true %.3f m/s, cm_speed %.3f m/s (%+.2f%%)"
                             % (file, clipped, true_speed, got, 100 * err))
            else:
                errors.append(abs(err))
        print("\n  cm_speed: %d X2 passages, %d wrong; %d of %d clipped ones not recognised; "
              "recognised: median %.3f%%, max %.3f%%"
              % (self.n_x2, len(wrong), len(unknown), clipped_x2, 100 * np.median(errors), 100 * np.max(errors)))
        if wrong:
            self.fail("cm_speed wrong on %d of %d X2 passages:\n  %s" % (len(wrong), self.n_x2, "\n  ".join(wrong)))
        self.assertLessEqual(4 * len(unknown), clipped_x2, unknown)

    def cabin_misses(self, speed_of):
        """Passages where cm_cabin_bogie(accel, fs, speed_of(row)) disagrees with the truth."""
        misses = []
        checked = 0
        for r in self.rows:
            speed = speed_of(r)
            if speed is None or r["train_type"] != "X2":  # cm_cabin_bogie knows the X2 only
                continue
            checked += 1
            got = self.one("SELECT cm_cabin_bogie(?, ?, ?)", r["accel"], r["fs"], speed)
            v = r["true_speed"]
            where = "%s (%s, clipped %d, %.1f s)" % (r["file"], r["train_type"], r["clipped"],
                                                     len(r["samples"]) / r["fs"])
            if r["cabin_t0"] is None:
                if got is not None:
                    misses.append("%s: no cabin-car bogie in the recording, got %s" % (where, got))
                continue
            if got is None:
                misses.append("%s: NULL, expected [%.3f, %.3f] s" % (where, r["cabin_t0"], r["cabin_t1"]))
                continue
            w = json.loads(got)
            self.assertEqual(sorted(w), ["t0", "t1", "t_center"], got)
            e0, e1 = abs(w["t0"] - r["cabin_t0"]) * v, abs(w["t1"] - r["cabin_t1"]) * v
            ec = abs(w["t_center"] - 0.5 * (r["cabin_t0"] + r["cabin_t1"])) * v
            if max(e0, e1, ec) > WINDOW_TOLERANCE:
                misses.append("%s: [%.3f, %.3f] s, expected [%.3f, %.3f] s: %.2f m, %.2f m off"
                              % (where, w["t0"], w["t1"], r["cabin_t0"], r["cabin_t1"], e0, e1))
        return misses, checked

    def test_cabin_bogie_at_the_true_speed(self):
        misses, checked = self.cabin_misses(lambda r: r["true_speed"])
        if misses:
            self.fail("cm_cabin_bogie(accel, fs, true_speed) wrong on %d of %d passages:\n  %s"
                      % (len(misses), checked, "\n  ".join(misses)))

    def test_cabin_bogie_at_the_estimated_speed(self):
        """The SQL chain: cm_cabin_bogie(accel, fs, cm_speed(accel, fs)), on the X2 passages whose
        speed came out within 1% (the others fail test_speed_within_1_percent)."""
        speeds = self.speeds()

        def estimated(r):
            if r["train_type"] != "X2":
                return None
            got = speeds[r["file"]][2]
            return got if isinstance(got, float) and abs(got / r["true_speed"] - 1) <= SPEED_TOLERANCE else None

        misses, checked = self.cabin_misses(estimated)
        if misses:
            self.fail("cm_cabin_bogie(accel, fs, cm_speed(accel, fs)) wrong on %d of %d passages:"
                      "\n  %s" % (len(misses), checked, "\n  ".join(misses)))

    def test_reference_bogie_of_every_type(self):
        """cm_reference_bogie(accel, fs): the recognised train's reference bogie (the X2's cabin
        car, the other types' as train_types names them) against the truth, on every passage of a
        catalogue type; where the truth has none, none."""
        misses, checked = [], 0
        for r in self.rows:
            got = self.one("SELECT cm_reference_bogie(?, ?)", r["accel"], r["fs"])
            recognised = self.one("SELECT cm_train_type(?, ?)", r["accel"], r["fs"])
            where = "%s (%s, read as %s)" % (r["file"], r["train_type"], recognised)
            if recognised != r["train_type"]:
                if got is not None:
                    misses.append("%s: a window of the wrong type" % where)
                continue
            checked += 1
            if r["cabin_t0"] is None:
                if got is not None:
                    misses.append("%s: no reference bogie in the recording, got %s" % (where, got))
                continue
            if got is None:
                misses.append("%s: NULL, expected [%.3f, %.3f] s" % (where, r["cabin_t0"], r["cabin_t1"]))
                continue
            w, v = json.loads(got), r["true_speed"]
            self.assertEqual(w["train_type"], recognised)
            e0, e1 = abs(w["t0"] - r["cabin_t0"]) * v, abs(w["t1"] - r["cabin_t1"]) * v
            if max(e0, e1) > WINDOW_TOLERANCE:
                misses.append("%s: [%.3f, %.3f] s, expected [%.3f, %.3f] s" % (where, w["t0"], w["t1"],
                                                                               r["cabin_t0"], r["cabin_t1"]))
        self.assertGreater(checked, 100)
        if misses:
            self.fail("cm_reference_bogie wrong on %d of %d passages:\n  %s" % (len(misses), checked, "\n  ".join(misses)))

    def test_cabin_bogie_is_one_of_cm_bogies(self):
        """cm_cabin_bogie's window is 10 m of travel centred on one of cm_bogies' bogies (within
        WINDOW_TOLERANCE of travel: an X2 read by the recogniser has its centre from the axle
        pulses, cm_bogies from their energy)."""
        for r in self.rows[::7]:
            got = self.one("SELECT cm_cabin_bogie(?, ?, ?)", r["accel"], r["fs"], r["true_speed"])
            bogies = self.conn.execute("SELECT idx, t_center, t0, t1, dist_prev, dist_next, strength"
                                       " FROM cm_bogies(?, ?, ?)", (r["accel"], r["fs"], r["true_speed"])).fetchall()
            self.assertEqual([b[0] for b in bogies], list(range(len(bogies))))
            for k, (idx, tc, t0, t1, dp, dn, strength) in enumerate(bogies):
                self.assertAlmostEqual((t1 - t0) * r["true_speed"], 10.0, delta=1e-9)
                self.assertAlmostEqual(0.5 * (t0 + t1), tc, delta=1e-12)
                self.assertTrue(0 < strength <= 1, strength)
                if k > 0:
                    self.assertAlmostEqual(dp, (tc - bogies[k - 1][1]) * r["true_speed"], delta=1e-6)
                    self.assertEqual(dp, bogies[k - 1][5])
            if bogies:
                self.assertIsNone(bogies[0][4])
                self.assertIsNone(bogies[-1][5])
                self.assertEqual(max(b[6] for b in bogies), 1.0)
            if got is not None:
                w = json.loads(got)
                v = r["true_speed"]
                self.assertAlmostEqual((w["t1"] - w["t0"]) * v, 10.0, delta=1e-6)  # JSON figures: 10 digits
                self.assertAlmostEqual(0.5 * (w["t0"] + w["t1"]), w["t_center"], delta=1e-8)
                self.assertTrue(any(abs(b[1] - w["t_center"]) * v < WINDOW_TOLERANCE for b in bogies),
                                "%s: %s not among %s" % (r["file"], got, bogies))

    def test_saturated_equals_clipped(self):
        rows = self.conn.execute("SELECT file, clipped, cm_saturated(accel, range_g), range_g FROM passages"
                                 " ORDER BY file").fetchall()
        misses = []
        for file, clipped, saturated, range_g in rows:
            if saturated != clipped:
                peak = float(np.max(np.abs(next(r["samples"] for r in self.rows if r["file"] == file))))
                misses.append("%s: clipped %d, cm_saturated %d (max |a| = %.4f g of %g g)"
                              % (file, clipped, saturated, peak / 9.80665, range_g))
        if misses:
            self.fail("cm_saturated differs from the manifest on %d of %d passages:\n  %s"
                      % (len(misses), len(rows), "\n  ".join(misses)))

    def test_saturated_at_the_range(self):
        """Closed form: a signal reaching ±range_g·g is saturated, one well inside is not."""
        g = 9.80665
        x = np.sin(np.linspace(0, 20, 4000))
        for range_g in (50.0, 100.0):
            self.assertEqual(self.one("SELECT cm_saturated(?, ?)", f32(x * range_g * g), range_g), 1)
            self.assertEqual(self.one("SELECT cm_saturated(?, ?)", f32(-np.abs(x) * range_g * g), range_g), 1)
            self.assertEqual(self.one("SELECT cm_saturated(?, ?)", f32(x * 0.9 * range_g * g), range_g), 0)
        self.assertEqual(self.one("SELECT cm_saturated(x'', 50)"), 0)

    def test_metrics_consistent_with_the_functions(self):
        """cm_metrics(accel, fs, range_g) against the functions it chains, on one passage per
        crossing and kind (X2 complete / partial / clipped, other trains)."""
        picked = {}
        for r in self.rows:
            key = (r["crossing_id"], r["train_type"], r["clipped"], r["cabin_t0"] is None)
            picked.setdefault(key, r)
        checked_indicators = 0
        for r in picked.values():
            with self.subTest(file=r["file"]):
                a, fs, rg = r["accel"], r["fs"], r["range_g"]
                m = json.loads(self.one("SELECT cm_metrics(?, ?, ?)", a, fs, rg))
                for key in ("method_version", "train_type", "flags", "saturated", "speed", "t0", "t1", "t_center",
                            "peak_u", "peak_v", "peak_a", "c_u", "c_v", "c_a", "lambda1", "lambda2", "f_highpass",
                            "note"):
                    self.assertIn(key, m)
                self.assertEqual((m["lambda1"], m["lambda2"]), (1, 0.2))
                self.assertEqual(m["saturated"], self.one("SELECT cm_saturated(?, ?)", a, rg))
                self.assertEqual(bool(m["flags"] & 32), bool(m["saturated"]))
                try:
                    speed = self.one("SELECT cm_speed(?, ?)", a, fs)
                except Exception:
                    speed = None
                if speed is None:
                    self.assertIsNone(m["speed"], m)
                    continue
                self.assertAlmostEqual(m["speed"], speed, delta=1e-9 * speed)
                window = self.one("SELECT cm_reference_bogie(?, ?)", a, fs)
                if window is None:
                    self.assertIsNone(m["t0"], m)
                    self.assertTrue(m["flags"] & 4, m)
                    self.assertIsNone(m["c_a"])
                    continue
                w = json.loads(window)
                self.assertEqual(m["train_type"], w["train_type"])
                for key in ("t0", "t1", "t_center"):
                    self.assertAlmostEqual(m[key], w[key], delta=1e-8)
                if m["saturated"]:  # the paper discards clipped passages: no peaks, no indicators
                    self.assertIsNone(m["c_a"], m)
                    self.assertIsNone(m["peak_u"], m)
                    continue
                for gamma in "uva":
                    c = self.one("SELECT cm_indicator(?, ?, ?, 1, 0.2, ?, ?, ?)", a, fs, speed, gamma, w["t0"], w["t1"])
                    self.assertAlmostEqual(m["c_" + gamma], c, delta=1e-8 * c, msg="c_" + gamma)
                checked_indicators += 1
                peak_a = self.one("SELECT ts_max_abs(ts_slice(ts_lowpass(?, ?, 250), ?, ?, ?))", a, fs, fs,
                                  w["t0"], w["t1"])
                self.assertAlmostEqual(m["peak_a"], peak_a, delta=1e-6 * peak_a)
                for key, fn in (("peak_u", "cm_displacement"), ("peak_v", "cm_velocity")):
                    peak = self.one("SELECT ts_max_abs(ts_slice(ts_lowpass(%s(?, ?, ?), ?, 250), ?, ?, ?))" % fn,
                                    a, fs, speed, fs, fs, w["t0"], w["t1"])
                    # cm_displacement / cm_velocity return float32: 1e-6 covers their rounding.
                    self.assertAlmostEqual(m[key], peak, delta=1e-5 * peak, msg=key)
                self.assertTrue(0.1 <= m["f_highpass"] <= 2.0, m["f_highpass"])
        self.assertGreater(checked_indicators, 3)

    def test_metrics_over_a_table(self):
        """The refresh's query shape: json_extract over every passage, in one statement."""
        rows = self.conn.execute(
            "SELECT file, json_extract(m, '$.speed'), json_extract(m, '$.saturated'), clipped, train_type"
            " FROM (SELECT file, clipped, train_type, cm_metrics(accel, fs, range_g) AS m FROM passages"
            " WHERE file GLOB '*_000[0-3].f32')").fetchall()
        self.assertEqual(len(rows), 24)
        for file, speed, saturated, clipped, train_type in rows:
            self.assertIn(saturated, (0, 1))
            if train_type == "X2" and speed is not None:
                self.assertGreater(speed, 20)


class IndicatorOnSinusoids(SqlTestCase):
    """C_{λ1-λ2,γ} of a sum of sinusoids: in-band components (away from the band edges) count
    with amplitude A (a), A/(2πf) (v), A/(2πf)² (u); out-of-band ones, strong and close to the
    quasi-static band, do not. The RMS of sinusoid k is A_k/√2."""

    FS = 2000.0
    CASES = ((44.44, 1.0, 0.2), (30.0, 1.0, 0.2), (61.0, 1.0, 0.2), (44.44, 3.0, 0.5), (20.0, 1.5, 0.1))

    def signal(self, rng, speed, l1, l2, seconds=8.0):
        """x, and a function giving the ideal response of its in-band components, per γ."""
        f_low, f_high = speed / l1, speed / l2
        t = np.arange(int(seconds * self.FS)) / self.FS
        inband = np.array([f_low * 1.6, math.sqrt(f_low * f_high), f_high / 1.6])
        outband = np.array([f for f in (0.7, f_low / 8, f_low / 4, f_high * 3, f_high * 4) if f < 0.45 * self.FS])
        a_in = rng.uniform(5, 50, len(inband))
        a_out = rng.uniform(5, 100, len(outband))
        phase_in = rng.uniform(0, 2 * np.pi, len(inband))
        x = np.zeros_like(t)
        for a, f, phase in zip(a_in, inband, phase_in):
            x += a * np.sin(2 * np.pi * f * t + phase)
        for a, f in zip(a_out, outband):
            x += a * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
        w = 2 * np.pi * inband

        def ideal(gamma):
            # a sin(wt + p) integrates to -a/w cos(wt + p), and twice to -a/w² sin(wt + p).
            out = np.zeros_like(t)
            for a, ww, phase in zip(a_in, w, phase_in):
                out += {"a": a * np.sin(ww * t + phase), "v": -a / ww * np.cos(ww * t + phase),
                        "u": -a / ww ** 2 * np.sin(ww * t + phase)}[gamma]
            return out

        long_run = {"a": math.sqrt(np.sum(a_in ** 2) / 2), "v": math.sqrt(np.sum((a_in / w) ** 2) / 2),
                    "u": math.sqrt(np.sum((a_in / w ** 2) ** 2) / 2)}
        return x, ideal, long_run

    def test_windows_inside_the_recording(self):
        """Windows of 10 m of travel (the cabin-bogie window) and longer, at least 0.75 s from
        the ends of an 8 s recording, where zero-phase filtering has no end transient left.
        The reference is the RMS over the window's samples of the in-band components alone
        (over a short window their cross terms do not vanish); for long windows it is the
        long-run value sqrt(sum (A_k/(2 pi f_k)^n)^2 / 2)."""
        rng = np.random.default_rng(17)
        worst = 0.0
        for speed, l1, l2 in self.CASES:
            x, ideal, long_run = self.signal(rng, speed, l1, l2)
            i = np.arange(len(x))
            for t0, length in ((0.75, 10.0 / speed), (3.0, 10.0 / speed), (2.0, 2.0), (1.0, 6.25)):
                t1 = t0 + length
                inside = (t0 <= i / self.FS) & (i / self.FS < t1)
                for gamma in "uva":
                    c = self.one("SELECT cm_indicator(?, ?, ?, ?, ?, ?, ?, ?)", f32(x), self.FS, speed, l1, l2, gamma,
                                 t0, t1)
                    expected = math.sqrt(np.mean(ideal(gamma)[inside] ** 2))
                    if length > 6:
                        self.assertLess(abs(expected / long_run[gamma] - 1), 0.01)
                    err = c / expected - 1
                    worst = max(worst, abs(err))
                    self.assertLess(abs(err), INDICATOR_TOLERANCE,
                                    "v=%g λ=%g-%g γ=%s window [%.3f, %.3f) s: C = %.6g, expected %.6g (%+.2f%%)"
                                    % (speed, l1, l2, gamma, t0, t1, c, expected, 100 * err))
        print("\n  cm_indicator on sinusoids: worst relative error %.3f%%" % (100 * worst))

    def test_whole_signal_equals_its_definition(self):
        """Without a window: C is the RMS of the whole band-passed (and integrated) signal, i.e.
        of ts_bandpass, then ts_integrate with its high-pass at half the lower band edge
        (core/monitor/indicator.hpp); 'a' exactly SciPy's sosfiltfilt band-pass."""
        rng = np.random.default_rng(18)
        for speed, l1, l2 in self.CASES:
            x, _, _ = self.signal(rng, speed, l1, l2)
            b = f32(x)
            f_low, f_high = speed / l1, speed / l2
            band = ss.sosfiltfilt(ss.butter(4, [f_low, f_high], "band", fs=self.FS, output="sos"),
                                  np.frombuffer(b, "<f4").astype(np.float64))
            c_a = self.one("SELECT cm_indicator(?, ?, ?, ?, ?, 'a')", b, self.FS, speed, l1, l2)
            self.assertAlmostEqual(c_a, math.sqrt(np.mean(band ** 2)), delta=1e-6 * c_a)
            for gamma, times in (("v", 1), ("u", 2)):
                c = self.one("SELECT cm_indicator(?, ?, ?, ?, ?, ?)", b, self.FS, speed, l1, l2, gamma)
                composed = unf32(self.one("SELECT ts_integrate(ts_bandpass(?, ?, ?, ?), ?, ?, ?)", b, self.FS,
                                          f_low, f_high, self.FS, 0.5 * f_low, times))
                rms = math.sqrt(np.mean(composed ** 2))
                # The composition rounds the band-passed signal to float32 in between.
                self.assertAlmostEqual(c, rms, delta=1e-5 * rms, msg="v=%g λ=%g-%g γ=%s" % (speed, l1, l2, gamma))

    def test_window_equals_slice(self):
        """[t0, t1) selects the samples t0 <= i/fs < t1, as ts_slice does."""
        rng = np.random.default_rng(19)
        x, _, _ = self.signal(rng, 44.44, 1.0, 0.2)
        b = f32(x)
        band = self.one("SELECT ts_bandpass(?, 2000, 44.44, 222.2)", b)
        for t0, t1 in ((1.0, 1.225), (0.0005, 0.0015), (2.00025, 7.99)):
            c = self.one("SELECT cm_indicator(?, 2000, 44.44, 1, 0.2, 'a', ?, ?)", b, t0, t1)
            piece = unf32(self.one("SELECT ts_slice(?, 2000, ?, ?)", band, t0, t1))
            self.assertAlmostEqual(c, math.sqrt(np.mean(piece ** 2)), delta=1e-6 * c)

    def test_gamma_long_names(self):
        rng = np.random.default_rng(20)
        x, _, _ = self.signal(rng, 44.44, 1.0, 0.2)
        for short, long_name in (("u", "displacement"), ("v", "velocity"), ("a", "acceleration")):
            self.assertEqual(self.one("SELECT cm_indicator(?, 2000, 44.44, 1, 0.2, ?)", f32(x), short),
                             self.one("SELECT cm_indicator(?, 2000, 44.44, 1, 0.2, ?)", f32(x), long_name))


class Statistics(SqlTestCase):
    """stats_pearson(x, y) and stats_linreg_error(x, y) = mean |y - ŷ| / |ŷ| with ŷ the
    least-squares line of y on x, against scipy.stats; NULL rows skipped; < 2 rows -> NULL."""

    def aggregate(self, name, xs, ys):
        self.conn.execute("DROP TABLE IF EXISTS pts")
        self.conn.execute("CREATE TEMP TABLE pts(x, y)")
        self.conn.executemany("INSERT INTO pts VALUES (?, ?)", list(zip(xs, ys)))
        return self.one("SELECT %s(x, y) FROM pts" % name)

    @staticmethod
    def linreg_error(x, y):
        fit = scipy.stats.linregress(x, y)
        yhat = fit.intercept + fit.slope * np.asarray(x)
        return float(np.mean(np.abs(np.asarray(y) - yhat) / np.abs(yhat)))

    def test_against_scipy(self):
        rng = np.random.default_rng(21)
        for n in (2, 3, 5, 40, 1000):
            for offset in (0.0, 1e6):
                x = rng.standard_normal(n) * 3 + offset
                y = 2.5 * x + 10 + rng.standard_normal(n) * (1 + abs(offset) * 1e-3) + 5 * (offset == 0)
                r = self.aggregate("stats_pearson", x.tolist(), y.tolist())
                expected = scipy.stats.pearsonr(x, y)[0] if n > 2 else np.corrcoef(x, y)[0, 1]
                self.assertAlmostEqual(r, expected, delta=1e-9, msg="n=%d offset=%g" % (n, offset))
                e = self.aggregate("stats_linreg_error", x.tolist(), y.tolist())
                self.assertAlmostEqual(e, self.linreg_error(x, y), delta=1e-9 * max(1.0, self.linreg_error(x, y)),
                                       msg="n=%d offset=%g" % (n, offset))

    def test_integers_and_reals_mixed(self):
        x = [1, 2.0, 3, 4.5]
        y = [2, 4.1, 5.9, 9]
        self.assertAlmostEqual(self.aggregate("stats_pearson", x, y), np.corrcoef(x, y)[0, 1], delta=1e-12)

    def test_null_rows_are_skipped(self):
        rng = np.random.default_rng(22)
        x = rng.standard_normal(30)
        y = x * 0.5 + rng.standard_normal(30) + 3
        xs, ys = list(x), list(y)
        xs_null = xs + [None, 1.0, None]
        ys_null = ys + [2.0, None, None]
        for name, reference in (("stats_pearson", np.corrcoef(x, y)[0, 1]),
                                ("stats_linreg_error", self.linreg_error(x, y))):
            self.assertAlmostEqual(self.aggregate(name, xs_null, ys_null), reference, delta=1e-12)

    def test_fewer_than_two_rows_is_null(self):
        for name in ("stats_pearson", "stats_linreg_error"):
            self.assertIsNone(self.aggregate(name, [], []))
            self.assertIsNone(self.aggregate(name, [1.0], [2.0]))
            self.assertIsNone(self.aggregate(name, [1.0, None, 3.0], [2.0, 5.0, None]))

    def test_zero_variance_is_null(self):
        self.assertIsNone(self.aggregate("stats_pearson", [1, 1, 1], [1, 2, 3]))
        self.assertIsNone(self.aggregate("stats_pearson", [1, 2, 3], [2, 2, 2]))
        self.assertIsNone(self.aggregate("stats_linreg_error", [1, 1, 1], [1, 2, 3]))
        # y constant is fine for the regression: the line is y itself, error 0.
        self.assertEqual(self.aggregate("stats_linreg_error", [1, 2, 3], [2, 2, 2]), 0.0)

    def test_group_by(self):
        rng = np.random.default_rng(23)
        rows, groups = [], {}
        for g in range(4):
            x = rng.standard_normal(20)
            y = (g - 1.5) * x + rng.standard_normal(20) * 0.3 + 4
            groups[g] = (x, y)
            rows += [(g, a, b) for a, b in zip(x, y)]
        self.conn.execute("CREATE TEMP TABLE grp(g, x, y)")
        self.conn.executemany("INSERT INTO grp VALUES (?, ?, ?)", rows)
        got = self.conn.execute("SELECT g, stats_pearson(x, y), stats_linreg_error(x, y) FROM grp GROUP BY g"
                                " ORDER BY g").fetchall()
        self.conn.execute("DROP TABLE grp")
        for g, r, e in got:
            x, y = groups[g]
            self.assertAlmostEqual(r, np.corrcoef(x, y)[0, 1], delta=1e-12)
            self.assertAlmostEqual(e, self.linreg_error(x, y), delta=1e-12)


if __name__ == "__main__":
    unittest.main()
