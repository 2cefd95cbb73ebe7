"""Where a control step's time goes, phase by phase (the breakdown in docs/performance.md).

Runs the default walk closed loop at 1 kHz for ``WARMUP + STEPS`` control steps with the
chosen controller, then replays the last ``STEPS`` recorded states through the same
controller, calling the phases of ``WholeBodyController.step`` one by one with a clock
around each: the model update, the controller's ``prepare`` (references, interface
terms), the task residuals and cost accumulation, each constraint block, the bounds, the
solve, the torques and ``finish`` (certificates).  Medians and p90 in µs.  Where the
default blocks are filled by one compiled call (:mod:`anchorwbc.qp.fused_rows`) that call
is one phase; ``ANCHORWBC_KERNELS=numpy`` shows the blocks one by one.

Run: ``python scripts/profile_step.py [proposed|standard]`` (~10 s).  The timings of the
replay are a little lower than ``anchorwbc bench``'s closed-loop ones (no world step
between control steps to evict the caches).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from anchorwbc.config import Layer, resolve_command
from anchorwbc.qp.context import QPContext
from anchorwbc.scenarios.walk import build_walk

WARMUP, STEPS = 500, 3000


def record(name: str) -> tuple[object, list]:
    """(controller, states): a closed-loop walk's (q, v, t, reference) per control step."""
    tree = resolve_command("walk", [name], [
        Layer("profile", {"controllers": {name: {"control_rate": 1000.0}}})])
    world, ctrl, *_, reference = build_walk(tree)
    state = world.state()
    ctrl.reset(state.q, state.v, state.t)
    states = []
    for _ in range(WARMUP + STEPS):
        state = world.state()
        ref = reference(state.t, state)
        states.append((state.q.copy(), state.v.copy(), state.t, ref))
        world.step(ctrl.step(state.q, state.v, state.t, ref).tau, 1)
    return ctrl, states[WARMUP:]


def profile(ctrl, states: list) -> dict[str, list[float]]:
    """Per-phase wall times [µs] of each replayed step."""
    clock = time.perf_counter
    out: dict[str, list[float]] = {}

    def add(key: str, seconds: float) -> None:
        out.setdefault(key, []).append(seconds * 1e6)

    for q, v, _t, ref in states:
        t0 = clock()
        ctrl.model.update(q, v)
        t1 = clock()
        targets, interface = ctrl.prepare(ref)
        t2 = clock()
        qp = ctrl.qp_for(ref.stance)
        ctx = QPContext(ctrl.model, qp.layout, ref, targets, interface)
        p = qp.problem
        t3 = clock()
        qp._assemble_cost(ctx, p)
        t4 = clock()
        if qp.fused_rows is not None and qp.fused_rows.fill(ctx, p):
            t5 = t6 = clock()
            add("constraints + bounds (one call, qp/fused_rows.py)", t5 - t4)
        else:
            for con, rows in qp._blocks:
                ta = clock()
                con.fill(ctx, p.C[rows], p.cl[rows], p.cu[rows], False)
                add(f"constraint: {con.name}", clock() - ta)
            t5 = clock()
            for bound in qp.bounds:
                bound.fill_bounds(ctx, p.lb, p.ub)
            t6 = clock()
        result = ctrl.solver.solve(p)
        t7 = clock()
        qp.torques(ctx, result.x)
        t8 = clock()
        ctrl.finish(ctx, result.x, result)
        t9 = clock()
        for key, dt in (("model terms", t1 - t0), ("prepare", t2 - t1), ("context", t3 - t2),
                        ("tasks + cost", t4 - t3), ("bounds", t6 - t5), ("solve", t7 - t6),
                        ("torques", t8 - t7), ("finish", t9 - t8), ("total", t9 - t0)):
            add(key, dt)
    return out


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "proposed"
    ctrl, states = record(name)
    times = profile(ctrl, states)
    print(f"{name}: {len(states)} replayed walking steps at 1 kHz [µs]")
    print(f"  {'phase':<40}{'median':>10}{'p90':>10}")
    for key, vals in times.items():
        print(f"  {key:<40}{np.median(vals):>10.1f}{np.percentile(vals, 90):>10.1f}")
    solver = ctrl.solver
    print(f"  warm start: {solver.warm_hits} warm, {solver.corrected} corrected, "
          f"{solver.cold_solves} cold")


if __name__ == "__main__":
    main()
