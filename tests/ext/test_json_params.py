"""The JSON that railcm reads, checked against an independent parser, Python's json module
(RFC 8259), on mutated texts: the parameters and options of the mbs_* and geo_* functions
(core/io/json_object.hpp) and ts_from_json's arrays (core/io/sample_text.hpp), both reading
numbers by core/io/json_number.hpp.

The texts are flat objects whose first key is one no function knows ("zz_sentinel"), so a
text our parser accepts fails at once on that key ("unknown simulator parameter") and a text it
refuses fails with "invalid JSON at character N"; nothing is simulated. For each text the two
must agree: our parser accepts exactly the flat objects (scalar values, no key twice, finite
numbers, strings that are Unicode: no lone surrogate) that Python's parser reads.

The other functions taking JSON (mbs_reference, mbs_calibrate, mbs_frf, mbs_simulate,
geo_import_scan's options) get the same texts with a crossing or scan that does not exist: each
call must return or raise an error that names the function, never an internal error or a crash.
ts_from_json must accept exactly the arrays of numbers that Python reads and whose values fit a
float32, and give each as numpy's float32 of Python's value, to the bit.
Runs in a child process, so that a crash is reported with the input that caused it."""
import json
import math
import sqlite3
import unittest

import numpy as np

from railcm_test_util import EXT, classify_sql_error, fuzz_report, run_fuzz_child

SENTINEL = '{"zz_sentinel": 0'
BASES = [
    ', "zz_speed": 44.4, "zz_name": "EV-60E", "zz_flag": true, "zz_none": null}',
    ', "zz_a": -1.5e-3, "zz_b": 1E+5, "zz_c": "x\\"y\\\\z\\/\\n\\t\\r\\b\\f", "zz_d": false}',
    '}',
    ',"zz_e":0,"zz_f":-0,"zz_g":0.25,"zz_h":12345678901234567890}',
    ' ,\n\t"zz_\u00e9": "\u20ac", "zz_i": 2.2250738585072014e-308 }\r\n',
    ', "zz_u": "\\u00e9\\u20AC\\ud83d\\ude00\\u0041\\u0000", "zz_\\u0076": 1}',
]
ALPHABET = list('{}[]:,"\\ \n\t0123456789-+.eEtrufalsnbx/cdDA') + ["\x01", "\x1f", "\x7f", "\u00e9", "\u20ac",
                                                                    "\\u", "\\ud83d", "\\ude00", "\\u0000", "\U0001f600"]
NUMBERS = ["007", "00", "0", "-0", "1.", ".5", "-.5", "1e", "1e+", "1E-5", "+1", "1e999", "-1e999", "1e-999",
           "-", "0x10", "1_000", "Infinity", "-Infinity", "NaN", "1.0e+308", "4.9e-324", "1e-400", "01.5",
           "123456789012345678901234567890", "1" + "0" * 400, "0." + "0" * 400 + "1", "2e-1", "-0.0e-0"]
ARRAYS = ["[1, -2.5, 3e-2, 0, -0, 1E+5, 4.9e-324, 3.4e38]", "[]", "[ 0.5 ]", "[\n-1e-5,\t2\r]",
          "[123456789, 0.1, 7e-46, -3.4028234663852886e38]"]
# Functions taking JSON that must fail (a crossing, wheel or scan that does not exist) or
# refuse the text; the calls are (sql, text position).
OTHERS = [
    ("mbs_reference", "SELECT mbs_reference('no such crossing', ?1)"),
    ("mbs_calibrate", "SELECT mbs_calibrate('no such crossing', ?1)"),
    ("mbs_frf", "SELECT count(*) FROM mbs_frf(?1, 1.0, 2.0, 3)"),
    ("mbs_simulate", "SELECT count(*) FROM mbs_simulate(?1)"),
    ("geo_import_scan", "SELECT geo_import_scan('no such crossing', 1767225600, x'00', ?1)"),
]


