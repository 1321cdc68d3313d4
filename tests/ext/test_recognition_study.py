"""The recognition study (issue 22) on 600 synthesized passages: every catalogue type 60 times,
120 near misses (one vehicle 3-10 % longer) and 120 novel trains, over degradations 0.05-1 and
sensors of +-50 g and +-100 g, as bench_train_recognition makes and prints them (its confusion
matrix is in the test's output).

Asserted: no passage with a speed off by more than 1 %; at least 99 % of the foreign trains
'unknown'. The issue's target for catalogue trains (99 % recognised) is not met: 95.6 % here
(unclipped 95.7 %, clipped 93.5 %), 96.2-96.7 % on three seeds of 1000 passages (bench), about
half of the misses trains cut before or after their locomotive whose coaches are, scaled,
freight wagons (ambiguous by their axles alone). The test holds the unclipped share at 95 % and
the clipped one (read from the crossing strikes) at 85 % or more so that neither can fall unseen.
The same passages with the types a train describer reports (--reported), which settle what the
axles cannot: 97.5 % here (98.0-98.3 % on the three seeds); held at 97 %, no wrong speed, 99 % of
the foreign trains 'unknown'.
The benchmarks are not built under the sanitizers: skipped there."""
import os
import re
import subprocess
import unittest

from railcm_test_util import BUILD_DIR

BENCH = os.path.join(BUILD_DIR, "bench", "bench_train_recognition")
PER_TYPE = 60
SEED = 20261225


def share(text, label):
    m = re.search(re.escape(label) + r"[^\n]*?(\d+) / (\d+)", text)
    if not m:
        raise AssertionError("no line %r in:\n%s" % (label, text))
    return int(m.group(1)), int(m.group(2))


def run_bench(*extra):
    done = subprocess.run([BENCH, "--per-type", str(PER_TYPE), "--seed", str(SEED), *extra], capture_output=True,
                          text=True, timeout=900)
    if done.returncode != 0:
        raise AssertionError("bench_train_recognition failed (%d): %s" % (done.returncode, done.stderr))
    print("\n" + done.stdout)
    return done.stdout


class SpeedsAndForeignTrains:
    """What holds on either traffic: no wrong speed, 99 % of the foreign trains 'unknown'."""

    def test_no_speed_off_by_more_than_1_percent(self):
        m = re.search(r"; (\d+) passages beyond 1 %", self.out)
        self.assertIsNotNone(m, self.out)
        self.assertEqual(int(m.group(1)), 0)

    def test_foreign_trains_are_unknown(self):
        right, of = share(self.out, "foreign trains read 'unknown':")
        self.assertGreaterEqual(right, 0.99 * of)


@unittest.skipUnless(os.path.exists(BENCH), "bench_train_recognition is not built (sanitized build)")
class RecognitionStudy(SpeedsAndForeignTrains, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = run_bench()

    def test_at_least_500_passages(self):
        catalogue = share(self.out, "catalogue trains recognised right:")[1]
        foreign = share(self.out, "foreign trains read 'unknown':")[1]
        self.assertGreaterEqual(catalogue + foreign, 500)

    def test_catalogue_trains_on_unclipped_recordings(self):
        right, of = share(self.out, "  unclipped recordings (target >= 99 %): ")
        self.assertGreater(of, 300)
        self.assertGreaterEqual(right, 0.95 * of)

    def test_catalogue_trains_on_clipped_recordings(self):
        right, of = share(self.out, "  clipped recordings:                    ")
        self.assertGreater(of, 20)
        self.assertGreaterEqual(right, 0.85 * of)


@unittest.skipUnless(os.path.exists(BENCH), "bench_train_recognition is not built (sanitized build)")
class RecognitionStudyWithReportedTypes(SpeedsAndForeignTrains, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = run_bench("--reported")

    def test_catalogue_trains(self):
        right, of = share(self.out, "catalogue trains recognised right:")
        self.assertGreaterEqual(right, 0.97 * of)


if __name__ == "__main__":
    unittest.main()
