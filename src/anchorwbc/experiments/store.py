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
  kill loses at most the trials in flight. Only one process is expected to write at a time
  (the campaign parent; workers return results), but several processes may open the file
  sequentially or read concurrently.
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
import warnings
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any

__all__ = [
    "CAMPAIGN_COLUMNS",
    "TRIAL_COLUMNS",
    "CampaignConflictError",
    "ResultStore",
    "campaign_id",
    "canonical_json",
    "collect_versions",
    "git_revision",
    "machine_info",
    "utc_now",
]

SCHEMA_VERSION = 1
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
    # certificate audit (anchorwbc.audit; NULL for controllers without p_int)
    "p_int_positive_fraction": "REAL",
    "p_int_max_w": "REAL",
    "p_int_positive_integral_j": "REAL",
    "corollary1_worst_violation_j": "REAL",
    "corollary1_worst_interval_violation_j": "REAL",
    "theorem1_violations": "INTEGER",
    "output_error_over_epsilon_max": "REAL",
    "passivity_relaxed_steps": "INTEGER",
    "passivity_slack_max_w": "REAL",
    "error": "TEXT",
    "extra_json": "TEXT",
    "finished_utc": "TEXT NOT NULL",
}

_CAMPAIGN_JSON = ("controllers", "config_json", "versions_json", "machine_json")
_TRIAL_JSON = ("disturbance_json", "extra_json")
_TRIAL_REQUIRED = ("campaign_id", "scenario", "controller", "trial", "seed", "success")
_TRIAL_KEY = ("campaign_id", "controller", "trial")


class CampaignConflictError(ValueError):
    """A campaign id is already registered with a different scenario, seed or config."""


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

    Usable as a context manager. Opening creates the schema if missing (and adds any
    columns introduced by a newer version of this module).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = str(path)
        if self.path != ":memory:":
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        self._conn = sqlite3.connect(self.path, timeout=30.0)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute("PRAGMA journal_mode=WAL")
        self._conn.execute("PRAGMA synchronous=NORMAL")
        self._conn.execute("PRAGMA foreign_keys=ON")
        self._create_schema()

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

    def _create_schema(self) -> None:
        with self._conn:
            self._conn.execute(_create_table_sql("campaigns", CAMPAIGN_COLUMNS, ()))
            unique = f"UNIQUE ({', '.join(_TRIAL_KEY)})"
            self._conn.execute(_create_table_sql("trials", TRIAL_COLUMNS, (unique,)))
            self._add_missing_columns("campaigns", CAMPAIGN_COLUMNS)
            self._add_missing_columns("trials", TRIAL_COLUMNS)
            self._conn.execute(
                "CREATE INDEX IF NOT EXISTS trials_scenario ON trials (scenario, campaign_id)"
            )
            self._conn.execute(f"PRAGMA user_version={SCHEMA_VERSION}")

    def _add_missing_columns(self, table: str, columns: Mapping[str, str]) -> None:
        existing = {row["name"] for row in self._conn.execute(f"PRAGMA table_info({table})")}
        for name, decl in columns.items():
            if name not in existing:
                # ALTER TABLE cannot add NOT NULL/PRIMARY KEY columns without a default.
                plain = decl.split()[0]
                self._conn.execute(f"ALTER TABLE {table} ADD COLUMN {name} {plain}")

    def columns(self, table: str) -> list[str]:
        """Column names of ``table`` as stored in the database file."""
        if table not in ("campaigns", "trials"):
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
        with self._conn:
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
        crashed row (``error`` not NULL) is replaced.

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
        with self._conn:
            cursor = self._conn.execute(sql, values)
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

    def success_counts(self, campaign_id: str) -> dict[str, tuple[int, int]]:
        """``{controller: (successes, recorded trials)}`` for a campaign."""
        rows = self._conn.execute(
            "SELECT controller, SUM(success), COUNT(*) FROM trials WHERE campaign_id = ? "
            "GROUP BY controller ORDER BY controller",
            (campaign_id,),
        )
        return {row[0]: (int(row[1]), int(row[2])) for row in rows}


def _create_table_sql(table: str, columns: Mapping[str, str], constraints: Iterable[str]) -> str:
    parts = [f"{name} {decl}" for name, decl in columns.items()] + list(constraints)
    return f"CREATE TABLE IF NOT EXISTS {table} ({', '.join(parts)})"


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
