"""Alert events and their notifications (migration 15, cm_alert_ack, cm_alert_comment,
scripts/railcm-notify), end to end against a real HTTP server (http.server) and a real SMTP
server (Debian's python3-aiosmtpd, with AUTH), both started here on 127.0.0.1.

The database: one crossing, a C_v level rule (warning) and a saturation rule (critical) with
two-day windows, 40 days of 8 passages whose metrics are written directly (the method version
current, so that only the rule evaluation of cm_refresh() runs). C_v is high on days 10-19 and
again on days 28-31, and days 14-17 saturate: the level alert opens, is escalated by the
saturation alert, is acknowledged and commented while open, closes by its hysteresis all the
same, is acknowledged again once closed, and the relapse is a new episode. Two channels: a
webhook (every severity, signed with an HMAC key from an environment variable) and an e-mail
channel (critical only, SMTP password from a secrets file).

Delivery is checked with the servers refusing connections and then up, with a server that
answers after the sender's timeout, and with the sender SIGKILLed while the server holds its
request: every event reaches each channel, a channel's events of an alert in order, the only
repeats are those of the interrupted attempts and carry the same idempotency key, and no secret
appears in the database, a view, a log line or an error. Servers and senders are bounded in
time; the whole file runs in a few seconds.
"""
import email
import hashlib
import hmac
import http.server
import json
import logging
import os
import secrets
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import warnings

from railcm_test_util import EXT, SOURCE_DIR, connect

from aiosmtpd.controller import Controller
from aiosmtpd.smtp import AuthResult, LoginPassword

NOTIFY = os.path.join(SOURCE_DIR, "scripts", "railcm-notify")
SCHEMA = os.path.join(SOURCE_DIR, "sql", "schema.sql")
DAY = 86400.0
T0 = 1767225600.0  # 2026-01-01T00:00:00Z
HOOK_SECRET = "hook-key-" + secrets.token_hex(12)
SMTP_PASSWORD = "smtp-pw-" + secrets.token_hex(12)
SMTP_USER = "railcm-notify"
# The sender runs on the plain interpreter: no sanitizer runtime (it loads no extension).
SENDER_ENV = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "ASAN_OPTIONS", "UBSAN_OPTIONS")}
SENDER_ENV["RAILCM_TEST_HOOK_KEY"] = HOOK_SECRET


def method_version():
    with open(os.path.join(SOURCE_DIR, "core", "version.hpp")) as f:
        return int(f.read().split("kMethodVersion = ")[1].split(";")[0])


