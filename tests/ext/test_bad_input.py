"""Bad input (issue 2, "Bad input"): every case of the issue's list is a test asserting an
sqlite3.OperationalError whose message holds the function's name, the argument's name and the
offending value; wrong types; NULL in gives NULL out for every function and argument; and
random garbage never crashes (a fuzz run in a child process, so that a crash is reported with
the input that caused it)."""
import os
import sqlite3
import unittest

import numpy as np

from railcm_test_util import (FuzzCalls, SqlTestCase, classify_sql_error, connect, f32, run_fuzz_child,
                              synth_passages)

FS = 2000.0

# Every SQL function: its arguments (name, a valid value's kind) in call order, how many are
# required, and its kind ('scalar', 'table' or 'aggregate'). Names as in docs/functions.md.
FUNCTIONS = [
    ("railcm_version", [], 0, "scalar"),
    ("railcm_limits", [], 0, "scalar"),
    ("ts_from_json", [("json", "json")], 1, "scalar"),
    ("ts_to_json", [("signal", "signal")], 1, "scalar"),
    ("ts_from_csv", [("csv", "csv"), ("column", "column")], 1, "scalar"),
    ("ts_csv_rate", [("csv", "csv"), ("options", "csv_options")], 2, "scalar"),
    ("ts_from_int16", [("blob", "int16"), ("scale", "scale")], 2, "scalar"),
    ("ts_len", [("signal", "signal")], 1, "scalar"),
    ("ts_rms", [("signal", "signal")], 1, "scalar"),
    ("ts_max_abs", [("signal", "signal")], 1, "scalar"),
    ("ts_slice", [("signal", "signal"), ("fs", "fs"), ("t0", "t0"), ("t1", "t1")], 4, "scalar"),
    ("ts_lowpass", [("signal", "signal"), ("fs", "fs"), ("fc", "fc"), ("order", "order")], 3, "scalar"),
    ("ts_highpass", [("signal", "signal"), ("fs", "fs"), ("fc", "fc"), ("order", "order")], 3, "scalar"),
    ("ts_bandpass", [("signal", "signal"), ("fs", "fs"), ("f_low", "f_low"), ("f_high", "f_high"),
                     ("order", "order")], 4, "scalar"),
    ("ts_bandpass_wavelength", [("signal", "signal"), ("fs", "fs"), ("speed", "speed"),
                                ("lambda_long", "lambda1"), ("lambda_short", "lambda2"), ("order", "order")],
     5, "scalar"),
    ("ts_integrate", [("signal", "signal"), ("fs", "fs"), ("f_highpass", "f_highpass"), ("times", "times")],
     2, "scalar"),
    ("ts_each", [("signal", "signal"), ("fs", "fs")], 1, "table"),
    ("cm_saturated", [("accel", "accel"), ("range_g", "range_g")], 2, "scalar"),
    ("cm_speed", [("accel", "accel"), ("fs", "fs"), ("axle_spacing", "axle_spacing")], 2, "scalar"),
    ("cm_displacement", [("accel", "accel"), ("fs", "fs"), ("speed", "speed"), ("axle_spacing", "axle_spacing")],
     3, "scalar"),
    ("cm_velocity", [("accel", "accel"), ("fs", "fs"), ("speed", "speed"), ("axle_spacing", "axle_spacing")],
     3, "scalar"),
    ("cm_indicator", [("accel", "accel"), ("fs", "fs"), ("speed", "speed"), ("lambda1", "lambda1"),
                      ("lambda2", "lambda2"), ("gamma", "gamma"), ("t0", "t0"), ("t1", "t1")], 6, "scalar"),
    ("cm_cabin_bogie", [("accel", "accel"), ("fs", "fs"), ("speed", "speed"), ("axle_spacing", "axle_spacing")],
     3, "scalar"),
    ("cm_bogies", [("accel", "accel"), ("fs", "fs"), ("speed", "speed"), ("axle_spacing", "axle_spacing")],
     3, "table"),
    ("cm_metrics", [("accel", "accel"), ("fs", "fs"), ("range_g", "range_g")], 2, "scalar"),
    ("stats_pearson", [("x", "x"), ("y", "y")], 2, "aggregate"),
    ("stats_linreg_error", [("x", "x"), ("y", "y")], 2, "aggregate"),
]

SIGNAL_FUNCTIONS = [(name, args[0][0], kind) for name, args, _, kind in FUNCTIONS
                    if args and args[0][1] in ("signal", "accel")]


def call_sql(name, n_args, kind):
    """SQL calling `name` with n_args placeholders; one row for every kind."""
    placeholders = ", ".join("?" for _ in range(n_args))
    if kind == "table":
        return "SELECT count(*) FROM %s(%s)" % (name, placeholders)
    if kind == "aggregate":
        return "SELECT %s(a, b) FROM (SELECT ? AS a, ? AS b)" % name
    return "SELECT %s(%s)" % (name, placeholders)


