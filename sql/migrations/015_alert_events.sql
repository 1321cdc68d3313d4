-- Migration 15: every alert's history of events, notification channels and their outbox, and
-- the unit of every alert's value and threshold.
-- An event (opened, escalated, acknowledged, commented, closed) is written in the transaction
-- that makes it: by the rule evaluation of cm_refresh() (opened, escalated, closed) and by
-- cm_alert_ack() and cm_alert_comment(); the trigger below queues it, in the same transaction,
-- for every enabled channel whose severity filter it passes. scripts/railcm-notify delivers the
-- outbox. Secrets are never stored here (a dashboard user reads every table): a channel names the
-- environment variable or the secrets file the sender reads its secret from.
-- Times are Unix seconds, UTC.

-- What an alert's value and threshold are measured in, from its rule: a level rule's metric's
-- unit (c_u, peak_u: m; c_v, peak_v: m/s; c_a, peak_a: m/s²), a trend rule's per 30 days
-- ('m/s per 30 d'), a baseline rule's 'ratio' (to the baseline median), a silence rule's 's', a
-- saturation rule's 'share' (of the window's passages, 0 to 1). Filled in by the trigger below
-- when a row is inserted without one.
ALTER TABLE alerts ADD COLUMN unit TEXT;
UPDATE alerts SET unit = (
  SELECT CASE r.kind
           WHEN 'silence' THEN 's'
           WHEN 'saturation' THEN 'share'
           WHEN 'baseline' THEN 'ratio'
           ELSE CASE WHEN r.metric IN ('c_u', 'peak_u') THEN 'm'
                     WHEN r.metric IN ('c_v', 'peak_v') THEN 'm/s'
                     WHEN r.metric IN ('c_a', 'peak_a') THEN 'm/s²' END
                || CASE WHEN r.kind = 'trend' THEN ' per 30 d' ELSE '' END
         END
    FROM alert_rules AS r WHERE r.rule_id = alerts.rule_id);
CREATE TRIGGER IF NOT EXISTS alert_unit AFTER INSERT ON alerts WHEN NEW.unit IS NULL BEGIN
  UPDATE alerts SET unit = (
    SELECT CASE r.kind
             WHEN 'silence' THEN 's'
             WHEN 'saturation' THEN 'share'
             WHEN 'baseline' THEN 'ratio'
             ELSE CASE WHEN r.metric IN ('c_u', 'peak_u') THEN 'm'
                       WHEN r.metric IN ('c_v', 'peak_v') THEN 'm/s'
                       WHEN r.metric IN ('c_a', 'peak_a') THEN 'm/s²' END
                  || CASE WHEN r.kind = 'trend' THEN ' per 30 d' ELSE '' END
           END
      FROM alert_rules AS r WHERE r.rule_id = NEW.rule_id)
   WHERE alert_id = NEW.alert_id;
END;

-- One row per event of an alert, in the order written (event_id). The alert's crossing, sensor,
-- rule, severity, value, threshold and unit are copied in as they were at the event, so that the
-- history, and a notification repeated later, say what was known then.
--   opened        the rule's value exceeded its threshold (t: the evaluated instant, data time);
--   escalated     an alert of the same crossing opened with a higher severity than every other
--                 open one had (severity: that higher one; escalated_by: the alert that did);
--   acknowledged  cm_alert_ack(): who, comment (t: when, wall clock); also of a closed alert;
--   commented     cm_alert_comment(): who, comment;
--   closed        the value fell below threshold × hysteresis (t: data time; value: that value).
CREATE TABLE IF NOT EXISTS alert_events (
  event_id     INTEGER PRIMARY KEY,
  alert_id     INTEGER NOT NULL REFERENCES alerts (alert_id),
  kind         TEXT NOT NULL CHECK (kind IN ('opened', 'escalated', 'acknowledged', 'commented', 'closed')),
  t            REAL NOT NULL,           -- Unix s: data time for opened/escalated/closed, else wall clock
  recorded_at  REAL NOT NULL,           -- Unix s, wall clock, when the row was written
  who          TEXT,                    -- acknowledged, commented: who
  comment      TEXT,
  severity     TEXT NOT NULL CHECK (severity IN ('info', 'warning', 'critical')),  -- what channels filter on
  escalated_by INTEGER,                 -- an alerts.alert_id
  crossing_id  TEXT,
  sensor_id    TEXT,
  train_type   TEXT,
  rule_id      INTEGER,
  rule_name    TEXT,
  alert_open   INTEGER NOT NULL,        -- 1 while the alert was open at the event (0 from its close on)
  value        REAL,                    -- opened: alerts.value; closed: the value that closed it
  threshold    REAL,
  unit         TEXT,
  CHECK ((kind IN ('acknowledged', 'commented')) = (who IS NOT NULL)),
  CHECK ((kind = 'escalated') = (escalated_by IS NOT NULL))
);
CREATE INDEX IF NOT EXISTS alert_events_by_alert ON alert_events (alert_id, event_id);
-- History is not rewritten; it goes with its alert when the alert is deleted (also on a
-- connection without PRAGMA foreign_keys), undelivered notifications with it.
CREATE TRIGGER IF NOT EXISTS alert_event_kept BEFORE UPDATE ON alert_events BEGIN
  SELECT RAISE(ABORT, 'alert_events: an event is history and is not changed');
END;
CREATE TRIGGER IF NOT EXISTS alert_deleted AFTER DELETE ON alerts BEGIN
  DELETE FROM notification_outbox WHERE event_id IN (SELECT event_id FROM alert_events WHERE alert_id = OLD.alert_id);
  DELETE FROM alert_events WHERE alert_id = OLD.alert_id;
