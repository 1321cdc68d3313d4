"""The monitoring database: migrations, idempotent import, cm_refresh (batched, resumable after
SIGKILL, refusing to run inside a transaction or a writing statement), views readable without
the extension."""
import os
import shutil
import signal
import sqlite3
import subprocess
import tempfile
import time
import unittest

from railcm_test_util import EXT, SOURCE_DIR

MAKE_DEMO = os.path.join(SOURCE_DIR, "fixtures", "make-demo-db")
SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
METRIC_COLUMNS = ("passage_id, method_version, train_type, flags, saturated, speed, t0, t1, peak_u, peak_v, "
                  "peak_a, c_u, c_v, c_a, lambda1, lambda2, f_highpass, note, used_known")


def shell(db, *commands, check=True):
    """Runs commands in the sqlite3 shell with railcm loaded; returns stdout."""
    args = ["sqlite3", "-bail", db, ".load " + EXT[:-3] if EXT.endswith(".so") else EXT] + list(commands)
    done = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if check and done.returncode != 0:
        raise AssertionError("sqlite3 failed (%d): %s" % (done.returncode, done.stderr))
    return done


class RefreshTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="railcm-refresh-")
        cls.reference = os.path.join(cls.tmp, "reference.db")
        subprocess.run([MAKE_DEMO, cls.reference, "8", "3", "2"], check=True, capture_output=True, timeout=900)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def copy_without_metrics(self, name):
        db = os.path.join(self.tmp, name)
        shutil.copy(self.reference, db)
        conn = sqlite3.connect(db)
        conn.execute("DELETE FROM passage_metrics")
        conn.execute("DELETE FROM crossing_daily")
        conn.commit()
        conn.close()
        return db

    def metrics(self, db):
        conn = sqlite3.connect(db)
        rows = conn.execute("SELECT %s FROM passage_metrics ORDER BY passage_id" % METRIC_COLUMNS).fetchall()
        daily = conn.execute("SELECT * FROM crossing_daily ORDER BY crossing_id, day").fetchall()
        conn.close()
        return rows, daily

    def test_every_passage_gets_a_row(self):
        conn = sqlite3.connect(self.reference)
        passages = conn.execute("SELECT count(*) FROM passages").fetchone()[0]
        rows = conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0]
        saturated_without_c = conn.execute(
            "SELECT count(*) FROM passage_metrics WHERE saturated = 1 AND c_u IS NOT NULL").fetchone()[0]
        conn.close()
        self.assertGreater(passages, 0)
        self.assertEqual(rows, passages)
        self.assertEqual(saturated_without_c, 0, "a saturated passage gets no indicator")

    def test_refresh_again_does_nothing(self):
        db = os.path.join(self.tmp, "again.db")
        shutil.copy(self.reference, db)
        out = shell(db, "SELECT cm_refresh()").stdout
        self.assertIn('"done":0', out)

    def test_killed_refresh_resumes_to_the_same_metrics(self):
        db = self.copy_without_metrics("killed.db")
        total = sqlite3.connect(db).execute("SELECT count(*) FROM passages").fetchone()[0]
        args = ["sqlite3", db, ".load " + EXT[:-3], "SELECT cm_refresh(2)"]
        process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        committed = 0
        deadline = time.time() + 300
        while time.time() < deadline and process.poll() is None:
            try:
                committed = sqlite3.connect(db, timeout=1).execute("SELECT count(*) FROM passage_metrics").fetchall()[0][0]
            except sqlite3.OperationalError:
                committed = 0
            if committed >= 4:
                break
            time.sleep(0.01)
        process.send_signal(signal.SIGKILL)
        process.wait()
        after_kill = sqlite3.connect(db).execute("SELECT count(*) FROM passage_metrics").fetchone()[0]
        self.assertGreater(after_kill, 0, "some batches committed before the kill")
        self.assertLess(after_kill, total, "the kill came mid-way")
        self.assertEqual(after_kill % 2, 0, "whole batches only: nothing half-written")
        shell(db, "SELECT cm_refresh(2)")
        self.assertEqual(self.metrics(db), self.metrics(self.reference))

    def test_interrupt_stops_between_batches_and_keeps_what_finished(self):
        db = self.copy_without_metrics("interrupted.db")
        conn = sqlite3.connect(db, check_same_thread=False, isolation_level=None)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        watcher = sqlite3.connect(db, timeout=5, check_same_thread=False)

        def interrupt_when_started():
            deadline = time.time() + 120
            while time.time() < deadline:
                try:
                    # fetchall: an unfinished cursor would hold its old snapshot open.
                    if watcher.execute("SELECT count(*) FROM passage_metrics").fetchall()[0][0] >= 2:
                        break
                except sqlite3.OperationalError:
                    pass
                time.sleep(0.005)
            conn.interrupt()  # what Ctrl-C in the sqlite3 shell does

        import threading
        thread = threading.Thread(target=interrupt_when_started)
        thread.start()
        with self.assertRaises(sqlite3.OperationalError) as e:
            conn.execute("SELECT cm_refresh(2)").fetchall()
        thread.join()
        self.assertIn("interrupt", str(e.exception).lower())
        kept = watcher.execute("SELECT count(*) FROM passage_metrics").fetchall()[0][0]
        total = watcher.execute("SELECT count(*) FROM passages").fetchall()[0][0]
        self.assertGreater(kept, 0)
        self.assertLess(kept, total)
        self.assertEqual(kept % 2, 0, "whole batches only")
        watcher.close()
        conn.close()
        shell(db, "SELECT cm_refresh(2)")
        self.assertEqual(self.metrics(db), self.metrics(self.reference))

    def test_changed_passages_leave_no_stale_metrics_or_rollups(self):
        # A passage deleted, one moved to another day and one given another recording, then a
        # refresh: the same metrics and rollups as a refresh from scratch of the changed database
        # (the triggers of migration 8 remove what the changes made stale).
        db = os.path.join(self.tmp, "changed.db")
        shutil.copy(self.reference, db)
        conn = sqlite3.connect(db, isolation_level=None)
        first, moved, rerecorded = [r[0] for r in conn.execute("SELECT passage_id FROM passages ORDER BY passage_id LIMIT 3")]
        (other,) = conn.execute("SELECT accel FROM passages ORDER BY passage_id DESC LIMIT 1").fetchone()
        before = self.metrics(db)
        conn.execute("DELETE FROM passages WHERE passage_id = ?", (first,))
        conn.execute("UPDATE passages SET t_start = t_start + 3 * 86400 + 17 WHERE passage_id = ?", (moved,))
        conn.execute("UPDATE passages SET accel = ? WHERE passage_id = ?", (other, rerecorded))
        conn.close()
        shell(db, "SELECT cm_refresh()")
        scratch = os.path.join(self.tmp, "changed-from-scratch.db")
        shutil.copy(db, scratch)
        conn = sqlite3.connect(scratch)
        conn.execute("DELETE FROM passage_metrics")
        conn.execute("DELETE FROM crossing_daily")
        conn.commit()
        conn.close()
        shell(scratch, "SELECT cm_refresh()")
        after = self.metrics(db)
        self.assertEqual(after, self.metrics(scratch))
        self.assertNotEqual(after[1], before[1], "the changes moved no rollup")

    def locked_by_another_writer(self, name):
        """A copy without metrics and a second connection holding its write transaction."""
        db = self.copy_without_metrics(name)
        writer = sqlite3.connect(db, isolation_level=None, check_same_thread=False)
        writer.execute("BEGIN IMMEDIATE")
        writer.execute("UPDATE crossings SET name = name")
        return db, writer

    def test_waits_for_another_writer_and_gives_the_same_metrics(self):
        # An ingest committing while the refresh runs: the shell's busy timeout is 0, so only
        # railcm's own wait (kMinWriteLockWaitMs, ext/sql_exec.hpp) keeps the refresh going.
        db, writer = self.locked_by_another_writer("waits.db")
        import threading
        release = threading.Timer(1.5, lambda: writer.execute("COMMIT"))
        release.start()
        shell(db, "SELECT cm_refresh()")
        release.join()
        writer.close()
        self.assertEqual(self.metrics(db), self.metrics(self.reference))

    def test_gives_up_on_a_writer_that_keeps_the_lock(self):
        db, writer = self.locked_by_another_writer("locked.db")
        start = time.time()
        done = shell(db, "SELECT cm_refresh()", check=False)
        waited = time.time() - start
        writer.execute("ROLLBACK")
        writer.close()
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("cm_refresh: SQL: database is locked: another connection held its write transaction for",
                      done.stderr)
        self.assertGreater(waited, 10.0)
        self.assertLess(waited, 120.0)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchone()[0], 0)
        conn.close()

    def test_interrupt_ends_the_wait(self):
        db, writer = self.locked_by_another_writer("interrupt-wait.db")
        conn = sqlite3.connect(db, check_same_thread=False, isolation_level=None)
        conn.enable_load_extension(True)
        conn.load_extension(EXT)
        import threading
        interrupt = threading.Timer(2.0, conn.interrupt)  # Ctrl-C in the shell, while it waits
        start = time.time()
        interrupt.start()
        with self.assertRaises(sqlite3.OperationalError) as e:
            conn.execute("SELECT cm_refresh(1)").fetchall()
        interrupt.join()
        self.assertLess(time.time() - start, 9.0, "the interrupt did not end the wait")
        self.assertIn("interrupt", str(e.exception).lower())
        writer.execute("ROLLBACK")
        writer.close()
        conn.close()

    def test_refuses_inside_a_transaction_or_a_writing_statement(self):
        db = os.path.join(self.tmp, "refuse.db")
        shutil.copy(self.reference, db)
        done = shell(db, "BEGIN", "SELECT cm_refresh()", check=False)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("cm_refresh: refuses to run inside an open transaction", done.stderr)
        done = shell(db, "CREATE TABLE t (x)", "INSERT INTO t SELECT cm_refresh()", check=False)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("cm_refresh", done.stderr)

    def test_migrate_refuses_inside_a_transaction_and_is_idempotent(self):
        db = os.path.join(self.tmp, "migrate.db")
        shutil.copy(self.reference, db)
        done = shell(db, "BEGIN", "SELECT railcm_migrate()", check=False)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("railcm_migrate: refuses to run inside an open transaction", done.stderr)
        first = shell(db, "SELECT railcm_migrate()").stdout.strip()
        second = shell(db, "SELECT railcm_migrate()").stdout.strip()
        self.assertEqual(first, second)
        conn = sqlite3.connect(db)
        self.assertEqual(conn.execute("SELECT count(*) FROM passage_metrics").fetchall()[0][0],
                         sqlite3.connect(self.reference).execute("SELECT count(*) FROM passage_metrics").fetchall()[0][0])
        conn.close()

    def test_reimport_changes_nothing(self):
        db = os.path.join(self.tmp, "reimport.db")
        shutil.copy(self.reference, db)
        conn = sqlite3.connect(db)
        before = conn.execute("SELECT count(*), total(length(accel)) FROM passages").fetchone()
        conn.execute("INSERT OR IGNORE INTO passages (crossing_id, t_start, fs, accel) "
                     "SELECT crossing_id, t_start, fs, accel FROM passages")
        conn.commit()
        self.assertEqual(conn.execute("SELECT count(*), total(length(accel)) FROM passages").fetchone(), before)
        conn.close()

    def test_views_answer_without_the_extension(self):
        conn = sqlite3.connect(self.reference)  # no extension loaded
        views = [r[0] for r in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view'")]
        self.assertIn("v_crossing_summary", views)
        for view in views:
            rows = conn.execute("SELECT * FROM \"%s\"" % view).fetchall()
            self.assertIsInstance(rows, list)
        conn.close()

    def test_older_database_upgrades_without_loss(self):
        db = os.path.join(self.tmp, "v1.db")
        with open(os.path.join(SOURCE_DIR, "sql", "migrations", "001_initial.sql")) as f:
            v1 = f.read()
        conn = sqlite3.connect(db)
        conn.executescript(v1 + "CREATE TABLE schema_version (version INTEGER NOT NULL);"
                                "INSERT INTO schema_version VALUES (1);"
                                "INSERT INTO crossings (crossing_id, line_speed) VALUES ('X 1', 44.4);"
                                "INSERT INTO passages (crossing_id, t_start, accel) VALUES ('X 1', 1.5, x'00000000');")
        conn.commit()
        conn.close()
        shell(db, ".read " + SCHEMA)
        conn = sqlite3.connect(db)
        latest = max(int(name.split("_")[0]) for name in os.listdir(os.path.join(SOURCE_DIR, "sql", "migrations"))
                     if name.endswith(".sql"))
        self.assertEqual(conn.execute("SELECT max(version) FROM schema_version").fetchone()[0], latest)
        self.assertEqual(conn.execute("SELECT crossing_id, t_start, length(accel), known_speed FROM passages").fetchall(),
                         [("X 1", 1.5, 4, None)])
        conn.close()


if __name__ == "__main__":
    unittest.main()
