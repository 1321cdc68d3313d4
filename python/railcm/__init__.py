"""railcm from Python: a connection with the railcm SQLite extension loaded, a passage's
recording as a numpy array, and the refresh with a progress callback (docs/python.md).

    import railcm
    conn = railcm.connect("monitoring.db")
    samples = railcm.recording(conn, passage_id)        # numpy float32, m/s²
    summary = railcm.refresh(conn, progress=lambda done, total: print(done, "of", total))

Only Python's standard library is needed, and numpy for recording().
"""
import json
import os
import sqlite3
import urllib.parse

__all__ = ["Error", "ExtensionError", "EXTENSION_ENV", "connect", "default_extension",
           "extension_candidates", "load_extension", "recording", "refresh", "version"]

EXTENSION_ENV = "RAILCM_EXTENSION"
MODES = ("ro", "rw", "rwc")


class Error(Exception):
    """A one-line reason why railcm cannot be used as asked (no such database, no extension, ...)."""


class ExtensionError(Error):
    """The railcm extension cannot be found or loaded, or this Python's sqlite3 cannot load any."""


def _here():
    return os.path.dirname(os.path.abspath(__file__))


def extension_candidates():
    """Where connect() looks for railcm.so when given no extension and RAILCM_EXTENSION is unset,
    in order: from a checkout (python/railcm), the checkout's build/railcm.so; installed
    (PREFIX/lib/python3/dist-packages/railcm, or pip's PREFIX/lib/python3.X/dist-packages),
    PREFIX/lib/railcm/railcm.so; then /usr/local/lib/railcm and /usr/lib/railcm."""
    here = _here()
    found = []
    checkout = os.path.normpath(os.path.join(here, "..", ".."))
    if os.path.isfile(os.path.join(checkout, "CMakeLists.txt")):
        found.append(os.path.join(checkout, "build", "railcm.so"))
    found.append(os.path.normpath(os.path.join(here, "..", "..", "..", "railcm", "railcm.so")))
    for fixed in ("/usr/local/lib/railcm/railcm.so", "/usr/lib/railcm/railcm.so"):
        if fixed not in found:
            found.append(fixed)
    return found


def default_extension():
    """The extension connect() loads when given none: $RAILCM_EXTENSION, else the first of
    extension_candidates() that exists. ExtensionError when there is none."""
    named = os.environ.get(EXTENSION_ENV)
    if named:
        return named
    candidates = extension_candidates()
    for path in candidates:
        if os.path.isfile(path):
            return path
    raise ExtensionError("no railcm extension found (looked for %s); give extension=PATH or set %s"
                         % (", ".join(candidates), EXTENSION_ENV))


def _message(error):
    """SQLite's message on one line, with its result code's name when not the generic one."""
    text = " ".join(str(error).split()) or type(error).__name__
    name = getattr(error, "sqlite_errorname", None)
    return "%s (%s)" % (text, name) if name and name != "SQLITE_ERROR" else text


def load_extension(conn, extension=None):
    """Loads railcm into an open sqlite3 connection (extension as for connect()), leaving
    extension loading off afterwards. Returns the path loaded."""
    path = extension if extension else default_extension()
    if not hasattr(conn, "enable_load_extension"):
        raise ExtensionError("this Python's sqlite3 module cannot load extensions (it was built without "
                             "SQLite extension loading: no enable_load_extension); use a Python built with "
                             "--enable-loadable-sqlite-extensions, such as Debian's /usr/bin/python3")
    try:
        conn.enable_load_extension(True)
    except sqlite3.Error as error:
        raise ExtensionError("this Python's SQLite refuses to load extensions: %s" % _message(error))
    try:
        # SQLite adds the platform's suffix itself; given with it, it is used as it is.
        conn.load_extension(path)
    except sqlite3.Error as error:
        raise ExtensionError("cannot load the railcm extension %s: %s" % (path, _message(error)))
    finally:
        conn.enable_load_extension(False)
    return path


