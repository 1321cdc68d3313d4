-- Migration 11: crossing designs as a catalogue. A crossing names its design by foreign key
-- instead of a CHECK on two names, so that adding a design is an INSERT. The simulator takes a
-- crossing's rail fastening from its design row (ext/mbs_reference.cpp, crossing_nominal_params).
-- Units are SI: N/m and N s/m per rail seat.

CREATE TABLE IF NOT EXISTS designs (
  design_id     TEXT PRIMARY KEY,              -- e.g. 'EV-60E'
  name          TEXT,
  rail          TEXT,                          -- rail profile of the panel
  fastening     TEXT NOT NULL DEFAULT 'direct' CHECK (fastening IN ('direct', 'resilient')),
  pad_stiffness REAL NOT NULL CHECK (pad_stiffness > 0),  -- N/m, vertical, per rail seat
  pad_damping   REAL NOT NULL CHECK (pad_damping >= 0),   -- N s/m, vertical, per rail seat
  source        TEXT                           -- where the figures come from
);
-- The two designs of the paper (its Table 1 and, for the rail pads, Table 4). The calibration
-- varies the pads of resilient designs only, as the paper calibrates them on EV-60E panels only.
INSERT OR IGNORE INTO designs (design_id, name, rail, fastening, pad_stiffness, pad_damping, source) VALUES
  ('EV-60E', 'EV-60E turnout, resilient rail pads between crossing rail and sleepers', '60E1', 'resilient',
   60e6, 6e3, 'the paper, Tables 1 and 4: pad 60 MN/m, 6 kN s/m'),
  ('UIC60', 'UIC60 turnout, direct and very stiff crossing-rail fastening', 'UIC60', 'direct',
   1200e6, 25e3, 'the paper, Tables 1 and 4: pad 1200 MN/m, 25 kN s/m');

-- Any design a crossing already names is kept, with the pads of its fastening class.
INSERT OR IGNORE INTO designs (design_id, name, fastening, pad_stiffness, pad_damping, source)
SELECT DISTINCT design, design, 'direct', 1200e6, 25e3, 'migration 11: named by a crossing'
  FROM crossings WHERE design IS NOT NULL;

-- The crossings table again, with design a foreign key (SQLite's procedure for a changed
-- constraint: a new table, the rows copied, the old dropped, the new renamed; railcm_migrate
-- runs migrations with foreign keys off and checks them before it commits).
CREATE TABLE crossings_v11 (
  crossing_id    TEXT PRIMARY KEY,            -- e.g. 'VAD 131'
  location       TEXT,
  name           TEXT,
  design         TEXT REFERENCES designs (design_id),
  ratio          TEXT DEFAULT '1:18.5',
  direction      TEXT CHECK (direction IN ('facing', 'trailing')),
  radius         REAL,                        -- m
  installed_year INTEGER,                     -- crossing rail installation
  sensor_range_g REAL NOT NULL DEFAULT 100 CHECK (sensor_range_g > 0),  -- ± range in g
  fs             REAL NOT NULL DEFAULT 2000 CHECK (fs > 0),             -- Hz
  sensor_offset  REAL,                        -- m, x of the instrumented sleeper from the nose tip
  line_speed     REAL CHECK (line_speed > 0)  -- m/s, the dominant line speed
);
INSERT INTO crossings_v11 (crossing_id, location, name, design, ratio, direction, radius, installed_year,
                           sensor_range_g, fs, sensor_offset, line_speed)
SELECT crossing_id, location, name, design, ratio, direction, radius, installed_year, sensor_range_g, fs,
       sensor_offset, line_speed FROM crossings;
DROP TABLE crossings;
ALTER TABLE crossings_v11 RENAME TO crossings;

-- The foreign key holds only on connections with PRAGMA foreign_keys on; these hold on all.
CREATE TRIGGER IF NOT EXISTS crossing_design_known BEFORE INSERT ON crossings
WHEN NEW.design IS NOT NULL AND NOT EXISTS (SELECT 1 FROM designs WHERE design_id = NEW.design) BEGIN
  SELECT RAISE(ABORT, 'crossings.design must name a row of designs: INSERT INTO designs first');
END;
CREATE TRIGGER IF NOT EXISTS crossing_design_known_update BEFORE UPDATE OF design ON crossings
WHEN NEW.design IS NOT NULL AND NOT EXISTS (SELECT 1 FROM designs WHERE design_id = NEW.design) BEGIN
  SELECT RAISE(ABORT, 'crossings.design must name a row of designs: INSERT INTO designs first');
END;
CREATE TRIGGER IF NOT EXISTS design_in_use BEFORE DELETE ON designs
WHEN EXISTS (SELECT 1 FROM crossings WHERE design = OLD.design_id) BEGIN
  SELECT RAISE(ABORT, 'designs: a crossing still names this design');
END;
