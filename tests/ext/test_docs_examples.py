"""Runs every example of docs/functions.md and checks the output written beside it.

Format (docs/functions.md, "Examples"): every ```sql block runs, in document order, in one
database. A statement ends with a line ending in ';'. The lines `-- => ...` after it are its
result, one per row, columns separated by ' | ', NULL as NULL; `-- => error: message` means the
statement fails with exactly that message. Numbers match to the digits written (3.54 means
|actual - 3.54| <= 0.005); JSON objects and arrays are compared value by value the same way;
other text exactly. A statement without `-- =>` lines must succeed.

Also: every function the extension registers has a heading in docs/functions.md.
"""
import json
import os
import re
import sqlite3
import unittest
from decimal import Decimal, InvalidOperation

from railcm_test_util import BUILD_DIR, SOURCE_DIR, connect

DOC = os.path.join(SOURCE_DIR, "docs", "functions.md")


def parse_examples(text):
    """[(line number, sql, expected lines or None)] from the ```sql blocks of text."""
    examples = []
    in_block = False
    statement, start, expected = [], 0, None
    for number, line in enumerate(text.splitlines(), 1):
        if not in_block:
            if line.strip() == "```sql":
                in_block = True
            continue
        if line.strip() == "```":
            if statement:
                examples.append((start, "\n".join(statement), expected))
            in_block, statement, expected = False, [], None
            continue
        if line.startswith("-- =>"):
            if expected is None:
                assert not statement, "line %d: a result line inside a statement" % number
                assert examples, "line %d: a result line before any statement" % number
                # The result belongs to the statement just finished.
                last = examples.pop()
                expected = []
                examples.append((last[0], last[1], expected))
            expected.append(line[len("-- =>"):].strip())
            continue
        if expected is not None and not statement:
            expected = None  # a new statement begins
        if not statement:
            start = number
            if not line.strip():
                continue
        statement.append(line)
        if line.rstrip().endswith(";"):
            examples.append((start, "\n".join(statement), None))
            statement = []
            expected = None
    assert not in_block, "unterminated ```sql block"
    return examples


def precision(token):
    """Half a unit in the last digit written, or None if token is not a plain number."""
    try:
        d = Decimal(token)
    except InvalidOperation:
        return None
    if not d.is_finite():
        return None
    return 0.5 * 10.0 ** d.as_tuple().exponent


def same_value(actual, expected_text):
    """actual (a Python value from SQLite) against the text written in the docs."""
    if expected_text == "NULL":
        return actual is None
    if actual is None:
        return False
    if isinstance(actual, (int, float)) and not isinstance(actual, bool):
        tolerance = precision(expected_text)
        if tolerance is None:
            return False
        return abs(actual - float(expected_text)) <= tolerance * (1 + 1e-9)
    if isinstance(actual, bytes):
        return actual.hex().upper() == expected_text
    if expected_text[:1] in "[{":
        try:
            return same_json(json.loads(actual, parse_float=Decimal),
                             json.loads(expected_text, parse_float=Decimal))
        except ValueError:
            return False
    return actual == expected_text


def same_json(actual, expected):
    if isinstance(expected, dict):
        return isinstance(actual, dict) and sorted(actual) == sorted(expected) and all(
            same_json(actual[k], expected[k]) for k in expected)
    if isinstance(expected, list):
        return isinstance(actual, list) and len(actual) == len(expected) and all(
            same_json(a, e) for a, e in zip(actual, expected))
    if isinstance(expected, (int, Decimal)) and not isinstance(expected, bool):
        if not isinstance(actual, (int, Decimal)) or isinstance(actual, bool):
            return False
        tolerance = 0.5 * 10.0 ** Decimal(expected).as_tuple().exponent
        return abs(float(actual) - float(expected)) <= tolerance * (1 + 1e-9)
    return actual == expected


def render(rows):
    return ["%s" % " | ".join("NULL" if v is None else (v.hex().upper() if isinstance(v, bytes) else repr(v)
                                                           if isinstance(v, float) else str(v)) for v in row)
            for row in rows]


