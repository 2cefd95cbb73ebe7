"""SQLite result store for Monte-Carlo campaigns (stdlib :mod:`sqlite3` only).

Two tables:

``campaigns``
    One row per campaign: scenario, campaign seed, number of trials asked for, controllers,
    the full configuration (canonical JSON), git revision, package versions, creation time and
    machine description.
``trials``
    One row per (campaign, controller, trial) with the outcome and metrics of that trial,
    ``UNIQUE(campaign_id, controller, trial)``.

Design decisions
----------------
* **Campaign identity.** :func:`campaign_id` hashes *only* ``scenario``, ``seed`` and
  ``config`` (sha256 of canonical JSON, first 16 hex characters). The number of trials, the
  worker count, the backend and the list of controllers are deliberately *not* part of the
  identity: re-running the same command, asking for more trials, adding a controller or
  switching from 2 local workers to a Ray cluster finds the same campaign and resumes it.
  Anything that changes the *physics or controllers* of a trial must therefore be inside
  ``config``.
* **Re-registration.** :meth:`ResultStore.register_campaign` keeps the first registration's
  provenance (git revision, versions, machine, creation time); it raises
  :class:`CampaignConflictError` if the stored scenario/seed/config differ, grows
  ``n_trials`` to the maximum asked for and extends ``controllers`` (order-preserving union).
  A different git revision or package versions on resume only emits a :class:`UserWarning`.
* **Duplicates.** :meth:`ResultStore.record_trial` never creates a second row for the same
  ``(campaign_id, controller, trial)``. An existing *finished* row (``error IS NULL``) is kept
  and the new one ignored (first result wins; trials are deterministic in their seed). An
  existing *crashed* row (``error IS NOT NULL``) is replaced, so crashed trials can be retried.
* **Durability.** WAL journal mode; every :meth:`record_trial` is its own transaction, so a
  kill loses at most the trials in flight. Several campaign processes may write the same
  file at once: a trial is *claimed* (``claims`` table, see :meth:`ResultStore.try_claim`)
  before it runs, in an ``IMMEDIATE`` transaction, so two processes never run the same trial;
  recording a trial drops its claim in the same transaction.
* **Not our file.** Opening checks the file before anything is written: a directory, a file
  that is not SQLite, a damaged database, another program's database or tables of another
  schema raise :class:`StoreError` (a one-line message naming the file) and leave the file
  byte-for-byte untouched. ``ResultStore(path, readonly=True)`` (the report, ``campaigns``)
  opens ``file:...?mode=ro`` and never creates, migrates or alters anything.

Schema versions and migration
-----------------------------
The schema version is ``PRAGMA user_version`` (:data:`SCHEMA_VERSION`):

* 0 -- an empty database (no tables): a writer creates the current schema.
* 1 -- ``campaigns`` and ``trials`` with the columns of :data:`CAMPAIGN_COLUMNS` and
  :data:`TRIAL_COLUMNS` (the first released layout).
* 2 -- adds the ``claims`` table (:data:`CLAIM_COLUMNS`) for concurrent campaigns.

Opening a store *for writing* runs the steps of :data:`MIGRATIONS` from the stored version up
to :data:`SCHEMA_VERSION`, all in one transaction (a failure leaves the file as it was). A
read-only open accepts any version from :data:`OLDEST_SCHEMA_VERSION` to
:data:`SCHEMA_VERSION` as is. A newer version is refused (upgrade anchorwbc). To change the
schema: bump :data:`SCHEMA_VERSION`, add the step ``old -> old + 1`` to :data:`MIGRATIONS`
(``CREATE TABLE``/``ALTER TABLE ... ADD COLUMN`` with a default, never dropping data) and
teach :func:`_schema_problem` the new version's required tables; docs/reliability.md keeps
the same list.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import json
import math
import os
import platform
import sqlite3
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any, TypeVar

__all__ = [
    "CAMPAIGN_COLUMNS",
    "CLAIM_COLUMNS",
    "MIGRATIONS",
    "SCHEMA_VERSION",
    "TRIAL_COLUMNS",
    "CampaignConflictError",
    "ClaimOwner",
    "ResultStore",
    "StoreError",
    "campaign_id",
    "canonical_json",
    "collect_versions",
    "git_revision",
    "machine_info",
    "read_store",
    "utc_now",
]

T = TypeVar("T")

SCHEMA_VERSION = 2
OLDEST_SCHEMA_VERSION = 1
CLAIM_DONE, CLAIM_BUSY, CLAIM_TAKEN = "done", "busy", "claimed"
BUSY_TIMEOUT_S = 30.0
CAMPAIGN_ID_LENGTH = 16
VERSIONED_PACKAGES = ("numpy", "scipy", "mujoco", "daqp", "proxsuite", "anchorwbc", "ray")

#: Column name -> SQL declaration of the ``campaigns`` table.
CAMPAIGN_COLUMNS: dict[str, str] = {
    "campaign_id": "TEXT PRIMARY KEY",
    "scenario": "TEXT NOT NULL",
    "seed": "INTEGER NOT NULL",
    "n_trials": "INTEGER NOT NULL",
    "controllers": "TEXT NOT NULL",
    "config_json": "TEXT NOT NULL",
    "git_revision": "TEXT",
    "versions_json": "TEXT",
    "created_utc": "TEXT NOT NULL",
    "machine_json": "TEXT",
}

#: Column name -> SQL declaration of the ``trials`` table.
TRIAL_COLUMNS: dict[str, str] = {
    "id": "INTEGER PRIMARY KEY AUTOINCREMENT",
    "campaign_id": "TEXT NOT NULL REFERENCES campaigns(campaign_id)",
    "scenario": "TEXT NOT NULL",
    "controller": "TEXT NOT NULL",
    "trial": "INTEGER NOT NULL",
    "seed": "INTEGER NOT NULL",
    "disturbance_json": "TEXT",
    "success": "INTEGER NOT NULL CHECK (success IN (0, 1))",
    "failure_reason": "TEXT",
    "fall_time_s": "REAL",
    "energy_tau2": "REAL",
    "max_com_error_m": "REAL",
    "max_output_error_m": "REAL",
    "epsilon_estimate_m": "REAL",
    "solve_time_median_us": "REAL",
    "solve_time_max_us": "REAL",
    "wall_time_s": "REAL",
    "error": "TEXT",
    "extra_json": "TEXT",
    "finished_utc": "TEXT NOT NULL",
}

#: Column name -> SQL declaration of the ``claims`` table (schema version 2): one row per
#: trial being run, by whom, and until when the lease holds without a renewal.
CLAIM_COLUMNS: dict[str, str] = {
    "campaign_id": "TEXT NOT NULL",
    "controller": "TEXT NOT NULL",
    "trial": "INTEGER NOT NULL",
    "owner": "TEXT NOT NULL",
    "host": "TEXT NOT NULL",
    "pid": "INTEGER NOT NULL",
    "pid_started": "REAL",
    "lease_until": "REAL NOT NULL",
}

_CAMPAIGN_JSON = ("controllers", "config_json", "versions_json", "machine_json")
_TRIAL_JSON = ("disturbance_json", "extra_json")
_TRIAL_REQUIRED = ("campaign_id", "scenario", "controller", "trial", "seed", "success")
_TRIAL_KEY = ("campaign_id", "controller", "trial")


class CampaignConflictError(ValueError):
    """A campaign id is already registered with a different scenario, seed or config."""


class StoreError(ValueError):
    """The file cannot be used as a result store; the message is one line naming the file."""


@dataclass(frozen=True)
class ClaimOwner:
    """Who holds a claim: a random token per campaign run, plus the process that runs it.

    ``pid_started`` (the process start time) tells a live claimant from a recycled pid.
    """

    token: str
    host: str
    pid: int
    pid_started: float | None


def utc_now() -> str:
    """Current UTC time as ISO-8601 with a trailing ``Z`` (second resolution)."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _jsonable(value: Any) -> Any:
    """``json.dumps`` fallback: numpy scalars/arrays, paths, sets and dataclass-likes."""
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, set | frozenset):
        return sorted(value)
    if hasattr(value, "__dataclass_fields__"):
        return {name: getattr(value, name) for name in value.__dataclass_fields__}
    raise TypeError(f"object of type {type(value).__name__} is not JSON serializable")