def python_accepts(text):
    """True when Python's json reads `text` as a flat object of finite numbers, strings, true,
    false and null with no key twice, every string Unicode (Python keeps a lone surrogate that
    \\u escapes write; no UTF-8 holds one, so railcm refuses it)."""
    def unicode(string):
        return not any(0xD800 <= ord(ch) <= 0xDFFF for ch in string)

    def pairs(members):
        keys = [k for k, _ in members]
        if len(set(keys)) != len(keys):
            raise ValueError("a key twice")
        return dict(members)

    def constant(name):
        raise ValueError(name)

    try:
        value = json.loads(text, object_pairs_hook=pairs, parse_constant=constant, parse_int=float)
    except (ValueError, RecursionError):
        return False
    if not isinstance(value, dict):
        return False
    if not all(unicode(k) for k in value) or not all(unicode(v) for v in value.values() if isinstance(v, str)):
        return False
    for v in value.values():
        if isinstance(v, (dict, list)):
            return False
        if isinstance(v, (bool, str)) or v is None:
            continue
        if not math.isfinite(v):
            return False
    return True


def python_reads_array(text):
    """Python's json reading of `text` as a ts_from_json signal: a flat array of numbers (not
    true or false) that are finite as doubles and as float32; the float32 values, or None."""
    def constant(name):
        raise ValueError(name)

    try:
        # Integers as floats: Python's int would read "-0" as 0, losing the sign JSON writes.
        value = json.loads(text, parse_constant=constant, parse_int=float)
    except (ValueError, RecursionError):
        return None
    if not isinstance(value, list):
        return None
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return None
        f = float(v)
        with np.errstate(over="ignore"):
            single = np.float32(f)
        if not math.isfinite(f) or not np.isfinite(single):
            return None
        out.append(single)
    return np.array(out, dtype="<f4")


def mutate(rng, text):
    chars = list(text)
    for _ in range(int(rng.integers(1, 4))):
        kind = int(rng.integers(0, 6))
        at = int(rng.integers(0, len(chars) + 1))
        if kind == 0 and chars:  # replace a character
            chars[min(at, len(chars) - 1)] = str(rng.choice(ALPHABET))
        elif kind == 1:  # insert one
            chars.insert(at, str(rng.choice(ALPHABET)))
        elif kind == 2 and chars:  # delete a run
            del chars[at:at + int(rng.integers(1, 4))]
        elif kind == 3 and chars:  # duplicate a run
            end = min(len(chars), at + int(rng.integers(1, 12)))
            chars[at:at] = chars[at:end]
        elif kind == 4:  # a tricky number in place of a value (after a ':', '[' or ',')
            s = "".join(chars)
            marks = [k for k in range(at, len(s)) if s[k] in ":[,"]
            if marks:
                end = marks[0] + 1
                while end < len(s) and s[end] not in ",}]":
                    end += 1
                chars = list(s[:marks[0] + 1] + " " + str(rng.choice(NUMBERS)) + s[end:])
        else:  # cut the text
            del chars[at:]
    return "".join(chars)


def texts(seed, n):
    rng = np.random.default_rng(seed)
    for k in range(n):
        base = BASES[k % len(BASES)]
        rest = base if k < len(BASES) else mutate(rng, base)
        yield SENTINEL + rest


