-- Calibration evaluations as they finish, so that an interrupted or killed mbs_calibrate
-- resumes without losing them: the searches are deterministic, so a rerun with the same
-- inputs replays the same sequence of parameter sets, takes the finished ones from here and
-- simulates only the rest. problem_hash identifies the objective (every simulator parameter,
-- the excitation, the measured passages and the code version); point the parameter set.
CREATE TABLE IF NOT EXISTS calibration_evaluations (
  problem_hash TEXT NOT NULL,
  point        TEXT NOT NULL,   -- the parameter set, every number in round-trip form
  objective    REAL,            -- m; NULL when the simulation failed
  residual     BLOB,            -- float64 differences whose RMS is the objective (Levenberg-Marquardt)
  error        TEXT,            -- why the simulation failed
  created_at   REAL NOT NULL,   -- Unix seconds
  PRIMARY KEY (problem_hash, point)
) WITHOUT ROWID;
