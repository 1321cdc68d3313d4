-- Views for dashboards: core SQL only, so that Grafana's SQLite plugin and a plain sqlite3
-- shell read them without railcm. railcm_migrate() drops and re-creates them after migrating.

-- Crossing-level views read the crossing's primary sensor (crossings.primary_sensor_id) and, for
-- the indicators, the X2 cabin-car passages that the paper's figures use; each ends with the
-- sensor_id and train_type it covers (train_type NULL: every train). The v_sensor_* views are the
-- same per crossing, sensor and train type. A type's comparable passages are those within ±5 % of
-- its reference speed at the crossing (v_reference_speeds).

-- The speed each train type is compared near at each crossing: a crossing_reference_speeds row,
-- else for 'X2' the line speed and for another type min(line speed, train_types.reference_speed);
-- source says which (NULL with speed NULL: no comparable passages).
DROP VIEW IF EXISTS v_reference_speeds;
CREATE VIEW v_reference_speeds AS
WITH types AS (SELECT 'X2' AS train_type UNION SELECT train_type_id FROM train_types
               UNION SELECT train_type FROM crossing_reference_speeds)
SELECT c.crossing_id, t.train_type,
       coalesce(o.speed, CASE WHEN t.train_type = 'X2' THEN c.line_speed ELSE min(c.line_speed, tt.reference_speed) END) AS speed,
       CASE WHEN o.speed IS NOT NULL THEN 'crossing'
            WHEN c.line_speed IS NULL THEN NULL
            WHEN t.train_type = 'X2' OR c.line_speed <= tt.reference_speed THEN 'line_speed'
            WHEN tt.reference_speed IS NOT NULL THEN 'train_type' END AS source
FROM crossings AS c
CROSS JOIN types AS t
LEFT JOIN crossing_reference_speeds AS o ON o.crossing_id = c.crossing_id AND o.train_type = t.train_type
LEFT JOIN train_types AS tt ON tt.train_type_id = t.train_type;

-- Per crossing: passages, measurable X2 cabin-car passages, saturated share, mean speed (over
-- every passage of the primary sensor), X2 indicators: rounded in display units (km/h, mm, µm,
-- mm/s, m/s²) and, unrounded, in SI units (m/s, m, m/s, m/s²).
DROP VIEW IF EXISTS v_crossing_summary;
CREATE VIEW v_crossing_summary AS
SELECT c.crossing_id,
       c.design,
       count(p.passage_id)                                          AS passages,
       sum(m.train_type = 'X2' AND m.c_v IS NOT NULL)               AS x2_measured,
       round(avg(coalesce(m.saturated, 0)), 3)                      AS saturated_share,
       round(avg(m.speed) * 3.6, 1)                                 AS mean_speed_kmh,
       round(avg(CASE WHEN m.train_type = 'X2' THEN m.peak_u END) * 1e3, 3) AS peak_u_mm,
       round(avg(CASE WHEN m.train_type = 'X2' THEN m.c_u END) * 1e6, 2)    AS c_u_um,
       round(avg(CASE WHEN m.train_type = 'X2' THEN m.c_v END) * 1e3, 3)    AS c_v_mm_s,
       round(avg(CASE WHEN m.train_type = 'X2' THEN m.c_a END), 2)          AS c_a_m_s2,
       avg(m.speed)                                                 AS mean_speed,
       avg(CASE WHEN m.train_type = 'X2' THEN m.peak_u END)         AS peak_u,
       avg(CASE WHEN m.train_type = 'X2' THEN m.c_u END)            AS c_u,
       avg(CASE WHEN m.train_type = 'X2' THEN m.c_v END)            AS c_v,
       avg(CASE WHEN m.train_type = 'X2' THEN m.c_a END)            AS c_a,
       c.primary_sensor_id                                          AS sensor_id,
       'X2'                                                         AS train_type
FROM crossings AS c
LEFT JOIN passages AS p ON p.crossing_id = c.crossing_id AND p.sensor_id = c.primary_sensor_id
LEFT JOIN passage_metrics AS m ON m.passage_id = p.passage_id
GROUP BY c.crossing_id
ORDER BY avg(CASE WHEN m.train_type = 'X2' THEN m.c_v END) DESC;

-- Daily rollups per crossing, sensor and train type, with the interventions of the day and the
-- type's reference speed. Time columns are Unix seconds (Grafana reads them as time).
DROP VIEW IF EXISTS v_sensor_daily;
CREATE VIEW v_sensor_daily AS
SELECT d.crossing_id, d.sensor_id, d.train_type,
       d.day AS time,
       d.passages,
       d.comparable,
       round(CAST(d.saturated AS REAL) / d.passages, 4) AS saturated_share,
       d.speed_mean,
       d.c_u_mean, d.c_u_median, d.c_u_p95,
       d.c_v_mean, d.c_v_median, d.c_v_p95,
       d.c_a_mean, d.c_a_median, d.c_a_p95,
       d.peak_u_mean,
       (SELECT r.speed FROM v_reference_speeds AS r
        WHERE r.crossing_id = d.crossing_id AND r.train_type = d.train_type) AS reference_speed,
       (SELECT group_concat(kind, ',') FROM maintenance_log AS ml
        WHERE ml.crossing_id = d.crossing_id AND ml.t >= d.day AND ml.t < d.day + 86400) AS interventions
FROM crossing_daily AS d;

-- Daily statistics per crossing: the primary sensor's passages and saturated share (every train)
-- and its X2 indicators, with the interventions of the day. SI units (speed m/s, c_u and peak_u
-- m, c_v m/s, c_a m/s²), and the same in display units in the columns named for them (km/h, µm,
-- mm/s, m/s², mm).
DROP VIEW IF EXISTS v_crossing_daily;
CREATE VIEW v_crossing_daily AS
SELECT d.crossing_id,
       d.day AS time,
       d.passages,
       coalesce(x.comparable, 0) AS comparable,
       round(CAST(d.saturated AS REAL) / d.passages, 4) AS saturated_share,
       x.speed_mean,
       x.c_u_mean, x.c_u_median, x.c_u_p95,
       x.c_v_mean, x.c_v_median, x.c_v_p95,
       x.c_a_mean, x.c_a_median, x.c_a_p95,
       x.peak_u_mean,
       (SELECT group_concat(kind, ',') FROM maintenance_log AS ml
        WHERE ml.crossing_id = d.crossing_id AND ml.t >= d.day AND ml.t < d.day + 86400) AS interventions,
       x.speed_mean * 3.6 AS speed_mean_kmh,
       x.c_u_mean * 1e6 AS c_u_mean_um, x.c_u_median * 1e6 AS c_u_median_um, x.c_u_p95 * 1e6 AS c_u_p95_um,
       x.c_v_mean * 1e3 AS c_v_mean_mm_s, x.c_v_median * 1e3 AS c_v_median_mm_s, x.c_v_p95 * 1e3 AS c_v_p95_mm_s,
       x.c_a_mean AS c_a_mean_m_s2, x.c_a_median AS c_a_median_m_s2, x.c_a_p95 AS c_a_p95_m_s2,
       x.peak_u_mean * 1e3 AS peak_u_mean_mm,
       d.sensor_id,
       'X2' AS train_type
