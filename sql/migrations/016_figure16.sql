-- The paper's Figure 16 cases (mbs_figure16()): every wheel of the wheel set over every crossing
-- at 160 km/h, with the nominal track parameters and each of the two pad designs (the stiff
-- UIC60 direct fastening and the soft EV-60E resilient pad), whatever the crossing's own design.
-- Kept apart from mbs_runs, whose reference sets these runs must not disturb.
CREATE TABLE IF NOT EXISTS figure16_runs (
  crossing_id       TEXT NOT NULL REFERENCES crossings (crossing_id),
  pad_design        TEXT NOT NULL,           -- designs.design_id whose fastening and pads the run used
  wheel_id          TEXT NOT NULL,
  speed             REAL NOT NULL,           -- m/s
  direction         TEXT,                    -- 'facing' or 'trailing' (the crossing's)
  q_max             REAL,                    -- N, as mbs_runs.q_max
  peak_u            REAL,                    -- m
  peak_v            REAL,                    -- m/s
  peak_a            REAL,                    -- m/s²
  c_u               REAL,                    -- m,    C_{1-0.2 m,u}
  c_v               REAL,                    -- m/s,  C_{1-0.2 m,v}
  c_a               REAL,                    -- m/s², C_{1-0.2 m,a}
  excitation        TEXT,                    -- 'geometry' or 'parametric'
  run_seconds       REAL,                    -- s of wall clock
  code_version      TEXT NOT NULL,
  input_hash        TEXT NOT NULL,
  params_json       TEXT NOT NULL,
  computed_at       REAL,                    -- Unix s
  PRIMARY KEY (crossing_id, pad_design, wheel_id)
);