def rows_sql(name, n_args):
    return "SELECT * FROM %s(%s)" % (name, ", ".join("?" for _ in range(n_args)))


_valid_passage = None


def valid_passage():
    """A complete, unclipped 7-car X2 passage from railcm-synth: cm_* functions succeed on it."""
    global _valid_passage
    if _valid_passage is None:
        rows = synth_passages(2, 99)
        good = [r for r in rows if r["train_type"] == "X2" and not r["clipped"] and r["cabin_t0"] is not None]
        _valid_passage = good[0]
    return _valid_passage


def valid_values():
    p = valid_passage()
    rng = np.random.default_rng(0)
    return {
        "json": "[1, 2, 3]", "csv": "t,a\n0,1\n1,2\n", "column": 2, "csv_options": '{"time_column": 1}',
        "int16": b"\x01\x00\xff\x7f", "scale": 0.5,
        "signal": f32(rng.standard_normal(4000)), "accel": p["accel"], "fs": FS, "t0": 1.0, "t1": 2.0,
        "fc": 100.0, "order": 4, "f_low": 10.0, "f_high": 100.0, "speed": p["true_speed"],
        "lambda1": 1.0, "lambda2": 0.2, "f_highpass": 0.5, "times": 1, "range_g": p["range_g"],
        "axle_spacing": 2.9, "gamma": "a", "x": 1.0, "y": 2.0,
    }


def quiet_signal(seconds, noise_rms, seed):
    """The sensor with no train: white noise of noise_rms m/s² (the synthesizer's level)."""
    return f32(np.random.default_rng(seed).standard_normal(int(seconds * FS)) * noise_rms)


class BadInputCase(SqlTestCase):

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.valid = valid_values()

    def args(self, name, **override):
        """Valid arguments for every parameter of `name` (all of them), with overrides by name."""
        spec = next(args for n, args, _, _ in FUNCTIONS if n == name)
        return [override.get(arg, self.valid[kind]) for arg, kind in spec]

    def assertCallError(self, name, args, *fragments):
        kind = next(k for n, _, _, k in FUNCTIONS if n == name)
        return self.assertSqlError(call_sql(name, len(args), kind), tuple(args), name, *fragments)


