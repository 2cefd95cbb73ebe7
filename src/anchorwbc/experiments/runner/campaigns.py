"""Generic, robot-independent paired Monte-Carlo campaign runner.

A *campaign* runs ``n_trials`` trials for each of several controllers. Trial ``i`` gets the
seed :func:`~.specs.trial_seed` ``(campaign_seed, i)`` for *every* controller, so the controllers
see the same random disturbance (paired draws, as in the paper's Table II), and the seed does not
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
  :class:`~.outcome.CampaignInterrupted` (a ``KeyboardInterrupt`` carrying the summary) is raised.
  Re-running the same command resumes.
* The parent is SIGKILLed -> its workers die with it (:mod:`.lifetime`: parent-death signal
  plus a watchdog thread in each worker), so no orphan keeps running or waiting.
* Crashed trials are re-run on resume (``retry_errors=True``, the default); pass
  ``retry_errors=False`` to keep them as they are.

Concurrent runs
---------------
Each trial is claimed in the store right before it is submitted
(:mod:`~anchorwbc.experiments.runner.claims`), so two processes running the same campaign on one
file split the trials instead of both running all of them. Trials claimed by another live run are
retried after this run's own ones, every :data:`WAIT_POLL_S` seconds, until they are recorded or
their claim goes stale (the claimant died or its lease expired) and is taken over: a run returns
when every requested trial is recorded.

Modules: :mod:`.specs` (seeds, specs, campaign meta), :mod:`~anchorwbc.experiments.runner.trials`
(one trial -> one row), :mod:`.local_backend` (process pool), :mod:`.ray_backend` (Ray),
:mod:`.outcome` (what a run returns or raises); this one orchestrates (:func:`run_campaign`) and
re-exports their public names.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any

from anchorwbc.experiments.runner.claims import TrialClaims
from anchorwbc.experiments.runner.local_backend import (
    DEFAULT_START_METHOD,
    _LocalPool,
    _run_in_process,
    cap_workers,
    usable_cpus,
)
from anchorwbc.experiments.runner.outcome import CampaignInterrupted, CampaignSummary
from anchorwbc.experiments.runner.progress import ProgressReporter
from anchorwbc.experiments.runner.ray_backend import (
    RAY_INSTALL_HINT,
    RAY_MAX_RETRIES,
    _import_ray,
    _run_ray,
)
from anchorwbc.experiments.runner.specs import (
    CampaignMeta,
    Claim,
    Record,
    TrialFn,
    TrialSpec,
    build_specs,
    trial_seed,
)
from anchorwbc.experiments.runner.trials import (
    FAILURE_ERROR,
    FAILURE_WORKER_DIED,
    error_row,
    execute_trial,
)
from anchorwbc.experiments.store import ResultStore, collect_versions, git_revision, machine_info

__all__ = [
    "BACKENDS",
    "DEFAULT_START_METHOD",
    "FAILURE_ERROR",
    "FAILURE_WORKER_DIED",
    "RAY_INSTALL_HINT",
    "RAY_MAX_RETRIES",
    "WAIT_POLL_S",
    "CampaignInterrupted",
    "CampaignMeta",
    "CampaignSummary",
    "Claim",
    "Record",
    "TrialFn",
    "TrialSpec",
    "build_specs",
    "cap_workers",
    "error_row",
    "execute_trial",
    "run_campaign",
    "run_campaigns",
    "trial_seed",
    "usable_cpus",
]

BACKENDS = ("local", "ray")
#: Seconds between two looks at trials claimed by another live run.
WAIT_POLL_S = 1.0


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
        self.ran_by: dict[str, int] = {}  # campaign id -> trials recorded by this run

    def __call__(self, row: dict[str, Any]) -> None:
        self._store.record_trial(row)
        self.ran += 1
        cid = str(row["campaign_id"])
        self.ran_by[cid] = self.ran_by.get(cid, 0) + 1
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
        campaign_meta: :class:`~.specs.CampaignMeta` or a dict with its fields.
        specs: Trials to run (usually :func:`~.specs.build_specs`); recorded ones are skipped.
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
        A :class:`~.outcome.CampaignSummary`.

    Raises:
        ~anchorwbc.experiments.runner.outcome.CampaignInterrupted: On Ctrl-C/SIGTERM, after
            recorded trials are safely stored.
    """
    (summary,) = run_campaigns(
        store, [(campaign_meta, specs)], trial_fn, workers, backend, ray_address, progress,
        retry_errors=retry_errors, in_process=in_process, on_result=on_result,
        start_method=start_method, ray_init_kwargs=ray_init_kwargs)
    return summary


def run_campaigns(
    store: ResultStore,
    campaigns: Sequence[tuple[CampaignMeta | Mapping[str, Any], Iterable[TrialSpec]]],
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
) -> list[CampaignSummary]:
    """Run (or resume) several campaigns through one pool (one worker start-up for all,
    e.g. the points of a sweep or an ablation); arguments as :func:`run_campaign`, one
    summary per campaign in order.  On Ctrl-C, :class:`~.outcome.CampaignInterrupted` carries the
    summary of the first campaign with unrecorded trials and (``summaries``) those of all."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "local" and workers < 1:
        raise ValueError(f"local backend needs workers >= 1, got {workers}")
    if backend == "ray":
        _import_ray()  # fail early with the install hint
    plans = []
    for meta_like, specs in campaigns:
        meta = _as_meta(meta_like)
        all_specs = _validate(meta, specs)
        _register(store, meta)
        done = store.done_keys(meta.campaign_id, include_errors=not retry_errors)
        plans.append((meta, all_specs, [spec for spec in all_specs if spec.key not in done]))
    names = list(dict.fromkeys(name for meta, _, _ in plans for name in meta.controllers))
    initial = {name: [0, 0] for name in names}
    for meta, all_specs, todo in plans:
        keys = {spec.key for spec in all_specs} - {s.key for s in todo}
        for name, (k, n) in _counts(store, meta.campaign_id, keys, meta.controllers)[0].items():
            initial[name][0] += k
            initial[name][1] += n
    n_all = sum(len(a) for _, a, _ in plans)
    todo_all = [spec for _, _, todo in plans for spec in todo]
    label = plans[0][0].campaign_id if len(plans) == 1 else f"{len(plans)} campaigns"
    reporter = ProgressReporter(n_all, names, initial={k: (v[0], v[1]) for k, v in
                                                       initial.items()},
                                label=label, enabled=progress)
    for meta, all_specs, todo in plans:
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
            elsewhere = _run_claimed(store, todo_all, dispatch, retry_errors, reporter)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        reporter.close()
    if elsewhere:
        reporter.message(f"{elsewhere} of the trials to run were recorded by another process")
    wall = time.monotonic() - start
    summaries = []
    for meta, all_specs, todo in plans:
        keys = {spec.key for spec in all_specs}
        counts, errors = _counts(store, meta.campaign_id, keys, meta.controllers)
        summaries.append(CampaignSummary(
            campaign_id=meta.campaign_id, total=len(all_specs),
            skipped=len(all_specs) - len(todo), ran=recorder.ran_by.get(meta.campaign_id, 0),
            errors=errors, interrupted=interrupted, wall_time_s=wall, counts=counts))
    if interrupted:
        reporter.message(f"interrupted: {recorder.ran} trials recorded this run; re-run to resume")
        unfinished = [s for s in summaries if s.skipped + s.ran < s.total] or summaries
        raise CampaignInterrupted(unfinished[0], summaries)
    return summaries