def canonical_json(value: Any) -> str:
    """Deterministic compact JSON (sorted keys, no whitespace, numpy-aware)."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), default=_jsonable, allow_nan=True
    )


def campaign_id(scenario: str, seed: int, config: Mapping[str, Any]) -> str:
    """Deterministic short campaign identifier.

    sha256 of the canonical JSON of ``{"scenario", "seed", "config"}``, first 16 hex
    characters. ``n_trials``, worker count, backend and controllers are intentionally not
    included so that re-running (or extending) the same campaign finds it again.
    """
    payload = canonical_json({"scenario": scenario, "seed": int(seed), "config": config})
    return hashlib.sha256(payload.encode("utf-8")).hexdigest()[:CAMPAIGN_ID_LENGTH]


def collect_versions(packages: Sequence[str] = VERSIONED_PACKAGES) -> dict[str, str | None]:
    """Python version and installed package versions (``None`` for missing packages)."""
    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in packages:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def git_revision(path: str | os.PathLike[str] | None = None) -> str | None:
    """``git rev-parse HEAD`` of the repository containing ``path`` (default: this package).

    A ``+dirty`` suffix marks uncommitted changes to tracked files. ``None`` when git or the
    repository is unavailable (e.g. a non-editable install).
    """
    where = Path(path) if path is not None else Path(__file__).resolve().parent
    try:
        head = _git(where, "rev-parse", "HEAD")
        dirty = _git(where, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def _git(where: Path, *args: str) -> str:
    """Run a git command in ``where`` and return its stripped stdout (raises on failure)."""
    result = subprocess.run(
        ["git", "-C", str(where), *args],
        capture_output=True,
        text=True,
        timeout=10,
        check=True,
    )
    return result.stdout.strip()


def _cpu_model() -> str:
    """CPU model name from ``/proc/cpuinfo`` (Linux) or :func:`platform.processor`."""
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, Any]:
    """Platform, hostname, CPU model and core counts of this machine."""
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "hostname": platform.node(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "usable_cores": usable,
        "python_implementation": platform.python_implementation(),
        "python_executable": sys.executable,
    }


def _encode(value: Any) -> Any:
    """Encode a value for a JSON column (strings are assumed to be JSON already)."""
    if value is None or isinstance(value, str):
        return value
    return canonical_json(value)


def _decode(value: Any) -> Any:
    return json.loads(value) if isinstance(value, str) else value


def _scalar(value: Any) -> Any:
    """Convert numpy scalars / bools to plain Python for sqlite binding; NaN -> NULL."""
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


class ResultStore:
    """SQLite-backed store of campaigns and trial results.

    Usable as a context manager. Opening for writing checks that the file is an empty
    database or a result store (:class:`StoreError` otherwise, file untouched), then creates
    or migrates the schema (see the module docstring). ``readonly=True`` opens the file
    read-only (``mode=ro``; ``immutable=1`` when no writer has it open, so nothing is
    created next to it either) and only accepts an existing store.
    """

    def __init__(self, path: str | os.PathLike[str], *, readonly: bool = False) -> None:
        self.path = str(path)
        self.readonly = readonly
        self._immutable = False
        if self.path == ":memory:":
            if readonly:
                raise StoreError(":memory: cannot be opened read-only")
            self._conn = sqlite3.connect(self.path)
        elif readonly:
            self._conn = self._open_readonly()
        else:
            self._conn = self._open_for_writing()
        self._conn.row_factory = sqlite3.Row
        try:
            self._prepare()
        except BaseException:
            self._conn.close()
            raise

    # ------------------------------------------------------------------ opening
    def _open_readonly(self) -> sqlite3.Connection:
        _check_file(self.path, must_exist=True)
        wal = Path(self.path + "-wal")
        # No -wal file: no connection has the database open, so it can be read as an
        # immutable file (no -shm/-wal is created; works in a read-only directory).
        # :meth:`snapshot_is_stale` tells a reader whether a writer appeared meanwhile.
        self._immutable = not wal.exists()
        query = "mode=ro&immutable=1" if self._immutable else "mode=ro"
        uri = f"{Path(self.path).resolve().as_uri()}?{query}"
        return sqlite3.connect(uri, uri=True, timeout=BUSY_TIMEOUT_S)

    def _open_for_writing(self) -> sqlite3.Connection:
        path = Path(self.path)
        _check_file(self.path, must_exist=False)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"{path}: cannot create {path.parent} ({exc.strerror})") from None
        _check_writable(path)
        return sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S)

    def _prepare(self) -> None:
        try:
            if self.readonly:
                problem = _schema_problem(self._conn)
                if problem is not None:
                    raise StoreError(f"{self.path}: {problem}")
            else:
                self._conn.execute("PRAGMA foreign_keys=ON")
                self._migrate()
                self._conn.execute("PRAGMA journal_mode=WAL")
                self._conn.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: {_sqlite_problem(exc)}") from None

    def _migrate(self) -> None:
        """Validate, then create or upgrade the schema in one IMMEDIATE transaction."""
        with self._immediate():
            version = _user_version(self._conn)
            if version == 0 and not _tables(self._conn):
                version = _create_v1(self._conn)
            problem = _schema_problem(self._conn)
            if problem is not None:
                raise StoreError(f"{self.path}: {problem}")
            while version < SCHEMA_VERSION:
                MIGRATIONS[version](self._conn)
                version += 1
                self._conn.execute(f"PRAGMA user_version={version}")

    @contextlib.contextmanager
    def _immediate(self) -> Iterator[None]:
        """A write transaction that takes the database's write lock at once."""
        self._conn.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self._conn.rollback()
            raise
        self._conn.commit()

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Close the underlying connection."""
        self._conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def snapshot_is_stale(self) -> bool:
        """True if this read-only view was opened immutable and a writer appeared since
        (a ``-wal`` file exists now): what was read may be torn, read it again."""
        return self._immutable and Path(self.path + "-wal").exists()

    @property
    def schema_version(self) -> int:
        """``PRAGMA user_version`` of the file."""
        return _user_version(self._conn)

    def columns(self, table: str) -> list[str]:
        """Column names of ``table`` as stored in the database file."""
        if table not in ("campaigns", "trials", "claims"):
            raise ValueError(f"unknown table {table!r}")
        return [row["name"] for row in self._conn.execute(f"PRAGMA table_info({table})")]

    @property
    def journal_mode(self) -> str:
        """SQLite journal mode of the connection (``"wal"`` unless unsupported)."""
        return str(self._conn.execute("PRAGMA journal_mode").fetchone()[0])

    # ------------------------------------------------------------------ campaigns
    def register_campaign(
        self,
        campaign_id: str,
        scenario: str,
        seed: int,
        n_trials: int,
        controllers: Sequence[str],
        config: Mapping[str, Any],
        *,
        git_revision: str | None = None,
        versions: Mapping[str, Any] | None = None,
        machine: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Insert a campaign, or keep the existing one with the same identity.

        Raises:
            CampaignConflictError: ``campaign_id`` exists with another scenario/seed/config.

        Returns:
            The stored campaign row (decoded, see :meth:`campaigns`).
        """
        config_json = canonical_json(config)
        with self._immediate():
            existing = self._campaign_row(campaign_id)
            if existing is None:
                self._insert_campaign(
                    campaign_id,
                    scenario,
                    seed,
                    n_trials,
                    controllers,
                    config_json,
                    git_revision,
                    versions,
                    machine,
                )
            else:
                _check_same_campaign(existing, scenario, seed, config_json)
                _warn_on_provenance_change(existing, git_revision, versions)
                self._extend_campaign(existing, n_trials, controllers)
        stored = self.campaign(campaign_id)
        assert stored is not None
        return stored

    def _insert_campaign(
        self,
        cid: str,
        scenario: str,
        seed: int,
        n_trials: int,
        controllers: Sequence[str],
        config_json: str,
        git_rev: str | None,
        versions: Mapping[str, Any] | None,
        machine: Mapping[str, Any] | None,
    ) -> None:
        row = {
            "campaign_id": cid,
            "scenario": scenario,
            "seed": int(seed),
            "n_trials": int(n_trials),
            "controllers": canonical_json(list(controllers)),
            "config_json": config_json,
            "git_revision": git_rev,
            "versions_json": _encode(dict(versions) if versions is not None else None),
            "created_utc": utc_now(),
            "machine_json": _encode(dict(machine) if machine is not None else None),
        }
        names = ", ".join(row)
        marks = ", ".join(f":{name}" for name in row)
        self._conn.execute(f"INSERT INTO campaigns ({names}) VALUES ({marks})", row)

    def _extend_campaign(
        self, existing: sqlite3.Row, n_trials: int, controllers: Sequence[str]
    ) -> None:
        merged = list(json.loads(existing["controllers"]))
        merged += [name for name in controllers if name not in merged]
        self._conn.execute(
            "UPDATE campaigns SET n_trials = MAX(n_trials, ?), controllers = ? "
            "WHERE campaign_id = ?",
            (int(n_trials), canonical_json(merged), existing["campaign_id"]),
        )

    def _campaign_row(self, cid: str) -> sqlite3.Row | None:
        cursor = self._conn.execute("SELECT * FROM campaigns WHERE campaign_id = ?", (cid,))
        row: sqlite3.Row | None = cursor.fetchone()
        return row

    def campaign(self, campaign_id: str) -> dict[str, Any] | None:
        """One decoded campaign row, or ``None`` if unknown."""
        row = self._campaign_row(campaign_id)
        return None if row is None else _decode_row(row, _CAMPAIGN_JSON)

    def campaigns(self) -> list[dict[str, Any]]:
        """All campaigns, oldest first, with JSON columns decoded to Python objects."""
        rows = self._conn.execute("SELECT * FROM campaigns ORDER BY created_utc, campaign_id")
        return [_decode_row(row, _CAMPAIGN_JSON) for row in rows]

    # ------------------------------------------------------------------ trials
    def done_keys(self, campaign_id: str, include_errors: bool = True) -> set[tuple[str, int]]:
        """``{(controller, trial)}`` already recorded for a campaign.

        Args:
            include_errors: If False, trials recorded with a crash (``error`` not NULL) are
                not counted as done, so that a resume re-runs them.
        """
        sql = "SELECT controller, trial FROM trials WHERE campaign_id = ?"
        if not include_errors:
            sql += " AND error IS NULL"
        return {(row[0], int(row[1])) for row in self._conn.execute(sql, (campaign_id,))}

    def record_trial(self, row: Mapping[str, Any]) -> bool:
        """Record one trial result in its own transaction.

        JSON columns (``disturbance_json``, ``extra_json``) accept Python objects or JSON
        strings; ``finished_utc`` defaults to now. An existing finished row with the same
        ``(campaign_id, controller, trial)`` is kept (the new row is ignored); an existing
        crashed row (``error`` not NULL) is replaced. The trial's claim, whoever holds it,
        is dropped in the same transaction.

        Returns:
            True if a row was inserted or replaced, False if the duplicate was ignored.
        """
        values = _prepare_trial_row(row)
        names = list(values)
        updates = ", ".join(f"{n} = excluded.{n}" for n in names if n not in _TRIAL_KEY)
        sql = (
            f"INSERT INTO trials ({', '.join(names)}) "
            f"VALUES ({', '.join(':' + n for n in names)}) "
            f"ON CONFLICT ({', '.join(_TRIAL_KEY)}) DO UPDATE SET {updates} "
            "WHERE trials.error IS NOT NULL"
        )
        key = tuple(values[name] for name in _TRIAL_KEY)
        with self._immediate():
            cursor = self._conn.execute(sql, values)
            self._conn.execute(
                "DELETE FROM claims WHERE campaign_id = ? AND controller = ? AND trial = ?", key
            )
        return cursor.rowcount > 0

    def trials(
        self, campaign_id: str | None = None, scenario: str | None = None
    ) -> list[dict[str, Any]]:
        """Trial rows (optionally filtered), ordered by campaign, controller, trial.

        JSON columns are decoded to Python objects (keys keep their ``*_json`` names).
        """
        clauses, params = [], []
        for column, value in (("campaign_id", campaign_id), ("scenario", scenario)):
            if value is not None:
                clauses.append(f"{column} = ?")
                params.append(value)
        where = f" WHERE {' AND '.join(clauses)}" if clauses else ""
        sql = f"SELECT * FROM trials{where} ORDER BY campaign_id, controller, trial"
        return [_decode_row(row, _TRIAL_JSON) for row in self._conn.execute(sql, params)]

    def trial_counts(self) -> list[dict[str, Any]]:
        """Per campaign and controller: ``recorded`` rows and ``crashed`` ones (no row
        bodies are read, so this is cheap on a store with stored time series)."""
        rows = self._conn.execute(
            "SELECT campaign_id, controller, COUNT(*) AS recorded, "
            "SUM(error IS NOT NULL) AS crashed FROM trials "
            "GROUP BY campaign_id, controller ORDER BY campaign_id, controller"
        )
        return [dict(row) for row in rows]

    def success_counts(self, campaign_id: str) -> dict[str, tuple[int, int]]:
        """``{controller: (successes, recorded trials)}`` for a campaign."""
        rows = self._conn.execute(
            "SELECT controller, SUM(success), COUNT(*) FROM trials WHERE campaign_id = ? "
            "GROUP BY controller ORDER BY controller",
            (campaign_id,),
        )
        return {row[0]: (int(row[1]), int(row[2])) for row in rows}

    # ------------------------------------------------------------------ claims
    def try_claim(
        self,
        key: tuple[str, str, int],
        owner: ClaimOwner,
        *,
        retry_errors: bool,
        lease_s: float,
        is_stale: Callable[[Mapping[str, Any], float], bool],
        now: float | None = None,
    ) -> str:
        """Claim trial ``key = (campaign_id, controller, trial)`` for ``owner``.

        In one IMMEDIATE transaction: a recorded trial (a crashed one too, unless
        ``retry_errors``) is :data:`CLAIM_DONE`; a claim of another owner that
        ``is_stale(claim, now)`` does not call stale is :data:`CLAIM_BUSY`; otherwise the
        claim is (re)written for ``owner`` with a lease of ``lease_s`` seconds and
        :data:`CLAIM_TAKEN` is returned (taking over a stale claim, or renewing our own).
        """
        now = time.time() if now is None else now
        where = "campaign_id = ? AND controller = ? AND trial = ?"
        with self._immediate():
            row = self._conn.execute(f"SELECT error FROM trials WHERE {where}", key).fetchone()
            if row is not None and (row["error"] is None or not retry_errors):
                return CLAIM_DONE
            claim = self._conn.execute(f"SELECT * FROM claims WHERE {where}", key).fetchone()
            if claim is not None and claim["owner"] != owner.token:
                if not is_stale(dict(claim), now):
                    return CLAIM_BUSY
            values = (*key, owner.token, owner.host, owner.pid, owner.pid_started, now + lease_s)
            self._conn.execute(
                f"INSERT OR REPLACE INTO claims ({', '.join(CLAIM_COLUMNS)}) "
                f"VALUES ({', '.join('?' * len(CLAIM_COLUMNS))})",
                values,
            )
        return CLAIM_TAKEN

    def renew_claims(self, token: str, lease_s: float, now: float | None = None) -> int:
        """Extend the lease of every claim of ``token``; returns how many it holds."""
        now = time.time() if now is None else now
        with self._immediate():
            cursor = self._conn.execute(
                "UPDATE claims SET lease_until = ? WHERE owner = ?", (now + lease_s, token)
            )
        return int(cursor.rowcount)

    def release_claims(self, token: str) -> int:
        """Drop every claim of ``token`` (a run that stops); returns how many there were."""
        with self._immediate():
            cursor = self._conn.execute("DELETE FROM claims WHERE owner = ?", (token,))
        return int(cursor.rowcount)

    def claims(self, campaign_id: str | None = None) -> list[dict[str, Any]]:
        """Current claims (all, or of one campaign); empty for a store before version 2."""
        if "claims" not in _tables(self._conn):
            return []
        sql, params = "SELECT * FROM claims", ()
        if campaign_id is not None:
            sql, params = sql + " WHERE campaign_id = ?", (campaign_id,)
        rows = self._conn.execute(sql + " ORDER BY campaign_id, trial, controller", params)
        return [dict(row) for row in rows]