FROM (SELECT a.crossing_id, a.sensor_id, a.day, sum(a.passages) AS passages, sum(a.saturated) AS saturated
      FROM crossings AS c JOIN crossing_daily AS a ON a.crossing_id = c.crossing_id AND a.sensor_id = c.primary_sensor_id
      GROUP BY a.crossing_id, a.sensor_id, a.day) AS d
LEFT JOIN crossing_daily AS x
       ON x.crossing_id = d.crossing_id AND x.sensor_id = d.sensor_id AND x.day = d.day AND x.train_type = 'X2';

-- Latest state per crossing, sensor and train type: the sensor's last day with passages, the
-- last 7 days of the type's rollups, and the open alerts of the sensor and type. Each sensor's
-- last day is one seek in crossing_daily's primary key and its 7 days one range.
DROP VIEW IF EXISTS v_sensor_latest;
CREATE VIEW v_sensor_latest AS
WITH last AS (SELECT s.crossing_id, s.sensor_id,
                     (SELECT max(d.day) FROM crossing_daily AS d
                      WHERE d.crossing_id = s.crossing_id AND d.sensor_id = s.sensor_id) AS day
              FROM sensors AS s),
     recent AS (
       SELECT d.crossing_id, d.sensor_id, d.train_type, last.day AS last_day, sum(d.passages) AS passages,
              sum(d.saturated) AS saturated, sum(d.comparable) AS comparable,
              sum(d.c_v_median * d.comparable) / nullif(sum(CASE WHEN d.c_v_median IS NOT NULL THEN d.comparable END), 0) AS c_v,
              sum(d.c_a_median * d.comparable) / nullif(sum(CASE WHEN d.c_a_median IS NOT NULL THEN d.comparable END), 0) AS c_a,
              sum(d.c_u_median * d.comparable) / nullif(sum(CASE WHEN d.c_u_median IS NOT NULL THEN d.comparable END), 0) AS c_u
       FROM last JOIN crossing_daily AS d
         ON d.crossing_id = last.crossing_id AND d.sensor_id = last.sensor_id AND d.day > last.day - 7 * 86400
       GROUP BY d.crossing_id, d.sensor_id, d.train_type)
SELECT r.crossing_id, r.sensor_id, r.train_type, c.design,
       (SELECT v.speed FROM v_reference_speeds AS v
        WHERE v.crossing_id = r.crossing_id AND v.train_type = r.train_type) AS reference_speed,
       r.last_day,
       r.passages AS passages_7d,
       r.comparable AS comparable_7d,
       round(CAST(r.saturated AS REAL) / nullif(r.passages, 0), 4) AS saturated_share_7d,
       r.c_u AS c_u_7d, r.c_v AS c_v_7d, r.c_a AS c_a_7d,
       (SELECT count(*) FROM alerts AS a WHERE a.sensor_id = r.sensor_id AND a.train_type = r.train_type
                                          AND a.closed_at IS NULL) AS open_alerts
FROM recent AS r JOIN crossings AS c USING (crossing_id);

-- Per train type, its sensors worst first, as v_crossing_ranking.
DROP VIEW IF EXISTS v_sensor_ranking;
CREATE VIEW v_sensor_ranking AS
SELECT train_type,
       row_number() OVER (PARTITION BY train_type ORDER BY coalesce(saturated_share_7d, 0) > 0.5 DESC,
                                                            coalesce(c_v_7d, -1) DESC) AS rank,
       crossing_id, sensor_id, design, c_v_7d, c_a_7d, c_u_7d, saturated_share_7d, comparable_7d, open_alerts
FROM v_sensor_latest;

-- Latest state per crossing: its primary sensor's last day with passages, the last 7 days of
-- rollups (passages and saturated share of every train, the X2 indicators: SI, and in µm, mm/s
-- and m/s² in the columns named so), and the open alerts of that sensor for X2 or every train.
-- Each crossing's last day is one seek in crossing_daily's primary key and its 7 days one range,
-- so that the view costs no scan of the years of rollups (docs/benchmarks.md).
DROP VIEW IF EXISTS v_crossing_latest;
CREATE VIEW v_crossing_latest AS
WITH last AS (SELECT c.crossing_id, c.primary_sensor_id AS sensor_id,
                     (SELECT max(d.day) FROM crossing_daily AS d
                      WHERE d.crossing_id = c.crossing_id AND d.sensor_id = c.primary_sensor_id) AS day
              FROM crossings AS c),
     recent AS (
       SELECT d.crossing_id, sum(d.passages) AS passages, sum(d.saturated) AS saturated,
              coalesce(sum(CASE WHEN d.train_type = 'X2' THEN d.comparable END), 0) AS comparable,
              sum(CASE WHEN d.train_type = 'X2' THEN d.c_v_median * d.comparable END) /
                nullif(sum(CASE WHEN d.train_type = 'X2' AND d.c_v_median IS NOT NULL THEN d.comparable END), 0) AS c_v,
              sum(CASE WHEN d.train_type = 'X2' THEN d.c_a_median * d.comparable END) /
                nullif(sum(CASE WHEN d.train_type = 'X2' AND d.c_a_median IS NOT NULL THEN d.comparable END), 0) AS c_a,
              sum(CASE WHEN d.train_type = 'X2' THEN d.c_u_median * d.comparable END) /
                nullif(sum(CASE WHEN d.train_type = 'X2' AND d.c_u_median IS NOT NULL THEN d.comparable END), 0) AS c_u
       FROM last JOIN crossing_daily AS d
         ON d.crossing_id = last.crossing_id AND d.sensor_id = last.sensor_id AND d.day > last.day - 7 * 86400
       GROUP BY d.crossing_id)