END;

-- Where events go. kind 'webhook': an HTTP(S) POST of the event as JSON to url, signed with
-- HMAC-SHA256 of the body when the channel has a secret. kind 'email': a message through
-- smtp_host:smtp_port (STARTTLS when starttls = 1), from sender to recipients (comma-separated),
-- logging in as smtp_user with the secret as password when smtp_user is set. An event reaches a
-- channel when its severity is at least min_severity (info < warning < critical). The secret is
-- read by the sender, never stored: from the environment variable secret_env (a name RAILCM_...)
-- or from the file secret_file (a name inside the sender's --secrets-dir, mode 600).
CREATE TABLE IF NOT EXISTS notification_channels (
  channel_id   INTEGER PRIMARY KEY,
  name         TEXT NOT NULL UNIQUE,
  kind         TEXT NOT NULL CHECK (kind IN ('webhook', 'email')),
  enabled      INTEGER NOT NULL DEFAULT 1,
  min_severity TEXT NOT NULL DEFAULT 'info' CHECK (min_severity IN ('info', 'warning', 'critical')),
  url          TEXT,                    -- webhook
  smtp_host    TEXT,                    -- email
  smtp_port    INTEGER CHECK (smtp_port IS NULL OR (smtp_port BETWEEN 1 AND 65535)),
  starttls     INTEGER NOT NULL DEFAULT 1 CHECK (starttls IN (0, 1)),
  smtp_user    TEXT,
  sender       TEXT,
  recipients   TEXT,
  secret_env   TEXT CHECK (secret_env IS NULL OR (secret_env GLOB 'RAILCM_?*' AND secret_env NOT GLOB '*[^A-Z0-9_]*'
                                                  AND length(secret_env) <= 64)),
  secret_file  TEXT CHECK (secret_file IS NULL OR (length(secret_file) BETWEEN 1 AND 255
                                                   AND secret_file NOT GLOB '*/*' AND secret_file NOT GLOB '.*')),
  created_at   REAL NOT NULL DEFAULT (unixepoch()),
  CHECK (secret_env IS NULL OR secret_file IS NULL),
  CHECK (kind <> 'webhook' OR (url GLOB 'http://?*' OR url GLOB 'https://?*')),
  CHECK (kind <> 'email' OR (smtp_host IS NOT NULL AND sender IS NOT NULL AND recipients IS NOT NULL)),
  CHECK (kind <> 'email' OR smtp_user IS NULL OR secret_env IS NOT NULL OR secret_file IS NOT NULL)
);

-- A key for this database's events, so that the idempotency keys of two databases never meet.
CREATE TABLE IF NOT EXISTS notification_instance (
  instance_id TEXT NOT NULL
);
INSERT INTO notification_instance (instance_id)
SELECT lower(hex(randomblob(16))) WHERE NOT EXISTS (SELECT 1 FROM notification_instance);

-- One row per event and channel. The sender delivers a channel's rows of one alert in event
-- order (a row waits while an earlier one of its alert and channel is undelivered), counts every
-- attempt before it sends (attempts, last_attempt_at), and sets delivered_at once the server has
-- acknowledged (HTTP 2xx, SMTP 250); after a failure it sets next_attempt_at (exponential
-- back-off) and last_error (never a secret). The same idempotency_key goes with every attempt
-- (HTTP header Idempotency-Key; e-mail Message-ID), so a receiver can drop a repeat.
CREATE TABLE IF NOT EXISTS notification_outbox (
  outbox_id       INTEGER PRIMARY KEY,
  event_id        INTEGER NOT NULL REFERENCES alert_events (event_id),
  channel_id      INTEGER NOT NULL REFERENCES notification_channels (channel_id),
  alert_id        INTEGER NOT NULL,
  idempotency_key TEXT NOT NULL UNIQUE,
  queued_at       REAL NOT NULL,
  attempts        INTEGER NOT NULL DEFAULT 0,
  next_attempt_at REAL NOT NULL DEFAULT 0,
  last_attempt_at REAL,
  delivered_at    REAL,
  last_error      TEXT,
  UNIQUE (event_id, channel_id)
);
CREATE INDEX IF NOT EXISTS notification_outbox_pending ON notification_outbox (channel_id, alert_id, event_id)
  WHERE delivered_at IS NULL;

-- An event is queued for every enabled channel that takes its severity, in its own transaction.
CREATE TRIGGER IF NOT EXISTS alert_event_queued AFTER INSERT ON alert_events BEGIN
  INSERT INTO notification_outbox (event_id, channel_id, alert_id, idempotency_key, queued_at)
  SELECT NEW.event_id, c.channel_id, NEW.alert_id,
         'railcm-' || (SELECT instance_id FROM notification_instance LIMIT 1) || '-' || NEW.event_id || '-' || c.channel_id,
         NEW.recorded_at
    FROM notification_channels AS c
   WHERE c.enabled
     AND (CASE NEW.severity WHEN 'critical' THEN 3 WHEN 'warning' THEN 2 ELSE 1 END)
         >= (CASE c.min_severity WHEN 'critical' THEN 3 WHEN 'warning' THEN 2 ELSE 1 END);
END;
-- A channel with undelivered or delivered rows is disabled (enabled = 0), not deleted.
CREATE TRIGGER IF NOT EXISTS notification_channel_in_use BEFORE DELETE ON notification_channels
WHEN EXISTS (SELECT 1 FROM notification_outbox WHERE channel_id = OLD.channel_id) BEGIN
  SELECT RAISE(ABORT, 'notification_channels: the outbox names this channel; set enabled = 0 instead');
END;
