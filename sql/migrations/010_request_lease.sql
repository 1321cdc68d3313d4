-- Migration 10: a request's claim names its worker process exactly. worker_pid alone is not
-- enough: once the worker is gone its pid can be given to an unrelated process, and the request
-- stayed 'running' for as long as that process lived. A claim now also stores the worker's
-- start time (field 22 of /proc/PID/stat, clock ticks since boot) and the boot it ran in
-- (/proc/sys/kernel/random/boot_id); a 'running' request is resumed when no process has that
-- pid, or the process with that pid started at another time or in another boot, or is a zombie.
-- Claims made before this migration (worker_started NULL) are dead when the process with that
-- pid started after the claim's last write (updated_at).
-- database.md, "Simulation requests".
ALTER TABLE mbs_requests ADD COLUMN worker_started INTEGER;  -- the worker's start time, ticks since boot
ALTER TABLE mbs_requests ADD COLUMN worker_boot TEXT;        -- the boot id of the worker's machine
