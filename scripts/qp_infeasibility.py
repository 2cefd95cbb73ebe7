"""Why a stored trial's QP was infeasible: replay it and find an irreducible infeasible set.

Replays one trial of a campaign store (the campaign's tree, the trial's drawn disturbance,
optionally changed with ``--set PATH=VALUE``), keeps the first QP that DAQP reports
infeasible (exitflag −1) and checks it as a linear feasibility problem (SciPy's HiGHS,
the cost dropped): the equalities alone, each inequality row with the equalities, then a
deletion filter over the inequality rows that leaves an irreducible infeasible subset
(IIS: infeasible, but feasible without any one of its rows).  The rows are named by the
constraint block that filled them (``DynamicsConstraint``, ``FrictionConstraint``, ...;
``bounds`` for the variable bounds).

Run: ``python scripts/qp_infeasibility.py DB TRIAL CONTROLLER [--campaign ID] [--set P=V]``
(e.g. a terrain trial of ``anchorwbc campaign terrain --set estimator.kind=inekf``);
one trial's replay, ~30 s.  Prints the trial's outcome and, if a QP failed, the IIS by
block.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter

import numpy as np
from scipy.optimize import linprog

from anchorwbc.experiments.runner.specs import CampaignMeta
from anchorwbc.experiments.store import ResultStore
from anchorwbc.experiments.studies.campaign import campaign_specs
from anchorwbc.experiments.trials import run_trial
from anchorwbc.qp import problem as problem_mod
from anchorwbc.qp import solver as solver_mod


def load_spec(db: str, trial: int, controller: str, campaign: str | None,
              overrides: list[str]):
    """The stored campaign's trial spec, with ``PATH=VALUE`` overrides of its tree."""
    with ResultStore(db, readonly=True) as store:
        rows = [c for c in store.campaigns() if campaign in (None, c["campaign_id"])]
    if not rows:
        sys.exit(f"qp_infeasibility: no campaign {campaign or ''} in {db}")
    c = rows[0]
    config = c["config_json"]
    for item in overrides:
        path, _, value = item.partition("=")
        node = config["tree"]
        *parents, leaf = path.split(".")
        for key in parents:
            node = node.setdefault(key, {})
        try:
            node[leaf] = float(value)
        except ValueError:
            node[leaf] = value
    meta = CampaignMeta(c["campaign_id"], c["scenario"], c["seed"], c["n_trials"],
                        tuple(c["controllers"]), config)
    specs = [s for s in campaign_specs(meta) if s.trial == trial and s.controller == controller]
    if not specs:
        sys.exit(f"qp_infeasibility: no trial {trial} of {controller} in {c['campaign_id']}")
    return specs[0]


def capture_first_failure(spec) -> tuple[dict, dict | None]:
    """Run the trial; the first failed QP (stack, limits, row names) or None."""
    last: dict = {}
    failed: dict = {}
    assemble, solve = problem_mod.WholeBodyQP.assemble, solver_mod.DaqpSolver.solve

    def assembling(self, ctx):
        last["qp"] = self
        return assemble(self, ctx)

    def solving(self, problem):
        result = solve(self, problem)
        if not result.ok and not failed:
            stack, limits = problem.stacked()
            names = ["bounds"] * problem.n
            names += [""] * (stack.shape[0] - problem.n)
            for con, rows in last["qp"]._blocks:
                for i in range(rows.start, rows.stop):
                    names[problem.n + i] = type(con).__name__
            failed.update(G=stack.copy(), limits=limits.copy(), names=names,
                          status=result.status)
        return result

    problem_mod.WholeBodyQP.assemble, solver_mod.DaqpSolver.solve = assembling, solving
    try:
        metrics = run_trial(spec)
    finally:
        problem_mod.WholeBodyQP.assemble, solver_mod.DaqpSolver.solve = assemble, solve
    return metrics, failed or None


def feasible(G: np.ndarray, lo: np.ndarray, hi: np.ndarray, eq: np.ndarray,
             rows: np.ndarray) -> bool:
    """Whether the equalities and the inequality ``rows`` admit a point (HiGHS LP)."""
    a, low, u = G[rows], lo[rows], hi[rows]
    up, down = np.isfinite(u), np.isfinite(low)
    a_ub = np.vstack([a[up], -a[down]])
    b_ub = np.r_[u[up], -low[down]]
    res = linprog(np.zeros(G.shape[1]), A_ub=a_ub if len(b_ub) else None,
                  b_ub=b_ub if len(b_ub) else None, A_eq=G[eq], b_eq=lo[eq],
                  bounds=[(None, None)] * G.shape[1], method="highs")
    return res.status == 0


def irreducible_set(failed: dict) -> tuple[np.ndarray, bool]:
    """Deletion filter over the inequality rows (empty if the whole system is feasible: then
    DAQP's failure was numerical, not infeasibility); also whether the equalities alone
    hold."""
    G, (lo, hi) = failed["G"], failed["limits"]
    finite = np.isfinite(lo) | np.isfinite(hi)
    eq = finite & (lo == hi)
    ineq = np.flatnonzero(finite & ~eq)
    alone = feasible(G, lo, hi, eq, np.array([], dtype=int))
    if feasible(G, lo, hi, eq, ineq):
        return np.array([], dtype=int), alone
    keep = list(ineq)
    for i in ineq:
        trial = [k for k in keep if k != i]
        if not feasible(G, lo, hi, eq, np.array(trial, dtype=int)):
            keep = trial
    return np.array(keep, dtype=int), alone


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("db")
    ap.add_argument("trial", type=int)
    ap.add_argument("controller")
    ap.add_argument("--campaign", default=None)
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE")
    args = ap.parse_args()
    spec = load_spec(args.db, args.trial, args.controller, args.campaign, args.set)
    metrics, failed = capture_first_failure(spec)
    print({k: metrics.get(k) for k in ("success", "failure_reason", "fall_time_s",
                                       "max_com_error_m", "qp_failures")})
    if failed is None:
        print("no QP failed")
        return
    G, (lo, hi) = failed["G"], failed["limits"]
    iis, alone = irreducible_set(failed)
    if not iis.size:
        print(f"first failure: {failed['status']}, but the rows are feasible as an LP: a "
              "numerical failure, not infeasibility")
        return
    eq = (np.isfinite(lo) | np.isfinite(hi)) & (lo == hi)
    eq_blocks = dict(Counter(failed["names"][i] for i in np.flatnonzero(eq)))
    print(f"first failure: {failed['status']}; {G.shape[1]} variables, {int(eq.sum())} "
          f"equality rows ({eq_blocks}); equalities "
          f"alone {'feasible' if alone else 'INFEASIBLE'}")
    print(f"irreducible infeasible set: {len(iis)} inequality rows with the equalities: "
          f"{dict(Counter(failed['names'][i] for i in iis))}")


if __name__ == "__main__":
    main()
