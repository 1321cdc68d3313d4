-- The default alert rules (fixed before any demo data is made), evaluated per sensor. Indicator
-- rules compare like with like: X2 cabin-car passages within ±5 % of the X2 reference speed (the
-- line speed), since the last intervention; the saturation and silence rules count every train
-- (train_type NULL). Values are SI: c_v in m/s; trend thresholds per 30 days; baseline
-- thresholds are ratios.
INSERT OR IGNORE INTO alert_rules (rule_id, name, crossing_id, kind, metric, threshold, window_days,
                                   min_passages, hysteresis, baseline_days, severity, train_type) VALUES
  -- C_v 50 % above what the crossing read in the two weeks after its last intervention
  -- (design-independent: each crossing is its own reference).
  (1, 'C_v up 50 % on its baseline', NULL, 'baseline', 'c_v', 1.5, 7, 10, 0.85, 14, 'warning', 'X2'),
  -- C_v rising by 5 mm/s per 30 days over six weeks: half a nominal crossing's whole C_v
  -- (about 10 mm/s) a month. The window and the minimum count come from the slope's noise:
  -- one passage's C_v scatters by about 15 % of the crossing's level (fixtures, the paper's
  -- Fig. 16), so the least-squares rise over W days of n passages a day has a standard error
  -- 0.15 C sqrt(12) 30 / (sqrt(n W) W) per 30 days. For a VAD 102-like panel (C_v about 30 mm/s)
  -- with 5 comparable passages a day, 150 passages (about 30 days) give 1.4 mm/s: the threshold
  -- is 3.5 standard errors; with 21 days and 30 passages (the first version) it was below 1
  -- and healthy crossings raised it by chance.
  (2, 'C_v rising', NULL, 'trend', 'c_v', 0.005, 42, 150, 0.5, 14, 'info', 'X2'),
  -- Most passages saturate: the acceleration exceeds the sensor's range (severe degradation).
  (3, 'Saturated passages over 50 %', NULL, 'saturation', NULL, 0.5, 7, 10, 0.8, 14, 'critical', NULL),
  -- The sensor has sent nothing for two days.
  (4, 'Sensor silent', NULL, 'silence', NULL, 2 * 86400, 1, 1, 1.0, 14, 'warning', NULL);