class DocsExamples(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        with open(DOC, encoding="utf-8") as f:
            cls.text = f.read()
        cls.examples = parse_examples(cls.text)

    def test_examples(self):
        conn = connect()
        self.assertGreater(len(self.examples), 40)
        checked = 0
        for line, sql, expected in self.examples:
            with self.subTest(line=line, sql=sql.splitlines()[0]):
                try:
                    rows = conn.execute(sql).fetchall()
                    error = None
                except sqlite3.Error as e:
                    rows, error = None, str(e)
                if expected is None:
                    self.assertIsNone(error, "docs/functions.md:%d failed: %s\n%s" % (line, error, sql))
                    continue
                checked += 1
                if len(expected) == 1 and expected[0].startswith("error:"):
                    want = expected[0][len("error:"):].strip()
                    self.assertEqual(error, want, "docs/functions.md:%d should fail with\n  %s\nbut %s\n%s"
                                     % (line, want, "failed with\n  %s" % error if error else
                                        "returned %s" % render(rows), sql))
                    continue
                self.assertIsNone(error, "docs/functions.md:%d failed: %s\n%s" % (line, error, sql))
                ok = len(rows) == len(expected)
                for row, want in zip(rows, expected):
                    cells = [c.strip() for c in want.split(" | ")]
                    ok = ok and len(cells) == len(row) and all(same_value(v, c) for v, c in zip(row, cells))
                self.assertTrue(ok, "docs/functions.md:%d\n%s\nexpected:\n  %s\nactual:\n  %s"
                                % (line, sql, "\n  ".join(expected), "\n  ".join(render(rows))))
        self.assertGreater(checked, 30)
        conn.close()

    def test_every_registered_function_has_a_heading(self):
        conn = connect()
        names = {r[0] for r in conn.execute(
            "SELECT name FROM pragma_function_list WHERE name GLOB 'ts_*' OR name GLOB 'cm_*' OR name GLOB 'stats_*'"
            " OR name GLOB 'mbs_*' OR name GLOB 'railcm*' UNION SELECT name FROM pragma_module_list"
            " WHERE name GLOB 'ts_*' OR name GLOB 'cm_*' OR name GLOB 'mbs_*'")}
        conn.close()
        headings = set(re.findall(r"^#{2,4} (\w+)\s*$", self.text, re.M))
        self.assertEqual(sorted(names - headings), [], "registered functions without a heading")
        self.assertEqual(sorted(n for n in headings - names if re.match(r"(ts|cm|stats|mbs|railcm)_", n)), [],
                         "headings of functions that are not registered")

    def test_simulator_keys(self):
        """The simulator's parameter table lists exactly the keys core/sim/sim_params.cpp knows;
        each documented key is accepted as a key (a probe value of the wrong type is refused for
        its type, not as an unknown key)."""
        section = self.text[self.text.index("## The simulator"):]
        table = [line for line in section.splitlines() if line.startswith("| `")]
        documented = set()
        for line in table:
            documented |= set(re.findall(r"`(\w+)`", line.split("|")[1]))
        with open(os.path.join(SOURCE_DIR, "core", "sim", "sim_params.cpp"), encoding="utf-8") as f:
            source = f.read()
        known = set()
        for table_name in ("kNumberFields", "kIntFields", "kTextFields"):
            body = source[source.index(table_name + "[] = {"):]
            body = body[:body.index("};")]
            known |= set(re.findall(r'^\s*\{"(\w+)",', body, re.M))
        self.assertGreater(len(known), 40)
        self.assertEqual(sorted(known - documented), [], "simulator keys missing from docs/functions.md")
        self.assertEqual(sorted(documented - known), [], "documented keys the simulator does not know")
        conn = connect()
        for key in sorted(documented):
            with self.subTest(key=key):
                with self.assertRaises(sqlite3.OperationalError) as raised:
                    conn.execute("SELECT mbs_summary(?)", (json.dumps({key: "__probe__"}),)).fetchall()
                self.assertIn(key, str(raised.exception))
                self.assertNotIn("unknown", str(raised.exception))
        conn.close()

    def test_version_is_the_project_version(self):
        """One version: the file VERSION, CMake's project version (as the build's cache holds it)
        and railcm_version() (docs/install.md)."""
        with open(os.path.join(SOURCE_DIR, "VERSION"), encoding="utf-8") as f:
            version = f.read().strip()
        self.assertRegex(version, r"^[0-9]+\.[0-9]+\.[0-9]+$")
        with open(os.path.join(BUILD_DIR, "CMakeCache.txt"), encoding="utf-8") as f:
            cached = re.search(r"^CMAKE_PROJECT_VERSION:STATIC=(.*)$", f.read(), re.M).group(1)
        self.assertEqual(cached, version)
        conn = connect()
        self.assertEqual(conn.execute("SELECT railcm_version()").fetchone()[0], version)
        conn.close()

    def test_parser(self):
        """The format itself: results attach to the statement before them."""
        text = "x\n```sql\nSELECT 1;\n-- => 1\nSELECT 2,\n  3;\n-- => 2 | 3\nCREATE TABLE t(a);\n```\n"
        self.assertEqual(parse_examples(text), [(3, "SELECT 1;", ["1"]), (5, "SELECT 2,\n  3;", ["2 | 3"]),
                                                (8, "CREATE TABLE t(a);", None)])
        self.assertTrue(same_value(3.5355339, "3.54"))
        self.assertFalse(same_value(3.546, "3.54"))
        self.assertTrue(same_value(None, "NULL"))
        self.assertTrue(same_value('{"a":5.0078,"b":[1,2]}', '{"a":5.008,"b":[1,2]}'))
        self.assertFalse(same_value('{"a":5.0098}', '{"a":5.008}'))
        self.assertTrue(same_value(3.582e-06, "3.582e-06"))
        self.assertFalse(same_value(3.592e-06, "3.582e-06"))


if __name__ == "__main__":
    unittest.main()
