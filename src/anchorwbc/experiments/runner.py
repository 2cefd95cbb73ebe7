"""Generic, robot-independent paired Monte-Carlo campaign runner.

A *campaign* runs ``n_trials`` trials for each of several controllers. Trial ``i`` gets the
seed :func:`trial_seed` ``(campaign_seed, i)`` for *every* controller, so the controllers see
the same random disturbance (paired draws, as in the paper's Table II), and the seed does not
depend on the worker count or backend.

:func:`run_campaign` skips trials already in the :class:`~anchorwbc.experiments.store.ResultStore`
(resume), runs the rest and records each result as soon as it arrives (one transaction per
trial). ``trial_fn(spec) -> dict`` must be a picklable top-level function returning at least
``{"success": bool}`` plus any metric columns of the ``trials`` table; unknown keys go to
``extra_json``, a ``"disturbance"`` key (default ``spec.params["disturbance"]``) goes to
``disturbance_json``.

Failure handling
----------------
* ``trial_fn`` raises -> the trial is recorded with ``success=0``,
  ``failure_reason="error"`` and ``error`` = traceback; the campaign goes on.
* A worker process dies (segfault, ``os._exit``, OOM kill) -> ``BrokenProcessPool`` for every
  trial in flight on that pool. Those trials are *suspects*: each is re-run alone in its own
  single-use one-process pool (up to ``workers`` of them concurrently, the shared pool is
  recreated for the remaining trials). A suspect that kills its private worker is the culprit
  and is recorded with ``failure_reason="worker_died"``; the innocent ones get their normal
  result. So exactly the offending trials are marked, nothing is lost or duplicated.
  (Ray retries crashed tasks ``RAY_MAX_RETRIES`` times, then records ``worker_died``.)
* Ctrl-C (or SIGTERM while the campaign runs in the main thread) -> worker processes are
  terminated, in-flight trials are dropped, everything already recorded stays, and
  :class:`CampaignInterrupted` (a ``KeyboardInterrupt`` carrying the summary) is raised.
  Re-running the same command resumes.
* The parent is SIGKILLed -> its workers die with it (:mod:`.lifetime`: parent-death signal
  plus a watchdog thread in each worker), so no orphan keeps running or waiting.
* Crashed trials are re-run on resume (``retry_errors=True``, the default); pass
  ``retry_errors=False`` to keep them as they are.

Concurrent runs
---------------
Each trial is claimed in the store right before it is submitted (:mod:`.claims`), so two
processes running the same campaign on one file split the trials instead of both running
all of them. Trials claimed by another live run are retried after this run's own ones,
every :data:`WAIT_POLL_S` seconds, until they are recorded or their claim goes stale (the
claimant died or its lease expired) and is taken over: a run returns when every requested
trial is recorded.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    CancelledError,
    Future,
    ProcessPoolExecutor,
    wait,
)
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .claims import TrialClaims
from .lifetime import die_with_parent
from .progress import ProgressReporter
from .store import (
    TRIAL_COLUMNS,
    ResultStore,
    campaign_id,
    canonical_json,
    collect_versions,
    git_revision,
    machine_info,
)

__all__ = [
    "BACKENDS",
    "FAILURE_ERROR",
    "FAILURE_WORKER_DIED",
    "CampaignInterrupted",
    "CampaignMeta",
    "CampaignSummary",
    "TrialFn",
    "TrialSpec",
    "build_specs",
    "cap_workers",
    "error_row",
    "execute_trial",
    "run_campaign",
    "trial_seed",
]

BACKENDS = ("local", "ray")
FAILURE_ERROR = "error"
FAILURE_WORKER_DIED = "worker_died"
RAY_MAX_RETRIES = 2
RAY_INSTALL_HINT = 'pip install -e ".[ray]"'
DEFAULT_START_METHOD = "spawn"
WAIT_POLL_S = 1.0

_IDENTITY_COLUMNS = ("campaign_id", "scenario", "controller", "trial", "seed")
_RESULT_COLUMNS = frozenset(TRIAL_COLUMNS) - {"id", "finished_utc", *_IDENTITY_COLUMNS}


# ---------------------------------------------------------------------------- seeds & specs
def trial_seed(campaign_seed: int, trial: int) -> int:
    """Seed of trial ``trial`` of a campaign, identical for all controllers.

    ``SeedSequence(campaign_seed, spawn_key=(trial,))`` -- the same stream as
    ``SeedSequence(campaign_seed).spawn(n)[trial]`` for any ``n > trial`` -- reduced to a
    32-bit unsigned integer (accepted by every RNG API, fits SQLite INTEGER).
    """
    if campaign_seed < 0 or trial < 0:
        raise ValueError("campaign_seed and trial must be non-negative")
    seq = np.random.SeedSequence(int(campaign_seed), spawn_key=(int(trial),))
    return int(seq.generate_state(1, dtype=np.uint32)[0])


@dataclass(frozen=True)
class TrialSpec:
    """Everything a worker needs to run one trial of one controller."""

    campaign_id: str
    scenario: str
    controller: str
    trial: int
    seed: int
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> tuple[str, int]:
        """``(controller, trial)``, the per-campaign identity of the trial."""
        return self.controller, self.trial


@dataclass(frozen=True)
class CampaignMeta:
    """Identity and description of a campaign (see :func:`store.campaign_id`)."""

    campaign_id: str
    scenario: str
    seed: int
    n_trials: int
    controllers: tuple[str, ...]
    config: dict[str, Any]

    @classmethod
    def create(
        cls,
        scenario: str,
        seed: int,
        n_trials: int,
        controllers: Sequence[str],
        config: Mapping[str, Any],
    ) -> CampaignMeta:
        """Build the meta with the deterministic id of ``(scenario, seed, config)``."""
        config = dict(config)
        return cls(
            campaign_id=campaign_id(scenario, seed, config),
            scenario=scenario,
            seed=int(seed),
            n_trials=int(n_trials),
            controllers=tuple(controllers),
            config=config,
        )


def build_specs(
    meta: CampaignMeta,
    params_fn: Callable[[int, int], dict[str, Any]] | None = None,
) -> list[TrialSpec]:
    """All specs of a campaign, ordered trial-major (controllers of a trial are adjacent).

    Args:
        meta: The campaign.
        params_fn: Optional ``(trial, seed) -> params`` (e.g. the drawn disturbance); called
            once per trial so that all controllers share the same params.
    """
    specs = []
    for trial in range(meta.n_trials):
        seed = trial_seed(meta.seed, trial)
        params = params_fn(trial, seed) if params_fn is not None else {}
        for controller in meta.controllers:
            specs.append(
                TrialSpec(meta.campaign_id, meta.scenario, controller, trial, seed, dict(params))
            )
    return specs


TrialFn = Callable[[TrialSpec], Mapping[str, Any]]


# ---------------------------------------------------------------------------- summary
@dataclass
class CampaignSummary:
    """Outcome of :func:`run_campaign` (counts cover the requested specs only)."""

    campaign_id: str
    total: int
    skipped: int
    ran: int
    errors: int
    interrupted: bool
    wall_time_s: float
    counts: dict[str, tuple[int, int]]

    def as_dict(self) -> dict[str, Any]:
        """Plain-dict view (JSON-friendly)."""
        return asdict(self)


class CampaignInterrupted(KeyboardInterrupt):
    """Raised by :func:`run_campaign` on Ctrl-C / SIGTERM; ``summary`` has what was recorded."""

    def __init__(self, summary: CampaignSummary) -> None:
        super().__init__(f"campaign {summary.campaign_id} interrupted")
        self.summary = summary


# ---------------------------------------------------------------------------- trial execution
def execute_trial(trial_fn: TrialFn, spec: TrialSpec, catch_all: bool = True) -> dict[str, Any]:
    """Run ``trial_fn(spec)`` and turn its result (or exception) into a ``trials`` row.

    Runs in the worker. JSON columns are encoded here so that unserializable results become
    trial errors rather than crashing the parent. ``finished_utc`` is set by the store.

    Args:
        catch_all: Also record ``BaseException`` (workers). In-process runs pass False so
            that ``KeyboardInterrupt`` stops the campaign.
    """
    start = time.perf_counter()
    catch: type[BaseException] | tuple[type[BaseException], ...]
    catch = BaseException if catch_all else (Exception, SystemExit)
    try:
        result = trial_fn(spec)
        return _result_row(spec, result, time.perf_counter() - start)
    except catch:
        return error_row(spec, traceback.format_exc(), time.perf_counter() - start)


def _identity(spec: TrialSpec) -> dict[str, Any]:
    return {name: getattr(spec, name) for name in _IDENTITY_COLUMNS}


def _result_row(spec: TrialSpec, result: Mapping[str, Any], wall_s: float) -> dict[str, Any]:
    if not isinstance(result, Mapping) or "success" not in result:
        raise TypeError(f"trial_fn must return a mapping with a 'success' key, got {result!r}")
    values = dict(result)
    extra = dict(values.pop("extra", None) or {})
    extra.update(values.pop("extra_json", None) or {})
    disturbance = values.pop("disturbance", values.pop("disturbance_json", None))
    if disturbance is None:
        disturbance = spec.params.get("disturbance")
    row = _identity(spec)
    for name, value in values.items():
        if name in _RESULT_COLUMNS:
            row[name] = value
        elif name not in _IDENTITY_COLUMNS:
            extra[name] = value
    row["success"] = bool(row["success"])
    row.setdefault("wall_time_s", wall_s)
    row["disturbance_json"] = None if disturbance is None else canonical_json(disturbance)
    row["extra_json"] = canonical_json(extra) if extra else None
    return row


def error_row(
    spec: TrialSpec, error: str, wall_s: float | None = None, reason: str = FAILURE_ERROR
) -> dict[str, Any]:
    """Row of a trial that crashed (``success=0``, ``failure_reason=reason``)."""
    disturbance = spec.params.get("disturbance")
    row = _identity(spec)
    row.update(
        success=False,
        failure_reason=reason,
        error=error,
        wall_time_s=wall_s,
        disturbance_json=None if disturbance is None else canonical_json(disturbance),
    )
    return row


def _worker_init(parent_pid: int | None) -> None:
    """Pool initializer: only the parent handles Ctrl-C (it terminates the workers), and
    the worker dies with its parent (see :func:`.lifetime.die_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return max(len(os.sched_getaffinity(0)), 1)
    return os.cpu_count() or 1


def cap_workers(workers: int, backend: str = "local") -> tuple[int, str | None]:
    """The local worker count limited to :func:`usable_cpus`, and a note when it was cut.

    Ray's ``workers`` (tasks in flight on a cluster) and invalid counts (< 1, rejected
    later with their own message) are returned as they are.
    """
    cpus = usable_cpus()
    if backend != "local" or workers <= cpus:
        return workers, None
    return cpus, f"--workers {workers} capped at {cpus}, the number of usable CPUs"


# ---------------------------------------------------------------------------- local backend
Record = Callable[[dict[str, Any]], None]
Claim = Callable[[TrialSpec], bool]


def _run_in_process(
    specs: Iterable[TrialSpec], trial_fn: TrialFn, record: Record, claim: Claim
) -> None:
    for spec in specs:
        if claim(spec):
            record(execute_trial(trial_fn, spec, catch_all=False))


class _LocalPool:
    """A shared process pool plus single-use isolation pools for crash suspects."""

    def __init__(
        self, trial_fn: TrialFn, workers: int, record: Record, start_method: str, claim: Claim
    ) -> None:
        self._fn = trial_fn
        self._limit = workers
        self._record = record
        self._claim = claim
        self._ctx = multiprocessing.get_context(start_method)
        # Workers of spawn/fork are our children; forkserver's are the server's.
        self._parent_pid = None if start_method == "forkserver" else os.getpid()
        self._shared: ProcessPoolExecutor | None = None
        self._queue: deque[TrialSpec] = deque()
        self._suspects: deque[TrialSpec] = deque()
        self._inflight: dict[Future[dict[str, Any]], _InFlight] = {}

    def run(self, specs: Iterable[TrialSpec]) -> None:
        """Run all specs, recording each result as it completes."""
        self._queue.extend(specs)
        try:
            while self._queue or self._suspects or self._inflight:
                self._fill()
                done, _ = wait(list(self._inflight), return_when=FIRST_COMPLETED)
                for future in done:
                    self._collect(future)
        except BaseException:
            self._kill_all()
            raise
        finally:
            self._shutdown_all()

    def _new_pool(self, workers: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            workers, mp_context=self._ctx, initializer=_worker_init, initargs=(self._parent_pid,)
        )

    def _fill(self) -> None:
        while self._suspects and len(self._inflight) < self._limit:
            spec = self._suspects.popleft()
            pool = self._new_pool(1)
            future = pool.submit(execute_trial, self._fn, spec)
            self._inflight[future] = _InFlight(spec, pool, isolated=True)
        while self._queue and len(self._inflight) < self._limit:
            spec = self._queue.popleft()
            if not self._claim(spec):
                continue
            future = self._submit_shared(spec)
            self._inflight[future] = _InFlight(spec, self._shared_pool())

    def _submit_shared(self, spec: TrialSpec) -> Future[dict[str, Any]]:
        pool = self._shared_pool()
        try:
            return pool.submit(execute_trial, self._fn, spec)
        except BrokenProcessPool:
            self._discard_shared(pool)
            return self._shared_pool().submit(execute_trial, self._fn, spec)

    def _shared_pool(self) -> ProcessPoolExecutor:
        if self._shared is None:
            self._shared = self._new_pool(self._limit)
        return self._shared

    def _discard_shared(self, pool: ProcessPoolExecutor) -> None:
        if pool is self._shared:
            self._shared = None
            pool.shutdown(wait=False, cancel_futures=True)

    def _collect(self, future: Future[dict[str, Any]]) -> None:
        job = self._inflight.pop(future)
        try:
            row = future.result()
        except CancelledError:  # queued on a pool discarded after a worker death
            self._queue.appendleft(job.spec)  # still claimed by us: the claim is renewed
        except BrokenProcessPool:
            self._on_worker_death(job)
        except Exception:  # e.g. the spec or the result could not be pickled
            self._record(error_row(job.spec, traceback.format_exc()))
        else:
            self._record(row)
        if job.isolated:
            job.pool.shutdown(wait=False)

    def _on_worker_death(self, job: _InFlight) -> None:
        if job.isolated:
            msg = "worker process died while running this trial alone (BrokenProcessPool)"
            self._record(error_row(job.spec, msg, reason=FAILURE_WORKER_DIED))
        else:
            self._suspects.append(job.spec)
            self._discard_shared(job.pool)

    def _pools(self) -> list[ProcessPoolExecutor]:
        pools = {id(job.pool): job.pool for job in self._inflight.values()}
        if self._shared is not None:
            pools[id(self._shared)] = self._shared
        return list(pools.values())

    def _kill_all(self) -> None:
        for pool in self._pools():
            # Private attribute (public terminate_workers() only exists from Python 3.14).
            for process in list((getattr(pool, "_processes", None) or {}).values()):
                with contextlib.suppress(Exception):
                    process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
        self._inflight.clear()

    def _shutdown_all(self) -> None:
        for pool in self._pools():
            pool.shutdown(wait=True, cancel_futures=True)
        self._shared = None


@dataclass(frozen=True)
class _InFlight:
    """A submitted trial: its spec, the pool running it, and whether it runs alone."""

    spec: TrialSpec
    pool: ProcessPoolExecutor
    isolated: bool = False


# ---------------------------------------------------------------------------- ray backend
def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            f"the 'ray' backend needs Ray, which is not installed: {RAY_INSTALL_HINT}"
        ) from exc
    return ray


def _run_ray(
    specs: Sequence[TrialSpec],
    trial_fn: TrialFn,
    workers: int,
    record: Record,
    claim: Claim,
    options: Mapping[str, Any],
) -> None:
    ray_address, ray_init_kwargs = options["ray_address"], options["ray_init_kwargs"]
    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"include_dashboard": False}
        kwargs.update(ray_init_kwargs or {})
        ray.init(address=ray_address or None, **kwargs)
    try:
        limit = workers if workers > 0 else max(int(ray.cluster_resources().get("CPU", 1)), 1)
        remote = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(execute_trial)
        fn_ref = ray.put(trial_fn)
        _ray_loop(ray, remote, fn_ref, deque(specs), limit, record, claim)
    finally:
        if started:
            ray.shutdown()


def _ray_loop(
    ray: Any,
    remote: Any,
    fn_ref: Any,
    queue: deque[TrialSpec],
    limit: int,
    record: Record,
    claim: Claim,
) -> None:
    inflight: dict[Any, TrialSpec] = {}
    try:
        while queue or inflight:
            while queue and len(inflight) < limit:
                spec = queue.popleft()
                if claim(spec):
                    inflight[remote.remote(fn_ref, spec)] = spec
            if not inflight:
                break
            ready, _ = ray.wait(list(inflight), num_returns=1)
            for ref in ready:
                spec = inflight.pop(ref)
                record(_ray_result(ray, ref, spec))
    except BaseException:
        for ref in inflight:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)
        raise


def _ray_result(ray: Any, ref: Any, spec: TrialSpec) -> dict[str, Any]:
    died = (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError)
    try:
        row: dict[str, Any] = ray.get(ref)
        return row
    except died:
        return error_row(spec, traceback.format_exc(), reason=FAILURE_WORKER_DIED)
    except ray.exceptions.RayError:
        return error_row(spec, traceback.format_exc())


# ---------------------------------------------------------------------------- orchestration
class _Recorder:
    """Parent-side sink: store, progress and the optional user callback."""

    def __init__(
        self,
        store: ResultStore,
        reporter: ProgressReporter,
        on_result: Callable[[dict[str, Any]], None] | None,
    ) -> None:
        self._store = store
        self._reporter = reporter
        self._on_result = on_result
        self.ran = 0

    def __call__(self, row: dict[str, Any]) -> None:
        self._store.record_trial(row)
        self.ran += 1
        self._reporter.update(
            row["controller"], bool(row["success"]), error=row.get("error") is not None
        )
        if self._on_result is not None:
            self._on_result(row)


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Turn SIGTERM into KeyboardInterrupt for the duration (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _validate(meta: CampaignMeta, specs: Iterable[TrialSpec]) -> list[TrialSpec]:
    """Check specs belong to the campaign; drop duplicate keys (first kept)."""
    unique: dict[tuple[str, int], TrialSpec] = {}
    for spec in specs:
        if spec.campaign_id != meta.campaign_id or spec.scenario != meta.scenario:
            raise ValueError(f"spec {spec.key} does not belong to campaign {meta.campaign_id}")
        if spec.controller not in meta.controllers:
            raise ValueError(f"spec controller {spec.controller!r} not in {meta.controllers}")
        unique.setdefault(spec.key, spec)
    return list(unique.values())


def _register(store: ResultStore, meta: CampaignMeta) -> None:
    store.register_campaign(
        meta.campaign_id,
        meta.scenario,
        meta.seed,
        meta.n_trials,
        meta.controllers,
        meta.config,
        git_revision=git_revision(),
        versions=collect_versions(),
        machine=machine_info(),
    )


def _counts(
    store: ResultStore, cid: str, keys: set[tuple[str, int]], controllers: Sequence[str]
) -> tuple[dict[str, tuple[int, int]], int]:
    """Per-controller ``(successes, recorded)`` and crash count over ``keys``."""
    counts = {name: [0, 0] for name in controllers}
    errors = 0
    for row in store.trials(campaign_id=cid):
        if (row["controller"], row["trial"]) in keys:
            counts[row["controller"]][0] += int(row["success"])
            counts[row["controller"]][1] += 1
            errors += int(row["error"] is not None)
    return {name: (s, n) for name, (s, n) in counts.items()}, errors


def _as_meta(meta: CampaignMeta | Mapping[str, Any]) -> CampaignMeta:
    if isinstance(meta, CampaignMeta):
        return meta
    values = dict(meta)
    values["controllers"] = tuple(values["controllers"])
    return CampaignMeta(**values)


def _dispatch(
    backend: str,
    specs: Sequence[TrialSpec],
    trial_fn: TrialFn,
    workers: int,
    record: Record,
    claim: Claim,
    options: dict[str, Any],
) -> None:
    if backend == "ray":
        _run_ray(specs, trial_fn, workers, record, claim, options)
    elif options["in_process"]:
        _run_in_process(specs, trial_fn, record, claim)
    else:
        _LocalPool(trial_fn, workers, record, options["start_method"], claim).run(specs)


def _run_claimed(
    store: ResultStore,
    todo: Sequence[TrialSpec],
    dispatch: Callable[[Sequence[TrialSpec], Claim], None],
    retry_errors: bool,
    reporter: ProgressReporter,
) -> int:
    """Run ``todo`` claiming each trial, then wait for (or take over) the trials other
    runs hold until every one is recorded. Returns how many others recorded."""
    with TrialClaims(store, retry_errors) as claims:
        pending: Sequence[TrialSpec] = todo
        waiting_said = False
        while pending:
            dispatch(pending, claims.claim)
            pending = claims.take_busy()
            if pending and not waiting_said:
                reporter.message(
                    f"waiting for {len(pending)} trials that another process is running "
                    "(taken over if it dies)"
                )
                waiting_said = True
            if pending:
                time.sleep(WAIT_POLL_S)
        return claims.done_elsewhere


def run_campaign(
    store: ResultStore,
    campaign_meta: CampaignMeta | Mapping[str, Any],
    specs: Iterable[TrialSpec],
    trial_fn: TrialFn,
    workers: int = 1,
    backend: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
    *,
    retry_errors: bool = True,
    in_process: bool | None = None,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    start_method: str = DEFAULT_START_METHOD,
    ray_init_kwargs: Mapping[str, Any] | None = None,
) -> CampaignSummary:
    """Run (or resume) a paired Monte-Carlo campaign.

    Args:
        store: Result store; the campaign is registered (insert-or-keep) first.
        campaign_meta: :class:`CampaignMeta` or a dict with its fields.
        specs: Trials to run (usually :func:`build_specs`); recorded ones are skipped.
        trial_fn: Picklable top-level ``spec -> {"success": bool, metric: value, ...}``.
        workers: Local: process count (>= 1). Ray: max tasks in flight (<= 0: cluster CPUs).
        backend: ``"local"`` (process pool) or ``"ray"``.
        ray_address: Ray cluster address (``None``: start/attach a local Ray).
        progress: Show a progress line on stderr.
        retry_errors: Re-run trials recorded as crashed (``error`` not NULL); False keeps
            them as they are.
        in_process: Run trials in this process (default: ``workers == 1``, local backend).
            In-process runs cannot survive a segfault of the trial.
        on_result: Called with each row after it is recorded (raising
            ``KeyboardInterrupt`` there interrupts the campaign like Ctrl-C).
        start_method: multiprocessing start method of the local pool (``"spawn"`` or
            ``"forkserver"``; ``"fork"`` is unsafe with MuJoCo/BLAS threads).
        ray_init_kwargs: Extra ``ray.init`` keyword arguments (e.g. ``runtime_env``).

    Returns:
        A :class:`CampaignSummary`.

    Raises:
        CampaignInterrupted: On Ctrl-C/SIGTERM, after recorded trials are safely stored.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "local" and workers < 1:
        raise ValueError(f"local backend needs workers >= 1, got {workers}")
    if backend == "ray":
        _import_ray()  # fail early with the install hint
    meta = _as_meta(campaign_meta)
    all_specs = _validate(meta, specs)
    _register(store, meta)
    done = store.done_keys(meta.campaign_id, include_errors=not retry_errors)
    todo = [spec for spec in all_specs if spec.key not in done]
    keys = {spec.key for spec in all_specs}
    initial, _ = _counts(store, meta.campaign_id, keys - {s.key for s in todo}, meta.controllers)
    reporter = ProgressReporter(
        len(all_specs),
        meta.controllers,
        initial=initial,
        label=meta.campaign_id,
        enabled=progress,
    )
    reporter.message(
        f"campaign {meta.campaign_id} ({meta.scenario}): {len(all_specs)} trials, "
        f"{len(all_specs) - len(todo)} already recorded, {len(todo)} to run "
        f"[{backend}, workers={workers}]"
    )
    recorder = _Recorder(store, reporter, on_result)
    options = {
        "ray_address": ray_address,
        "ray_init_kwargs": ray_init_kwargs,
        "in_process": (workers == 1) if in_process is None else in_process,
        "start_method": start_method,
    }
    start = time.monotonic()
    interrupted = False

    def dispatch(specs: Sequence[TrialSpec], claim: Claim) -> None:
        _dispatch(backend, specs, trial_fn, workers, recorder, claim, options)

    elsewhere = 0
    try:
        with _sigterm_as_interrupt():
            elsewhere = _run_claimed(store, todo, dispatch, retry_errors, reporter)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        reporter.close()
    if elsewhere:
        reporter.message(f"{elsewhere} of the trials to run were recorded by another process")
    counts, errors = _counts(store, meta.campaign_id, keys, meta.controllers)
    summary = CampaignSummary(
        campaign_id=meta.campaign_id,
        total=len(all_specs),
        skipped=len(all_specs) - len(todo),
        ran=recorder.ran,
        errors=errors,
        interrupted=interrupted,
        wall_time_s=time.monotonic() - start,
        counts=counts,
    )
    if interrupted:
        reporter.message(f"interrupted: {recorder.ran} trials recorded this run; re-run to resume")
        raise CampaignInterrupted(summary)
    return summary
