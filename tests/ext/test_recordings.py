"""Recording files (the issue's "Readers that never misread"): a corpus in tests/ext/recordings,
written by hand (index.csv says what each file must give; NAME.expect holds its samples as
decimal text) and by generate.py (random files of every accepted text layout and every binary
type and byte order, some corrupted on purpose). Every accepted file gives exactly the samples
it holds, through ts_from_csv and through scripts/railcm-ingest: for text the float32 nearest to
each decimal text, from an exact rational oracle (numpy's np.float32(text) rounds through a
double, which is wrong near a float32 halfway point); for binary bit for bit. Every other file
is refused with an error naming the file and the line (for binary: the sample or the length)."""
import csv
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import unittest
from decimal import Decimal, getcontext
from fractions import Fraction

import numpy as np

from railcm_test_util import EXT, SOURCE_DIR, SqlTestCase, unf32

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "recordings")
INGEST = os.path.join(SOURCE_DIR, "scripts", "railcm-ingest")
G = 9.80665
sys.path.insert(0, CORPUS)
import generate  # noqa: E402  (tests/ext/recordings/generate.py)


def nearest_float32(text):
    """The float32 nearest to the decimal text, ties to even, by exact rational arithmetic; a
    zero keeps the text's sign."""
    q = Fraction(text.strip().replace(",", "."))
    guess = np.float32(float(q))  # within one float32 step of the answer
    best = None
    with np.errstate(over="ignore"):  # the step past FLT_MAX is inf, skipped below
        candidates = (np.nextafter(guess, np.float32(-np.inf)), guess, np.nextafter(guess, np.float32(np.inf)))
    for candidate in candidates:
        if not np.isfinite(candidate):
            continue
        key = (abs(Fraction(float(candidate)) - q), int(np.array(candidate).view(np.uint32)) & 1)
        if best is None or key < best[0]:
            best = (key, candidate)
    value = best[1]
    if value == 0:
        return np.float32(-0.0) if text.strip().startswith("-") else np.float32(0.0)
    return value


def expected_samples(texts, gravity):
    if gravity:  # the reader reads the double nearest the text, then converts: as numpy here
        return np.array([float(t.replace(",", ".")) * G for t in texts]).astype(np.float32)
    return np.array([nearest_float32(t) for t in texts], dtype=np.float32)


def names_line(message, line):
    return re.search(r"\bline %d\b|\blines \d+ to %d\b" % (line, line), message) is not None


def hand_cases():
    with open(os.path.join(CORPUS, "index.csv"), newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    cases = []
    for r in rows:
        case = {"file": r["file"], "kind": "text", "options": json.loads(r["options"]),
                "fs": float(r["fs"]) if r["fs"] else None, "error": None, "line": None}
        if r["expect"] == "ok":
            with open(os.path.join(CORPUS, r["file"] + ".expect"), encoding="utf-8") as f:
                case["values"] = f.read().split()
            case["gravity"] = r["in_g"] == "yes"
        else:
            case["error"], case["line"] = r["expect"], int(r["line"])
        cases.append(case)
    return cases


def read_text(path):
    with open(path, encoding="utf-8", newline="") as f:
        return f.read()


def make_db(folder):
    db = os.path.join(folder, "db.sqlite")
    subprocess.run(["sqlite3", "-bail", db, ".load " + EXT[:-3], ".read " + os.path.join(SOURCE_DIR, "sql", "schema.sql"),
                    "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4)"], check=True,
                   capture_output=True)
    return db


def ingest(db, manifest):
    done = subprocess.run([INGEST, db, manifest], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, RAILCM_EXT=EXT))
    conn = sqlite3.connect(db)
    try:
        conn.enable_load_extension(True)
        conn.load_extension(EXT)  # the stored recordings, coded by ingest, as float32
        stored = {t: blob for t, blob in conn.execute("SELECT t_start, ts_slice(accel, 1, 0, 1e9) FROM passages")}
    finally:
        conn.close()
    return done, stored