SELECT c.crossing_id, c.design, c.line_speed,
       last.day AS last_day,
       (SELECT max(t_start) FROM passages AS p WHERE p.sensor_id = c.primary_sensor_id) AS last_passage,
       recent.passages AS passages_7d,
       recent.comparable AS comparable_7d,
       round(CAST(recent.saturated AS REAL) / nullif(recent.passages, 0), 4) AS saturated_share_7d,
       recent.c_u AS c_u_7d, recent.c_v AS c_v_7d, recent.c_a AS c_a_7d,
       -- An alert naming no sensor or type (written by hand) is the crossing's.
       (SELECT count(*) FROM alerts AS a WHERE a.crossing_id = c.crossing_id
                                          AND coalesce(a.sensor_id, c.primary_sensor_id) = c.primary_sensor_id
                                          AND coalesce(a.train_type, 'X2') = 'X2' AND a.closed_at IS NULL) AS open_alerts,
       recent.c_u * 1e6 AS c_u_7d_um, recent.c_v * 1e3 AS c_v_7d_mm_s, recent.c_a AS c_a_7d_m_s2,
       c.primary_sensor_id AS sensor_id,
       'X2' AS train_type
FROM crossings AS c
LEFT JOIN last USING (crossing_id)
LEFT JOIN recent USING (crossing_id);

