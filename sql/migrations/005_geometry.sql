-- Migration 5: wheel profiles and crossing geometry (issue 5, docs/geometry.md).
-- Units are SI (conventions.md): m, rad; scan dates are Unix seconds (UTC).

-- One row per wheel profile: the 19-wheel set (geo_load_wheel_set()) and measured profiles
-- imported from CSV (geo_import_wheel_csv()). The profile itself is in wheel_profile_points.
CREATE TABLE IF NOT EXISTS wheel_profiles (
  wheel_id      TEXT PRIMARY KEY,             -- e.g. 'S1002', 'WORN07', 'HOLLOW2'
  kind          TEXT NOT NULL CHECK (kind IN ('nominal', 'worn', 'hollow', 'measured')),
  cone_angle    REAL,                         -- rad, (z(-25 mm) - z(+55 mm)) / 0.080 m
  flange_height REAL,                         -- m, max z - z(0)
  points        INTEGER NOT NULL CHECK (points >= 2),
  source        TEXT                          -- how it was made or which file it came from
);

-- The profile as (y, z) points: y in m from the taping line, positive towards the field side;
-- z in m, the radius above the taping-line radius (about +0.028 m at the flange tip).
CREATE TABLE IF NOT EXISTS wheel_profile_points (
  wheel_id TEXT NOT NULL REFERENCES wheel_profiles (wheel_id) ON DELETE CASCADE,
  y        REAL NOT NULL,
  z        REAL NOT NULL,
  PRIMARY KEY (wheel_id, y)
) WITHOUT ROWID;

-- One row per processed scan (or sampled fixture surface) of a crossing. A scan is stored
-- with all its profiles in one transaction, or not at all.
CREATE TABLE IF NOT EXISTS crossing_scans (
  crossing_id TEXT NOT NULL,                  -- 'NOMINAL' or a crossings.crossing_id
  scan_date   INTEGER NOT NULL,               -- Unix s (UTC) of the scan
  source      TEXT,                           -- file name, or 'fixture surface'
  points      INTEGER,                        -- points read
  outliers    INTEGER,                        -- points removed as outliers
  coverage    REAL CHECK (coverage BETWEEN 0 AND 1),  -- share of the running surface with data
  x_first     REAL NOT NULL,                  -- m, first station
  x_step      REAL NOT NULL CHECK (x_step > 0),  -- m, station spacing (0.01)
  stations    INTEGER NOT NULL CHECK (stations >= 2),
  y0          REAL NOT NULL,                  -- m, first lateral sample
  dy          REAL NOT NULL CHECK (dy > 0),   -- m, lateral spacing (0.0001)
  ny          INTEGER NOT NULL CHECK (ny >= 2),
  note        TEXT,                           -- pipeline facts (JSON)
  PRIMARY KEY (crossing_id, scan_date)
);

-- One 2D cross-section per station: z(y) on the scan's lateral grid as a float32 BLOB (NaN
-- where the scan has no surface); split_y: samples with y < split_y are the nose, the others
-- the wing rail (NULL: before the nose tip, all wing rail).
CREATE TABLE IF NOT EXISTS crossing_profiles (
  crossing_id TEXT NOT NULL,
  scan_date   INTEGER NOT NULL,
  station     INTEGER NOT NULL,               -- 0 .. stations-1; x = x_first + station * x_step
  x           REAL NOT NULL,                  -- m from the nose tip
  split_y     REAL,                           -- m
  coverage    REAL,                           -- share of this profile's running surface with data
  z           BLOB NOT NULL,                  -- float32 little-endian, m, ny samples
  PRIMARY KEY (crossing_id, scan_date, station),
  FOREIGN KEY (crossing_id, scan_date) REFERENCES crossing_scans (crossing_id, scan_date) ON DELETE CASCADE
) WITHOUT ROWID;
