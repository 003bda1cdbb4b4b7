"""The SQLite index of a sweep: one row per recorded run, its parameters and summary
figures, keyed by the run's parameter hash.

Consistency rules:

- The index is written by the sweep's own process only (workers return their outcome;
  they never open the database), in WAL mode with ``synchronous = FULL``.
- A run is recorded in one transaction, after its folder was renamed into place: a row
  marked "done" always has a complete folder; a folder without a row is an interrupted
  run and is computed again.
- ``key`` is UNIQUE: a run is never recorded twice. A failed run is replaced only when
  it is retried.
- The index remembers the model version (a hash of the model sources) it was made with
  and refuses to mix runs of another version.
"""
import json
import sqlite3
import time
from contextlib import contextmanager
from pathlib import Path

SCHEMA_VERSION = "1"
STATUSES = ("done", "failed")
#: Summary figures stored as columns (cosim.outputs.run_summary.summary keys); the whole summary is
#: kept as JSON too.
METRICS = ("peak_az_m_s2", "peak_az_g", "rms_az_m_s2", "rms_az_g", "dominant_frequency_hz",
           "mean_speed_m_per_h", "max_sinkage_m", "mean_slip", "mean_drawbar_pull_n")
PARAMETER_COLUMNS = (("surface", "TEXT NOT NULL"), ("speed_m_per_h", "REAL NOT NULL"),
                     ("length_m", "REAL NOT NULL"), ("seed", "INTEGER NOT NULL"),
                     ("step_s", "REAL NOT NULL"), ("soil", "TEXT"),
                     ("settings", "TEXT NOT NULL"))
_CASE_COLUMN = {"surface": "surface", "speed": "speed_m_per_h", "length": "length_m",
                "seed": "seed", "step": "step_s", "soil": "soil"}

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    key TEXT NOT NULL UNIQUE,
    status TEXT NOT NULL CHECK (status IN ({', '.join(repr(s) for s in STATUSES)})),
    folder TEXT NOT NULL,
    backend TEXT NOT NULL,
    {', '.join(f'{name} {kind}' for name, kind in PARAMETER_COLUMNS)},
    parameters TEXT NOT NULL,
    {', '.join(f'{m} REAL' for m in METRICS)},
    summary TEXT,
    error TEXT,
    wall_time_s REAL,
    worker TEXT,
    finished_at TEXT NOT NULL
);
"""


class RunIndexError(RuntimeError):
    """The index cannot be used (corrupt, another schema, another model version)."""


class Index:
    """The run index of one sweep folder (``sqlite3`` from the standard library)."""

    def __init__(self, path):
        self.path = Path(path)
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
            self._db.row_factory = sqlite3.Row
            check = self._db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise RunIndexError(f"run index {str(self.path)!r} is damaged ({check})")
            tables = {row[0] for row in self._db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            if tables - {"meta", "runs"} or ("runs" in tables and "meta" not in tables):
                raise RunIndexError(f"{str(self.path)!r} is not a run index of a sweep "
                                    f"(its tables: {', '.join(sorted(tables))}): give the "
                                    "sweep another output folder")
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            with self._transaction():
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self._db.execute(statement)
                version = self.meta("schema_version")
                if version is None:
                    self._set_meta("schema_version", SCHEMA_VERSION)
                elif version != SCHEMA_VERSION:
                    raise RunIndexError(f"run index {str(self.path)!r} has schema version "
                                      f"{version}; this program writes {SCHEMA_VERSION}")
        except sqlite3.DatabaseError as exc:
            raise RunIndexError(f"run index {str(self.path)!r} is not a usable SQLite "
                              f"database: {exc}") from None

    @contextmanager
    def _transaction(self):
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def close(self):
        self._db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- meta ------------------------------------------------------------------------
    def meta(self, key):
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def _set_meta(self, key, value):
        self._db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    def bind_model(self, version):
        """Record the model version, or RunIndexError if the index holds another one."""
        with self._transaction():
            known = self.meta("model_version")
            if known is None:
                self._set_meta("model_version", version)
            elif known != version:
                raise RunIndexError(
                    f"run index {str(self.path)!r} holds runs of model version {known[:12]}, "
                    f"but the model sources are now version {version[:12]}: the results "
                    "would mix two models. Write this sweep to a new output folder.")

    # -- runs ------------------------------------------------------------------------
    def statuses(self):
        """{key: status} of every recorded run."""
        return dict(self._db.execute("SELECT key, status FROM runs").fetchall())

    def forget(self, keys):
        """Remove the rows of ``keys`` (runs to do again: their folders are gone)."""
        with self._transaction():
            self._db.executemany("DELETE FROM runs WHERE key = ?", [(k,) for k in keys])

    def record(self, run, outcome, folder):
        """Record one run (one transaction).

        Parameters
        ----------
        run : cosim.experiment.spec.Run
        outcome : dict
            "status" ("done" or "failed"), "summary" (dict or None), "error" (str or None),
            "wall_time_s" [s], "worker" (str).
        folder : str
            The run's folder, relative to the sweep folder.
        """
        status = outcome["status"]
        if status not in STATUSES:
            raise ValueError(f"run status {status!r} is unknown: valid are {STATUSES}")
        summary = outcome.get("summary") or {}
        p = run.parameters
        row = {"key": run.key, "status": status, "folder": folder, "backend": run.backend,
               **{column: p[field] for field, column in _CASE_COLUMN.items()},
               "settings": json.dumps(p["settings"], sort_keys=True),
               "parameters": json.dumps(p, sort_keys=True),
               **{m: _real(summary.get(m)) for m in METRICS},
               "summary": json.dumps(summary) if summary else None,
               "error": outcome.get("error"), "wall_time_s": outcome.get("wall_time_s"),
               "worker": outcome.get("worker"),
               "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        names = ", ".join(row)
        marks = ", ".join("?" for _ in row)
        with self._transaction():
            self._db.execute("DELETE FROM runs WHERE key = ? AND status = 'failed'", (run.key,))
            self._db.execute(f"INSERT INTO runs ({names}) VALUES ({marks})", list(row.values()))

    def rows(self, status=None):
        """Recorded runs as dicts (in recording order), optionally of one status; the
        JSON columns (settings, parameters, summary) decoded."""
        query = "SELECT * FROM runs"
        args = ()
        if status is not None:
            query += " WHERE status = ?"
            args = (status,)
        out = []
        for row in self._db.execute(query + " ORDER BY id", args):
            item = dict(row)
            for name in ("settings", "parameters", "summary"):
                item[name] = json.loads(item[name]) if item[name] else None
            out.append(item)
        return out

    def integrity(self):
        """SQLite's full integrity check: "ok" or the problems found."""
        return "; ".join(r[0] for r in self._db.execute("PRAGMA integrity_check"))


def _real(value):
    """A summary figure as a float for its column (None stays None)."""
    return None if value is None else float(value)