# ---------------------------------------------------------------------------- schema
def _create_table_sql(table: str, columns: Mapping[str, str], constraints: Iterable[str]) -> str:
    parts = [f"{name} {decl}" for name, decl in columns.items()] + list(constraints)
    return f"CREATE TABLE IF NOT EXISTS {table} ({', '.join(parts)})"


def _create_v1(conn: sqlite3.Connection) -> int:
    """Schema version 1 in an empty database: ``campaigns`` and ``trials``."""
    conn.execute(_create_table_sql("campaigns", CAMPAIGN_COLUMNS, ()))
    unique = f"UNIQUE ({', '.join(_TRIAL_KEY)})"
    conn.execute(_create_table_sql("trials", TRIAL_COLUMNS, (unique,)))
    conn.execute("CREATE INDEX IF NOT EXISTS trials_scenario ON trials (scenario, campaign_id)")
    conn.execute("PRAGMA user_version=1")
    return 1


def _add_claims(conn: sqlite3.Connection) -> None:
    """Migration 1 -> 2: the ``claims`` table of concurrent campaigns."""
    key = f"PRIMARY KEY ({', '.join(_TRIAL_KEY)})"
    conn.execute(_create_table_sql("claims", CLAIM_COLUMNS, (key,)))


#: ``version -> step`` upgrading a store from ``version`` to ``version + 1`` (in the open
#: transaction; the caller then sets ``PRAGMA user_version``).
MIGRATIONS: dict[int, Callable[[sqlite3.Connection], None]] = {1: _add_claims}