-- Ranking, worst first. A crossing whose passages mostly saturate (the sensor's range is
-- exceeded: the paper's VAD 131) ranks above every measurable one, however few passages it has
-- left to measure; then by C_v over the last 7 days. The design is shown beside: an EV-60E
-- panel reads lower than a UIC60 one with the same geometry (the paper's Figure 11). Indicators
-- in SI and in µm, mm/s and m/s² (the columns named so); last_day the crossing's last day (Unix s).
DROP VIEW IF EXISTS v_crossing_ranking;
CREATE VIEW v_crossing_ranking AS
SELECT row_number() OVER (ORDER BY coalesce(saturated_share_7d, 0) > 0.5 DESC,
                                   coalesce(c_v_7d, -1) DESC) AS rank,
       crossing_id, design, c_v_7d, c_a_7d, c_u_7d, saturated_share_7d, comparable_7d, open_alerts,
       c_v_7d_mm_s, c_a_7d_m_s2, c_u_7d_um, last_day,
       sensor_id, train_type
FROM v_crossing_latest;

-- The 20 measurable passages of each crossing, sensor and train type closest to the type's
-- reference speed, within ±5 % (the paper's section 6 selection, for every type). Each one's 20
-- come from an ORDER BY ... LIMIT 20 over its own passages (a bounded sort), and only those 20
-- are ranked: a window over all of a year's passages cost 100 ms a crossing (docs/benchmarks.md).
-- CROSS JOIN keeps the sensor and type outermost, so that the passages are fetched by passage_id
-- from the list.
DROP VIEW IF EXISTS v_sensor_closest_passages;
CREATE VIEW v_sensor_closest_passages AS
SELECT * FROM (
  SELECT s.crossing_id, s.sensor_id, r.train_type, p.passage_id, p.t_start AS time, m.speed,
         r.speed AS reference_speed, m.c_u, m.c_v, m.c_a, m.peak_u, m.peak_v, m.peak_a,
         row_number() OVER (PARTITION BY s.sensor_id, r.train_type ORDER BY abs(m.speed - r.speed), p.passage_id) AS closeness
  FROM sensors AS s
  CROSS JOIN v_reference_speeds AS r ON r.crossing_id = s.crossing_id AND r.speed > 0
  CROSS JOIN passages AS p ON p.passage_id IN (
    -- The reference speed again, from tables of this subquery: its ORDER BY cannot name r. They
    -- are joined on the outer row's keys, so that the sensor's index alone finds the passages.
    SELECT p2.passage_id
    FROM passages AS p2
    JOIN passage_metrics AS m2 USING (passage_id)
    JOIN crossings AS c2 ON c2.crossing_id = s.crossing_id
    LEFT JOIN crossing_reference_speeds AS o2 ON o2.crossing_id = s.crossing_id AND o2.train_type = r.train_type
    LEFT JOIN train_types AS t2 ON t2.train_type_id = r.train_type
    WHERE p2.sensor_id = s.sensor_id
      AND m2.saturated = 0 AND m2.train_type = r.train_type AND m2.c_v IS NOT NULL
      AND abs(m2.speed / r.speed - 1) <= 0.05
    ORDER BY abs(m2.speed - coalesce(o2.speed, CASE WHEN m2.train_type = 'X2' THEN c2.line_speed
                                                    ELSE min(c2.line_speed, t2.reference_speed) END)), p2.passage_id
    LIMIT 20)
  CROSS JOIN passage_metrics AS m ON m.passage_id = p.passage_id)
WHERE closeness <= 20;

-- The 20 measurable X2 cabin-car passages of each crossing's primary sensor closest to its X2
-- reference speed (the line speed), within ±5 % (the paper's section 6 selection), as above.
DROP VIEW IF EXISTS v_closest_passages;
CREATE VIEW v_closest_passages AS
SELECT * FROM (
  SELECT c.crossing_id, p.passage_id, p.t_start AS time, m.speed, c.line_speed,
         m.c_u, m.c_v, m.c_a, m.peak_u, m.peak_v, m.peak_a,
         row_number() OVER (PARTITION BY c.crossing_id ORDER BY abs(m.speed - coalesce(o.speed, c.line_speed)),
                                                                p.passage_id) AS closeness,
         c.primary_sensor_id AS sensor_id, 'X2' AS train_type, coalesce(o.speed, c.line_speed) AS reference_speed
  FROM crossings AS c
  LEFT JOIN crossing_reference_speeds AS o ON o.crossing_id = c.crossing_id AND o.train_type = 'X2'
  CROSS JOIN passages AS p ON p.passage_id IN (
    SELECT p2.passage_id
    FROM passages AS p2
    JOIN passage_metrics AS m2 USING (passage_id)
    JOIN crossings AS c2 ON c2.crossing_id = c.crossing_id
    LEFT JOIN crossing_reference_speeds AS o2 ON o2.crossing_id = c.crossing_id AND o2.train_type = 'X2'
    WHERE p2.sensor_id = c.primary_sensor_id
      AND m2.saturated = 0 AND m2.train_type = 'X2' AND m2.c_v IS NOT NULL
      AND abs(m2.speed / coalesce(o2.speed, c2.line_speed) - 1) <= 0.05
    ORDER BY abs(m2.speed - coalesce(o2.speed, c2.line_speed)), p2.passage_id
    LIMIT 20)
  CROSS JOIN passage_metrics AS m ON m.passage_id = p.passage_id)
WHERE closeness <= 20;

-- Every passage of each crossing's primary sensor, every train, with its metrics (NULL where none
-- were computed): what a speed distribution or a scatter plot reads. time is t_start (Unix s);
-- SI units (speed m/s, c_u m, c_v m/s, c_a m/s²), and the same in km/h, µm, mm/s and m/s² in the
-- columns named so; train_type the recognised type ('unknown' when none), last as in the other
-- crossing-level views.
DROP VIEW IF EXISTS v_crossing_passages;
CREATE VIEW v_crossing_passages AS
SELECT p.t_start AS time, c.crossing_id, p.passage_id, m.saturated, m.flags,
       m.speed, m.c_u, m.c_v, m.c_a,
       m.speed * 3.6 AS speed_kmh, m.c_u * 1e6 AS c_u_um, m.c_v * 1e3 AS c_v_mm_s, m.c_a AS c_a_m_s2,
       p.sensor_id, m.train_type
FROM crossings AS c
JOIN passages AS p ON p.sensor_id = c.primary_sensor_id
LEFT JOIN passage_metrics AS m ON m.passage_id = p.passage_id;

-- Share of saturated passages per crossing's primary sensor (every train), over all time and
-- over its last 30 days.
DROP VIEW IF EXISTS v_saturation_share;
CREATE VIEW v_saturation_share AS
WITH days AS (SELECT d.* FROM crossings AS c
              JOIN crossing_daily AS d ON d.crossing_id = c.crossing_id AND d.sensor_id = c.primary_sensor_id),
     last AS (SELECT crossing_id, max(day) AS day FROM days GROUP BY crossing_id)
SELECT d.crossing_id,
       round(CAST(sum(d.saturated) AS REAL) / sum(d.passages), 4) AS saturated_share,
       round(CAST(sum(CASE WHEN d.day > last.day - 30 * 86400 THEN d.saturated END) AS REAL) /
             sum(CASE WHEN d.day > last.day - 30 * 86400 THEN d.passages END), 4) AS saturated_share_30d,
       sum(d.passages) AS passages,
       d.sensor_id,
       NULL AS train_type
FROM days AS d JOIN last USING (crossing_id)
GROUP BY d.crossing_id;

-- The display unit of each unit an alert's value and threshold are in (alerts.unit, migration
-- 15): value × factor is the value in display_unit. mm/s for m/s and µm for m (also per 30 days,
-- a trend's), % for a share, h for s; m/s² and ratios as they are.
DROP VIEW IF EXISTS v_display_units;
CREATE VIEW v_display_units AS
SELECT 'm/s' AS unit, 1e3 AS factor, 'mm/s' AS display_unit
UNION ALL SELECT 'm/s per 30 d', 1e3, 'mm/s per 30 d'
UNION ALL SELECT 'm', 1e6, 'µm'
UNION ALL SELECT 'm per 30 d', 1e6, 'µm per 30 d'
UNION ALL SELECT 'm/s²', 1.0, 'm/s²'
UNION ALL SELECT 'm/s² per 30 d', 1.0, 'm/s² per 30 d'
UNION ALL SELECT 'ratio', 1.0, 'ratio'
UNION ALL SELECT 'share', 100.0, '%'
UNION ALL SELECT 's', 1 / 3600.0, 'h';

-- Open alerts of every sensor, newest first, with their rule, sensor and train type (NULL:
-- every train). value, threshold and last_value are in unit (SI, migration 15); display_value,
-- display_threshold and display_last_value the same in display_unit (mm/s for m/s, µm for m,
-- % for a share, h for s; m/s², ratios as they are; NULL for an alert without a unit).
DROP VIEW IF EXISTS v_alerts_open;
CREATE VIEW v_alerts_open AS
SELECT a.alert_id, a.crossing_id, r.name AS rule, r.kind, r.metric, a.severity,
       a.opened_at AS time, a.value, a.threshold, a.last_value, a.passages,
       a.window_start, a.window_end, a.acknowledged_at, a.acknowledged_by,
       a.sensor_id, a.train_type, a.unit,
       a.value * u.factor AS display_value,
       a.threshold * u.factor AS display_threshold,
       a.last_value * u.factor AS display_last_value,
       u.display_unit
FROM alerts AS a LEFT JOIN alert_rules AS r USING (rule_id)
LEFT JOIN v_display_units AS u ON u.unit = a.unit
WHERE a.closed_at IS NULL
ORDER BY a.opened_at DESC;

-- The levels that each enabled level, baseline, trend and saturation rule compares against, per
-- crossing (its primary sensor), rule and day of that sensor's rollups, computed from the tables
-- as ext/alert_evaluation.cpp computes them, so that the report, a dashboard and an analyst read
-- the numbers the refresh compares with. A day's levels are those of the instant the refresh
-- evaluates it at: its end (UTC), or for the day of the latest passage that passage's time.
--   level       opening_level the threshold, closing_level threshold × hysteresis;
--   baseline    baseline the median of the metric over the comparable passages of the baseline
--               period (baseline_days from the last intervention, or from the sensor's first
--               passage), opening_level threshold × baseline, closing_level × hysteresis; on the
--               days whose window lies after the baseline period, when the period had
--               min_passages comparable passages and a median above 0;
--   trend       trend_level the least-squares line of the window's comparable passages at the
--               instant; opening_level and closing_level the lines through the window's mean
--               point with the slopes threshold and threshold × hysteresis (per 30 days), at the
--               same instant: trend_level is above opening_level exactly when the slope is above
--               the threshold; on the days whose window has min_passages comparable passages;
--   saturation  metric 'saturated_share' (0 to 1, as v_crossing_daily's): opening_level the
--               threshold, closing_level threshold × hysteresis.
-- The rule compares its window's value (level, baseline: the median; trend: the line) with these
-- on the days its window holds min_passages passages. Silence rules have no daily level. SI
-- units, the metric's (c_u, peak_u m; c_v, peak_v m/s; c_a, peak_a m/s²), and beside them the
-- display columns *_mm_s (c_v, peak_v), *_um (c_u, peak_u) and *_m_s2 (c_a, peak_a), NULL for
-- the other metrics. Comparable passages are the rule's train type's, unsaturated, with the
-- metric measured, within ±5 % of the type's reference speed (v_reference_speeds). Trend sums
-- take times from the instant (x = t_start - t), which keeps their squares exact enough.
-- Each layer is a SELECT DISTINCT (its rows are distinct anyway): SQLite does not flatten it,
-- which would compute a correlated subquery again for every use of its column (the whole view:
-- 4.3 s flattened, 0.1 s so, on the demo), and a query's conditions on crossing_id, rule_id and
-- time still reach the rollups' index, so that one crossing's range costs only its own days.
DROP VIEW IF EXISTS v_alert_levels;
CREATE VIEW v_alert_levels AS
WITH evaluated AS (
  SELECT DISTINCT c.crossing_id, c.primary_sensor_id AS sensor_id, d.day AS time, r.rule_id, r.kind,
         CASE WHEN r.kind = 'saturation' THEN 'saturated_share' ELSE r.metric END AS metric,
         r.train_type, r.threshold, r.hysteresis, r.min_passages,
         r.window_days * 86400 AS window_s, r.baseline_days * 86400 AS baseline_s,
         -- The evaluated instant: the day's end, or the latest passage within the time limits
         -- (railcm_limits()) for the day in progress.
         min(d.day + 86400, (SELECT max((SELECT max(p.t_start) FROM passages AS p
                                      WHERE p.sensor_id = s.sensor_id AND p.t_start >= 631152000
                                        AND p.t_start < 4102444800)) FROM sensors AS s)) AS t,
         -- The last intervention up to that instant.
         (SELECT max(ml.t) FROM maintenance_log AS ml
          WHERE ml.crossing_id = c.crossing_id
            AND ml.t <= min(d.day + 86400, (SELECT max((SELECT max(p.t_start) FROM passages AS p
                                                  WHERE p.sensor_id = s.sensor_id AND p.t_start >= 631152000
                                                    AND p.t_start < 4102444800)) FROM sensors AS s))) AS since,
         (SELECT min(p.t_start) FROM passages AS p WHERE p.sensor_id = c.primary_sensor_id) AS first_passage,
         coalesce((SELECT o.speed FROM crossing_reference_speeds AS o
                   WHERE o.crossing_id = c.crossing_id AND o.train_type = r.train_type),
                  CASE WHEN r.train_type = 'X2' THEN c.line_speed
                       ELSE min(c.line_speed, (SELECT tt.reference_speed FROM train_types AS tt
                                               WHERE tt.train_type_id = r.train_type)) END) AS reference_speed
  FROM crossings AS c
  JOIN crossing_daily AS d
    ON d.crossing_id = c.crossing_id AND d.sensor_id = c.primary_sensor_id
   AND d.train_type = (SELECT min(x.train_type) FROM crossing_daily AS x   -- one row per day
                       WHERE x.crossing_id = d.crossing_id AND x.sensor_id = d.sensor_id AND x.day = d.day)
  JOIN alert_rules AS r
    ON r.enabled AND r.kind IN ('level', 'baseline', 'trend', 'saturation')
   AND (r.crossing_id IS NULL OR r.crossing_id = c.crossing_id)
),
windows AS (
  -- The window (window_start, t]: window_days back, cut at the last intervention (a saturation
  -- rule's is not cut); the baseline period (base_start, base_start + baseline_days].
  SELECT DISTINCT e.*,
         CASE WHEN e.kind = 'saturation' OR e.since IS NULL OR e.t - e.window_s > e.since THEN e.t - e.window_s
              ELSE e.since END AS window_start,
         coalesce(e.since, e.first_passage) AS base_start
  FROM evaluated AS e
),
sums AS (
  SELECT DISTINCT w.*,
         CASE WHEN w.kind = 'baseline' AND w.reference_speed > 0 AND w.window_start >= w.base_start + w.baseline_s THEN
           (SELECT count(*) FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.base_start AND p.t_start <= w.base_start + w.baseline_s
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS base_n,
         CASE WHEN w.kind = 'trend' AND w.reference_speed > 0 THEN
           (SELECT count(*) FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.window_start AND p.t_start <= w.t
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS n,
         CASE WHEN w.kind = 'trend' AND w.reference_speed > 0 THEN
           (SELECT sum(p.t_start - w.t) FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.window_start AND p.t_start <= w.t
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS sx,
         CASE WHEN w.kind = 'trend' AND w.reference_speed > 0 THEN
           (SELECT sum((CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END))
            FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.window_start AND p.t_start <= w.t
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS sy,
         CASE WHEN w.kind = 'trend' AND w.reference_speed > 0 THEN
           (SELECT sum((p.t_start - w.t) * (p.t_start - w.t))
            FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.window_start AND p.t_start <= w.t
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS sxx,
         CASE WHEN w.kind = 'trend' AND w.reference_speed > 0 THEN
           (SELECT sum((p.t_start - w.t) *
                        (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                              WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END))
            FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.window_start AND p.t_start <= w.t
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL) END AS sxy
  FROM windows AS w
),
stats AS (
  SELECT DISTINCT w.*,
         -- The median as the refresh takes it: the middle value, or the mean of the two middle ones.
         CASE WHEN w.base_n >= w.min_passages THEN
           (SELECT 0.5 * (min(v) + max(v)) FROM (
              SELECT v, row_number() OVER (ORDER BY v) AS k FROM (
                SELECT (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                      WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) AS v
            FROM passages AS p JOIN passage_metrics AS m USING (passage_id)
            WHERE p.sensor_id = w.sensor_id AND p.t_start > w.base_start AND p.t_start <= w.base_start + w.baseline_s
              AND m.saturated = 0 AND m.train_type = w.train_type AND abs(m.speed / w.reference_speed - 1) <= 0.05
              AND (CASE w.metric WHEN 'c_u' THEN m.c_u WHEN 'c_v' THEN m.c_v WHEN 'c_a' THEN m.c_a WHEN 'peak_u' THEN m.peak_u
                                 WHEN 'peak_v' THEN m.peak_v WHEN 'peak_a' THEN m.peak_a END) IS NOT NULL))
            WHERE k IN ((w.base_n + 1) / 2, (w.base_n + 2) / 2)) END AS base_median,
         CASE WHEN w.n >= w.min_passages AND w.sxx - w.sx * w.sx / w.n > 0 THEN
           (w.sxy - w.sx * w.sy / w.n) / (w.sxx - w.sx * w.sx / w.n) END AS slope
  FROM sums AS w
),
levels AS (
  SELECT crossing_id, rule_id, metric, time,
         CASE WHEN kind = 'baseline' AND base_median > 0 THEN base_median END AS baseline,
         CASE kind WHEN 'level' THEN threshold WHEN 'saturation' THEN threshold
                   WHEN 'baseline' THEN CASE WHEN base_median > 0 THEN threshold * base_median END
                   WHEN 'trend' THEN CASE WHEN slope IS NOT NULL THEN sy / n - threshold / 2592000.0 * sx / n END
         END AS opening_level,
         CASE kind WHEN 'level' THEN threshold * hysteresis WHEN 'saturation' THEN threshold * hysteresis
                   WHEN 'baseline' THEN CASE WHEN base_median > 0 THEN threshold * hysteresis * base_median END
                   WHEN 'trend' THEN CASE WHEN slope IS NOT NULL THEN sy / n - threshold * hysteresis / 2592000.0 * sx / n END
         END AS closing_level,
         CASE WHEN kind = 'trend' AND slope IS NOT NULL THEN sy / n - slope * sx / n END AS trend_level
  FROM stats
)
SELECT crossing_id, rule_id, metric, time, baseline, opening_level, closing_level, trend_level,
       CASE WHEN metric IN ('c_v', 'peak_v') THEN baseline * 1e3 END AS baseline_mm_s,
       CASE WHEN metric IN ('c_v', 'peak_v') THEN opening_level * 1e3 END AS opening_level_mm_s,
       CASE WHEN metric IN ('c_v', 'peak_v') THEN closing_level * 1e3 END AS closing_level_mm_s,
       CASE WHEN metric IN ('c_v', 'peak_v') THEN trend_level * 1e3 END AS trend_level_mm_s,
       CASE WHEN metric IN ('c_u', 'peak_u') THEN baseline * 1e6 END AS baseline_um,
       CASE WHEN metric IN ('c_u', 'peak_u') THEN opening_level * 1e6 END AS opening_level_um,
       CASE WHEN metric IN ('c_u', 'peak_u') THEN closing_level * 1e6 END AS closing_level_um,
       CASE WHEN metric IN ('c_u', 'peak_u') THEN trend_level * 1e6 END AS trend_level_um,
       CASE WHEN metric IN ('c_a', 'peak_a') THEN baseline * 1.0 END AS baseline_m_s2,
       CASE WHEN metric IN ('c_a', 'peak_a') THEN opening_level * 1.0 END AS opening_level_m_s2,
       CASE WHEN metric IN ('c_a', 'peak_a') THEN closing_level * 1.0 END AS closing_level_m_s2,
       CASE WHEN metric IN ('c_a', 'peak_a') THEN trend_level * 1.0 END AS trend_level_m_s2
FROM levels
WHERE opening_level IS NOT NULL;

-- Reference simulations against measurements (issue 6; the paper's Figures 21 and 22 as a table):
-- one row per crossing and parameter set ('nominal', 'calibrated') of mbs_runs, the simulated
-- mean, min and max of the peaks of u, v, a and of C_{1-0.2 m,γ} over the wheel profiles, beside
-- the same over the primary sensor's 20 measured passages nearest the dominant speed (X2
-- cabin-car bogie measured, not saturated). SI units: m, m/s, m/s².
DROP VIEW IF EXISTS v_reference_comparison;
CREATE VIEW v_reference_comparison AS
WITH ranked AS (
  SELECT p.crossing_id, m.speed, m.peak_u, m.peak_v, m.peak_a, m.c_u, m.c_v, m.c_a,
         row_number() OVER (PARTITION BY p.crossing_id ORDER BY abs(m.speed - c.line_speed), p.passage_id) AS nearness
  FROM passages AS p
  JOIN passage_metrics AS m USING (passage_id)
  JOIN crossings AS c ON c.crossing_id = p.crossing_id AND c.primary_sensor_id = p.sensor_id
  WHERE m.saturated = 0 AND m.train_type = 'X2' AND m.c_v IS NOT NULL AND m.peak_u IS NOT NULL AND m.speed IS NOT NULL
),
measured AS (
  SELECT crossing_id, count(*) AS passages, avg(speed) AS speed,
         avg(peak_u) AS peak_u_mean, min(peak_u) AS peak_u_min, max(peak_u) AS peak_u_max,
         avg(peak_v) AS peak_v_mean, min(peak_v) AS peak_v_min, max(peak_v) AS peak_v_max,
         avg(peak_a) AS peak_a_mean, min(peak_a) AS peak_a_min, max(peak_a) AS peak_a_max,
         avg(c_u) AS c_u_mean, min(c_u) AS c_u_min, max(c_u) AS c_u_max,
         avg(c_v) AS c_v_mean, min(c_v) AS c_v_min, max(c_v) AS c_v_max,
         avg(c_a) AS c_a_mean, min(c_a) AS c_a_min, max(c_a) AS c_a_max
  FROM ranked WHERE nearness <= 20 GROUP BY crossing_id
),
simulated AS (
  SELECT crossing_id, parameter_set, count(*) AS runs, avg(speed) AS speed, avg(q_max) AS q_max_mean,
         avg(peak_u) AS peak_u_mean, min(peak_u) AS peak_u_min, max(peak_u) AS peak_u_max,
         avg(peak_v) AS peak_v_mean, min(peak_v) AS peak_v_min, max(peak_v) AS peak_v_max,
         avg(peak_a) AS peak_a_mean, min(peak_a) AS peak_a_min, max(peak_a) AS peak_a_max,
         avg(c_u) AS c_u_mean, min(c_u) AS c_u_min, max(c_u) AS c_u_max,
         avg(c_v) AS c_v_mean, min(c_v) AS c_v_min, max(c_v) AS c_v_max,
         avg(c_a) AS c_a_mean, min(c_a) AS c_a_min, max(c_a) AS c_a_max
  FROM mbs_runs GROUP BY crossing_id, parameter_set
)
SELECT s.crossing_id, s.parameter_set, s.runs, coalesce(m.passages, 0) AS measured_passages,
       s.speed AS simulated_speed, m.speed AS measured_speed, s.q_max_mean AS simulated_q_max_mean,
       m.peak_u_mean AS measured_peak_u_mean, s.peak_u_mean AS simulated_peak_u_mean, m.peak_u_min AS measured_peak_u_min, s.peak_u_min AS simulated_peak_u_min, m.peak_u_max AS measured_peak_u_max, s.peak_u_max AS simulated_peak_u_max,
       m.peak_v_mean AS measured_peak_v_mean, s.peak_v_mean AS simulated_peak_v_mean, m.peak_v_min AS measured_peak_v_min, s.peak_v_min AS simulated_peak_v_min, m.peak_v_max AS measured_peak_v_max, s.peak_v_max AS simulated_peak_v_max,
       m.peak_a_mean AS measured_peak_a_mean, s.peak_a_mean AS simulated_peak_a_mean, m.peak_a_min AS measured_peak_a_min, s.peak_a_min AS simulated_peak_a_min, m.peak_a_max AS measured_peak_a_max, s.peak_a_max AS simulated_peak_a_max,
       m.c_u_mean AS measured_c_u_mean, s.c_u_mean AS simulated_c_u_mean, m.c_u_min AS measured_c_u_min, s.c_u_min AS simulated_c_u_min, m.c_u_max AS measured_c_u_max, s.c_u_max AS simulated_c_u_max,
       m.c_v_mean AS measured_c_v_mean, s.c_v_mean AS simulated_c_v_mean, m.c_v_min AS measured_c_v_min, s.c_v_min AS simulated_c_v_min, m.c_v_max AS measured_c_v_max, s.c_v_max AS simulated_c_v_max,
       m.c_a_mean AS measured_c_a_mean, s.c_a_mean AS simulated_c_a_mean, m.c_a_min AS measured_c_a_min, s.c_a_min AS simulated_c_a_min, m.c_a_max AS measured_c_a_max, s.c_a_max AS simulated_c_a_max,
       (SELECT primary_sensor_id FROM crossings AS c WHERE c.crossing_id = s.crossing_id) AS sensor_id,
       'X2' AS train_type
FROM simulated AS s
LEFT JOIN measured AS m USING (crossing_id)
ORDER BY s.crossing_id, s.parameter_set;

-- Indicators against Q_max over simulated runs (the paper's Figures 15, 16 and 23 numbers), per
-- source ('reference': mbs_runs, run_set its parameter set; 'figure16': figure16_runs, run_set
-- its pad design): for γ = u, v, a of C_{1-0.2 m,γ} and of the peaks, the Pearson coefficient
-- with Q_max and the linear-regression mean error (mean of |Q − Q̂| / |Q̂|, Q̂ = a + b x the
-- least-squares line of Q_max on the indicator, as stats_linreg_error), over all crossings
-- (scope 'all', crossing_id NULL) and within each crossing (scope 'crossing'). NULL where the
-- indicator does not vary. Written with sums, in two passes, so that it needs no extension.
DROP VIEW IF EXISTS v_indicator_correlation;
DROP VIEW IF EXISTS v_figure16;
DROP VIEW IF EXISTS v_simulated_indicator_fits;
CREATE VIEW v_simulated_indicator_fits AS
WITH runs AS (
  SELECT 'reference' AS source, crossing_id, parameter_set AS run_set, q_max, peak_u, peak_v, peak_a, c_u, c_v, c_a
  FROM mbs_runs
  UNION ALL
  SELECT 'figure16', crossing_id, pad_design, q_max, peak_u, peak_v, peak_a, c_u, c_v, c_a FROM figure16_runs
),
points AS (
  SELECT source, crossing_id, run_set, 'peak_u' AS indicator, peak_u AS x, q_max AS y FROM runs
  UNION ALL
  SELECT source, crossing_id, run_set, 'peak_v' AS indicator, peak_v AS x, q_max AS y FROM runs
  UNION ALL
  SELECT source, crossing_id, run_set, 'peak_a' AS indicator, peak_a AS x, q_max AS y FROM runs
  UNION ALL
  SELECT source, crossing_id, run_set, 'c_u' AS indicator, c_u AS x, q_max AS y FROM runs
  UNION ALL
  SELECT source, crossing_id, run_set, 'c_v' AS indicator, c_v AS x, q_max AS y FROM runs
  UNION ALL
  SELECT source, crossing_id, run_set, 'c_a' AS indicator, c_a AS x, q_max AS y FROM runs
),
scoped AS (
  SELECT source, 'all' AS scope, NULL AS crossing_id, run_set, indicator, x, y FROM points
  WHERE x IS NOT NULL AND y IS NOT NULL
  UNION ALL
  SELECT source, 'crossing', crossing_id, run_set, indicator, x, y FROM points WHERE x IS NOT NULL AND y IS NOT NULL
),
means AS (
  SELECT source, scope, crossing_id, run_set, indicator, count(*) AS n, avg(x) AS mx, avg(y) AS my
  FROM scoped GROUP BY source, scope, crossing_id, run_set, indicator
),
moments AS (
  SELECT s.source, s.scope, s.crossing_id, s.run_set, s.indicator, m.n, m.mx, m.my,
         sum((s.x - m.mx) * (s.x - m.mx)) AS sxx, sum((s.y - m.my) * (s.y - m.my)) AS syy,
         sum((s.x - m.mx) * (s.y - m.my)) AS sxy
  FROM scoped AS s
  JOIN means AS m ON m.source = s.source AND m.scope = s.scope AND m.crossing_id IS s.crossing_id
                 AND m.run_set = s.run_set AND m.indicator = s.indicator
  GROUP BY s.source, s.scope, s.crossing_id, s.run_set, s.indicator
),
fits AS (
  -- "Does not vary": a spread below 1e-9 of the mean (rounding of equal values).
  SELECT *, CASE WHEN n >= 2 AND sxx > 1e-18 * n * mx * mx THEN sxy / sxx END AS slope FROM moments
),
errors AS (
  SELECT f.source, f.scope, f.crossing_id, f.run_set, f.indicator,
         avg(abs(s.y - (f.my + f.slope * (s.x - f.mx))) / abs(f.my + f.slope * (s.x - f.mx))) AS mean_error
  FROM fits AS f
  JOIN scoped AS s ON s.source = f.source AND s.scope = f.scope AND s.crossing_id IS f.crossing_id
                  AND s.run_set = f.run_set AND s.indicator = f.indicator
  WHERE f.slope IS NOT NULL
  GROUP BY f.source, f.scope, f.crossing_id, f.run_set, f.indicator
)
SELECT f.source, f.scope, f.crossing_id, f.run_set, f.indicator, f.n,
       CASE WHEN f.slope IS NOT NULL AND f.syy > 1e-18 * f.n * f.my * f.my THEN f.sxy / sqrt(f.sxx * f.syy) END AS pearson,
       e.mean_error AS linreg_mean_error,
       f.slope, f.my - f.slope * f.mx AS intercept
FROM fits AS f
LEFT JOIN errors AS e ON e.source = f.source AND e.scope = f.scope AND e.crossing_id IS f.crossing_id
                     AND e.run_set = f.run_set AND e.indicator = f.indicator;

-- The reference runs' correlations (mbs_runs), per parameter set.
CREATE VIEW v_indicator_correlation AS
SELECT scope, crossing_id, run_set AS parameter_set, indicator, n, pearson, linreg_mean_error, slope, intercept
FROM v_simulated_indicator_fits WHERE source = 'reference'
ORDER BY scope, crossing_id, parameter_set, indicator;

-- The paper's Figure 16 (and Figure 15, for the peaks): over the figure16_runs of all crossings,
-- per pad design ('UIC60' stiff, 'EV-60E' soft) and indicator, Pearson with Q_max and the
-- linear-regression mean error (Q_max in N, the indicators in m, m/s, m/s²).
CREATE VIEW v_figure16 AS
SELECT f.run_set AS pad_design, f.indicator, f.n, f.pearson, f.linreg_mean_error, f.slope, f.intercept
FROM v_simulated_indicator_fits AS f
WHERE f.source = 'figure16' AND f.scope = 'all'
ORDER BY CASE f.run_set WHEN 'UIC60' THEN 0 ELSE 1 END, f.run_set, f.indicator;

-- Every alert's events (migration 15), oldest first per alert: what happened (opened, escalated,
-- acknowledged, commented, closed), when (time: data time for opened/escalated/closed, the
-- wall clock for acknowledged/commented; recorded_at: when written), by whom and with what
-- comment, the value, threshold and unit known then (and in display_unit, as v_alerts_open),
-- and how many of its notifications are queued and delivered.
DROP VIEW IF EXISTS v_alert_history;
CREATE VIEW v_alert_history AS
SELECT e.t AS time, e.event_id, e.alert_id, e.kind, e.severity, e.who, e.comment,
       e.crossing_id, e.sensor_id, e.train_type, e.rule_id, e.rule_name AS rule,
       e.value, e.threshold, e.unit, e.escalated_by, e.alert_open, e.recorded_at,
       (SELECT count(*) FROM notification_outbox AS o WHERE o.event_id = e.event_id) AS notifications,
       (SELECT count(*) FROM notification_outbox AS o WHERE o.event_id = e.event_id AND o.delivered_at IS NOT NULL)
         AS delivered,
       e.value * u.factor AS display_value,
       e.threshold * u.factor AS display_threshold,
       u.display_unit
FROM alert_events AS e
LEFT JOIN v_display_units AS u ON u.unit = e.unit
ORDER BY e.alert_id, e.event_id;

-- Who acknowledged which alert, and when: one row per acknowledgement (an alert acknowledged
-- twice has two), with whether the alert was still open then and its episode's times.
DROP VIEW IF EXISTS v_alert_acknowledgements;
CREATE VIEW v_alert_acknowledgements AS
SELECT e.t AS time, e.alert_id, e.who, e.comment, e.alert_open AS was_open,
       e.crossing_id, e.sensor_id, e.train_type, e.rule_name AS rule, a.severity,
       a.opened_at, a.closed_at, e.event_id
FROM alert_events AS e
LEFT JOIN alerts AS a ON a.alert_id = e.alert_id
WHERE e.kind = 'acknowledged'
ORDER BY e.t DESC, e.event_id DESC;

-- Delivery state of every notification (one per event and channel): 'delivered'; 'waiting'
-- behind an earlier undelivered event of the same alert on the same channel (events of an alert
-- go out in order); 'retrying' after a failed attempt (next_attempt_at, last_error); 'queued'
-- not yet tried; 'channel disabled'. Times Unix s; time is when it was queued.
DROP VIEW IF EXISTS v_notification_deliveries;
CREATE VIEW v_notification_deliveries AS
SELECT o.queued_at AS time, o.outbox_id, o.event_id, o.alert_id, e.kind, e.severity, e.crossing_id,
       c.name AS channel, c.kind AS channel_kind, o.idempotency_key,
       CASE WHEN o.delivered_at IS NOT NULL THEN 'delivered'
            WHEN NOT c.enabled THEN 'channel disabled'
            WHEN EXISTS (SELECT 1 FROM notification_outbox AS b
                         WHERE b.channel_id = o.channel_id AND b.alert_id = o.alert_id AND b.delivered_at IS NULL
                           AND b.event_id < o.event_id) THEN 'waiting'
            WHEN o.attempts > 0 THEN 'retrying'
            ELSE 'queued' END AS state,
       o.attempts, o.last_attempt_at, o.next_attempt_at, o.delivered_at, o.last_error
FROM notification_outbox AS o
LEFT JOIN alert_events AS e ON e.event_id = o.event_id
LEFT JOIN notification_channels AS c ON c.channel_id = o.channel_id
ORDER BY o.event_id, o.channel_id;

-- Per channel: what it takes, where its secret comes from (the name only), and its outbox:
-- delivered, undelivered, the oldest undelivered one's queue time, the last delivery and the
-- last error.
DROP VIEW IF EXISTS v_notification_channels;
CREATE VIEW v_notification_channels AS
SELECT c.channel_id, c.name, c.kind, c.enabled, c.min_severity,
       CASE WHEN c.secret_env IS NOT NULL THEN 'env ' || c.secret_env
            WHEN c.secret_file IS NOT NULL THEN 'file ' || c.secret_file END AS secret_from,
       (SELECT count(*) FROM notification_outbox AS o WHERE o.channel_id = c.channel_id AND o.delivered_at IS NOT NULL)
         AS delivered,
       (SELECT count(*) FROM notification_outbox AS o WHERE o.channel_id = c.channel_id AND o.delivered_at IS NULL)
         AS undelivered,
       (SELECT min(o.queued_at) FROM notification_outbox AS o WHERE o.channel_id = c.channel_id AND o.delivered_at IS NULL)
         AS oldest_undelivered_at,
       (SELECT max(o.delivered_at) FROM notification_outbox AS o WHERE o.channel_id = c.channel_id) AS last_delivered_at,
       (SELECT o.last_error FROM notification_outbox AS o WHERE o.channel_id = c.channel_id AND o.last_error IS NOT NULL
        ORDER BY o.last_attempt_at DESC LIMIT 1) AS last_error
FROM notification_channels AS c
ORDER BY c.channel_id;
