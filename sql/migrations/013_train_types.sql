-- Migration 13: the train types that pass the crossings, as a catalogue. A passage's axles are
-- matched against it (cm_train_type, cm_refresh): the pattern of axle distances tells the type,
-- and its scale the speed. Adding a type is an INSERT. Every figure's source is in
-- docs/train_types.md; the `source` column says whether a figure is published or estimated.
-- Units are SI: m, N, m/s. The JSON columns are checked when the catalogue is read (an error names
-- the row): a CHECK with json_valid() would be refused on connections that do not trust the schema.

-- A vehicle, or an articulated unit that never separates: its axles, from its front end.
CREATE TABLE IF NOT EXISTS vehicle_types (
  vehicle_type_id TEXT PRIMARY KEY,                    -- e.g. 'X2-UB2X'
  name            TEXT,
  length          REAL NOT NULL CHECK (length > 0),    -- m over couplers or buffers
  axles           TEXT NOT NULL CHECK (axles LIKE '[%]'),  -- JSON array: m from the front end, ascending
  axle_load       REAL NOT NULL CHECK (axle_load > 0), -- N, nominal, per axle
  source          TEXT
);

-- A train type: a unit of vehicle groups in order, repeated `units` times (units coupled, each
-- either way round). A group is one or more vehicle types, `min` to `max` of them in a row, each
-- any of the group's types:
--   {"units": [1, 2], "groups": [{"vehicles": ["X2-X2"], "count": [1, 1]}, ...]}
-- The formation is read in either direction. The indicator's reference bogie is the `front` or
-- `rear` bogie (two leading or trailing axles) of `reference_vehicle` as listed in the formation.
CREATE TABLE IF NOT EXISTS train_types (
  train_type_id     TEXT PRIMARY KEY,                  -- e.g. 'X2'
  name              TEXT,
  category          TEXT NOT NULL CHECK (category IN ('high-speed', 'regional', 'loco-hauled passenger',
                                                      'freight')),
  formation         TEXT NOT NULL CHECK (formation LIKE '{%}'),  -- JSON, below
  reference_vehicle TEXT REFERENCES vehicle_types (vehicle_type_id),  -- NULL: no indicator
  reference_bogie   TEXT CHECK (reference_bogie IN ('front', 'rear')),
  reference_speed   REAL NOT NULL CHECK (reference_speed > 0),  -- m/s, typical speed on a main line
  max_speed         REAL NOT NULL CHECK (max_speed > 0),        -- m/s, the type's top speed
  source            TEXT,
  CHECK ((reference_vehicle IS NULL) = (reference_bogie IS NULL))
);

-- Bogie vehicles are listed by length L, bogie centres c and wheelbase w: axles at
-- (L - c)/2 ± w/2 and (L + c)/2 ± w/2. Axle loads are t × 9806.65 N.
INSERT OR IGNORE INTO vehicle_types (vehicle_type_id, name, length, axles, axle_load, source) VALUES
  ('X2-X2', 'X2 power car', 17.75, '[2.9375, 5.8375, 11.9125, 14.8125]', 17.5 * 9806.65,
   'published: L 17.75 m, c 8.975 m, w 2.9 m, 17.5 t'),
  ('X2-coach', 'X2 coach (UA2, UB2, URB2)', 24.95, '[2.175, 5.075, 19.875, 22.775]', 15.5 * 9806.65,
   'published: L 24.95 m, c 17.7 m, w 2.9 m; 15.5 t as the paper''s Table 4'),
  ('X2-UB2X', 'X2 driving trailer (cabin car)', 24.95, '[2.175, 5.075, 19.875, 22.775]', 15.5 * 9806.65,
   'published: L 24.95 m, c 17.7 m, w 2.9 m; 15.5 t as the paper''s Table 4'),
  ('Regina-car', 'Regina X50-X54 car', 27.3, '[2.8, 5.5, 21.8, 24.5]', 15.0 * 9806.65,
   'published: 2-car unit 54.6 m, 120 t on 8 axles; estimated: c 19.0 m, w 2.7 m'),
  ('X60-unit', 'X60 Coradia Nordic, 6 cars on 7 Jacobs bogies', 107.3,
   '[2.25, 4.95, 18.93, 21.63, 35.61, 38.31, 52.29, 54.99, 68.97, 71.67, 85.65, 88.35, 102.33, 105.03]',
   16.0 * 9806.65, 'published: 107.3 m, 6 cars, 7 bogies; estimated: bogie pitch 16.68 m, w 2.7 m, 16 t'),
  ('Rc', 'Rc electric locomotive (Rc1-Rc7, Rd2)', 15.52, '[2.56, 5.26, 10.26, 12.96]', 19.5 * 9806.65,
   'published: L 15.52 m, 78 t on 4 axles; estimated: c 7.7 m, w 2.7 m'),
  ('TRAXX', 'TRAXX F140 AC electric locomotive (BR 185, Hector Rail 241)', 18.9, '[2.95, 5.55, 13.35, 15.95]',
   21.25 * 9806.65, 'published: L 18.9 m, 85 t on 4 axles, w 2.6 m; estimated: c 10.4 m'),
  ('B7', 'SJ B7 coach (A7, B7, BF7)', 26.4, '[2.45, 4.95, 21.45, 23.95]', 12.0 * 9806.65,
   'published: L 26.4 m; estimated: c 19.0 m, w 2.5 m, 12 t with passengers'),
  ('Sgns', 'Sgns container wagon on Y25 bogies', 19.64, '[1.82, 3.62, 16.02, 17.82]', 20.0 * 9806.65,
   'published: L 19.64 m, c 14.2 m, Y25 w 1.8 m; estimated: 20 t loaded'),
  ('Habbins', 'Habbins sliding-wall van on Y25 bogies', 23.26, '[2.23, 4.03, 19.23, 21.03]', 20.0 * 9806.65,
   'published: L 23.26 m, Y25 w 1.8 m; estimated: c 17.0 m, 20 t loaded'),
  ('Falns', 'Falns hopper wagon on Y25 bogies', 15.74, '[1.72, 3.52, 12.22, 14.02]', 22.5 * 9806.65,
   'published: L 15.74 m, Y25 w 1.8 m, 22.5 t; estimated: c 10.5 m'),
  ('Gbs', 'Gbs two-axle covered wagon', 14.02, '[3.01, 11.01]', 16.0 * 9806.65,
   'published: L 14.02 m, wheelbase 8.0 m; estimated: 16 t loaded'),
  ('Hbbins', 'Hbbins two-axle sliding-wall van', 15.5, '[2.75, 12.75]', 18.0 * 9806.65,
   'published: L 15.5 m, wheelbase 10.0 m; estimated: 18 t loaded'),
  ('Tds', 'Tds two-axle hopper wagon', 9.64, '[2.12, 7.52]', 20.0 * 9806.65,
   'published: L 9.64 m; estimated: wheelbase 5.4 m, 20 t loaded');