#: Tables (with their required columns) of each schema version.
_SCHEMA_TABLES: dict[int, dict[str, Mapping[str, str]]] = {
    1: {"campaigns": CAMPAIGN_COLUMNS, "trials": TRIAL_COLUMNS},
    2: {"campaigns": CAMPAIGN_COLUMNS, "trials": TRIAL_COLUMNS, "claims": CLAIM_COLUMNS},
}


def _user_version(conn: sqlite3.Connection) -> int:
    return int(conn.execute("PRAGMA user_version").fetchone()[0])


def _tables(conn: sqlite3.Connection) -> set[str]:
    rows = conn.execute(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
    )
    return {str(row[0]) for row in rows}


def _names(items: Iterable[str], limit: int = 5) -> str:
    names = sorted(items)
    more = f" and {len(names) - limit} more" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def _schema_problem(conn: sqlite3.Connection) -> str | None:
    """Why the database is not a usable result store, or None if it is one."""
    version, tables = _user_version(conn), _tables(conn)
    if not tables:
        return "empty database, not a result store (no campaigns recorded)"
    if not {"campaigns", "trials"} & tables:
        return f"not an anchorwbc result store (its tables: {_names(tables)})"
    if version > SCHEMA_VERSION:
        return (f"schema version {version} is newer than this anchorwbc's "
                f"({SCHEMA_VERSION}); upgrade anchorwbc to use it")
    expected = _SCHEMA_TABLES[max(version, OLDEST_SCHEMA_VERSION)]
    for table in sorted(tables & set(expected)):
        present = {str(row[1]) for row in conn.execute(f"PRAGMA table_info({table})")}
        missing = [name for name in expected[table] if name not in present]
        if missing:
            return f"table {table} has another schema (no column {_names(missing)})"
    absent = set(expected) - tables
    if absent:
        return f"not an anchorwbc result store (no {_names(absent)} table)"
    if version < OLDEST_SCHEMA_VERSION:
        return "not an anchorwbc result store (no schema version)"
    return None


