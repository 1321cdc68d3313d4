"""Codecs and basics against numpy: ts_from_json / ts_to_json, ts_from_csv, ts_from_int16,
ts_each, ts_slice, ts_len, ts_rms, ts_max_abs; round trips, header lines, 1-based columns,
CRLF, blank lines, unaligned blobs, empty signals."""
import json
import sqlite3
import unittest

import numpy as np

from railcm_test_util import SqlTestCase, f32, unf32

F32 = np.finfo(np.float32)


def random_signal(rng, n):
    """float32 values over many magnitudes, with exact zeros and both signs."""
    x = rng.standard_normal(n) * 10.0 ** rng.uniform(-6, 6, n)
    x[rng.random(n) < 0.05] = 0.0
    return x.astype("<f4")


class Json(SqlTestCase):

    def test_round_trip_is_exact(self):
        """ts_to_json writes enough digits that ts_from_json gives back the same float32 bits."""
        rng = np.random.default_rng(1)
        for n in (1, 2, 17, 1000):
            x = random_signal(rng, n)
            self.assertEqual(self.one("SELECT ts_from_json(ts_to_json(?))", f32(x)), f32(x), "n = %d" % n)

    def test_to_json_parses_as_the_samples(self):
        rng = np.random.default_rng(2)
        x = random_signal(rng, 300)
        text = self.one("SELECT ts_to_json(?)", f32(x))
        values = json.loads(text)
        self.assertIsInstance(values, list)
        np.testing.assert_array_equal(np.asarray(values, dtype=np.float64).astype("<f4"), x)

    def test_from_json_rounds_doubles_to_float32(self):
        rng = np.random.default_rng(3)
        values = list(rng.standard_normal(200) * 1e3)
        blob = self.one("SELECT ts_from_json(?)", json.dumps(values))
        np.testing.assert_array_equal(unf32(blob), np.asarray(values).astype("<f4").astype(np.float64))

    def test_whitespace_and_layout(self):
        blob = self.one("SELECT ts_from_json(?)", " \n[ 1 ,\t2.5e0,\r\n-3E-1 ,0 ]\n ")
        np.testing.assert_array_equal(unf32(blob), np.float32([1, 2.5, -0.3, 0]).astype(np.float64))

    def test_empty(self):
        self.assertEqual(self.one("SELECT ts_from_json('[]')"), b"")
        self.assertEqual(self.one("SELECT ts_from_json('[ ]')"), b"")
        self.assertEqual(self.one("SELECT ts_to_json(x'')"), "[]")
        self.assertEqual(self.one("SELECT typeof(ts_from_json('[]'))"), "blob")

    def test_extreme_float32_values_round_trip(self):
        """±FLT_MAX, the smallest normal and subnormal, -0: ts_to_json's text reads back."""
        x = np.array([F32.max, -F32.max, F32.tiny, -F32.tiny, F32.smallest_subnormal, -0.0, 1 / 3,
                      np.nextafter(np.float32(1), np.float32(2))], dtype="<f4")
        text = self.one("SELECT ts_to_json(?)", f32(x))
        np.testing.assert_array_equal(np.asarray(json.loads(text), dtype=np.float64).astype("<f4"), x)
        try:
            back = self.one("SELECT ts_from_json(?)", text)
        except sqlite3.OperationalError as e:
            self.fail("ts_from_json(ts_to_json(x)) fails for x = %s: ts_to_json gave %s, ts_from_json says: %s"
                      % (x, text, e))
        self.assertEqual(back, f32(x), "ts_from_json(ts_to_json(x)) for x = %s (text %s)" % (x, text))