INSERT OR IGNORE INTO train_types (train_type_id, name, category, formation, reference_vehicle, reference_bogie,
                                   reference_speed, max_speed, source) VALUES
  ('X2', 'X2 (X2000) set: power car, 2-7 coaches, driving trailer; one or two sets', 'high-speed',
   '{"units": [1, 2], "groups": [{"vehicles": ["X2-X2"], "count": [1, 1]},
                                 {"vehicles": ["X2-coach"], "count": [2, 7]},
                                 {"vehicles": ["X2-UB2X"], "count": [1, 1]}]}',
   'X2-UB2X', 'rear', 200 / 3.6, 200 / 3.6,
   'the reference bogie is the cabin car''s bogie at the end opposite the power car'),
  ('Regina', 'Regina X50-X54 EMU, 1-3 two-car units', 'regional',
   '{"units": [1, 3], "groups": [{"vehicles": ["Regina-car"], "count": [2, 2]}]}',
   'Regina-car', 'front', 160 / 3.6, 200 / 3.6, 'the leading bogie of the unit''s end car'),
  ('X60', 'X60 Coradia Nordic EMU, 1-2 units', 'regional',
   '{"units": [1, 2], "groups": [{"vehicles": ["X60-unit"], "count": [1, 1]}]}',
   'X60-unit', 'front', 160 / 3.6, 160 / 3.6, 'the end bogie of the unit'),
  ('Rc-coaches', 'Rc locomotive with 3-10 coaches', 'loco-hauled passenger',
   '{"units": [1, 1], "groups": [{"vehicles": ["Rc"], "count": [1, 1]}, {"vehicles": ["B7"], "count": [3, 10]}]}',
   'Rc', 'rear', 160 / 3.6, 160 / 3.6, 'the locomotive''s bogie next to the coaches'),
  ('freight-bogie', 'freight train: 1-2 locomotives, 5-40 bogie wagons of any kind', 'freight',
   '{"units": [1, 1], "groups": [{"vehicles": ["Rc", "TRAXX"], "count": [1, 2]},
                                 {"vehicles": ["Sgns", "Habbins", "Falns"], "count": [5, 40]}]}',
   'Rc', 'rear', 90 / 3.6, 100 / 3.6, 'the locomotive''s bogie next to the wagons, when an Rc hauls'),
  ('freight-2axle', 'freight train: 1-2 locomotives, 5-40 two-axle wagons of any kind', 'freight',
   '{"units": [1, 1], "groups": [{"vehicles": ["Rc", "TRAXX"], "count": [1, 2]},
                                 {"vehicles": ["Gbs", "Hbbins", "Tds"], "count": [5, 40]}]}',
   'Rc', 'rear', 90 / 3.6, 100 / 3.6, 'the locomotive''s bogie next to the wagons, when an Rc hauls');