class BlobLength(BadInputCase):
    """A float32 blob whose length is not a multiple of 4."""

    def test_every_signal_function(self):
        for name, arg, _ in SIGNAL_FUNCTIONS:
            for length in (1, 7, 4001):
                with self.subTest(function=name, length=length):
                    blob = bytes(range(256)) * (length // 256) + bytes(length % 256)
                    self.assertCallError(name, self.args(name, **{arg: blob}), arg, "divisible by 4", str(length))

    def test_int16_blob_of_odd_length(self):
        self.assertCallError("ts_from_int16", [b"\x01\x02\x03", 1.0], "blob", "divisible by 2", "3")


class NonFiniteSamples(BadInputCase):
    """NaN or ±Inf samples (SQLite cannot hold NaN as a number, but a blob can)."""

    def test_every_signal_function(self):
        rng = np.random.default_rng(1)
        for name, arg, _ in SIGNAL_FUNCTIONS:
            if name == "ts_len":  # counts samples without reading them (see test_ts_len_counts_any_samples)
                continue
            for bad, text in ((np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf")):
                with self.subTest(function=name, value=text):
                    x = rng.standard_normal(3000).astype("<f4")
                    k = int(rng.integers(0, len(x)))
                    x[k] = bad
                    self.assertCallError(name, self.args(name, **{arg: f32(x)}), arg, "sample %d" % k, text)

    def test_ts_len_counts_any_samples(self):
        self.assertEqual(self.one("SELECT ts_len(?)", f32([1.0, np.nan, np.inf])), 3)

    def test_signalling_nan_and_negative_nan_bit_patterns(self):
        for bits in (0x7F800001, 0xFFC00000, 0x7FFFFFFF):
            blob = f32([1.0, 2.0]) + int(bits).to_bytes(4, "little") + f32([3.0])
            self.assertCallError("ts_rms", [blob], "signal", "sample 2", "nan")


class SamplingRate(BadInputCase):
    """fs <= 0 (and infinite: 1e999 is +Inf in SQLite)."""

    def test_every_function_with_fs(self):
        for name, args, _, kind in FUNCTIONS:
            if "fs" not in [a for a, _ in args]:
                continue
            for fs, text in ((0, "0"), (-2000.0, "-2000"), (-1e-300, "-1e-300"), (1e999, "inf")):
                with self.subTest(function=name, fs=text):
                    self.assertCallError(name, self.args(name, fs=fs), "fs", text)


class Speed(BadInputCase):
    """speed <= 0 m/s."""

    def test_every_function_with_speed(self):
        for name, args, _, kind in FUNCTIONS:
            if "speed" not in [a for a, _ in args]:
                continue
            for speed, text in ((0, "0"), (-44.4, "-44.4"), (1e999, "inf")):
                with self.subTest(function=name, speed=text):
                    self.assertCallError(name, self.args(name, speed=speed), "speed", text)


class Wavelengths(BadInputCase):
    """λ1 <= λ2 (the long wavelength must be the longer one), and wavelengths <= 0."""

    def test_cm_indicator(self):
        for l1, l2 in ((0.2, 1.0), (0.5, 0.5)):
            self.assertCallError("cm_indicator", self.args("cm_indicator", lambda1=l1, lambda2=l2),
                                 "lambda1", "%g" % l1, "lambda2", "%g" % l2)
        self.assertCallError("cm_indicator", self.args("cm_indicator", lambda2=0), "lambda2", "0")
        self.assertCallError("cm_indicator", self.args("cm_indicator", lambda1=-1), "lambda1", "-1")

    def test_ts_bandpass_wavelength(self):
        for l1, l2 in ((0.2, 1.0), (0.5, 0.5)):
            self.assertCallError("ts_bandpass_wavelength",
                                 self.args("ts_bandpass_wavelength", lambda_long=l1, lambda_short=l2),
                                 "lambda_long", "%g" % l1, "lambda_short", "%g" % l2)
        self.assertCallError("ts_bandpass_wavelength", self.args("ts_bandpass_wavelength", lambda_short=0),
                             "lambda_short", "0")


class Nyquist(BadInputCase):
    """A band edge at or above the Nyquist frequency fs/2."""

    def test_lowpass_highpass(self):
        for name in ("ts_lowpass", "ts_highpass"):
            for fc in (1000, 1200.5):
                self.assertCallError(name, self.args(name, fc=fc), "fc", "%g" % fc, "Nyquist", "1000")

    def test_bandpass(self):
        self.assertCallError("ts_bandpass", self.args("ts_bandpass", f_high=1000), "f_high", "1000", "Nyquist")
        self.assertCallError("ts_bandpass", self.args("ts_bandpass", f_low=1000, f_high=1100), "f_low", "1000",
                             "Nyquist")

    def test_bandpass_wavelength(self):
        # speed / lambda_short = 200 / 0.2 = 1000 Hz = fs/2: the message must name an argument
        # of this function (lambda_short and the speed) and the value.
        self.assertCallError("ts_bandpass_wavelength", self.args("ts_bandpass_wavelength", speed=200.0),
                             "1000", "Nyquist", "lambda_short")

    def test_integrate(self):
        self.assertCallError("ts_integrate", self.args("ts_integrate", f_highpass=1000), "f_highpass", "1000",
                             "Nyquist")

    def test_indicator(self):
        for speed, edge in ((200.0, "1000"), (250.0, "1250")):
            self.assertCallError("cm_indicator", self.args("cm_indicator", speed=speed), "lambda2", edge,
                                 "Nyquist")

    def test_other_cut_offs_not_positive(self):
        self.assertCallError("ts_lowpass", self.args("ts_lowpass", fc=0), "fc", "0")
        self.assertCallError("ts_highpass", self.args("ts_highpass", fc=-5), "fc", "-5")
        self.assertCallError("ts_bandpass", self.args("ts_bandpass", f_low=0), "f_low", "0")
        self.assertCallError("ts_bandpass", self.args("ts_bandpass", f_low=200, f_high=100), "f_low", "200",
                             "f_high", "100")
        self.assertCallError("ts_integrate", self.args("ts_integrate", f_highpass=0), "f_highpass", "0")


class TooShort(BadInputCase):
    """A signal too short for the band asked: no longer than the filters' padding."""

    def test_filters(self):
        rng = np.random.default_rng(3)
        # Order-4 padding: 15 samples (low/high-pass, 2 sections), 27 (band-pass, 4 sections).
        for name, n in (("ts_lowpass", 15), ("ts_highpass", 15), ("ts_bandpass", 27),
                        ("ts_bandpass_wavelength", 27)):
            x = f32(rng.standard_normal(n))
            self.assertCallError(name, self.args(name, signal=x), "signal", "%d samples" % n, "too short")
        self.assertCallError("ts_integrate", self.args("ts_integrate", signal=f32([1.0])), "signal",
                             "1 samples", "too short")
        self.assertCallError("ts_lowpass", self.args("ts_lowpass", signal=b""), "signal", "0 samples",
                             "too short")

    def test_chain_functions(self):
        rng = np.random.default_rng(4)
        x = f32(rng.standard_normal(20))
        for name in ("cm_indicator", "cm_speed", "cm_displacement", "cm_velocity", "cm_cabin_bogie", "cm_bogies"):
            with self.subTest(function=name):
                # The core words it "signal of 20 samples"; the SQL argument is accel.
                message = self.assertCallError(name, self.args(name, accel=x), "20 samples", "too short")
                self.assertTrue("accel" in message or "signal" in message, message)

    def test_empty_signal_for_rms_and_max_abs(self):
        for name in ("ts_rms", "ts_max_abs"):
            self.assertCallError(name, [b""], "signal", "empty", "0 samples")


class Gamma(BadInputCase):
    """An unknown gamma (the response: 'u', 'v' or 'a')."""

    def test_unknown(self):
        for gamma in ("x", "U", "", "uv", "a ", "acc"):
            with self.subTest(gamma=gamma):
                self.assertCallError("cm_indicator", self.args("cm_indicator", gamma=gamma), "gamma",
                                     "'%s'" % gamma)

    def test_not_text(self):
        self.assertCallError("cm_indicator", self.args("cm_indicator", gamma=b"u"), "gamma", "BLOB")
        self.assertCallError("cm_indicator", self.args("cm_indicator", gamma=1), "gamma", "INTEGER")


class NoAxle(BadInputCase):
    """No axle found: the sensor recorded no train. Functions that need axles fail with
    "no axle found"; cm_bogies has no rows and cm_cabin_bogie is NULL (no cabin car)."""

    QUIET = (("zeros", lambda: f32(np.zeros(16000))),
             ("noise 0.02 m/s2", lambda: quiet_signal(8, 0.02, 1)),
             ("noise 0.05 m/s2", lambda: quiet_signal(8, 0.05, 2)),
             ("noise 0.05 m/s2 + 1 g offset", lambda: f32(np.frombuffer(quiet_signal(8, 0.05, 3), "<f4") + 9.81)))

    def test_cm_speed(self):
        # With the wheelbase stated, no axle is an error; without, no train recognised: NULL.
        for label, make in self.QUIET:
            with self.subTest(signal=label):
                self.assertCallError("cm_speed", [make(), FS, 2.9], "no axle found")
                self.assertIsNone(self.one("SELECT cm_speed(?, ?)", make(), FS))
                self.assertEqual(self.one("SELECT cm_train_type(?, ?)", make(), FS), "unknown")

    def test_cm_displacement_and_velocity(self):
        for label, make in self.QUIET:
            for name in ("cm_displacement", "cm_velocity"):
                with self.subTest(signal=label, function=name):
                    self.assertCallError(name, [make(), FS, 44.4], "no axle found")

    def test_cm_bogies_and_cabin_bogie(self):
        for label, make in self.QUIET:
            with self.subTest(signal=label):
                x = make()
                self.assertEqual(self.conn.execute(rows_sql("cm_bogies", 3), (x, FS, 44.4)).fetchall(), [],
                                 "cm_bogies of a quiet signal (%s)" % label)
                self.assertIsNone(self.one("SELECT cm_cabin_bogie(?, ?, 44.4)", x, FS))

    def test_cm_metrics_reports_it_in_the_json(self):
        import json
        for label, make in self.QUIET:
            with self.subTest(signal=label):
                m = json.loads(self.one("SELECT cm_metrics(?, ?, 50)", make(), FS))
                self.assertIsNone(m["speed"], "cm_metrics of a quiet signal (%s): %s" % (label, m))
                self.assertTrue(m["flags"] & 2, m)  # kFlagNoAxles


class OtherArguments(BadInputCase):
    """The other wrong arguments: order, times, range_g, axle_spacing, windows, column, scale,
    malformed text, results that do not fit a float32."""

    def test_order(self):
        for name in ("ts_lowpass", "ts_highpass", "ts_bandpass", "ts_bandpass_wavelength"):
            for order, text in ((0, "0"), (13, "13"), (-1, "-1"), (2.5, "2.5")):
                self.assertCallError(name, self.args(name, order=order), "order", text)
            self.assertCallError(name, self.args(name, order="4"), "order", "TEXT")

    def test_times(self):
        for times in (0, 3):
            self.assertCallError("ts_integrate", self.args("ts_integrate", times=times), "times", str(times))

    def test_range_g(self):
        for name in ("cm_saturated", "cm_metrics"):
            for r in (0, -50):
                self.assertCallError(name, self.args(name, range_g=r), "range_g", str(r))

    def test_axle_spacing(self):
        for name in ("cm_speed", "cm_displacement", "cm_velocity", "cm_cabin_bogie", "cm_bogies"):
            for d in (0, -2.9):
                self.assertCallError(name, self.args(name, axle_spacing=d), "axle_spacing", "%g" % d)

    def test_windows(self):
        self.assertCallError("ts_slice", self.args("ts_slice", t0=2.0, t1=1.0), "t1", "1", "t0", "2")
        self.assertCallError("ts_slice", self.args("ts_slice", t0=1.0, t1=1.0), "t1", "t0")
        self.assertCallError("cm_indicator", self.args("cm_indicator", t0=2.0, t1=1.5), "t1", "1.5", "t0", "2")
        self.assertCallError("cm_indicator", self.args("cm_indicator", t0=100.0, t1=200.0), "100", "200",
                             "no sample")
        self.assertCallError("cm_indicator", self.args("cm_indicator")[:7], "t0", "t1")

    def test_csv(self):
        self.assertCallError("ts_from_csv", ["1,2\n3,4\n", 0], "column", "0")
        self.assertCallError("ts_from_csv", ["1,2\n3,4\n", 3], "column 3", "line 1")
        self.assertCallError("ts_from_csv", ["1,2\n3,4\n", 1.5], "column", "1.5")
        self.assertCallError("ts_from_csv", ["a\n1\nx\n"], "line 3", "'x'")
        self.assertCallError("ts_from_csv", ["1,2\n3\n"], "line 2")

    def test_json(self):
        for text, fragment in (("1, 2", "'1, 2'"), ("[1, x]", "'x'"), ("[1,,2]", "element 1"),
                               ("[NaN]", "'NaN'"), ("[[1]]", "'[1]'"), ("", "''"), ("[1e39]", "1e+39")):
            with self.subTest(text=text):
                self.assertCallError("ts_from_json", [text], fragment)

    def test_messages_quoting_text_are_valid_utf8(self):
        """Messages quote the offending text, shortened: never in the middle of a UTF-8 character
        (Python cannot even decode such a message)."""
        for name, text in (("ts_from_json", "[x" + "\u00e9" * 30 + "]"), ("ts_from_json", "x" + "\u00e9" * 30),
                           ("ts_from_csv", "a\n1\nx" + "\u00e9" * 30 + "\n"),
                           ("ts_from_json", "[1, " + "\u20ac" * 20 + "]")):
            with self.subTest(function=name, text=text):
                try:
                    self.assertCallError(name, [text], "\u00e9" if "\u00e9" in text else "\u20ac")
                except UnicodeDecodeError as e:
                    self.fail("%s(%r): the error message is not valid UTF-8 (%s)" % (name, text, e))

    def test_int16_scale(self):
        self.assertCallError("ts_from_int16", [b"\x01\x00", 1e999], "scale", "inf")
        self.assertCallError("ts_from_int16", [b"\xff\x7f", 1e36], "3.2767e+40", "float32")


class WrongTypes(BadInputCase):
    """TEXT (or a number) where a BLOB is wanted, TEXT or BLOB where a number is, BLOB or a
    number where TEXT is."""

    def test_text_where_a_blob_is_wanted(self):
        for name, arg, _ in SIGNAL_FUNCTIONS:
            for value, type_name in (("abcd", "TEXT"), (1234, "INTEGER"), (1.5, "REAL")):
                with self.subTest(function=name, type=type_name):
                    self.assertCallError(name, self.args(name, **{arg: value}), arg, "BLOB", type_name)
        self.assertCallError("ts_from_int16", ["abcd", 1.0], "blob", "BLOB", "TEXT")

    def test_text_or_blob_where_a_number_is_wanted(self):
        for name, args, _, kind in FUNCTIONS:
            for arg, value_kind in args:
                if value_kind in ("signal", "accel", "json", "csv", "int16", "gamma", "x", "y"):
                    continue
                for value, type_name in (("2000", "TEXT"), (b"\x00\x00\x00\x00", "BLOB")):
                    with self.subTest(function=name, argument=arg, type=type_name):
                        self.assertCallError(name, self.args(name, **{arg: value}), arg, type_name)

    def test_not_text_where_text_is_wanted(self):
        self.assertCallError("ts_from_json", [b"[1]"], "json", "TEXT", "BLOB")
        self.assertCallError("ts_from_json", [1], "json", "TEXT", "INTEGER")
        self.assertCallError("ts_from_csv", [b"1\n2"], "csv", "TEXT", "BLOB")

    def test_aggregates(self):
        for name in ("stats_pearson", "stats_linreg_error"):
            for x, y, arg, type_name in ((1, "a", "y", "TEXT"), ("1", 2, "x", "TEXT"), (1, b"\x00", "y", "BLOB")):
                with self.subTest(function=name, argument=arg, type=type_name):
                    self.assertSqlError("SELECT %s(a, b) FROM (SELECT 1 AS a, 2 AS b UNION ALL SELECT ?, ?"
                                        " UNION ALL SELECT 3, 5)" % name, (x, y), name, arg, type_name)

    def test_aggregates_infinite_values(self):
        """±Inf (1e999 in SQL) is a wrong value, not a number of the correlation."""
        for name in ("stats_pearson", "stats_linreg_error"):
            with self.subTest(function=name):
                self.assertSqlError("SELECT %s(a, b) FROM (SELECT 1 AS a, 2 AS b UNION ALL SELECT 2, 1e999"
                                    " UNION ALL SELECT 3, 5)" % name, (), name, "y", "inf")


class NullInNullOut(BadInputCase):
    """NULL in any argument gives NULL (scalars) or no rows (table functions), for every
    registered argument count; aggregates skip NULL rows, and all-NULL input gives NULL."""

    def test_every_function_every_argument(self):
        checked = 0
        for name, args, required, kind in FUNCTIONS:
            if kind == "aggregate":
                continue
            for n in range(required, len(args) + 1):
                values = self.args(name)[:n]
                for k in range(n):
                    call = values[:k] + [None] + values[k + 1:]
                    with self.subTest(function=name, n_args=n, null_at=k + 1):
                        if kind == "table":
                            rows = self.conn.execute(rows_sql(name, n), call).fetchall()
                            self.assertEqual(rows, [], "%s with NULL argument %d" % (name, k + 1))
                        else:
                            self.assertIsNone(self.one(call_sql(name, n, kind), *call),
                                              "%s with NULL argument %d" % (name, k + 1))
                        checked += 1
        self.assertGreater(checked, 80)

    def test_valid_calls_are_not_null(self):
        """The valid arguments used above do give a value (so the NULLs above mean something)."""
        for name, args, required, kind in FUNCTIONS:
            if kind == "aggregate" or name == "cm_cabin_bogie":
                continue
            values = self.args(name)
            with self.subTest(function=name):
                value = self.one(call_sql(name, len(values), kind), *values)
                self.assertIsNotNone(value)
                if kind == "table":
                    self.assertGreater(value, 0)
        self.assertIsNotNone(self.one("SELECT cm_cabin_bogie(?, ?, ?)", *self.args("cm_cabin_bogie")[:3]))

    def test_aggregates(self):
        for name in ("stats_pearson", "stats_linreg_error"):
            self.assertIsNone(self.one("SELECT %s(a, b) FROM (SELECT NULL AS a, NULL AS b UNION ALL SELECT 1, NULL"
                                       " UNION ALL SELECT NULL, 2)" % name))
            self.assertIsNone(self.one("SELECT %s(a, b) FROM (SELECT 1 AS a, 2 AS b) WHERE 0" % name))


# ----------------------------------------------------------------------------------------
# Fuzz: random blobs, texts and numbers through every function, in a child process.

def fuzz_values(rng, passage):
    """Generators of random argument values, garbage and near-valid alike."""
    def random_bytes():
        return rng.bytes(int(rng.integers(0, 4100)))

    def finite_bits():
        n = int(rng.integers(0, 3000))
        bits = rng.integers(0, 2 ** 32, n, dtype=np.uint64).astype(np.uint32)
        bits[(bits & 0x7F800000) == 0x7F800000] &= 0xBFFFFFFF  # exponent 255 -> 127: finite
        return bits.astype("<u4").tobytes()

    def noise():
        n = int(rng.integers(0, 6000))
        return f32(rng.standard_normal(n) * 10.0 ** rng.uniform(-30, 30))

    def passage_piece():
        x = np.frombuffer(passage, "<f4").astype(np.float64)
        i0 = int(rng.integers(0, len(x)))
        i1 = int(rng.integers(i0, min(len(x), i0 + 12000) + 1))
        y = x[i0:i1] * 10.0 ** rng.uniform(-3, 3)
        if len(y) and rng.random() < 0.3:
            y[rng.integers(0, len(y), 5)] = rng.choice([3.4e38, -3.4e38, 1e-45, 0.0])
        if rng.random() < 0.3:
            y = np.clip(y, -rng.uniform(1, 500), rng.uniform(1, 500))
        return f32(y)

    def special():
        n = int(rng.integers(0, 2000))
        kind = rng.integers(0, 4)
        if kind == 0:
            return f32(np.full(n, rng.choice([0.0, 9.81, 3.4e38, -1e-40])))
        if kind == 1:
            return f32(np.resize([3.4e38, -3.4e38], n))
        if kind == 2:
            return f32(np.sin(np.arange(n) * rng.uniform(0, 3.2)) * rng.uniform(0, 1e3))
        return passage[: 4 * n] + rng.bytes(int(rng.integers(0, 4)))

    def text():
        kind = rng.integers(0, 4)
        if kind == 0:
            return "".join(chr(int(c)) for c in rng.integers(1, 0x3000, int(rng.integers(0, 200))))
        if kind == 1:
            return "[" + ",".join(str(v) for v in rng.standard_normal(int(rng.integers(0, 300)))) + \
                   rng.choice(["]", "", ",]", "]]"])
        if kind == 2:
            sep = str(rng.choice([",", ";", "\t", " "]))
            lines = [sep.join(str(v) for v in rng.standard_normal(int(rng.integers(1, 4))))
                     for _ in range(int(rng.integers(0, 200)))]
            return str(rng.choice(["", "t,a\n", "x\r\n"])) + str(rng.choice(["\n", "\r\n", "\n\n"])).join(lines)
        return str(rng.choice(["u", "v", "a", "", "nan", "inf", "1e999", "-0", "[]", "\x00", "' OR 1"]))

    def number():
        kind = rng.integers(0, 6)
        if kind == 0:
            return float(rng.choice([0.0, -0.0, 1e-300, -1.0, 1e300, 1e999, -1e999, 2000.0, 0.5, 44.4, 2.9, 1.0,
                                     0.2, 50.0, 100.0, 999.9, 1000.0]))
        if kind == 1:
            return int(rng.choice([0, 1, 2, 3, 4, 8, 12, 13, -1, 2 ** 31, -2 ** 63, 2 ** 63 - 1]))
        if kind == 2:
            return float(rng.uniform(-10, 2000))
        if kind == 3:
            return float(10.0 ** rng.uniform(-5, 5))
        if kind == 4:
            return float(rng.standard_normal() * 100)
        return int(rng.integers(-20, 20))

    blobs = [random_bytes, finite_bits, noise, passage_piece, special]

    def any_value():
        r = rng.random()
        if r < 0.45:
            return blobs[int(rng.integers(0, len(blobs)))]()
        if r < 0.65:
            return text()
        if r < 0.97:
            return number()
        return None

    return blobs, text, number, any_value


# Positive, finite, and absurd: sizes derived from them overflow integer arithmetic if unchecked.
EXTREMES = (1e-300, 1e-30, 1e30, 9.2e18, 1e300, -1e300, 2 ** 63 - 1, -2 ** 63)


def fuzz_main(seed, n_inputs):
    """Child process: n_inputs random inputs through every function. Prints a line before each
    call so that the parent can name the input of a crash; exits 1 on an unexpected outcome."""
    rng = np.random.default_rng(seed)
    conn = connect()
    passage = valid_passage()["accel"]
    blobs, text, number, any_value = fuzz_values(rng, passage)
    fuzz = FuzzCalls(conn)

    def cases():
        # First, deterministic: every numeric argument at absurd but positive and finite values
        # (and their negatives), the others valid, on a real passage.
        valid = valid_values()
        for name, args, required, kind in FUNCTIONS:
            for k, (arg, value_kind) in enumerate(args):
                if value_kind in ("signal", "accel", "int16", "json", "csv", "gamma", "x", "y"):
                    continue
                for extreme in EXTREMES:
                    values = [valid[v] for _, v in args]
                    values[k] = extreme
                    yield "extreme", name, args, kind, values
        for case in range(n_inputs):
            signal = blobs[int(rng.integers(0, len(blobs)))]()
            for name, args, required, kind in FUNCTIONS:
                n = int(rng.integers(required, len(args) + 1))
                values = []
                for i, (arg, value_kind) in enumerate(args[:n]):
                    r = rng.random()
                    if value_kind in ("signal", "accel", "int16"):
                        values.append(signal if r < 0.8 else any_value())
                    elif value_kind in ("json", "csv", "gamma"):
                        values.append(text() if r < 0.8 else any_value())
                    else:
                        values.append(number() if r < 0.85 else any_value())
                yield case, name, args, kind, values

    for case, name, args, kind, values in cases():
        if kind == "aggregate":
            sql = "SELECT %s(a, b) FROM (SELECT ? AS a, ? AS b UNION ALL SELECT 1, 2 UNION ALL SELECT 2, 5)" % name
        elif kind == "table":
            sql = rows_sql(name, len(values))
        else:
            sql = call_sql(name, len(values), kind)
        fuzz.call(case, name, sql, values)
    fuzz.report()


class NoSchema(SqlTestCase):
    """Functions that read or write railcm's tables, on a database the schema was never read
    into: an error that names the missing table and says what to do, not SQLite's bare one."""

    CALLS = [
        ("geo_wheel_z", "SELECT geo_wheel_z('S1002', 0.0)"),
        ("geo_cone_angle", "SELECT geo_cone_angle('S1002')"),
        ("geo_trajectory", "SELECT count(*) FROM geo_trajectory('NOMINAL', 'S1002')"),
        ("geo_transition", "SELECT geo_transition('NOMINAL', 'S1002')"),
        ("geo_dip_angle", "SELECT geo_dip_angle('NOMINAL', 'S1002')"),
        ("geo_height_difference", "SELECT geo_height_difference('NOMINAL', 0.5, -0.0325, 0.0325)"),
        ("geo_fatigue_area", "SELECT geo_fatigue_area('NOMINAL')"),
        ("mbs_summary", "SELECT mbs_summary('{\"crossing_id\": \"NOMINAL\", \"wheel_id\": \"S1002\"}')"),
        ("mbs_reference", "SELECT mbs_reference('NOMINAL')"),
        ("mbs_figure16", "SELECT mbs_figure16()"),
        ("mbs_calibrate", "SELECT mbs_calibrate('NOMINAL')"),
        ("mbs_process_requests", "SELECT mbs_process_requests()"),
        ("cm_refresh", "SELECT cm_refresh()"),
        ("cm_retention", "SELECT cm_retention('{\"keep_days\": 1}')"),
        ("cm_alert_ack", "SELECT cm_alert_ack(1, 'anna', 'seen')"),
        ("cm_alert_comment", "SELECT cm_alert_comment(1, 'anna', 'seen')"),
    ]

    def test_each_names_the_table_and_the_remedy(self):
        for name, sql in self.CALLS:
            with self.subTest(name):
                message = self.assertSqlError(sql, (), name + ":", "no such table: ", "railcm_migrate()")
                self.assertIsNone(classify_sql_error(name, message), message)

    def test_with_the_schema_the_hint_is_gone(self):
        conn = connect()
        conn.execute("SELECT railcm_migrate()").fetchall()
        for name, sql in self.CALLS:
            with self.subTest(name):
                try:
                    conn.execute(sql).fetchall()
                except sqlite3.OperationalError as e:
                    self.assertNotIn("no such table", str(e))
        conn.close()


class InsideAWritingStatement(unittest.TestCase):
    """Functions that write, called from a statement that writes (INSERT ... SELECT f()): a clear
    refusal and nothing written, not SQLite's "cannot open savepoint - SQL statements in
    progress" (or, for the procedures, a commit from inside the caller's statement)."""

    def test_each_refuses_and_writes_nothing(self):
        import tempfile
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            f.write("".join("%.6f,%.6f\n" % (y, 0.0) for y in np.linspace(-0.07, 0.065, 50)))
            wheel_csv = f.name
        conn = connect()
        conn.isolation_level = None
        conn.execute("SELECT railcm_migrate()").fetchall()
        conn.execute("CREATE TABLE sink (x)")
        calls = [
            ("geo_load_wheel_set", "geo_load_wheel_set()"),
            ("geo_import_wheel_csv", "geo_import_wheel_csv('W', '%s')" % wheel_csv),
            ("geo_import_scan", "geo_import_scan('X', 0, '/nonexistent.ply')"),
            ("geo_store_nominal_crossing", "geo_store_nominal_crossing('N')"),
            ("cm_refresh", "cm_refresh()"),
            ("cm_retention", "cm_retention('{\"keep_days\": 0}')"),
            ("cm_alert_ack", "cm_alert_ack(1, 'anna', 'seen')"),
            ("cm_alert_comment", "cm_alert_comment(1, 'anna', 'seen')"),
            ("railcm_migrate", "railcm_migrate()"),
            ("mbs_reference", "mbs_reference('X')"),
            ("mbs_figure16", "mbs_figure16()"),
            ("mbs_calibrate", "mbs_calibrate('X')"),
            ("mbs_process_requests", "mbs_process_requests()"),
        ]
        for name, call in calls:
            with self.subTest(name):
                with self.assertRaises(sqlite3.OperationalError) as e:
                    conn.execute("INSERT INTO sink SELECT " + call).fetchall()
                self.assertIn(name + ": refuses to run inside a statement that writes: call it as SELECT " + name,
                              str(e.exception))
                self.assertFalse(conn.in_transaction)
        for table in ("sink", "wheel_profiles", "wheel_profile_points", "crossing_scans", "crossing_profiles"):
            self.assertEqual(conn.execute("SELECT count(*) FROM " + table).fetchone()[0], 0, table)
        conn.close()
        os.unlink(wheel_csv)


class Fuzz(unittest.TestCase):

    def test_garbage_never_crashes(self):
        n_inputs = int(os.environ.get("RAILCM_FUZZ_INPUTS", "300"))
        _, _, last = run_fuzz_child(self, "import test_bad_input as t; t.fuzz_main(%d, %d)" % (20240601, n_inputs))
        print("\n  fuzz: %d inputs x %d functions: %s" % (n_inputs, len(FUNCTIONS), last))


if __name__ == "__main__":
    unittest.main()