class Csv(SqlTestCase):

    def column(self, text, *column):
        sql = "SELECT ts_from_csv(?%s)" % (", ?" if column else "")
        return unf32(self.one(sql, text, *column))

    def test_against_numpy(self):
        """Random tables written with numpy; every column from 1, and the default (last)."""
        rng = np.random.default_rng(4)
        for n_rows, n_cols, sep in ((1, 1, ","), (50, 3, ","), (200, 4, ";"), (20, 2, "\t")):
            table = random_signal(rng, n_rows * n_cols).astype(np.float64).reshape(n_rows, n_cols)
            lines = [sep.join(repr(float(v)) for v in row) for row in table]
            text = "\n".join(lines) + "\n"
            for c in range(1, n_cols + 1):
                np.testing.assert_array_equal(self.column(text, c), table[:, c - 1].astype("<f4"),
                                              "column %d of %dx%d sep %r" % (c, n_rows, n_cols, sep))
            np.testing.assert_array_equal(self.column(text), table[:, -1].astype("<f4"))

    def test_header_line(self):
        text = "time,acceleration\n0,1.5\n0.0005,-2\n0.001,3\n"
        np.testing.assert_array_equal(self.column(text), [1.5, -2, 3])
        np.testing.assert_array_equal(self.column(text, 1), np.float32([0, 0.0005, 0.001]))
        np.testing.assert_array_equal(self.column(text, 2), [1.5, -2, 3])
        # The header may be non-numeric in the chosen column only.
        np.testing.assert_array_equal(self.column("t,a\n1,2\n", 1), [1])
        np.testing.assert_array_equal(self.column("a\n", 1), [])

    def test_crlf_and_blank_lines(self):
        text = "\r\n\r\nt,a\r\n0,1\r\n\r\n   \r\n1,2\r\n2,3\r\n\r\n"
        np.testing.assert_array_equal(self.column(text), [1, 2, 3])
        np.testing.assert_array_equal(self.column(text, 1), [0, 1, 2])
        np.testing.assert_array_equal(self.column("1\n2\n3"), [1, 2, 3])  # no final newline

    def test_fields_with_spaces_and_signs(self):
        np.testing.assert_array_equal(self.column(" 1 , +2.5 \n-3 ,  4e1\n", 2), [2.5, 40])
        np.testing.assert_array_equal(self.column(" 1 , +2.5 \n-3 ,  4e1\n", 1), [1, -3])

    def test_column_as_whole_real(self):
        np.testing.assert_array_equal(self.column("1,2\n3,4\n", 2.0), [2, 4])

    def test_empty_text(self):
        self.assertEqual(self.one("SELECT ts_from_csv('')"), b"")
        self.assertEqual(self.one("SELECT ts_from_csv(?)", "\n\r\n\n"), b"")
        self.assertEqual(self.one("SELECT ts_from_csv('time,acceleration')"), b"")

    def test_json_and_csv_agree(self):
        rng = np.random.default_rng(5)
        x = random_signal(rng, 100)
        csv_text = "a\n" + "\n".join(repr(float(v)) for v in x)
        self.assertEqual(self.one("SELECT ts_from_csv(?) = ts_from_json(ts_to_json(?))", csv_text, f32(x)), 1)


class Int16(SqlTestCase):

    def test_against_numpy(self):
        rng = np.random.default_rng(6)
        for n, scale in ((1, 1.0), (100, 9.80665 * 100 / 32768), (5000, -0.001), (7, 3)):
            raw = rng.integers(-32768, 32768, n).astype("<i2")
            raw[0] = -32768
            blob = self.one("SELECT ts_from_int16(?, ?)", raw.tobytes(), scale)
            expected = (raw.astype(np.float64) * scale).astype("<f4")
            np.testing.assert_array_equal(unf32(blob), expected, "n = %d, scale = %g" % (n, scale))

    def test_little_endian(self):
        blob = self.one("SELECT ts_from_int16(x'0100ff7f0080ffff', 0.5)")
        np.testing.assert_array_equal(unf32(blob), [0.5, 32767 * 0.5, -32768 * 0.5, -0.5])

    def test_empty(self):
        self.assertEqual(self.one("SELECT ts_from_int16(x'', 2)"), b"")


class Each(SqlTestCase):

    def test_rows(self):
        rng = np.random.default_rng(7)
        x = random_signal(rng, 1234)
        rows = self.conn.execute("SELECT i, t, value FROM ts_each(?, 2000)", (f32(x),)).fetchall()
        self.assertEqual([r[0] for r in rows], list(range(len(x))))
        np.testing.assert_allclose([r[1] for r in rows], np.arange(len(x)) / 2000.0, rtol=1e-15, atol=0)
        np.testing.assert_array_equal([r[2] for r in rows], x.astype(np.float64))

    def test_without_fs_t_is_null(self):
        rows = self.conn.execute("SELECT i, t, value FROM ts_each(ts_from_json('[4, 5]'))").fetchall()
        self.assertEqual(rows, [(0, None, 4.0), (1, None, 5.0)])

    def test_named_arguments_and_aggregates(self):
        rng = np.random.default_rng(8)
        x = random_signal(rng, 500)
        total = self.one("SELECT sum(value) FROM ts_each WHERE signal = ? AND fs = 100", f32(x))
        self.assertAlmostEqual(total, float(np.sum(x.astype(np.float64))), delta=1e-9 * np.abs(x).sum())
        self.assertEqual(self.one("SELECT max(t) FROM ts_each(?, 100)", f32(x)), 499 / 100)

    def test_lateral_join_over_a_table(self):
        self.conn.execute("CREATE TEMP TABLE sig(id INTEGER PRIMARY KEY, x BLOB)")
        rng = np.random.default_rng(9)
        signals = {k: random_signal(rng, k * 10) for k in range(0, 6)}
        self.conn.executemany("INSERT INTO sig VALUES (?, ?)", [(k, f32(v)) for k, v in signals.items()])
        rows = self.conn.execute("SELECT id, count(e.i), sum(e.value * e.value) FROM sig LEFT JOIN ts_each(sig.x) AS e"
                                 " GROUP BY id ORDER BY id").fetchall()
        self.conn.execute("DROP TABLE sig")
        for k, count, energy in rows:
            self.assertEqual(count, len(signals[k]))
            if len(signals[k]):
                self.assertAlmostEqual(energy, float(np.sum(signals[k].astype(np.float64) ** 2)),
                                       delta=1e-12 * float(np.sum(signals[k].astype(np.float64) ** 2)))

    def test_empty(self):
        self.assertEqual(self.conn.execute("SELECT * FROM ts_each(x'', 10)").fetchall(), [])


