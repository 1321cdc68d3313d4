-- railcm schema: read by the sqlite3 shell with railcm loaded, it creates a monitoring database
-- or brings an older one up to date without loss (sql/migrations/NNN_*.sql, applied in order,
-- each in one transaction, by railcm_migrate(); then the views of sql/views.sql). Idempotent.
-- Freed pages go back to the file system on PRAGMA incremental_vacuum (cm_retention() runs it);
-- this takes effect on a new database only: an existing one needs one VACUUM after it.
PRAGMA auto_vacuum = INCREMENTAL;
PRAGMA journal_mode = WAL;
PRAGMA foreign_keys = ON;
SELECT railcm_migrate();