class Corpus(SqlTestCase):

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.tmp = tempfile.mkdtemp(prefix="railcm-recordings-")
        cls.generated = os.path.join(cls.tmp, "generated")
        os.mkdir(cls.generated)
        cls.cases = generate.generate(cls.generated, seed=20260306)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)
        super().tearDownClass()

    def check_text(self, folder, cases):
        """ts_from_csv on every text case: the samples, or an error naming the line."""
        accepted = refused = 0
        for case in cases:
            if case["kind"] != "text":
                continue
            text = read_text(os.path.join(folder, case["file"]))
            options = json.dumps(case["options"])
            with self.subTest(file=case["file"], options=options):
                if case["error"] is None:
                    try:
                        got = unf32(self.one("SELECT ts_from_csv(?, ?)", text, options)).astype(np.float32)
                    except sqlite3.Error as e:
                        self.fail("%s refused: %s" % (case["file"], e))
                    want = expected_samples(case["values"], case["gravity"])
                    self.assertEqual(got.tobytes(), want.tobytes(), "%s: %s != %s" % (case["file"], got, want))
                    if case["fs"]:
                        rate = self.one("SELECT ts_csv_rate(?, ?)", text, options)
                        self.assertAlmostEqual(rate / case["fs"], 1.0, delta=1e-3, msg=case["file"])
                    accepted += 1
                else:
                    with self.assertRaises(sqlite3.OperationalError) as raised:
                        self.one("SELECT ts_from_csv(?, ?)", text, options)
                    message = str(raised.exception)
                    self.assertIn(case["error"], message, case["file"])
                    self.assertTrue(names_line(message, case["line"]), "%s: %s" % (case["file"], message))
                    refused += 1
        return accepted, refused

    def check_ingest(self, folder, cases):
        """railcm-ingest on every case: the stored samples, or a refusal naming file and line."""
        rows = [generate.manifest_row(c, generate.T0 + 600 * i) for i, c in enumerate(cases)]
        manifest = os.path.join(folder, "manifest.csv")
        generate.write_manifest(manifest, rows)
        done, stored = ingest(make_db(folder), manifest)
        self.assertNotIn("Traceback", done.stderr)
        errors = {}
        for line in done.stderr.splitlines():
            m = re.match(r"railcm-ingest: (.*) \(manifest line (\d+)\): (.*)$", line)
            if m:
                errors[int(m.group(2))] = (m.group(1), m.group(3))
        accepted = refused = 0
        for i, case in enumerate(cases):
            manifest_line = i + 2
            with self.subTest(file=case["file"], manifest_line=manifest_line):
                t_start = generate.T0 + 600 * i
                if case["error"] is None:
                    self.assertNotIn(manifest_line, errors, case["file"])
                    if case["kind"] == "text":
                        want = expected_samples(case["values"], case["gravity"]).astype("<f4").tobytes()
                    else:
                        want = bytes.fromhex(case["expected_hex"])
                    self.assertEqual(stored.get(t_start), want, case["file"])
                    accepted += 1
                else:
                    self.assertIn(manifest_line, errors, "%s should be refused: %s" % (case["file"], done.stderr))
                    name, reason = errors[manifest_line]
                    self.assertEqual(name, case["file"])
                    self.assertIn(case["error"], reason, case["file"])
                    if case["kind"] == "text":
                        self.assertTrue(names_line(reason, case["line"]), "%s: %s" % (case["file"], reason))
                    self.assertNotIn(t_start, stored)
                    refused += 1
        self.assertIn("%d rows: %d imported, 0 already present, %d refused" % (len(cases), accepted, refused),
                      done.stderr)
        self.assertEqual(done.returncode, 1 if refused else 0, done.stderr)
        return accepted, refused

    def test_hand_written_files(self):
        cases = hand_cases()
        accepted, refused = self.check_text(CORPUS, cases)
        self.assertGreaterEqual(accepted, 15)
        self.assertGreaterEqual(refused, 10)
        folder = os.path.join(self.tmp, "hand")
        os.mkdir(folder)
        for name in {c["file"] for c in cases}:
            shutil.copy(os.path.join(CORPUS, name), folder)
        ingested = self.check_ingest(folder, cases)
        print("hand-written: %d accepted, %d refused by ts_from_csv; by railcm-ingest %d and %d"
              % (accepted, refused, *ingested))

    def test_decimal_comma_in_semicolon_and_tab_layouts(self):
        """The issue's must-show by name: both layouts read right without options, checked here
        against the file's own text split by hand (test_hand_written_files ingests them too)."""
        for name, sep in (("semicolon_decimal_comma.csv", ";"), ("tab_decimal_comma.txt", "\t")):
            text = read_text(os.path.join(CORPUS, name))
            fields = [line.split(sep)[1] for line in text.splitlines()[1:] if line]
            self.assertTrue(all("." not in f for f in fields) and sum("," in f for f in fields) >= 3, name)
            got = unf32(self.one("SELECT ts_from_csv(?)", text))
            np.testing.assert_array_equal(got, np.float32([float(f.replace(",", ".")) for f in fields]), name)

    def test_generated_files(self):
        accepted, refused = self.check_text(self.generated, self.cases)
        self.assertGreater(accepted, 50)
        self.assertGreater(refused, 10)
        ingested = self.check_ingest(self.generated, self.cases)
        binary = [c for c in self.cases if c["kind"] == "binary"]
        self.assertEqual({c["format"] for c in binary},
                         {"i16", "i32", "f32", "f64", "i16be", "i32be", "f32be", "f64be"})
        layouts = {(c["layout"]["delimiter"], c["layout"]["decimal"], c["layout"]["header"])
                   for c in self.cases if c["kind"] == "text" and c["error"] is None}
        self.assertEqual(layouts, set(generate.LAYOUTS), "every delimiter, decimal and header combination, accepted")
        print("generated: %d text files (%d accepted, %d refused by ts_from_csv); %d binary; railcm-ingest: "
              "%d imported, %d refused" % (accepted + refused, accepted, refused, len(binary), *ingested))

    def test_float32_nearest_to_decimal_text(self):
        rng = np.random.default_rng(7)
        # Short decimal texts (up to 9 significant digits): numpy agrees with the exact oracle.
        short = [generate.decimal_text(rng) for _ in range(20000)]
        got = unf32(self.one("SELECT ts_from_csv(?)", "a\n" + "\n".join(short))).astype(np.float32)
        want = np.array([nearest_float32(t) for t in short], dtype=np.float32)
        self.assertEqual(got.tobytes(), want.tobytes())
        self.assertEqual(got.tobytes(), np.array([np.float32(t) for t in short]).tobytes())
        # Texts a hair above or below float32 halfway points: a double rounds them onto the
        # halfway point, and then ties-to-even picks the wrong neighbour half of the time.
        hard = []
        getcontext().prec = 400  # enough for the exact decimal expansion of any float32 halfway point
        for bits in rng.integers(0x00800000, 0x7F000000, 3000, dtype=np.int64).astype(np.uint32):
            a = np.array(bits, dtype=np.uint32).view(np.float32)
            b = np.nextafter(a, np.float32(np.inf))
            half = (Decimal(float(a)) + Decimal(float(b))) / 2  # exact: both are dyadic
            nudge = half * Decimal(10) ** -100 * int(rng.choice([-1, 0, 1]))
            hard.append(format(half + nudge, "e"))
        got = unf32(self.one("SELECT ts_from_csv(?)", "a\n" + "\n".join(hard))).astype(np.float32)
        want = np.array([nearest_float32(t) for t in hard], dtype=np.float32)
        self.assertEqual(got.tobytes(), want.tobytes())
        through_double = np.array([np.float32(float(t)) for t in hard], dtype=np.float32)
        differ = int(np.sum(through_double.view(np.uint32) != want.view(np.uint32)))
        self.assertGreater(differ, 100, "the hard cases should defeat double-then-float rounding")
        print("nearest float32: %d short texts agree with numpy; %d near-halfway texts exact, %d of them "
              "misread through a double" % (len(short), len(hard), differ))


if __name__ == "__main__":
    unittest.main()