class Slice(SqlTestCase):

    def expected(self, x, fs, t0, t1):
        i = np.arange(len(x))
        return x[(t0 <= i / fs) & (i / fs < t1)]

    def test_against_numpy(self):
        rng = np.random.default_rng(10)
        for _ in range(300):
            n = int(rng.integers(0, 300))
            fs = float(rng.choice([1.0, 2000.0, 44100.0, 0.37, 10.0]))
            x = random_signal(rng, n)
            duration = n / fs
            t0 = float(rng.uniform(-0.2, 1.2) * duration) if n else float(rng.uniform(-1, 1))
            t1 = t0 + float(rng.uniform(0.001, 1.0) * max(duration, 1 / fs))
            actual = unf32(self.one("SELECT ts_slice(?, ?, ?, ?)", f32(x), fs, t0, t1))
            np.testing.assert_array_equal(actual, self.expected(x, fs, t0, t1).astype(np.float64),
                                          "n=%d fs=%g [%r, %r)" % (n, fs, t0, t1))

    def test_sample_times_on_the_edges(self):
        """t0 and t1 equal to sample times: t0 is in, t1 is out."""
        x = np.arange(20, dtype="<f4")
        for fs in (10.0, 2000.0, 3.0):
            for a, b in ((0, 20), (3, 7), (0, 1), (19, 20), (5, 6)):
                t0, t1 = a / fs, b / fs
                actual = unf32(self.one("SELECT ts_slice(?, ?, ?, ?)", f32(x), fs, t0, t1))
                np.testing.assert_array_equal(actual, x[a:b], "fs=%g [%d/fs, %d/fs)" % (fs, a, b))

    def test_clipped_to_the_signal(self):
        x = np.arange(10, dtype="<f4")
        self.assertEqual(unf32(self.one("SELECT ts_slice(?, 10, -5, 50)", f32(x))).tolist(), x.tolist())
        self.assertEqual(self.one("SELECT ts_slice(?, 10, 5, 50)", f32(x)), b"")
        self.assertEqual(self.one("SELECT ts_slice(?, 10, -5, -1)", f32(x)), b"")
        self.assertEqual(self.one("SELECT ts_slice(x'', 10, 0, 1)"), b"")


class Basics(SqlTestCase):

    def test_against_numpy(self):
        rng = np.random.default_rng(11)
        for n in (1, 2, 3, 100, 10001):
            x = random_signal(rng, n)
            d = x.astype(np.float64)
            b = f32(x)
            self.assertEqual(self.one("SELECT ts_len(?)", b), n)
            rms = self.one("SELECT ts_rms(?)", b)
            self.assertAlmostEqual(rms, float(np.sqrt(np.mean(d ** 2))), delta=1e-13 * np.sqrt(np.mean(d ** 2)))
            self.assertEqual(self.one("SELECT ts_max_abs(?)", b), float(np.max(np.abs(d))))

    def test_rms_of_extremes_does_not_overflow(self):
        """FLT_MAX squared overflows float32, not the double arithmetic."""
        b = f32([F32.max, -F32.max])
        self.assertEqual(self.one("SELECT ts_rms(?)", b), float(F32.max))
        self.assertEqual(self.one("SELECT ts_max_abs(?)", b), float(F32.max))

    def test_empty(self):
        self.assertEqual(self.one("SELECT ts_len(x'')"), 0)
        self.assertEqual(self.one("SELECT ts_len(ts_from_json('[]'))"), 0)