_SQLITE_PROBLEMS = {
    "file is not a database": "not an SQLite database (damaged, or another format)",
    "database disk image is malformed": "damaged SQLite database (malformed)",
    "attempt to write a readonly database": "read-only (a campaign needs to write to it)",
    "unable to open database file": "cannot be opened (unable to open database file)",
    "database is locked": f"locked by another process for more than {BUSY_TIMEOUT_S:g} s",
}


def _sqlite_problem(exc: sqlite3.DatabaseError) -> str:
    """A short description of an sqlite3 error met while opening a store."""
    text = str(exc)
    for pattern, problem in _SQLITE_PROBLEMS.items():
        if pattern in text:
            return problem
    return f"SQLite error: {text}"


def _check_file(path: str, must_exist: bool) -> None:
    """Refuse a directory or a special file before SQLite sees the path.

    The file itself is never opened here: closing any descriptor of a database file drops
    the POSIX locks that SQLite connections of this process hold on it (a classic way to
    corrupt a database). A file that is not SQLite is reported by SQLite itself, read-only.
    """
    p = Path(path)
    if p.is_dir():
        raise StoreError(f"{path}: is a directory, not a result file")
    if not p.exists():
        if must_exist:
            raise StoreError(f"{path}: no such result file")
        return
    if not p.is_file():
        raise StoreError(f"{path}: not a regular file")
    if must_exist and p.stat().st_size == 0:
        raise StoreError(f"{path}: empty file, not a result store")