def fuzz_main(seed, n, n_others):
    conn = sqlite3.connect(":memory:", isolation_level=None)
    conn.enable_load_extension(True)
    conn.load_extension(EXT)
    values = errors = 0
    anomalies = {}
    counts = {"both accept": 0, "both refuse": 0}
    for k, text in enumerate(texts(seed, n)):
        print("INPUT mbs_summary %r" % text, flush=True)
        try:
            conn.execute("SELECT mbs_summary(?1)", (text,)).fetchall()
            values += 1
            anomalies.setdefault(("mbs_summary", "no error for the unknown key"), repr(text))
            continue
        except sqlite3.OperationalError as e:
            errors += 1
            message = str(e)
        wrong = classify_sql_error("mbs_summary", message)
        if wrong:
            anomalies.setdefault(("mbs_summary", wrong[0]), "%r -> %s" % (text, wrong[1]))
            continue
        ours = "invalid JSON" not in message
        if ours and "zz_sentinel" not in message:
            anomalies.setdefault(("mbs_summary", "accepted, but not stopped at the first key"), "%r -> %s" % (text, message))
        theirs = python_accepts(text)
        if ours != theirs:
            what = "accepted what Python refuses" if ours else "refused what Python reads"
            anomalies.setdefault(("mbs_summary", what), "%r -> %s" % (text, message))
        else:
            counts["both accept" if ours else "both refuse"] += 1
        if k < n_others:
            for name, sql in OTHERS:
                print("INPUT %s %r" % (name, text), flush=True)
                try:
                    conn.execute(sql, (text,)).fetchall()
                    values += 1
                except sqlite3.OperationalError as e:
                    errors += 1
                    wrong = classify_sql_error(name, str(e))
                    if wrong:
                        anomalies.setdefault((name, wrong[0]), "%r -> %s" % (text, wrong[1]))
    rng = np.random.default_rng(seed + 1)
    arrays = {"arrays both read": 0, "arrays both refuse": 0}
    for k in range(n):
        base = ARRAYS[k % len(ARRAYS)]
        text = base if k < len(ARRAYS) else mutate(rng, base)
        print("INPUT ts_from_json %r" % text, flush=True)
        expected = python_reads_array(text)
        try:
            (blob,) = conn.execute("SELECT ts_from_json(?1)", (text,)).fetchone()
            values += 1
        except sqlite3.OperationalError as e:
            errors += 1
            wrong = classify_sql_error("ts_from_json", str(e))
            if wrong:
                anomalies.setdefault(("ts_from_json", wrong[0]), "%r -> %s" % (text, wrong[1]))
            elif expected is not None:
                anomalies.setdefault(("ts_from_json", "refused what Python reads"), "%r -> %s" % (text, e))
            else:
                arrays["arrays both refuse"] += 1
            continue
        if expected is None:
            anomalies.setdefault(("ts_from_json", "accepted what Python refuses"), repr(text))
        elif bytes(blob) != expected.tobytes():
            anomalies.setdefault(("ts_from_json", "values differ from Python's as float32"),
                                 "%r -> %s against %s" % (text, np.frombuffer(bytes(blob), "<f4"), expected))
        else:
            arrays["arrays both read"] += 1
    counts.update(arrays)
    print("COUNTS %s" % json.dumps(counts), flush=True)
    # The comparison must see both answers often, or it tests nothing.
    if min(counts["both accept"], counts["both refuse"], counts["arrays both read"],
           counts["arrays both refuse"]) < n // 10:
        anomalies[("mbs_summary", "one-sided comparison")] = json.dumps(counts)
    fuzz_report(values, errors, anomalies)


class JsonParams(unittest.TestCase):
    def test_agrees_with_python_json(self):
        values, errors, last = run_fuzz_child(self, "import test_json_params as t; t.fuzz_main(20261222, 6000, 300)")
        print("\n  json params: %s" % last)
        self.assertGreater(values, 600, last)
        self.assertGreater(errors, 6000, last)

    def test_python_oracle_itself(self):
        # The oracle's own judgement on texts whose answer is known.
        self.assertTrue(python_accepts('{"a": 1, "b": "x", "c": true, "d": null, "e": -0.5e-3}'))
        self.assertTrue(python_accepts("{}"))
        self.assertTrue(python_accepts('{"a": 1e-999}'))  # underflows to 0: a finite number
        for text in ['{"a": 007}', '{"a": 1.}', '{"a": .5}', '{"a": +1}', '{"a": 1e999}', '{"a": NaN}',
                     '{"a": 1, "a": 2}', '{"a": [1]}', '{"a": {"b": 1}}', "[]", '{"a": 1} x', '{"a": "\x01"}',
                     '{"a": 1' + "0" * 400 + "}"]:
            self.assertFalse(python_accepts(text), text)
        self.assertTrue(python_accepts('{"a": "\\u0041\\ud83d\\ude00"}'))
        self.assertFalse(python_accepts('{"a": "\\ud83d"}'))
        self.assertFalse(python_accepts('{"\\udc00": 1}'))
        self.assertEqual(python_reads_array("[1, -0, 1e-400, -1e-400]").tobytes(),
                         np.array([1, -0.0, 0, -0.0], "<f4").tobytes())
        for text in ["[1e39]", "[true]", '["1"]', "[[1]]", "[1,]", "[007]", "{}", "[NaN]"]:
            self.assertIsNone(python_reads_array(text), text)


if __name__ == "__main__":
    unittest.main()
