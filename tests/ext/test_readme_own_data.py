"""README.md, "Your own crossings and recordings": its commands, run as written from a folder
laid out like the repository's root, on a recordings folder whose manifest is the section's own
example, with an HDF5, a WAV and a CSV file made from synthesized passages of those crossings.
Every command succeeds; each file's samples are stored exactly as its format says; the refresh
computes every passage and the views list them."""
import csv
import datetime
import io
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from railcm_test_util import BUILD_DIR, EXT, SOURCE_DIR, synth_passages

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "recordings"))
import logger_files  # noqa: E402  (tests/ext/recordings/logger_files.py)

README = os.path.join(SOURCE_DIR, "README.md")
WRITER = os.path.join(BUILD_DIR, "railcm-test-hdf5")
G = logger_files.STANDARD_GRAVITY


def section(text, title):
    start = text.index("\n## " + title + "\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end >= 0 else len(text)]


def unix_seconds(text):
    return datetime.datetime.fromisoformat(text).timestamp()


class OwnData(unittest.TestCase):

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="railcm-readme-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def recording(self, row, samples):
        """Writes the row's file from a passage's samples (m/s²): the float32 BLOB it must give."""
        path = os.path.join(self.tmp, "recordings", row["file"])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        folder, name = os.path.split(path)
        ext = os.path.splitext(name)[1]
        if ext == ".h5":
            channel = int(row["channel"])
            columns = np.zeros((len(samples), channel + 1), dtype=np.float32)
            columns[:, channel - 1] = samples / G
            logger_files.hdf5(folder, name, WRITER, ("dataset", row["dataset"], "f32", columns),
                              ("attr", row["dataset"], "fs", "f64", "2000"))
            return (columns[:, channel - 1].astype(np.float64) * G).astype("<f4").tobytes()
        if ext == ".wav":
            scale = float(row["scale"])
            counts = np.clip(np.round(samples / G / scale), -32768, 32767).astype(np.int64)
            logger_files.write(folder, name, logger_files.wav_bytes(counts.reshape(-1, 1), "i16", 2000))
            return (counts * scale * G).astype("<f4").tobytes()
        self.assertEqual(ext, ".csv")
        with open(path, "w", encoding="utf-8") as f:
            f.write("accel\n" + "".join("%r\n" % float(x) for x in samples))
        return samples.astype("<f4").tobytes()

    def test_the_sections_commands_work_as_written(self):
        with open(README, encoding="utf-8") as f:
            text = section(f.read(), "Your own crossings and recordings")
        blocks = re.findall(r"```(\w+)\n(.*?)```", text, re.S)
        commands = [line for lang, body in blocks if lang == "sh" for line in body.splitlines() if line.strip()]
        manifests = [body for lang, body in blocks if lang == "csv"]
        self.assertEqual(len(manifests), 1)
        self.assertGreaterEqual(len(commands), 5)
        for name in ("sql", "fixtures", "scripts"):
            os.symlink(os.path.join(SOURCE_DIR, name), os.path.join(self.tmp, name))
        os.symlink(BUILD_DIR, os.path.join(self.tmp, "build"))
        os.mkdir(os.path.join(self.tmp, "recordings"))
        with open(os.path.join(self.tmp, "recordings", "manifest.csv"), "w", encoding="utf-8") as f:
            f.write(manifests[0])
        rows = list(csv.DictReader(io.StringIO(manifests[0])))
        passages = {}
        for p in synth_passages(2, 20260306):
            passages.setdefault(p["crossing_id"], p["samples"])
        want = {unix_seconds(r["t_start"]): self.recording(r, passages[r["crossing_id"]]) for r in rows}
        self.assertEqual({os.path.splitext(r["file"])[1] for r in rows}, {".h5", ".wav", ".csv"})
        outputs = []
        for command in commands:
            with self.subTest(command=command):
                done = subprocess.run(["bash", "-c", command], cwd=self.tmp, capture_output=True, text=True,
                                      timeout=600, env=dict(os.environ, RAILCM_EXT=EXT))
                self.assertEqual(done.returncode, 0, "%s\n%s" % (command, done.stderr))
                outputs.append(done)
        ingest = [o for c, o in zip(commands, outputs) if c.startswith("scripts/railcm-ingest")]
        self.assertEqual(len(ingest), 1)
        self.assertIn("%d rows: %d imported, 0 already present, 0 refused" % (len(rows), len(rows)),
                      ingest[0].stderr)
        conn = sqlite3.connect(os.path.join(self.tmp, "my.db"))
        try:
            crossings = conn.execute("SELECT count(*) FROM crossings").fetchone()[0]
            conn.enable_load_extension(True)
            conn.load_extension(EXT)  # the stored recordings, coded by ingest, as float32
            stored = {t: (fs, blob) for t, fs, blob in
                      conn.execute("SELECT t_start, fs, ts_slice(accel, 1, 0, 1e9) FROM passages")}
            measured = conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0]
        finally:
            conn.close()
        with open(os.path.join(SOURCE_DIR, "fixtures", "crossings.csv"), encoding="utf-8") as f:
            self.assertEqual(crossings, len(f.read().splitlines()) - 1)
        self.assertEqual(set(stored), set(want))
        for t, blob in want.items():
            self.assertEqual(stored[t], (2000.0, blob), t)
        self.assertEqual(measured, len(rows))
        summary = outputs[-1].stdout
        self.assertIn("crossing_id|design|passages|", summary)
        for r in rows:
            self.assertRegex(summary, r"(?m)^%s\|[^|]*\|1\|" % re.escape(r["crossing_id"]))


if __name__ == "__main__":
    unittest.main()