def _check_writable(path: Path) -> None:
    """A campaign writes the file and creates ``-wal``/``-shm`` files next to it."""
    if path.exists() and not os.access(path, os.W_OK):
        raise StoreError(f"{path}: read-only file (a campaign needs to write to it)")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise StoreError(f"{path}: read-only directory {path.parent} (a campaign needs to "
                         "create files next to the result file)")


def _decode_row(row: sqlite3.Row, json_columns: Sequence[str]) -> dict[str, Any]:
    out = dict(row)
    for name in json_columns:
        if name in out:
            out[name] = _decode(out[name])
    return out


def _prepare_trial_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a trial row and convert it to sqlite-bindable values."""
    unknown = set(row) - set(TRIAL_COLUMNS) - {"id"}
    if unknown:
        raise ValueError(f"unknown trial columns {sorted(unknown)}; put them in extra_json")
    missing = [name for name in _TRIAL_REQUIRED if row.get(name) is None]
    if missing:
        raise ValueError(f"trial row is missing required columns {missing}")
    # Every column is bound (missing ones as NULL) so that replacing a crashed row
    # clears all of its old values.
    values = {name: _scalar(row.get(name)) for name in TRIAL_COLUMNS if name != "id"}
    for name in _TRIAL_JSON:
        if name in values:
            values[name] = _encode(values[name])
    values["success"] = int(bool(values["success"]))
    if values["finished_utc"] is None:
        values["finished_utc"] = utc_now()
    return values


def _check_same_campaign(existing: sqlite3.Row, scenario: str, seed: int, config_json: str) -> None:
    stored = (existing["scenario"], int(existing["seed"]), existing["config_json"])
    if stored != (scenario, int(seed), config_json):
        raise CampaignConflictError(
            f"campaign {existing['campaign_id']} already exists with a different "
            "scenario/seed/config; use another result file or campaign id"
        )


def _warn_on_provenance_change(
    existing: sqlite3.Row, git_rev: str | None, versions: Mapping[str, Any] | None
) -> None:
    changed = []
    if git_rev is not None and existing["git_revision"] not in (None, git_rev):
        changed.append(f"git revision {existing['git_revision']} -> {git_rev}")
    if versions is not None and existing["versions_json"] is not None:
        old = json.loads(existing["versions_json"])
        diffs = [k for k, v in versions.items() if k in old and old[k] != v]
        if diffs:
            changed.append(f"package versions ({', '.join(sorted(diffs))})")
    if changed:
        warnings.warn(
            f"resuming campaign {existing['campaign_id']} with changed "
            + "; ".join(changed)
            + " (the stored provenance is the first run's)",
            UserWarning,
            stacklevel=3,
        )


def read_store(path: str | os.PathLike[str], read: Callable[[ResultStore], T]) -> T:
    """``read(store)`` on a read-only view of the store at ``path``.

    Nothing is created or changed. If a writer appeared while an immutable view was read
    (see :meth:`ResultStore.snapshot_is_stale`), the read is repeated through SQLite's
    locks. An SQLite error while reading (a damaged page) becomes a :class:`StoreError`.
    """
    while True:
        with ResultStore(path, readonly=True) as store:
            try:
                value = read(store)
            except sqlite3.DatabaseError as exc:
                raise StoreError(f"{path}: {_sqlite_problem(exc)}") from None
            if not store.snapshot_is_stale():
                return value
