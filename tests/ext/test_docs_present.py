"""README.md and docs/ describe the present and point nowhere outside the repository.

The equivalent of issue 26's check,

    grep -rniE '\\bsessions?\\b|\\.\\./shared' README.md docs/

must find nothing: history (what was tried in which session, per-session or per-host figures)
belongs in commit bodies and notes, and a database connection is called a connection. The test
lists every line found, as file:line: text. Standard library only; it needs no extension.
"""
import os
import re
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("RAILCM_SOURCE_DIR", os.path.normpath(os.path.join(HERE, "..", "..")))

# grep -i -E: \b is a word boundary, '.' escaped; re.IGNORECASE for -i.
PATTERN = re.compile(r"\bsessions?\b|\.\./shared", re.IGNORECASE)


def documents(root):
    """README.md and every file under docs/ (as grep -r walks it), sorted."""
    paths = [os.path.join(root, "README.md")]
    for directory, subdirectories, files in os.walk(os.path.join(root, "docs")):
        subdirectories.sort()
        paths.extend(os.path.join(directory, name) for name in sorted(files))
    return paths


def matches(root):
    """[(path relative to root, line number, line)] of every line PATTERN finds."""
    found = []
    for path in documents(root):
        with open(path, encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, 1):
                if PATTERN.search(line):
                    found.append((os.path.relpath(path, root), number, line.rstrip("\n")))
    return found


class DocsDescribeThePresent(unittest.TestCase):
    def test_the_documents_exist(self):
        self.assertTrue(os.path.isfile(os.path.join(SOURCE_DIR, "README.md")), SOURCE_DIR)
        self.assertTrue(os.path.isdir(os.path.join(SOURCE_DIR, "docs")), SOURCE_DIR)

    def test_the_pattern_is_greps(self):
        for line in ("Fifth session: 0.889", "as in the SESSIONS before", "see ../shared/notes.md",
                     "(sixth session's figures)"):
            self.assertTrue(PATTERN.search(line), line)
        for line in ("a connection", "sessional", "obsessions", "shared/ without the dots"):
            self.assertFalse(PATTERN.search(line), line)

    def test_no_session_history_and_no_path_outside_the_repository(self):
        found = matches(SOURCE_DIR)
        self.assertEqual(found, [], "\n" + "\n".join("%s:%d: %s" % f for f in found))


if __name__ == "__main__":
    unittest.main()
