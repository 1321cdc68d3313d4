-- Migration 6: per-crossing reference simulations and model calibration (issue 6, the paper's
-- sections 6 and 7): the runs of mbs_reference(), the calibrations of mbs_calibrate() with their
-- whole search trace, and the request queue that mbs_process_requests() works through.
-- Units are SI (conventions.md); times are Unix seconds (UTC).

-- One reference run: one wheel profile at the crossing's dominant speed with one parameter set.
-- A run is recomputed only when its input_hash (every simulator parameter, the excitation
-- samples and the wheel) or its code_version changes; otherwise mbs_reference() skips it.
CREATE TABLE IF NOT EXISTS mbs_runs (
  run_id            INTEGER PRIMARY KEY,
  crossing_id       TEXT NOT NULL REFERENCES crossings (crossing_id),
  wheel_id          TEXT NOT NULL,
  parameter_set     TEXT NOT NULL CHECK (parameter_set IN ('nominal', 'calibrated')),
  calibration_id    INTEGER,                 -- the calibration used ('calibrated' runs)
  speed             REAL NOT NULL,           -- m/s
  direction         TEXT,                    -- 'facing' or 'trailing'
  q_max             REAL,                    -- N, leading wheelset, crossing rail, 250 Hz low-passed
  peak_u            REAL,                    -- m,     250 Hz low-passed max |u| of the instrumented sleeper
  peak_v            REAL,                    -- m/s
  peak_a            REAL,                    -- m/s²
  c_u               REAL,                    -- m,     C_{1-0.2 m,u} of the simulated measurement
  c_v               REAL,                    -- m/s,   C_{1-0.2 m,v}
  c_a               REAL,                    -- m/s²,  C_{1-0.2 m,a}
  dip_angle         REAL,                    -- rad, of the crossing-rail wheel's trajectory
  transition        REAL,                    -- m, x of the wheel transition (track frame)
  excitation        TEXT,                    -- 'geometry' (scanned crossing, wheel profile) or 'parametric'
  run_seconds       REAL,                    -- s of wall clock for the simulation
  steps             INTEGER,
  dofs              INTEGER,
  unconverged_steps INTEGER,
  code_version      TEXT NOT NULL,
  input_hash        TEXT NOT NULL,
  params_json       TEXT NOT NULL,           -- every simulator parameter that differs from the defaults
  computed_at       REAL,
  UNIQUE (crossing_id, wheel_id, parameter_set)
);

-- One calibration of a crossing's track parameters (mbs_calibrate()). The chosen one (chosen = 1,
-- at most one per crossing) is the crossing's calibration: its parameters are the
-- 'calibrated' parameter set of mbs_reference().
CREATE TABLE IF NOT EXISTS calibrations (
  calibration_id      INTEGER PRIMARY KEY,
  crossing_id         TEXT NOT NULL REFERENCES crossings (crossing_id),
  method              TEXT NOT NULL CHECK (method IN ('grid', 'optimiser')),
  chosen              INTEGER NOT NULL DEFAULT 0 CHECK (chosen IN (0, 1)),
  ballast_stiffness   REAL,                  -- N/m per m of sleeper
  ballast_damping     REAL,                  -- N s/m per m of sleeper
  pad_stiffness       REAL,                  -- N/m per rail seat
  pad_damping         REAL,                  -- N s/m per rail seat
  voided_sleepers     INTEGER,
  void_depth          REAL,                  -- m
  rail_bending_factor REAL,
  params_json         TEXT NOT NULL,         -- the chosen parameters as mbs_* params_json
  objective           REAL,                  -- m, RMS of measured minus simulated sleeper displacement
  nominal_objective   REAL,                  -- m, the same with the nominal parameters
  simulations         INTEGER,               -- simulator runs the search used
  passages            INTEGER,               -- measured passages in the objective
  passage_ids         TEXT,                  -- their passage_id, comma-separated
  speed               REAL,                  -- m/s, of the simulations
  seconds             REAL,
  options             TEXT,
  code_version        TEXT,
  created_at          REAL
);
CREATE UNIQUE INDEX IF NOT EXISTS calibrations_chosen ON calibrations (crossing_id) WHERE chosen = 1;

-- Every objective evaluation of a calibration, in order.
CREATE TABLE IF NOT EXISTS calibration_trace (
  calibration_id      INTEGER NOT NULL REFERENCES calibrations (calibration_id) ON DELETE CASCADE,
  step                INTEGER NOT NULL,      -- 1, 2, ... in evaluation order
  phase               TEXT NOT NULL,         -- 'coarse', 'fine' (grid), 'screening' or 'optimiser'
  ballast_stiffness   REAL,
  ballast_damping     REAL,
  pad_stiffness       REAL,
  pad_damping         REAL,
  voided_sleepers     INTEGER,
  void_depth          REAL,
  rail_bending_factor REAL,
  objective           REAL,                  -- m (NULL when the simulation failed)
  note                TEXT,
  PRIMARY KEY (calibration_id, step)
);

-- Requests from dashboards: INSERT INTO mbs_requests (kind, crossing_id) VALUES ('reference', 'SG 21A');
-- then mbs_process_requests() (or scripts/railcm-worker DB) works through them in request_id
-- order. status and done/total are written as the work goes (readable from other connections
-- in WAL mode); a failed request keeps its error and the others go on.
CREATE TABLE IF NOT EXISTS mbs_requests (
  request_id  INTEGER PRIMARY KEY,
  kind        TEXT NOT NULL CHECK (kind IN ('reference', 'calibrate')),
  crossing_id TEXT NOT NULL,
  options     TEXT,                          -- options_json of mbs_reference / mbs_calibrate
  status      TEXT NOT NULL DEFAULT 'pending' CHECK (status IN ('pending', 'running', 'done', 'failed')),
  done        INTEGER NOT NULL DEFAULT 0,    -- runs (reference) or simulations (calibrate) finished
  total       INTEGER,                       -- of how many (known once started)
  error       TEXT,                          -- why it failed
  result      TEXT,                          -- the function's JSON summary
  worker_pid  INTEGER,                       -- process working on it (a dead one's request is resumed)
  attempts    INTEGER NOT NULL DEFAULT 0,
  created_at  REAL NOT NULL DEFAULT ((julianday('now') - 2440587.5) * 86400.0),
  started_at  REAL,
  updated_at  REAL,
  finished_at REAL
);
CREATE INDEX IF NOT EXISTS mbs_requests_by_status ON mbs_requests (status, request_id);