class Unaligned(SqlTestCase):
    """Blobs whose bytes start at any address: substr() of a longer blob and columns stored
    after odd-length values (read straight from the page). Every function decodes them as the
    aligned copy."""

    def test_substr_and_table_columns(self):
        rng = np.random.default_rng(12)
        x = random_signal(rng, 999)
        b = f32(x)
        reference = [self.one("SELECT ts_rms(?)", b), self.one("SELECT ts_max_abs(?)", b),
                     self.one("SELECT ts_to_json(?)", b), self.one("SELECT ts_lowpass(?, 2000, 100)", b),
                     self.one("SELECT ts_slice(?, 2000, 0.1, 0.3)", b)]
        queries = ("SELECT ts_rms(%s)", "SELECT ts_max_abs(%s)", "SELECT ts_to_json(%s)",
                   "SELECT ts_lowpass(%s, 2000, 100)", "SELECT ts_slice(%s, 2000, 0.1, 0.3)")
        for offset in range(1, 8):
            prefixed = bytes(range(offset)) + b + b"\x01\x02\x03"
            expr = "substr(?, %d, %d)" % (offset + 1, len(b))
            for sql, want in zip(queries, reference):
                self.assertEqual(self.one(sql % expr, prefixed), want, "%s, offset %d" % (sql, offset))
            self.assertEqual(self.one("SELECT ts_len(%s)" % expr, prefixed), len(x))
        self.conn.execute("CREATE TEMP TABLE u(pad TEXT, x BLOB)")
        self.conn.executemany("INSERT INTO u VALUES (?, ?)", [("p" * k, b) for k in range(8)])
        for sql, want in zip(queries, reference):
            got = [r[0] for r in self.conn.execute(sql % "x" + " FROM u").fetchall()]
            self.assertEqual(got, [want] * 8, sql)
        got = [r[0] for r in self.conn.execute("SELECT count(*) FROM u, ts_each(u.x) GROUP BY u.rowid")]
        self.assertEqual(got, [len(x)] * 8)
        self.conn.execute("DROP TABLE u")


class CodedRecordings(SqlTestCase):
    """ts_encode: a logger's samples (whole multiples of its converter's step) in the lossless coded
    form, which every function reads as it reads float32; a tampered one is an error naming the
    function and the argument."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        rng = np.random.default_rng(5)
        t = np.arange(16000) / 2000.0
        step = 2 * 50 * 9.80665 / 2 ** 16  # a 16-bit logger over +-50 g
        x = 3 * np.sin(2 * np.pi * 7 * t) + rng.normal(0, 0.05, t.size)
        cls.samples = (np.round(x / step) * step).astype(np.float32)
        cls.raw = f32(cls.samples)

    def test_round_trip_is_exact_and_smaller(self):
        coded = self.one("SELECT ts_encode(?)", self.raw)
        self.assertLess(len(coded) * 2, len(self.raw))  # at least 2x smaller than float32
        self.assertEqual(self.one("SELECT ts_to_json(?) = ts_to_json(?)", coded, self.raw), 1)
        self.assertEqual(self.one("SELECT ts_len(?)", coded), 16000)
        self.assertEqual(self.one("SELECT ts_slice(?, 2000, 0, 8)", coded), self.raw)  # every bit

    def test_every_function_reads_it_as_float32(self):
        coded = self.one("SELECT ts_encode(?)", self.raw)
        for sql in ("SELECT ts_rms(?)", "SELECT ts_max_abs(?)", "SELECT ts_to_json(ts_lowpass(?, 2000, 20))",
                    "SELECT cm_metrics(?, 2000)"):
            self.assertEqual(self.one(sql, coded), self.one(sql, self.raw), sql)

    def test_samples_on_no_grid_come_back_exactly(self):
        rng = np.random.default_rng(9)
        raw = f32(rng.normal(0, 1e3, 4000).astype(np.float32))
        coded = self.one("SELECT ts_encode(?)", raw)
        self.assertLessEqual(len(coded), len(raw))
        self.assertEqual(self.one("SELECT ts_encode(?) = ?", raw, coded), 1)
        self.assertEqual(self.one("SELECT ts_slice(?, 1, 0, 4000)", coded), raw)

    def test_tampered_or_oversized_is_an_error_naming_the_argument(self):
        coded = bytearray(self.one("SELECT ts_encode(?)", self.raw))
        cut = bytes(coded[: len(coded) // 2])
        self.assertSqlError("SELECT ts_rms(?)", (cut,), "ts_rms", "signal", "corrupt at sample")
        huge = bytearray(coded)
        huge[5:9] = (1 << 30).to_bytes(4, "little")
        with self.assertRaises(sqlite3.Error) as failed:
            self.conn.execute("SELECT ts_rms(?)", (bytes(huge),)).fetchall()
        self.assertIn("1073741824", str(failed.exception))
        self.assertEqual(failed.exception.sqlite_errorcode, sqlite3.SQLITE_TOOBIG)
        self.assertIsNone(self.one("SELECT ts_encode(NULL)"))


if __name__ == "__main__":
    unittest.main()
