"""Garbage in the passages table through cm_refresh() (issue 3; the brief's "no crash, whatever
the bytes"): recordings of random bytes, float32 garbage, pieces of real passages scaled by up to
10^±30, TEXT where a BLOB belongs; sampling rates from 1e-300 to 1e30 Hz and TEXT; start times in ms,
µs, 1e308, negative or TEXT; known speeds and windows that are absurd. The database is written
without the schema's limit triggers (a database railcm opens is untrusted). The refresh runs in
the sqlite3 shell (under the sanitizers when scripts/test loads the sanitized extension) and
must finish, give every passage exactly one metrics row (a failed one flagged 128 with its
error, never a missing row), count them in its summary, and find nothing to do when run
again."""
import json
import os
import sqlite3
import subprocess
import tempfile
import unittest

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, f32, synth_passages


def refresh(db):
    done = subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], "SELECT cm_refresh()"],
                          capture_output=True, text=True, timeout=900)
    return done.returncode, done.stdout, done.stderr


class RefreshFuzz(unittest.TestCase):

    def test_garbage_passages_each_get_their_row(self):
        rng = np.random.default_rng(20261220)
        real = [r["accel"] for r in synth_passages(2, 5)]
        tmp = tempfile.mkdtemp(prefix="railcm-refresh-fuzz-")
        db = os.path.join(tmp, "fuzz.db")
        subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3],
                        ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                        ".read " + os.path.join(SOURCE_DIR, "sql", "alert_rules.sql"),
                        "INSERT INTO crossings (crossing_id, design, direction, sensor_range_g, fs, sensor_offset, "
                        "line_speed) VALUES ('F', 'UIC60', 'facing', 100, 2000, 0.3, 44.4)"],
                       check=True, capture_output=True, timeout=120)

        def accel():
            kind = rng.integers(0, 7)
            if kind == 0:
                return rng.bytes(int(rng.integers(0, 9000)))
            if kind == 1:  # finite float32 bit patterns of any magnitude
                bits = rng.integers(0, 2 ** 32, int(rng.integers(0, 20000)), dtype=np.uint64).astype(np.uint32)
                bits[(bits & 0x7F800000) == 0x7F800000] &= 0xBFFFFFFF
                return bits.astype("<u4").tobytes()
            if kind == 2:  # a real passage, cut and scaled
                x = np.frombuffer(real[int(rng.integers(0, len(real)))], "<f4").astype(np.float64)
                i0 = int(rng.integers(0, len(x)))
                return f32(x[i0:] * 10.0 ** rng.uniform(-30, 30))
            if kind == 3:  # a real passage, clipped hard or with a few huge samples
                x = np.frombuffer(real[int(rng.integers(0, len(real)))], "<f4").astype(np.float64)
                x[rng.integers(0, len(x), 5)] = rng.choice([3.4e38, -3.4e38, 0.0])
                return f32(np.clip(x, -rng.uniform(1, 1000), rng.uniform(1, 1000)))
            if kind == 4:
                return f32(np.full(int(rng.integers(0, 20000)), rng.choice([0.0, 9.81, -3.4e38])))
            if kind == 5 and rng.random() < 0.3:  # a real passage with NaN, ±inf or subnormal samples
                x = np.frombuffer(real[int(rng.integers(0, len(real)))], "<f4").copy()
                x[rng.integers(0, len(x), 3)] = rng.choice([np.nan, np.inf, -np.inf, 1e-45, -1e-40])
                return x.tobytes()
            if kind == 5:
                return "".join(chr(int(c)) for c in rng.integers(32, 0x3000, int(rng.integers(0, 300))))
            return real[int(rng.integers(0, len(real)))]

        def number(valid):
            r = rng.random()
            if r < 0.5:
                return valid
            if r < 0.8:
                return float(rng.choice([1e-300, 1e-30, 0.5, 1.0, 100.0, 1e5, 1e9, 1e30, 1e300]))
            if r < 0.9:
                return float(rng.uniform(-10, 10))
            return "x" + str(rng.integers(0, 9))

        used_infinities = set()

        def start_time(k):
            valid = 1767225600 + 600 * k
            r = rng.random()
            if r < 0.85:
                return valid
            # Bad values made unique per passage ((crossing, t_start) is unique).
            infinite = float("inf") if k % 2 else float("-inf")
            if r < 0.87 and infinite not in used_infinities:  # once each: (crossing, t_start) is unique
                used_infinities.add(infinite)
                return infinite
            return [valid * 1000, valid * 1000000, 1e308 / (k + 1), -valid, 1e10 + k, k, k + 0.5,
                    "x%d" % k][int(rng.integers(0, 8))]

        conn = sqlite3.connect(db)
        for (name,) in conn.execute("SELECT name FROM sqlite_schema WHERE name LIKE 'passage_limits%'").fetchall():
            conn.execute('DROP TRIGGER "%s"' % name)
        n = 400
        for k in range(n):
            fs = number(2000.0)
            if isinstance(fs, float) and fs <= 0:
                fs = -fs + 1e-3  # the schema's CHECK (fs > 0)
            known = [number(None) if rng.random() < 0.15 else None for _ in range(3)]
            conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel, known_speed, known_t0, known_t1) "
                         "VALUES ('F', ?, ?, ?, ?, ?, ?)", (start_time(k), fs, accel(), *known))
        # Coded recordings (ts_encode of real passages): whole, with bytes changed past the magic,
        # or cut short. A tampered one that does not decode is that passage's error.
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        coded_whole = 0
        for k in range(n, n + 60):
            coded = bytearray(conn.execute("SELECT ts_encode(?)", (real[k % len(real)],)).fetchone()[0])
            assert coded[:4] == b"\x43\x52\xc0\x7f", "a real passage is stored coded"
            if k % 3 == 0:
                coded_whole += 1
            elif k % 3 == 1:
                for at in rng.integers(4, len(coded), int(rng.integers(1, 9))):
                    coded[at] = int(rng.integers(0, 256))
            else:
                coded = coded[:int(rng.integers(4, len(coded)))]
            conn.execute("INSERT INTO passages (crossing_id, t_start, fs, accel) VALUES ('F', ?, 2000, ?)",
                         (1767225600 + 600 * k, bytes(coded)))
        n += 60
        conn.commit()
        conn.close()

        rc, out, err = refresh(db)
        self.assertEqual(rc, 0, "cm_refresh failed or crashed (exit %d): %s" % (rc, err[-3000:]))
        summary = json.loads(out)
        conn = sqlite3.connect(db)
        rows = conn.execute("SELECT count(*), count(DISTINCT passage_id) FROM passage_metrics").fetchone()
        missing = conn.execute("SELECT count(*) FROM passages WHERE passage_id NOT IN "
                               "(SELECT passage_id FROM passage_metrics)").fetchone()[0]
        errors = conn.execute("SELECT count(*) FROM passage_metrics WHERE error IS NOT NULL").fetchone()[0]
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics WHERE (error IS NOT NULL) "
                                      "<> (flags = 128)").fetchone()[0], 0)
        bad_times = conn.execute("SELECT count(*) FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
                                 "WHERE NOT (typeof(p.t_start) IN ('integer', 'real') AND p.t_start >= 631152000 "
                                 "AND p.t_start < 4102444800) AND m.error LIKE 't_start = %'").fetchone()[0]
        all_bad_times = conn.execute("SELECT count(*) FROM passages WHERE NOT (typeof(t_start) IN ('integer', 'real') "
                                     "AND t_start >= 631152000 AND t_start < 4102444800)").fetchone()[0]
        self.assertEqual(bad_times, all_bad_times)
        self.assertGreater(bad_times, 20)
        # The alert walk covers only the days of valid passages: none of the bad times moved it.
        until = conn.execute("SELECT evaluated_until FROM alert_state").fetchone()[0]
        self.assertLessEqual(until, 1767225600 + 600 * n)
        self.assertEqual(summary["errors"], errors, summary)
        measured = conn.execute("SELECT count(c_v) FROM passage_metrics").fetchone()[0]
        coded = conn.execute("SELECT count(*), count(m.error), sum(m.error LIKE '%coded recording%') "
                             "FROM passages AS p JOIN passage_metrics AS m USING (passage_id) "
                             "WHERE substr(p.accel, 1, 4) = x'4352C07F'").fetchone()
        # The whole ones (inserted k = passage_id - 1 with k % 3 == 0) decode: none fails.
        whole = conn.execute("SELECT count(*), count(m.c_v) FROM passages AS p JOIN passage_metrics AS m "
                             "USING (passage_id) WHERE p.passage_id > ? AND (p.passage_id - 1) % 3 = 0 "
                             "AND m.error IS NULL", (n - 60,)).fetchone()
        conn.close()
        self.assertEqual(rows, (n, n))
        self.assertEqual(missing, 0)
        self.assertEqual(summary["done"], n, summary)
        self.assertEqual(summary["measured"], measured, summary)
        # Both outcomes: garbage refused with a note, and real passages measured.
        self.assertGreater(errors, 20, summary)
        self.assertGreater(measured, 5, summary)
        # Coded: every one has its row; the cut and tampered ones that do not decode are flagged
        # by their recording (a cut that drops only padding, or an edit that keeps the stream
        # well-formed, decodes), and the whole ones are measured.
        self.assertEqual(coded[0], 60)
        self.assertGreaterEqual(coded[2], 20, coded)
        self.assertEqual(whole[0], coded_whole, whole)
        self.assertGreater(whole[1], coded_whole // 2, whole)
        rc, out, err = refresh(db)
        self.assertEqual(rc, 0, err[-3000:])
        self.assertEqual(json.loads(out)["done"], 0)
        print("\n  refresh fuzz: %d passages, %d failed (%d of them by their time), %d measured"
              % (n, errors, bad_times, measured))


if __name__ == "__main__":
    unittest.main()
