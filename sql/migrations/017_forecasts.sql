-- Migration 17: the forecast of when each crossing's indicator reaches the level of each level
-- and baseline rule (docs/forecast.md states the model). cm_refresh() rewrites the table after
-- evaluating the alert rules, in the same transaction, so that a dashboard's SQLite (which may
-- lack math functions) only reads it, through v_crossing_forecast.
-- One row per sensor and rule: the rule's metric over the comparable passages of its train type
-- since the crossing's last intervention (or the sensor's first passage).
--   level        the level the rule opens at, in unit: a level rule's threshold; a baseline
--                rule's threshold × the median of its baseline period (NULL until that is known);
--   status       'reached', 'forecast', 'not within a year' or 'too little data';
--   date         the day (its start, Unix s, UTC) the trend's median reaches the level;
--   date_low, date_high  the 90 % interval of that day: the days the trend's 95 % and 5 %
--                quantiles reach it (date_high NULL: later than a year ahead); for 'reached', the
--                days from which the filtered median and those quantiles stayed above it;
--   since        the start of the fitted data; origin the last day fitted (its start, Unix s);
--   days         the days with a median that were fitted;
--   value, value_low, value_high  the trend's level at the origin and its 90 % interval, in unit;
--   trend, trend_low, trend_high  its slope at the origin and 90 % interval, unit per 30 d.
CREATE TABLE IF NOT EXISTS crossing_forecasts (
  sensor_id   TEXT NOT NULL,
  rule_id     INTEGER NOT NULL,
  crossing_id TEXT NOT NULL,
  metric      TEXT NOT NULL,
  train_type  TEXT NOT NULL,
  unit        TEXT NOT NULL,
  level       REAL,
  status      TEXT NOT NULL CHECK (status IN ('reached', 'forecast', 'not within a year', 'too little data')),
  date        REAL,
  date_low    REAL,
  date_high   REAL,
  since       REAL,
  origin      REAL,
  days        INTEGER NOT NULL,
  value       REAL,
  value_low   REAL,
  value_high  REAL,
  trend       REAL,
  trend_low   REAL,
  trend_high  REAL,
  computed_at REAL NOT NULL,   -- Unix s, wall clock
  PRIMARY KEY (sensor_id, rule_id)
);
