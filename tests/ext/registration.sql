-- What railcm.so registers: the exact list of SQL functions (name, kind, argument counts),
-- their flags, the table-valued functions and their columns, and railcm_version().
-- Flag classes: 'pure' = SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS (computes from its arguments
-- only, cheaply); 'direct' = SQLITE_DIRECTONLY (writes to the database, or runs for seconds: not
-- from views, triggers or other schema objects); 'catalogue' = SQLITE_INNOCUOUS only (reads the
-- database's train catalogue, so its result follows those rows: not deterministic).
-- Run by tests/run_sql_test.sh: every line printed must be exactly 1. A failing check prints
-- what differs instead of 1.

CREATE TEMP TABLE expected_function(name TEXT, type TEXT, narg INTEGER, class TEXT DEFAULT 'pure');
INSERT INTO expected_function(name, type, narg) VALUES
  ('railcm_version', 's', 0),
  ('railcm_limits', 's', 0),
  ('ts_from_json', 's', 1),
  ('ts_to_json', 's', 1),
  ('ts_from_csv', 's', 1), ('ts_from_csv', 's', 2),
  ('ts_csv_rate', 's', 2),
  ('ts_from_int16', 's', 2),
  ('ts_encode', 's', 1), ('ts_len', 's', 1),
  ('ts_rms', 's', 1),
  ('ts_max_abs', 's', 1),
  ('ts_slice', 's', 4),
  ('ts_lowpass', 's', 3), ('ts_lowpass', 's', 4),
  ('ts_highpass', 's', 3), ('ts_highpass', 's', 4),
  ('ts_bandpass', 's', 4), ('ts_bandpass', 's', 5),
  ('ts_bandpass_wavelength', 's', 5), ('ts_bandpass_wavelength', 's', 6),
  ('ts_integrate', 's', 2), ('ts_integrate', 's', 3), ('ts_integrate', 's', 4),
  ('cm_saturated', 's', 2),
  ('cm_displacement', 's', 3), ('cm_displacement', 's', 4),
  ('cm_velocity', 's', 3), ('cm_velocity', 's', 4),
  ('cm_indicator', 's', 6), ('cm_indicator', 's', 7), ('cm_indicator', 's', 8),
  ('stats_pearson', 'a', 2),
  ('stats_linreg_error', 'a', 2);
INSERT INTO expected_function VALUES
  ('cm_speed', 's', 2, 'catalogue'), ('cm_speed', 's', 3, 'catalogue'),
  ('cm_train_type', 's', 2, 'catalogue'), ('cm_reference_bogie', 's', 2, 'catalogue'),
  ('cm_cabin_bogie', 's', 3, 'catalogue'), ('cm_cabin_bogie', 's', 4, 'catalogue'),
  ('cm_metrics', 's', 2, 'catalogue'), ('cm_metrics', 's', 3, 'catalogue'),
  ('railcm_migrate', 's', 0, 'direct'),
  ('cm_refresh', 's', 0, 'direct'), ('cm_refresh', 's', 1, 'direct'), ('cm_refresh', 's', 2, 'direct'),
  ('cm_retention', 's', 0, 'direct'), ('cm_retention', 's', 1, 'direct'),
  ('cm_compress', 's', 0, 'direct'), ('cm_compress', 's', 1, 'direct'),
  ('cm_archive', 's', 1, 'direct'), ('cm_restore', 's', 1, 'direct'),
  ('cm_alert_ack', 's', 2, 'direct'), ('cm_alert_ack', 's', 3, 'direct'),
  ('cm_alert_comment', 's', 3, 'direct'),
  ('mbs_summary', 's', 1, 'direct'),
  ('mbs_reference', 's', 1, 'direct'), ('mbs_reference', 's', 2, 'direct'),
  ('mbs_figure16', 's', 0, 'direct'), ('mbs_figure16', 's', 1, 'direct'),
  ('mbs_process_requests', 's', 0, 'direct'), ('mbs_process_requests', 's', 1, 'direct'),
  ('mbs_calibrate', 's', 1, 'direct'), ('mbs_calibrate', 's', 2, 'direct');

CREATE TEMP VIEW railcm_function AS
  SELECT name, type, narg, enc, flags FROM pragma_function_list
  WHERE name GLOB 'ts_*' OR name GLOB 'cm_*' OR name GLOB 'stats_*' OR name GLOB 'mbs_*' OR name GLOB 'railcm*';

-- Every expected (name, kind, narg) is registered ...
SELECT coalesce((SELECT 'missing: ' || group_concat(name || '/' || type || '/' || narg, ', ')
                 FROM (SELECT name, type, narg FROM expected_function
                       EXCEPT SELECT name, type, narg FROM railcm_function)), 1);
-- ... and nothing else under railcm's prefixes.
SELECT coalesce((SELECT 'unexpected: ' || group_concat(name || '/' || type || '/' || narg, ', ')
                 FROM (SELECT name, type, narg FROM railcm_function
                       EXCEPT SELECT name, type, narg FROM expected_function)), 1);
-- One registration per (name, narg): UTF-8 only.
SELECT coalesce((SELECT 'not utf8 or registered twice: ' || group_concat(name || '/' || narg || '/' || enc, ', ')
                 FROM railcm_function WHERE enc <> 'utf8'), 1);
SELECT (SELECT count(*) FROM railcm_function) = (SELECT count(*) FROM expected_function);

-- Flags: pure functions are SQLITE_DETERMINISTIC (0x800) and SQLITE_INNOCUOUS (0x200000), not
-- SQLITE_DIRECTONLY (0x80000); direct ones are SQLITE_DIRECTONLY and not INNOCUOUS (they may be
-- deterministic). None uses SQLITE_SUBTYPE (0x100000).
CREATE TEMP VIEW function_class AS
  SELECT f.name, f.narg, f.flags, e.class FROM railcm_function f
  JOIN expected_function e ON e.name = f.name AND e.narg = f.narg AND e.type = f.type;
SELECT coalesce((SELECT 'pure but not deterministic: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'pure' AND (flags & 0x800) = 0), 1);
SELECT coalesce((SELECT 'pure but not innocuous: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'pure' AND (flags & 0x200000) = 0), 1);
SELECT coalesce((SELECT 'pure but direct-only: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'pure' AND (flags & 0x80000) <> 0), 1);
SELECT coalesce((SELECT 'direct but not direct-only: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'direct' AND (flags & 0x80000) = 0), 1);
SELECT coalesce((SELECT 'direct but innocuous: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'direct' AND (flags & 0x200000) <> 0), 1);
SELECT coalesce((SELECT 'catalogue but deterministic, direct-only or not innocuous: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE class = 'catalogue'
                 AND ((flags & 0x800) <> 0 OR (flags & 0x80000) <> 0 OR (flags & 0x200000) = 0)), 1);
SELECT coalesce((SELECT 'subtype: ' || group_concat(name || '/' || narg, ', ')
                 FROM function_class WHERE (flags & 0x100000) <> 0), 1);
SELECT (SELECT count(*) FROM function_class) = (SELECT count(*) FROM expected_function);

-- Table-valued functions: exactly these among the modules.
SELECT coalesce((SELECT group_concat(name, ',') FROM (SELECT name FROM pragma_module_list
                 WHERE name GLOB 'ts_*' OR name GLOB 'cm_*' OR name GLOB 'stats_*' OR name GLOB 'mbs_*'
                 OR name GLOB 'railcm*' ORDER BY name)), '') = 'cm_bogies,mbs_frf,mbs_simulate,ts_each';
-- Their columns, in order; the arguments are hidden columns.
SELECT (SELECT group_concat(name || ':' || type || ':' || hidden, ',') FROM pragma_table_xinfo('mbs_simulate'))
       = 't:REAL:0,x:REAL:0,q1:REAL:0,q2:REAL:0,u:REAL:0,v:REAL:0,a:REAL:0,params_json::1';
SELECT (SELECT group_concat(name || ':' || type || ':' || hidden, ',') FROM pragma_table_xinfo('mbs_frf'))
       = 'f:REAL:0,magnitude:REAL:0,phase:REAL:0,params_json::1,f_min::1,f_max::1,n::1,response::1';
SELECT (SELECT group_concat(name || ':' || type || ':' || hidden, ',') FROM pragma_table_xinfo('ts_each'))
       = 'i:INTEGER:0,t:REAL:0,value:REAL:0,signal::1,fs::1';
SELECT (SELECT group_concat(name || ':' || type || ':' || hidden, ',') FROM pragma_table_xinfo('cm_bogies'))
       = 'idx:INTEGER:0,t_center:REAL:0,t0:REAL:0,t1:REAL:0,dist_prev:REAL:0,dist_next:REAL:0,strength:REAL:0,'
         || 'accel::1,fs::1,speed::1,axle_spacing::1';

-- The flags at work. With trusted_schema off, a view may only use innocuous functions and
-- virtual tables (a non-innocuous one fails at prepare: "unsafe use of ..."). NULL arguments
-- make every call cheap and, NULL in giving NULL out, every value NULL.
PRAGMA trusted_schema = OFF;
CREATE VIEW every_function AS SELECT
  railcm_version() AS version,
  ts_from_json(NULL) AS c1, ts_to_json(NULL) AS c2, ts_from_csv(NULL) AS c3, ts_from_csv(NULL, 1) AS c4,
  ts_from_int16(NULL, 1) AS c5, ts_encode(NULL) AS c5e, ts_len(NULL) AS c6, ts_rms(NULL) AS c7, ts_max_abs(NULL) AS c8,
  ts_slice(NULL, 2000, 0, 1) AS c9, ts_lowpass(NULL, 2000, 100) AS c10, ts_lowpass(NULL, 2000, 100, 2) AS c11,
  ts_highpass(NULL, 2000, 100) AS c12, ts_highpass(NULL, 2000, 100, 2) AS c13,
  ts_bandpass(NULL, 2000, 10, 100) AS c14, ts_bandpass(NULL, 2000, 10, 100, 2) AS c15,
  ts_bandpass_wavelength(NULL, 2000, 40, 1, 0.2) AS c16, ts_bandpass_wavelength(NULL, 2000, 40, 1, 0.2, 2) AS c17,
  ts_integrate(NULL, 2000) AS c18, ts_integrate(NULL, 2000, 1) AS c19, ts_integrate(NULL, 2000, 1, 2) AS c20,
  cm_saturated(NULL, 50) AS c21, cm_speed(NULL, 2000) AS c22, cm_speed(NULL, 2000, 2.9) AS c23,
  cm_displacement(NULL, 2000, 40) AS c24, cm_displacement(NULL, 2000, 40, 2.9) AS c25,
  cm_velocity(NULL, 2000, 40) AS c26, cm_velocity(NULL, 2000, 40, 2.9) AS c27,
  cm_indicator(NULL, 2000, 40, 1, 0.2, 'a') AS c28, cm_indicator(NULL, 2000, 40, 1, 0.2, 'a', 0) AS c29,
  cm_indicator(NULL, 2000, 40, 1, 0.2, 'a', 0, 1) AS c30,
  cm_cabin_bogie(NULL, 2000, 40) AS c31, cm_cabin_bogie(NULL, 2000, 40, 2.9) AS c32,
  cm_metrics(NULL, 2000) AS c33, cm_metrics(NULL, 2000, 50) AS c34,
  (SELECT stats_pearson(x, y) FROM (SELECT NULL AS x, NULL AS y)) AS c35,
  (SELECT stats_linreg_error(x, y) FROM (SELECT NULL AS x, NULL AS y)) AS c36,
  (SELECT count(*) FROM ts_each(NULL)) AS c37, (SELECT count(*) FROM ts_each(NULL, 2000)) AS c38,
  (SELECT count(*) FROM cm_bogies(NULL, 2000, 40)) AS c39,
  (SELECT count(*) FROM cm_bogies(NULL, 2000, 40, 2.9)) AS c40,
  (SELECT count(*) FROM ts_each(x'0000803f00000040')) AS c41,
  ts_from_csv(NULL, '{}') AS c42, ts_csv_rate(NULL, '{"time_column": 1}') AS c43, cm_train_type(NULL, 2000) AS c44,
  cm_reference_bogie(NULL, 2000) AS c45;
SELECT coalesce(c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14, c15, c16, c17, c18, c19, c20,
                c21, c22, c23, c24, c25, c26, c27, c28, c29, c30, c31, c32, c33, c34, c35, c36, c42, c43, c44, c45) IS NULL
       AND c37 = 0 AND c38 = 0 AND c39 = 0 AND c40 = 0 AND c41 = 2
FROM every_function;

-- Deterministic functions may appear in generated columns and index expressions.
CREATE TABLE signals(x BLOB, n INTEGER AS (ts_len(x)), r REAL AS (ts_rms(x)));
CREATE INDEX signals_by_peak ON signals(ts_max_abs(x));
INSERT INTO signals(x) VALUES (ts_from_json('[3, -4]')), (ts_from_json('[1]'));
SELECT count(*) = 2 AND sum(n) = 3 AND abs(max(r) - sqrt(12.5)) < 1e-12 AND min(r) = 1 FROM signals;
SELECT (SELECT n FROM signals WHERE ts_max_abs(x) = 4) = 2;
PRAGMA trusted_schema = ON;

-- railcm_version(): a dotted version, the same on every call, constant-folded into views.
SELECT railcm_version() GLOB '[0-9]*.[0-9]*.[0-9]*' AND railcm_version() NOT GLOB '*[^0-9.]*';
SELECT (SELECT version FROM every_function) = railcm_version();
SELECT typeof(railcm_version()) = 'text';

-- geo_* (issue 5, docs/geometry.md): all read or write tables, so all are direct-only.
CREATE TEMP TABLE expected_geo(name TEXT, narg INTEGER);
INSERT INTO expected_geo VALUES
  ('geo_load_wheel_set', 0), ('geo_import_wheel_csv', 2),
  ('geo_store_nominal_crossing', 1), ('geo_store_nominal_crossing', 2),
  ('geo_import_scan', 3), ('geo_import_scan', 4),
  ('geo_wheel_z', 2), ('geo_cone_angle', 1),
  ('geo_transition', 2), ('geo_transition', 3), ('geo_dip_angle', 2), ('geo_dip_angle', 3),
  ('geo_height_difference', 2), ('geo_height_difference', 3), ('geo_height_difference', 4),
  ('geo_fatigue_area', 1), ('geo_fatigue_area', 2), ('geo_fatigue_area', 3);
SELECT coalesce((SELECT 'geo missing or unexpected: ' || group_concat(name || '/' || narg, ', ') FROM (
  SELECT * FROM (SELECT name, narg FROM expected_geo EXCEPT SELECT name, narg FROM pragma_function_list WHERE name GLOB 'geo_*')
  UNION ALL
  SELECT * FROM (SELECT name, narg FROM pragma_function_list WHERE name GLOB 'geo_*' EXCEPT SELECT name, narg FROM expected_geo))), 1);
SELECT coalesce((SELECT 'geo not direct-only, innocuous or not utf8: ' || group_concat(name || '/' || narg, ', ')
                 FROM pragma_function_list WHERE name GLOB 'geo_*'
                 AND ((flags & 0x80000) = 0 OR (flags & 0x200000) <> 0 OR enc <> 'utf8' OR type <> 's')), 1);
SELECT (SELECT count(*) FROM pragma_function_list WHERE name GLOB 'geo_*') = (SELECT count(*) FROM expected_geo);
SELECT coalesce((SELECT group_concat(name, ',') FROM pragma_module_list WHERE name GLOB 'geo_*'), '') = 'geo_trajectory';
SELECT (SELECT group_concat(name || ':' || type || ':' || hidden, ',') FROM pragma_table_xinfo('geo_trajectory'))
       = 'x:REAL:0,z:REAL:0,rail:TEXT:0,crossing_id::1,wheel_id::1,direction::1';