def connect(path, extension=None, *, mode="rwc", timeout=5.0, isolation_level=None, trusted_schema=False):
    """A sqlite3 connection to the database at path with the railcm extension loaded.

    extension: the path of railcm.so; None: $RAILCM_EXTENSION, else the installed one
    (extension_candidates()); False: load none (a plain connection, opened the same way).
    mode: 'rwc' (default) creates a missing database, 'rw' and 'ro' need one that exists and is
    a regular file ('ro' opens it read-only). timeout: seconds to wait for another connection's
    lock. isolation_level: as sqlite3.connect's; None (default) leaves transactions to the SQL
    (cm_refresh and the other procedures refuse to run inside one). trusted_schema: False
    (default) treats the database as untrusted (PRAGMA trusted_schema off: its views and
    triggers may call only innocuous functions, docs/database.md); True keeps SQLite's default.
    Extension loading is off again once railcm is loaded. Raises Error (ExtensionError for the
    extension) with a one-line reason."""
    if mode not in MODES:
        raise ValueError("mode must be one of %s, not %r" % (", ".join(MODES), mode))
    path = os.fspath(path)
    memory = path == ":memory:"
    if not memory and mode != "rwc":
        if not os.path.exists(path):
            raise Error("no such database: %s (make it with sql/schema.sql)" % path)
        if not os.path.isfile(path):
            raise Error("database %s is not a regular file" % path)
    try:
        if memory:
            conn = sqlite3.connect(path, timeout=timeout, isolation_level=isolation_level)
        else:
            conn = sqlite3.connect("file:%s?mode=%s" % (urllib.parse.quote(os.path.abspath(path)), mode), uri=True,
                                   timeout=timeout, isolation_level=isolation_level)
    except sqlite3.Error as error:
        raise Error("cannot open database %s: %s" % (path, _message(error)))
    try:
        if not trusted_schema:
            conn.execute("PRAGMA trusted_schema = OFF")
            if conn.execute("SELECT trusted_schema FROM pragma_trusted_schema").fetchone()[0] != 0:
                raise Error("cannot turn trusted_schema off in %s" % path)
        if extension is not False:
            load_extension(conn, extension)
    except sqlite3.Error as error:
        conn.close()
        raise Error("cannot use database %s: %s" % (path, _message(error)))
    except Error:
        conn.close()
        raise
    return conn


def version(conn):
    """The loaded extension's version, railcm_version()."""
    return conn.execute("SELECT railcm_version()").fetchone()[0]


def recording(conn, passage_id):
    """A passage's recording (passages.accel) as a numpy float32 array of m/s², whether it is
    stored as raw float32 samples or coded (ts_encode): the extension decodes it
    (ts_slice over the whole recording returns raw float32). Error when there is no such
    passage or its recording was dropped (retention)."""
    import numpy as np

    rows = conn.execute("SELECT accel IS NULL, ts_slice(accel, 1, 0, ts_len(accel) + 1) FROM passages "
                        "WHERE passage_id = ?", (passage_id,)).fetchall()
    if not rows:
        raise Error("no passage %r" % (passage_id,))
    dropped, blob = rows[0]
    if dropped:
        raise Error("passage %r has no recording (dropped by retention)" % (passage_id,))
    return np.frombuffer(blob, dtype="<f4")


_PROGRESS_FUNCTION = "railcm_python_progress"


def refresh(conn, progress=None, batch_size=None):
    """Runs cm_refresh() on conn (metrics, daily rollups, alerts: docs/database.md, "Refresh")
    and returns its JSON summary as a dict. progress(done, total) is called with done = 0 before
    the first batch and after each committed batch of batch_size passages (default 128); an
    exception it raises stops the refresh there (the committed batches stay) and is raised
    again here. conn must not be in an open transaction, and progress must not use conn."""
    # cm_refresh's own default batch (a NULL argument would make it return NULL unrun).
    batch_size = 128 if batch_size is None else batch_size
    if progress is None:
        row = conn.execute("SELECT cm_refresh(?)", (batch_size,)).fetchone()
        return json.loads(row[0])
    raised = []

    def call(done, total):
        if raised:
            raise RuntimeError("progress failed")
        try:
            progress(done, total)
        except BaseException as error:  # KeyboardInterrupt too: stop the refresh, raise it here
            raised.append(error)
            raise
        return None

    conn.create_function(_PROGRESS_FUNCTION, 2, call)
    try:
        row = conn.execute("SELECT cm_refresh(?, ?)", (batch_size, _PROGRESS_FUNCTION)).fetchone()
    except sqlite3.Error:
        if raised:
            raise raised[0] from None
        raise
    finally:
        # Python's sqlite3 (3.11) cannot drop a function: the name stays, calling no progress.
        conn.create_function(_PROGRESS_FUNCTION, 2, _not_refreshing)
    return json.loads(row[0])


def _not_refreshing(done, total):
    raise RuntimeError("%s is called by railcm.refresh() only" % _PROGRESS_FUNCTION)