def free_port():
    """A loopback port nothing listens on (yet): connections to it are refused."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, seconds, what):
    deadline = time.monotonic() + seconds
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("waited %g s for %s" % (seconds, what))
        time.sleep(0.01)


class Hook(http.server.ThreadingHTTPServer):
    """A webhook receiver: records every request (key, body, headers) as it arrives. hold_first:
    an Event the handler of the first request waits on (at most 10 s) before answering;
    delay_first: seconds it sleeps first instead."""
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, port):
        self.received = []
        self.lock = threading.Lock()
        self.hold_first = None
        self.delay_first = 0.0
        super().__init__(("127.0.0.1", port), HookHandler)
        self.thread = threading.Thread(target=self.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
        self.thread.start()

    def stop(self):
        if self.hold_first is not None:
            self.hold_first.set()
        self.shutdown()
        self.server_close()
        self.thread.join(5)

    def handle_error(self, request, client_address):
        pass  # a client that timed out or was killed: its answer has nowhere to go

    def keys(self):
        with self.lock:
            return [r["key"] for r in self.received]


class HookHandler(http.server.BaseHTTPRequestHandler):
    def do_POST(self):
        length = int(self.headers.get("Content-Length", "0"))
        body = self.rfile.read(min(length, 1 << 20))
        server = self.server
        with server.lock:
            first = not server.received
            server.received.append({"key": self.headers.get("Idempotency-Key"), "body": body,
                                    "signature": self.headers.get("X-Railcm-Signature"),
                                    "event": self.headers.get("X-Railcm-Event"), "path": self.path})
        if first and server.hold_first is not None:
            server.hold_first.wait(10)
        if first and server.delay_first:
            time.sleep(server.delay_first)
        self.send_response(200)
        self.send_header("Content-Length", "2")
        self.end_headers()
        self.wfile.write(b"ok")

    def log_message(self, *args):
        pass


class Mail:
    """An SMTP server that requires AUTH (SMTP_USER, SMTP_PASSWORD) and records each message."""

    def __init__(self, port):
        self.messages = []
        self.logins = []
        mail = self

        class Handler:
            async def handle_DATA(self, server, session, envelope):
                message = email.message_from_bytes(envelope.content)
                mail.messages.append({"message_id": message["Message-ID"], "key": message["X-Railcm-Idempotency-Key"],
                                      "to": list(envelope.rcpt_tos), "from": envelope.mail_from,
                                      "subject": message["Subject"], "body": message.get_payload(decode=True)})
                return "250 Message accepted for delivery"

        def authenticator(server, session, envelope, mechanism, auth_data):
            ok = (isinstance(auth_data, LoginPassword) and auth_data.login == SMTP_USER.encode()
                  and auth_data.password == SMTP_PASSWORD.encode())
            mail.logins.append(ok)
            return AuthResult(success=ok)

        self.controller = Controller(Handler(), hostname="127.0.0.1", port=port, authenticator=authenticator,
                                     auth_required=True, auth_require_tls=False, ready_timeout=5)
        self.controller.start()

    def stop(self):
        self.controller.stop()

    def keys(self):
        return [m["key"] for m in self.messages]


class NotifyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # AUTH without TLS is what this loopback server is for: aiosmtpd's warnings say nothing here.
        logging.getLogger("mail.log").setLevel(logging.ERROR)
        warnings.filterwarnings("ignore", message="Requiring AUTH while not requiring TLS")
        cls.tmp = tempfile.mkdtemp(prefix="railcm-notify-")
        cls.secrets_dir = os.path.join(cls.tmp, "secrets")
        os.mkdir(cls.secrets_dir, 0o700)
        path = os.path.join(cls.secrets_dir, "smtp-password")
        fd = os.open(path, os.O_WRONLY | os.O_CREAT, 0o600)
        os.write(fd, (SMTP_PASSWORD + "\n").encode())
        os.close(fd)
        cls.db = os.path.join(cls.tmp, "history.db")
        conn = connect(cls.db, autocommit=True)
        with open(SCHEMA) as f:
            conn.executescript(f.read())
        conn.execute("INSERT INTO crossings (crossing_id, design, line_speed, sensor_range_g) "
                     "VALUES ('X', 'UIC60', 44.4, 50)")
        conn.execute("INSERT INTO alert_rules (rule_id, name, kind, metric, threshold, window_days, min_passages, "
                     "hysteresis, severity, train_type) VALUES "
                     "(1, 'C_v level', 'level', 'c_v', 8e-3, 2, 6, 0.8, 'warning', 'X2'), "
                     "(2, 'Saturated', 'saturation', NULL, 0.5, 2, 6, 0.8, 'critical', NULL)")
        conn.execute("INSERT INTO notification_channels (channel_id, name, kind, min_severity, url, secret_env) "
                     "VALUES (1, 'hook', 'webhook', 'info', 'http://127.0.0.1:9/railcm', 'RAILCM_TEST_HOOK_KEY')")
        conn.execute("INSERT INTO notification_channels (channel_id, name, kind, min_severity, smtp_host, smtp_port, "
                     "starttls, smtp_user, sender, recipients, secret_file) VALUES (2, 'mail', 'email', 'critical', "
                     "'127.0.0.1', 9, 0, ?, 'railcm@example.org', 'track@example.org, ops@example.org', "
                     "'smtp-password')", (SMTP_USER,))
        cls.add_days(conn, 0, 17)
        cls.refresh1 = json.loads(conn.execute("SELECT cm_refresh()").fetchone()[0])
        cls.level1 = conn.execute("SELECT alert_id FROM alerts WHERE rule_id = 1").fetchone()[0]
        cls.saturation = conn.execute("SELECT alert_id FROM alerts WHERE rule_id = 2").fetchone()[0]
        # Acknowledged and commented while open: it still closes by its hysteresis.
        conn.execute("SELECT cm_alert_ack(?, 'anna', 'crew booked')", (cls.level1,))
        conn.execute("SELECT cm_alert_comment(?, 'bo', 'speed restriction 40 km/h')", (cls.level1,))
        cls.add_days(conn, 17, 40)
        cls.refresh2 = json.loads(conn.execute("SELECT cm_refresh()").fetchone()[0])
        conn.execute("SELECT cm_alert_ack(?, 'carl', 'closed after grinding')", (cls.level1,))
        conn.close()

    @classmethod
    def add_days(cls, conn, first, last):
        version = method_version()
        conn.execute("BEGIN")
        for day in range(first, last):
            for k in range(8):
                pid = day * 8 + k + 1
                saturated = 14 <= day < 18
                c_v = 10e-3 if (10 <= day < 20 or 28 <= day < 32) else 5e-3
                c_v *= 1 + 0.01 * ((k % 3) - 1)
                conn.execute("INSERT INTO passages (passage_id, crossing_id, t_start, fs, accel) "
                             "VALUES (?, 'X', ?, 2000, x'')", (pid, T0 + day * DAY + 1800 + k * 10800))
                conn.execute("INSERT INTO passage_metrics (passage_id, method_version, train_type, saturated, speed, "
                             "c_u, c_v, c_a) VALUES (?, ?, 'X2', ?, 44.4, ?, ?, ?)",
                             (pid, version, int(saturated), None if saturated else c_v / 500,
                              None if saturated else c_v, None if saturated else c_v * 600))
        conn.execute("COMMIT")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    # ---- helpers ----

    def copy(self, name, hook_port, smtp_port):
        db = os.path.join(self.tmp, name + ".db")
        shutil.copy(self.db, db)
        conn = sqlite3.connect(db)
        conn.execute("UPDATE notification_channels SET url = ? WHERE name = 'hook'",
                     ("http://127.0.0.1:%d/railcm?crossing=all" % hook_port,))
        conn.execute("UPDATE notification_channels SET smtp_port = ? WHERE name = 'mail'", (smtp_port,))
        conn.commit()
        conn.close()
        return db

    def notify(self, db, *args, env=None, timeout=30):
        proc = subprocess.run([sys.executable, NOTIFY, "--db", db, "--secrets-dir", self.secrets_dir] + list(args),
                              capture_output=True, text=True, timeout=timeout, env=env or SENDER_ENV)
        self.logs.append(proc.stderr + proc.stdout)
        self.assertNotIn("Traceback", proc.stderr)
        return proc

    def setUp(self):
        self.logs = []
        self.servers = []

    def tearDown(self):
        for server in self.servers:
            server.stop()

    def start_servers(self, hook_port, smtp_port):
        hook, mail = Hook(hook_port), Mail(smtp_port)
        self.servers += [hook, mail]
        return hook, mail

    def outbox(self, db):
        conn = sqlite3.connect(db)
        rows = conn.execute("SELECT o.idempotency_key, c.name, o.alert_id, o.event_id, o.attempts, o.delivered_at, "
                            "o.last_error FROM notification_outbox AS o JOIN notification_channels AS c "
                            "USING (channel_id) ORDER BY o.event_id, o.channel_id").fetchall()
        conn.close()
        return rows

    def assert_everything_delivered_once(self, db, hook, mail, repeated=()):
        """Every outbox row delivered; each server got each of its channel's keys, the keys in
        `repeated` exactly twice and every other exactly once; events of an alert in order."""
        rows = self.outbox(db)
        self.assertTrue(rows)
        self.assertEqual([r for r in rows if r[5] is None], [], "undelivered rows")
        for server, channel in ((hook, "hook"), (mail, "mail")):
            expected = [r[0] for r in rows if r[1] == channel]
            got = server.keys()
            self.assertEqual(sorted(set(got)), sorted(expected), channel)
            counts = {k: got.count(k) for k in set(got)}
            self.assertEqual({k for k, n in counts.items() if n > 1}, {k for k in repeated if k in expected},
                             "%s: repeats %r" % (channel, counts))
            self.assertTrue(all(n <= 2 for n in counts.values()), counts)
            event_of = {r[0]: (r[2], r[3]) for r in rows}
            last = {}
            for key in dict.fromkeys(got):  # first arrivals, in order
                alert, event = event_of[key]
                self.assertGreater(event, last.get(alert, 0), "%s: alert %d out of order" % (channel, alert))
                last[alert] = event
        return rows

    def assert_no_secret_anywhere(self, db):
        conn = sqlite3.connect(db)
        dump = "\n".join(conn.iterdump())
        for (view,) in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'view'").fetchall():
            dump += repr(conn.execute('SELECT * FROM "%s"' % view).fetchall())
        conn.close()
        for secret in (HOOK_SECRET, SMTP_PASSWORD):
            self.assertNotIn(secret, dump)
            for log in self.logs:
                self.assertNotIn(secret, log)

    # ---- the history ----

    def events(self, alert_id):
        conn = sqlite3.connect(self.db)
        rows = conn.execute("SELECT kind, time, severity, who, comment, alert_open, escalated_by, unit, value "
                            "FROM v_alert_history WHERE alert_id = ? ORDER BY event_id", (alert_id,)).fetchall()
        conn.close()
        return rows

    def test_refresh_and_acknowledgements_write_the_history(self):
        self.assertEqual((self.refresh1["alerts_opened"], self.refresh2["alerts_closed"]), (2, 3),
                         (self.refresh1, self.refresh2))
        conn = sqlite3.connect(self.db)
        alerts = conn.execute("SELECT alert_id, rule_id, opened_at, closed_at, unit, acknowledged_by FROM alerts "
                              "ORDER BY alert_id").fetchall()
        self.assertEqual(len(alerts), 3, alerts)
        level1, saturation, level2 = alerts
        self.assertEqual((level1[0], saturation[0]), (self.level1, self.saturation))
        self.assertEqual([a[1] for a in alerts], [1, 2, 1], "the relapse is a new episode of rule 1")
        self.assertEqual([(a[2], a[3]) for a in alerts],
                         [(T0 + 12 * DAY, T0 + 22 * DAY), (T0 + 16 * DAY, T0 + 20 * DAY),
                          (T0 + 30 * DAY, T0 + 34 * DAY)])
        self.assertEqual([a[4] for a in alerts], ["m/s", "share", "m/s"])
        self.assertEqual(level1[5], "anna", "the first acknowledgement stays on the alert")

        history = self.events(self.level1)
        self.assertEqual([h[0] for h in history],
                         ["opened", "escalated", "acknowledged", "commented", "closed", "acknowledged"])
        opened, escalated, ack1, comment, closed, ack2 = history
        self.assertEqual(opened[1:3], (T0 + 12 * DAY, "warning"))
        self.assertAlmostEqual(opened[8], 10e-3, places=6)
        self.assertEqual(escalated[1:3], (T0 + 16 * DAY, "critical"))
        self.assertEqual(escalated[6], self.saturation)
        self.assertEqual((ack1[3], ack1[4], ack1[5]), ("anna", "crew booked", 1))
        self.assertEqual((comment[3], comment[4], comment[5]), ("bo", "speed restriction 40 km/h", 1))
        self.assertEqual((closed[1], closed[5]), (T0 + 22 * DAY, 0))
        self.assertLess(closed[8], 8e-3 * 0.8, "closed by its hysteresis")
        self.assertEqual((ack2[3], ack2[4], ack2[5]), ("carl", "closed after grinding", 0), "recorded after its close")
        self.assertTrue(all(h[7] == "m/s" for h in history))
        self.assertLess(abs(ack2[1] - time.time()), 600, "an acknowledgement's time is the wall clock")
        self.assertEqual([h[0] for h in self.events(self.saturation)], ["opened", "closed"])
        self.assertEqual([h[0] for h in self.events(level2[0])], ["opened", "closed"], "no escalation: none open")

        acks = conn.execute("SELECT alert_id, who, was_open FROM v_alert_acknowledgements ORDER BY time").fetchall()
        self.assertEqual(acks, [(self.level1, "anna", 1), (self.level1, "carl", 0)])
        # One outbox row per event and channel that takes its severity: the webhook every event,
        # the critical-only mail the escalation and the saturation alert's two.
        per_channel = conn.execute("SELECT c.name, e.kind, e.severity FROM notification_outbox AS o "
                                   "JOIN notification_channels AS c USING (channel_id) JOIN alert_events AS e "
                                   "USING (event_id) ORDER BY o.event_id").fetchall()
        n_events = conn.execute("SELECT count(*) FROM alert_events").fetchone()[0]
        self.assertEqual(n_events, 10)
        self.assertEqual(len([r for r in per_channel if r[0] == "hook"]), n_events)
        self.assertEqual(sorted(r[1] for r in per_channel if r[0] == "mail"), ["closed", "escalated", "opened"])
        self.assertTrue(all(r[2] == "critical" for r in per_channel if r[0] == "mail"))
        states = conn.execute("SELECT state, count(*) FROM v_notification_deliveries GROUP BY state").fetchall()
        self.assertEqual(dict(states), {"queued": 5, "waiting": 8}, "first event of each alert and channel queued")
        conn.close()

    def test_acknowledgement_errors_and_transactions(self):
        db = os.path.join(self.tmp, "ack.db")
        shutil.copy(self.db, db)
        conn = connect(db, autocommit=True)
        count = "SELECT (SELECT count(*) FROM alert_events) || '/' || (SELECT count(*) FROM notification_outbox)"
        before = conn.execute(count).fetchone()[0]
        for sql, params, message, code in (
                ("SELECT cm_alert_ack(?, 'anna', 'seen')", (999,),
                 "cm_alert_ack: argument 1 (alert_id) = 999 names no alert (alerts.alert_id)", sqlite3.SQLITE_ERROR),
                ("SELECT cm_alert_comment(?, 'anna', ?)", (self.level1, "x" * 10001),
                 "cm_alert_comment: argument 3 (comment) holds 10001 bytes, above the maximum of 10000",
                 sqlite3.SQLITE_TOOBIG),
                ("SELECT cm_alert_ack(?, ?)", (self.level1, " "),
                 "cm_alert_ack: argument 2 (who) must not be empty, found ' '", sqlite3.SQLITE_ERROR),
                ("SELECT cm_alert_ack(?, 'a\nb')", (self.level1,),
                 "cm_alert_ack: argument 2 (who) must not hold control characters, found byte 10", sqlite3.SQLITE_ERROR),
                ("SELECT cm_alert_ack('1', 'anna')", (),
                 "cm_alert_ack: argument 1 (alert_id) must be an integer, found TEXT", sqlite3.SQLITE_ERROR)):
            with self.assertRaises(sqlite3.Error) as failed:
                conn.execute(sql, params).fetchall()
            self.assertEqual(str(failed.exception), message)
            self.assertEqual(failed.exception.sqlite_errorcode & 0xff, code, message)
        self.assertIsNone(conn.execute("SELECT cm_alert_ack(NULL, 'anna', 'seen')").fetchone()[0])
        self.assertIsNone(conn.execute("SELECT cm_alert_comment(?, 'anna', NULL)", (self.level1,)).fetchone()[0])
        self.assertEqual(conn.execute(count).fetchone()[0], before, "a failed or NULL call writes nothing")
        # Inside the caller's transaction: the event and its outbox rows go with it.
        conn.execute("BEGIN")
        self.assertEqual(conn.execute("SELECT cm_alert_ack(?, 'dora')", (self.saturation,)).fetchone()[0], 1)
        self.assertNotEqual(conn.execute(count).fetchone()[0], before)
        conn.execute("ROLLBACK")
        self.assertEqual(conn.execute(count).fetchone()[0], before)
        self.assertEqual(conn.execute("SELECT cm_alert_ack(?, 'dora')", (self.saturation,)).fetchone()[0], 1)
        self.assertEqual(conn.execute("SELECT kind, who, comment, alert_open FROM alert_events "
                                      "ORDER BY event_id DESC LIMIT 1").fetchone(), ("acknowledged", "dora", None, 0))
        self.assertEqual(conn.execute("SELECT count(*) FROM notification_outbox WHERE event_id = "
                                      "(SELECT max(event_id) FROM alert_events)").fetchone()[0], 2)
        with self.assertRaises(sqlite3.Error) as refused:  # direct-only: never from a view
            conn.execute("CREATE VIEW ack AS SELECT cm_alert_ack(1, 'x')")
            conn.execute("SELECT * FROM ack").fetchall()
        self.assertIn("unsafe use of cm_alert_ack()", str(refused.exception))
        with self.assertRaises(sqlite3.IntegrityError):
            conn.execute("UPDATE alert_events SET who = 'mallory'")
        conn.close()

    # ---- delivery ----

    def test_servers_down_then_up_lose_nothing_and_duplicate_nothing(self):
        hook_port, smtp_port = free_port(), free_port()
        db = self.copy("down-up", hook_port, smtp_port)
        for _ in range(2):  # nothing listens: refused
            proc = self.notify(db, "--once", "--retry-base", "0.05", "--timeout", "2")
            self.assertEqual(proc.returncode, 1, proc.stderr)
            self.assertIn("Connection refused", proc.stderr)
            time.sleep(0.12)
        rows = self.outbox(db)
        self.assertEqual([r for r in rows if r[5] is not None], [], "nothing delivered")
        tried = [r for r in rows if r[4] > 0]
        self.assertEqual(sorted({r[1] for r in tried}), ["hook", "mail"])
        self.assertTrue(all(r[4] == 2 and "Connection refused" in r[6] for r in tried), tried)
        hook, mail = self.start_servers(hook_port, smtp_port)
        time.sleep(0.25)  # past the second back-off (0.1 s)
        proc = self.notify(db, "--once", "--retry-base", "0.05", "--timeout", "5")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        rows = self.assert_everything_delivered_once(db, hook, mail)
        self.assertTrue(all(r[6] is None for r in rows))
        # What arrived: signed bodies that verify with the key, the same key in body and header.
        conn = sqlite3.connect(db)
        kinds = dict(conn.execute("SELECT o.idempotency_key, e.kind FROM notification_outbox AS o "
                                  "JOIN alert_events AS e USING (event_id)").fetchall())
        conn.close()
        for request in hook.received:
            expected = "sha256=" + hmac.new(HOOK_SECRET.encode(), request["body"], hashlib.sha256).hexdigest()
            self.assertTrue(hmac.compare_digest(request["signature"], expected))
            body = json.loads(request["body"])
            self.assertEqual(body["idempotency_key"], request["key"])
            self.assertEqual((body["event"]["kind"], request["event"]), (kinds[request["key"]],) * 2)
            self.assertEqual(request["path"], "/railcm?crossing=all")
        for message in mail.messages:
            self.assertEqual(message["message_id"], "<%s@railcm>" % message["key"])
            self.assertEqual(message["to"], ["track@example.org", "ops@example.org"])
            self.assertIn("[railcm] critical: alert", message["subject"])
            self.assertIn(message["key"].encode(), message["body"])
        self.assertTrue(mail.logins and all(mail.logins), "logged in with the password from the secrets file")
        # Nothing more to send.
        sent = (len(hook.received), len(mail.messages))
        proc = self.notify(db, "--once", "--retry-base", "0.05")
        self.assertEqual((proc.returncode, proc.stderr), (0, ""))
        self.assertEqual((len(hook.received), len(mail.messages)), sent)
        self.assert_no_secret_anywhere(db)

    def test_timeout_after_the_server_received_repeats_with_the_same_key(self):
        hook_port, smtp_port = free_port(), free_port()
        db = self.copy("timeout", hook_port, smtp_port)
        hook, mail = self.start_servers(hook_port, smtp_port)
        hook.delay_first = 1.0  # answers after the sender has given up
        started = time.monotonic()
        proc = self.notify(db, "--once", "--retry-base", "0.05", "--timeout", "0.3")
        self.assertEqual(proc.returncode, 1, proc.stderr)
        self.assertIn("timed out", proc.stderr)
        first = hook.keys()[0]
        self.assertEqual(hook.keys(), [first], "the webhook is not tried again in the same round")
        time.sleep(0.1)
        proc = self.notify(db, "--once", "--retry-base", "0.05", "--timeout", "5")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        rows = self.assert_everything_delivered_once(db, hook, mail, repeated={first})
        self.assertEqual([r[4] for r in rows if r[0] == first], [2])
        self.assertEqual(hook.keys().count(first), 2)
        self.assertLess(time.monotonic() - started, 10)
        self.assert_no_secret_anywhere(db)

    def test_sigkill_while_the_server_holds_the_request_repeats_with_the_same_key(self):
        hook_port, smtp_port = free_port(), free_port()
        db = self.copy("sigkill", hook_port, smtp_port)
        hook, mail = self.start_servers(hook_port, smtp_port)
        hook.hold_first = threading.Event()
        daemon = subprocess.Popen([sys.executable, NOTIFY, "--db", db, "--secrets-dir", self.secrets_dir,
                                   "--interval", "0.2", "--timeout", "5", "--retry-base", "0.05"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=SENDER_ENV)
        try:
            wait_until(lambda: hook.received, 10, "the webhook's first request")
            daemon.send_signal(signal.SIGKILL)
            out, err = daemon.communicate(timeout=10)
        finally:
            if daemon.poll() is None:
                daemon.kill()
                daemon.communicate()
        self.logs.append(out + err)
        hook.hold_first.set()
        first = hook.keys()[0]
        row = [r for r in self.outbox(db) if r[0] == first][0]
        self.assertEqual((row[4], row[5]), (1, None), "the attempt is counted, not marked delivered")
        proc = self.notify(db, "--once", "--retry-base", "0.05", "--timeout", "5")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        rows = self.assert_everything_delivered_once(db, hook, mail, repeated={first})
        self.assertEqual([r[4] for r in rows if r[0] == first], [2])
        self.assert_no_secret_anywhere(db)

    def test_daemon_delivers_new_events_and_stops_on_sigterm(self):
        hook_port, smtp_port = free_port(), free_port()
        db = self.copy("daemon", hook_port, smtp_port)
        hook, mail = self.start_servers(hook_port, smtp_port)
        daemon = subprocess.Popen([sys.executable, NOTIFY, "--db", db, "--secrets-dir", self.secrets_dir,
                                   "--interval", "0.1", "--timeout", "5"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=SENDER_ENV)
        try:
            n = len(self.outbox(db))
            wait_until(lambda: len(hook.received) + len(mail.messages) >= n, 10, "the queued events")
            # A second sender on the same database does nothing while the daemon holds it.
            proc = self.notify(db, "--once")
            self.assertEqual(proc.returncode, 0)
            self.assertIn("another railcm-notify delivers", proc.stderr)
            conn = connect(db, autocommit=True)
            conn.execute("SELECT cm_alert_comment(?, 'erik', 'inspected')", (self.saturation,))
            conn.close()
            # The comment on the critical alert goes to both channels.
            wait_until(lambda: len(hook.received) + len(mail.messages) == n + 2, 10, "the new comment")
            daemon.send_signal(signal.SIGTERM)
            out, err = daemon.communicate(timeout=10)
        finally:
            if daemon.poll() is None:
                daemon.kill()
                daemon.communicate()
        self.logs.append(out + err)
        self.assertEqual(daemon.returncode, 0, err)
        self.assertIn("stopped", err)
        self.assertEqual(json.loads(hook.received[-1]["body"])["event"]["comment"], "inspected")
        self.assert_everything_delivered_once(db, hook, mail)

    def test_secret_problems_and_hostile_rows_are_errors_without_the_secret(self):
        hook_port, smtp_port = free_port(), free_port()
        db = self.copy("secrets", hook_port, smtp_port)
        hook, mail = self.start_servers(hook_port, smtp_port)
        loose = os.path.join(self.tmp, "loose")
        os.mkdir(loose)
        with open(os.path.join(loose, "smtp-password"), "w") as f:
            f.write(SMTP_PASSWORD)
        os.chmod(os.path.join(loose, "smtp-password"), 0o644)
        env = {k: v for k, v in SENDER_ENV.items() if k != "RAILCM_TEST_HOOK_KEY"}
        proc = subprocess.run([sys.executable, NOTIFY, "--db", db, "--secrets-dir", loose, "--once",
                               "--retry-base", "0.01"],
                              capture_output=True, text=True, timeout=30, env=env)
        self.logs.append(proc.stderr)
        self.assertEqual(proc.returncode, 1)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertIn("environment variable RAILCM_TEST_HOOK_KEY is not set", proc.stderr)
        self.assertIn("readable or writable by others (mode 644): chmod 600 it", proc.stderr)
        self.assertEqual((hook.received, mail.messages), ([], []))
        conn = sqlite3.connect(db)
        errors = {r[0] for r in conn.execute("SELECT last_error FROM notification_outbox WHERE attempts > 0")}
        self.assertEqual(len(errors), 2, errors)
        # A row from a hostile database: a comment longer than the sender reads.
        conn.execute("INSERT INTO alert_events (alert_id, kind, t, recorded_at, who, comment, severity, alert_open) "
                     "VALUES (?, 'commented', 0, 0, 'x', ?, 'info', 1)", (self.saturation, "y" * 70000))
        conn.commit()
        conn.close()
        time.sleep(0.05)
        proc = self.notify(db, "--once", "--retry-base", "0.01")
        self.assertEqual(proc.returncode, 1)
        self.assertIn("holds a value longer than 65536 bytes", proc.stderr)
        self.assertEqual(len(mail.messages), 3)
        # A channel that asks for STARTTLS of a server without it: refused, the password unsent.
        conn = connect(db, autocommit=True)
        conn.execute("INSERT INTO notification_channels (name, kind, min_severity, smtp_host, smtp_port, starttls, "
                     "smtp_user, sender, recipients, secret_file) VALUES ('mail-tls', 'email', 'critical', "
                     "'127.0.0.1', ?, 1, ?, 'railcm@example.org', 'ops@example.org', 'smtp-password')",
                     (smtp_port, SMTP_USER))
        conn.execute("SELECT cm_alert_comment(?, 'erik', 'inspected')", (self.saturation,))
        conn.close()
        logins = len(mail.logins)
        proc = self.notify(db, "--once", "--retry-base", "0.01")
        self.assertEqual(proc.returncode, 1)
        self.assertIn("STARTTLS extension not supported by server", proc.stderr)
        self.assertEqual(len(mail.messages), 4, "the plain channel still delivers")
        self.assertEqual(len(mail.logins), logins + 1)
        self.assert_no_secret_anywhere(db)

    def test_a_planted_trigger_does_not_run_with_the_senders_powers(self):
        """trusted_schema off: a trigger on the outbox that calls load_extension() or
        fts3_tokenizer() fails the sender's write, which it reports (nothing sent); a trigger of
        constants is the control that runs."""
        hook_port, smtp_port = free_port(), free_port()
        hook, mail = self.start_servers(hook_port, smtp_port)
        for label, expr in (("control", "'control'"), ("load_extension", "load_extension('%s')" % EXT[:-3]),
                            ("fts3_tokenizer", "fts3_tokenizer('simple')")):
            with self.subTest(label):
                db = self.copy("planted-" + label, hook_port, smtp_port)
                conn = sqlite3.connect(db)
                conn.executescript("CREATE TABLE loot (x); CREATE TRIGGER planted AFTER UPDATE ON notification_outbox "
                                   "BEGIN INSERT INTO loot SELECT %s; END;" % expr)
                conn.close()
                sent = len(hook.received) + len(mail.messages)
                proc = self.notify(db, "--once")
                conn = sqlite3.connect(db)
                loot = conn.execute("SELECT count(*) FROM loot").fetchone()[0]
                conn.close()
                if label == "control":
                    self.assertEqual(proc.returncode, 0, proc.stderr)
                    self.assertGreater(loot, 0)
                else:
                    self.assertEqual(proc.returncode, 1)
                    self.assertIn("unsafe use of %s()" % label, proc.stderr)
                    self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
                    self.assertEqual((loot, len(hook.received) + len(mail.messages)), (0, sent))

    def test_usage_and_unusable_databases(self):
        proc = self.notify(os.path.join(self.tmp, "missing.db"), "--once")
        self.assertEqual(proc.returncode, 2)
        self.assertEqual(proc.stderr.strip().splitlines(), ["railcm-notify: no such database: %s (make it with "
                                                            "sql/schema.sql)" % os.path.join(self.tmp, "missing.db")])
        old = os.path.join(self.tmp, "old.db")
        conn = sqlite3.connect(old)
        conn.execute("CREATE TABLE alerts (alert_id INTEGER PRIMARY KEY)")
        conn.close()
        proc = self.notify(old, "--once")
        self.assertEqual(proc.returncode, 2)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1)
        self.assertIn("lacks notification_outbox (no such table): bring it up to date with sql/schema.sql",
                      proc.stderr)
        proc = self.notify(self.tmp, "--once")
        self.assertEqual((proc.returncode, len(proc.stderr.strip().splitlines())), (2, 1))
        proc = subprocess.run([sys.executable, NOTIFY, "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(proc.returncode, 0)
        self.assertIn("--once", proc.stdout)
        proc = self.notify(old, "--interval", "0")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("is not a positive number of seconds", proc.stderr)


if __name__ == "__main__":
    unittest.main()
