"""Markdown report of the Sec. IV campaigns, built from the result database alone.

:func:`write_report` reads the ``campaigns`` and ``trials`` tables of a
:class:`~anchorwbc.experiments.store.ResultStore` (no simulation is run) and writes
``report.md`` plus PNG figures next to it:

* provenance of each campaign (configuration, git revision, package versions, counts);
* Table I (estimation noise), Table II (push / terrain / model error, with 95 % Wilson
  intervals, the paired counts the paper quotes and the exact McNemar test), Table III
  (∫τᵀτ dt for the CoM heights), each beside the paper's numbers;
* failure reasons, QP solve times and the precision estimates ε (eq. 12);
* with the ``passive`` controller: the three-controller comparison (McNemar passive vs
  proposed and vs standard) and the certificate audit
  (:mod:`anchorwbc.experiments.report_passivity`);
* Figs. 3-5 from the time series stored with the ``stand``, ``stand_push`` and ``high_com``
  trials, and a bar chart of Table II.

The database is opened read-only (:func:`~anchorwbc.experiments.store.read_store`): the
report never creates, migrates or alters anything, and works on a read-only file or
directory. If a scenario has several campaigns (other seeds or configurations), the tables
use the one with the most *finished* trials (ties: the most recent), so a campaign whose
trials crashed never hides a valid one; every campaign is listed with its own counts
(successes, falls, crashes), and ``campaign=ID`` (``anchorwbc report --campaign ID``)
reports that campaign alone. Trials that crashed in the runner (``error`` not NULL) are
excluded from the statistics and counted separately from falls. Scenarios without a
campaign are reported as "not run".
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from anchorwbc.experiments.stats import mcnemar_exact, paired_counts, wilson_interval
from anchorwbc.experiments.store import ResultStore, StoreError, canonical_json, read_store, utc_now

__all__ = [
    "PAPER_TABLE_I",
    "PAPER_TABLE_II",
    "PAPER_TABLE_III",
    "SCENARIO_ORDER",
    "CampaignData",
    "load_campaigns",
    "primary_campaigns",
    "select_campaign",
    "write_report",
]

OURS, STANDARD = "proposed", "standard"
LABELS = {OURS: "Ours", STANDARD: "Standard"}
SCENARIO_ORDER = ("stand", "stand_push", "noise", "push", "terrain", "model_error", "high_com")
TABLE_II_SCENARIOS = ("push", "terrain", "model_error")
TABLE_II_TITLES = {"push": "Push disturbances", "terrain": "Uneven terrain",
                   "model_error": "Modeling error"}
NOT_RUN = "not run"
CHECK, CROSS = "✓", "✗"
FIG5_HEIGHT_M = 1.05

#: Table I of the paper: (σp [mm], σr [deg], σv [mm/s]) per level and its outcomes.
PAPER_TABLE_I: dict[str, Any] = {
    "levels": ((3.0, 0.5, 14.2), (3.7, 0.5, 18.5), (26.0, 0.9, 82.2), (34.9, 0.9, 107.8),
               (40.0, 1.5, 200.0), (50.0, 1.5, 250.0)),
    OURS: (True, True, True, True, True, False),
    STANDARD: (True, True, True, True, False, False),
}

#: Table II of the paper (of 100 trials) and the paired counts quoted in Sec. IV:
#: ``a_only`` = only ours succeeded, ``b_only`` = only the standard QP succeeded.
PAPER_TABLE_II: dict[str, dict[str, int]] = {
    "push": {"n": 100, OURS: 56, STANDARD: 13, "a_only": 47, "b_only": 4},
    "terrain": {"n": 100, OURS: 82, STANDARD: 0, "a_only": 82, "b_only": 0},
    "model_error": {"n": 100, OURS: 82, STANDARD: 42, "a_only": 43, "b_only": 3},
}

#: Table III of the paper: ∫τᵀτ dt (×10^5) per CoM height, None = failed (✗).
PAPER_TABLE_III: dict[str, Any] = {
    "heights": (0.95, 1.00, 1.02, 1.05),
    OURS: (3.77, 2.88, 2.60, 2.18),
    STANDARD: (3.51, 2.63, None, None),
}

PAPER_SOLVE_MS = {OURS: 3.0, STANDARD: 1.5}  # Sec. IV, Gurobi at 200 Hz
PAPER_EPSILON_STAND_M = 0.2  # Sec. IV, Fig. 3


# ============================================================================ data
@dataclass
class CampaignData:
    """One stored campaign and its trial rows."""

    info: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def cid(self) -> str:
        return str(self.info["campaign_id"])

    @property
    def scenario(self) -> str:
        return str(self.info["scenario"])

    @property
    def controllers(self) -> list[str]:
        return list(self.info["controllers"])

    def finished(self, controller: str | None = None) -> list[dict[str, Any]]:
        """Rows that did not crash in the runner (optionally of one controller)."""
        return [r for r in self.rows if r["error"] is None
                and (controller is None or r["controller"] == controller)]

    def crashed(self, controller: str) -> int:
        return sum(1 for r in self.rows if r["controller"] == controller and r["error"])

    def outcomes(self, controller: str) -> dict[int, bool]:
        """``{trial: success}`` of a controller over its finished trials."""
        return {int(r["trial"]): bool(r["success"]) for r in self.finished(controller)}


def load_campaigns(store: ResultStore) -> list[CampaignData]:
    """Every campaign with its trial rows."""
    return [CampaignData(info, store.trials(campaign_id=info["campaign_id"]))
            for info in store.campaigns()]


def _rank(camp: CampaignData) -> tuple[int, str]:
    return len(camp.finished()), str(camp.info["created_utc"])


def primary_campaigns(campaigns: Sequence[CampaignData]) -> dict[str, CampaignData]:
    """Per scenario, the campaign with the most finished (not crashed) trials (ties: the
    most recent), so that a crashed campaign is never preferred over a valid one."""
    best: dict[str, CampaignData] = {}
    for camp in campaigns:
        current = best.get(camp.scenario)
        if current is None or _rank(camp) >= _rank(current):
            best[camp.scenario] = camp
    return best


def select_campaign(campaigns: Sequence[CampaignData], wanted: str, db: Path) -> CampaignData:
    """The campaign whose id is ``wanted`` or starts with it (a unique prefix).

    Raises:
        StoreError: no such campaign, or an ambiguous prefix.
    """
    found = [c for c in campaigns if c.cid == wanted] or [
        c for c in campaigns if c.cid.startswith(wanted)]
    if len(found) == 1:
        return found[0]
    known = ", ".join(c.cid for c in campaigns) or "none"
    what = "is ambiguous" if found else "not found"
    raise StoreError(f"{db}: campaign {wanted!r} {what} (campaigns: {known})")


# ============================================================================ formatting
def fmt_ci(low: float, high: float) -> str:
    """A 95 % interval as ``[0.123, 0.456]``."""
    return f"[{low:.3f}, {high:.3f}]"


def fmt_p(p: float) -> str:
    """A p-value with 3 significant digits (``0.0625``, ``1.42e-10``, ``1``)."""
    return f"{p:.3g}"


def _fraction(succ: int, n: int) -> str:
    return f"{succ}/{n}"


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines + [""]


def _mark(success: bool | None) -> str:
    return "—" if success is None else (CHECK if success else CROSS)


def _median(values: Iterable[float | None]) -> float | None:
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return statistics.median(vals) if vals else None


def _max(values: Iterable[float | None]) -> float | None:
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return max(vals) if vals else None


def _num(value: float | None, spec: str) -> str:
    return "—" if value is None else format(value, spec)


# ============================================================================ sections
def _campaigns_section(campaigns: Sequence[CampaignData], primary: Mapping[str, CampaignData],
                       db: Path) -> list[str]:
    lines = ["## Campaigns", "", f"Database: `{db}` ({len(campaigns)} campaigns).", ""]
    missing = [s for s in SCENARIO_ORDER if s not in primary]
    if missing:
        lines += [f"Scenarios {NOT_RUN}: " + ", ".join(f"`{s}`" for s in missing) + ".", ""]
    ordered = sorted(campaigns, key=lambda c: (_scenario_rank(c.scenario), c.info["created_utc"]))
    for camp in ordered:
        lines += _campaign_block(camp, primary.get(camp.scenario) is camp)
    return lines


def _scenario_rank(name: str) -> int:
    return SCENARIO_ORDER.index(name) if name in SCENARIO_ORDER else len(SCENARIO_ORDER)


def _campaign_block(camp: CampaignData, is_primary: bool) -> list[str]:
    info = camp.info
    role = "reported" if is_primary else "not in the tables: another campaign of this " \
        "scenario has more finished trials; `anchorwbc report --campaign " + camp.cid + "`"
    versions = info.get("versions_json") or {}
    machine = info.get("machine_json") or {}
    lines = [
        f"### `{camp.scenario}` — campaign `{camp.cid}` ({role})", "",
        f"- seed {info['seed']}, {info['n_trials']} trials requested, controllers "
        f"{', '.join(camp.controllers)}; created {info['created_utc']}",
        f"- git revision: `{info.get('git_revision') or 'unknown'}`",
        "- versions: " + ", ".join(f"{k} {v}" for k, v in sorted(versions.items())),
        f"- machine: {machine.get('cpu_model', '?')}, {machine.get('usable_cores', '?')} "
        f"usable cores, {machine.get('platform', '?')}",
        f"- scenario configuration: `{canonical_json(_scenario_cfg(info))}`", "",
    ]
    rows = []
    for name in camp.controllers:
        fin = camp.finished(name)
        walls = [r["wall_time_s"] for r in fin]
        succ = sum(int(r["success"]) for r in fin)
        rows.append((name, len(fin) + camp.crashed(name), succ, len(fin) - succ,
                     camp.crashed(name), _num(_median(walls), ".2f")))
    lines += _table(("controller", "recorded", "successes", "falls", "crashed",
                     "median wall [s]"), rows)
    lines += ["<details><summary>full configuration tree (campaign identity)</summary>", "",
              "```json", canonical_json(info["config_json"]), "```", "", "</details>", ""]
    return lines


def _config(info: Mapping[str, Any]) -> dict[str, Any]:
    config = info.get("config_json")
    return config if isinstance(config, dict) else {}


def _scenario_cfg(info: Mapping[str, Any]) -> Any:
    """The campaign's scenario options (its tree's ``scenario`` section)."""
    config = _config(info)
    tree = config.get("tree")
    if isinstance(tree, dict):
        return tree.get("scenario", {})
    return config.get("scenario_config", config)  # stores written before the tree


# ---------------------------------------------------------------------------- Table I
def _noise_level(row: Mapping[str, Any]) -> int:
    dist = row.get("disturbance_json") or {}
    return int(dist.get("level", int(row["trial"]) % len(PAPER_TABLE_I["levels"])))


def _noise_counts(camp: CampaignData, controller: str) -> dict[int, tuple[int, int]]:
    counts: dict[int, list[int]] = {}
    for row in camp.finished(controller):
        cell = counts.setdefault(_noise_level(row), [0, 0])
        cell[0] += int(row["success"])
        cell[1] += 1
    return {level: (s, n) for level, (s, n) in counts.items()}


def _noise_sigma_mismatch(camp: CampaignData) -> list[int]:
    """Levels whose stored σ differ from the paper's (should be none)."""
    bad = set()
    for row in camp.rows:
        dist = row.get("disturbance_json") or {}
        level = _noise_level(row)
        stored = (dist.get("sigma_p_mm"), dist.get("sigma_r_deg"), dist.get("sigma_v_mm_s"))
        if None not in stored and level < len(PAPER_TABLE_I["levels"]):
            if not np.allclose(stored, PAPER_TABLE_I["levels"][level]):
                bad.add(level)
    return sorted(bad)


def _table_i(camp: CampaignData | None) -> list[str]:
    lines = ["## Table I — state-estimation noise", "",
             "Success = walks 5 s without falling. Cells: our successes over the noise seeds "
             "run at that level, then the paper's outcome (one trial per level).", ""]
    if camp is None:
        return lines + [f"Table I: {NOT_RUN} (no `noise` campaign in the database).", ""]
    levels = PAPER_TABLE_I["levels"]
    header = ["", *[f"level {k}" for k in range(len(levels))]]
    rows: list[list[str]] = [
        ["σp (mm)", *[f"{lv[0]:g}" for lv in levels]],
        ["σr (°)", *[f"{lv[1]:g}" for lv in levels]],
        ["σv (mm/s)", *[f"{lv[2]:g}" for lv in levels]],
    ]
    for name in (OURS, STANDARD):
        counts = _noise_counts(camp, name) if name in camp.controllers else {}
        cells = [_noise_cell(counts.get(k), PAPER_TABLE_I[name][k]) for k in range(len(levels))]
        rows.append([LABELS[name], *cells])
    lines += _table(header, rows)
    lines.append(f"Campaign `{camp.cid}`; cells read `ours (paper)`.")
    bad = _noise_sigma_mismatch(camp)
    if bad:
        lines.append(f"Warning: stored σ of level(s) {bad} differ from the paper's.")
    return lines + [""]


def _noise_cell(count: tuple[int, int] | None, paper: bool) -> str:
    if count is None:
        return f"{NOT_RUN} ({_mark(paper)})"
    return f"{_fraction(*count)} ({_mark(paper)})"


# ---------------------------------------------------------------------------- Table II
@dataclass(frozen=True)
class PairedResult:
    """Paired statistics of ours vs. standard in one scenario."""

    n: dict[str, int]
    successes: dict[str, int]
    counts: dict[str, int]
    p_value: float

    @property
    def std_failed(self) -> int:
        return self.counts["a_only"] + self.counts["both_fail"]

    @property
    def ours_failed(self) -> int:
        return self.counts["b_only"] + self.counts["both_fail"]


def paired_result(camp: CampaignData) -> PairedResult:
    """Success counts, paired 2x2 counts and exact McNemar p of ours vs. standard."""
    outcomes = {name: camp.outcomes(name) for name in (OURS, STANDARD)}
    counts = paired_counts(outcomes[OURS], outcomes[STANDARD])
    return PairedResult(
        n={k: len(v) for k, v in outcomes.items()},
        successes={k: sum(v.values()) for k, v in outcomes.items()},
        counts=counts,
        p_value=mcnemar_exact(counts["a_only"], counts["b_only"]),
    )


def _success_cell(succ: int, n: int) -> tuple[str, str]:
    if n == 0:
        return NOT_RUN, "—"
    return _fraction(succ, n), fmt_ci(*wilson_interval(succ, n))


def _table_ii(primary: Mapping[str, CampaignData]) -> list[str]:
    lines = ["## Table II — successful runs", "",
             "Our successes out of the N paired trials run, with 95 % Wilson intervals, beside "
             "the paper's (of 100).", ""]
    header = ("task", "Ours", "Ours 95% CI", "paper Ours", "Standard", "Standard 95% CI",
              "paper Standard")
    rows = []
    for scenario in TABLE_II_SCENARIOS:
        paper = PAPER_TABLE_II[scenario]
        camp = primary.get(scenario)
        if camp is None:
            rows.append((TABLE_II_TITLES[scenario], NOT_RUN, "—", f"{paper[OURS]}/100", NOT_RUN,
                         "—", f"{paper[STANDARD]}/100"))
            continue
        res = paired_result(camp)
        ours = _success_cell(res.successes[OURS], res.n[OURS])
        std = _success_cell(res.successes[STANDARD], res.n[STANDARD])
        rows.append((TABLE_II_TITLES[scenario], *ours, f"{paper[OURS]}/100", *std,
                     f"{paper[STANDARD]}/100"))
    lines += _table(header, rows)
    lines += ["### Paired comparison (exact McNemar test)", ""]
    for scenario in TABLE_II_SCENARIOS:
        lines.append(_paired_sentence(scenario, primary.get(scenario)))
    return lines + [""]


def _paper_paired(scenario: str) -> str:
    paper = PAPER_TABLE_II[scenario]
    std_failed = paper["n"] - paper[STANDARD]
    ours_failed = paper["n"] - paper[OURS]
    p = mcnemar_exact(paper["a_only"], paper["b_only"])
    return (f"paper: of the {std_failed} trials where standard failed, ours succeeded in "
            f"{paper['a_only']}; of the {ours_failed} where ours failed, standard succeeded in "
            f"{paper['b_only']}; p = {fmt_p(p)}")


def _paired_sentence(scenario: str, camp: CampaignData | None) -> str:
    if camp is None:
        return f"- **{scenario}**: {NOT_RUN} ({_paper_paired(scenario)})."
    res = paired_result(camp)
    if res.counts["n_paired"] == 0:
        return f"- **{scenario}**: no paired trials ({_paper_paired(scenario)})."
    return (f"- **{scenario}** ({res.counts['n_paired']} paired trials): "
            f"of the {res.std_failed} trials where standard failed, proposed succeeded in "
            f"{res.counts['a_only']}; of the {res.ours_failed} trials where proposed failed, "
            f"standard succeeded in {res.counts['b_only']}; both succeeded in "
            f"{res.counts['both_success']}, both failed in {res.counts['both_fail']}; "
            f"exact McNemar p = {fmt_p(res.p_value)} ({_paper_paired(scenario)}).")


# ---------------------------------------------------------------------------- Table III
def _height_of(row: Mapping[str, Any]) -> float | None:
    dist = row.get("disturbance_json") or {}
    height = dist.get("com_height")
    return None if height is None else round(float(height), 4)


def _energy_cells(camp: CampaignData, controller: str) -> dict[float, str]:
    """Per CoM height: mean ∫τᵀτ dt (×10^5) of the successful trials, ✗ if all failed."""
    groups: dict[float, list[dict[str, Any]]] = {}
    for row in camp.finished(controller):
        height = _height_of(row)
        if height is not None:
            groups.setdefault(height, []).append(row)
    cells = {}
    for height, rows in groups.items():
        ok = [r["energy_tau2"] for r in rows if r["success"] and r["energy_tau2"] is not None]
        if not ok:
            cells[height] = CROSS
            continue
        cell = f"{statistics.fmean(ok) / 1e5:.2f}"
        cells[height] = cell if len(ok) == len(rows) else f"{cell} ({len(ok)}/{len(rows)} ok)"
    return cells


def _table_iii(camp: CampaignData | None) -> list[str]:
    lines = ["## Table III — approximate energy use ∫τᵀτ dt (×10^5) over 5 s of walking", "",
             f"{CROSS} = fell. Cells read `ours (paper)`.", ""]
    if camp is None:
        return lines + [f"Table III: {NOT_RUN} (no `high_com` campaign in the database).", ""]
    paper_heights = [round(h, 4) for h in PAPER_TABLE_III["heights"]]
    cells = {name: _energy_cells(camp, name) for name in (OURS, STANDARD)}
    heights = sorted(set(paper_heights).union(*[c.keys() for c in cells.values()]))
    rows = []
    for name in (OURS, STANDARD):
        row = [f"{LABELS[name]} (×10^5)"]
        for height in heights:
            ours = cells[name].get(height, NOT_RUN)
            row.append(f"{ours} ({_paper_energy(name, height)})")
        rows.append(row)
    lines += _table(["CoM height (m)", *[f"{h:.2f}" for h in heights]], rows)
    return lines + [f"Campaign `{camp.cid}`.", ""]


def _paper_energy(controller: str, height: float) -> str:
    heights = [round(h, 4) for h in PAPER_TABLE_III["heights"]]
    if height not in heights:
        return "—"
    value = PAPER_TABLE_III[controller][heights.index(height)]
    return CROSS if value is None else f"{value:.2f}"


# ---------------------------------------------------------------------------- diagnostics
def _failure_section(primary: Mapping[str, CampaignData]) -> list[str]:
    lines = ["## Failure reasons", ""]
    rows = []
    for scenario in SCENARIO_ORDER:
        camp = primary.get(scenario)
        if camp is None:
            rows.append((scenario, "—", NOT_RUN, "—", "—"))
            continue
        for name in camp.controllers:
            fin = camp.finished(name)
            failed = [r for r in fin if not r["success"]]
            reasons = Counter(str(r["failure_reason"] or "unknown") for r in failed)
            if camp.crashed(name):
                reasons["runner error (excluded)"] = camp.crashed(name)
            text = ", ".join(f"{k}: {v}" for k, v in reasons.most_common()) or "—"
            falls = _median(r["fall_time_s"] for r in failed)
            rows.append((scenario, name, _fraction(len(failed), len(fin)), text,
                         _num(falls, ".2f")))
    return lines + _table(("scenario", "controller", "failed", "reasons",
                           "median fall time [s]"), rows)


def _solve_time_section(primary: Mapping[str, CampaignData]) -> list[str]:
    lines = ["## QP solve times", "",
             f"Median over trials of each trial's median solve time; the paper reports roughly "
             f"{PAPER_SOLVE_MS[OURS]:g} ms (ours) and {PAPER_SOLVE_MS[STANDARD]:g} ms "
             "(standard) with Gurobi.", ""]
    rows = []
    for scenario in SCENARIO_ORDER:
        camp = primary.get(scenario)
        if camp is None:
            rows.append((scenario, "—", NOT_RUN, "—"))
            continue
        for name in camp.controllers:
            fin = camp.finished(name)
            med = _median(r["solve_time_median_us"] for r in fin)
            top = _max(r["solve_time_max_us"] for r in fin)
            rows.append((scenario, name, _num(None if med is None else med / 1e3, ".3f"),
                         _num(None if top is None else top / 1e3, ".2f")))
    return lines + _table(("scenario", "controller", "median solve [ms]", "max solve [ms]"),
                          rows)


def _epsilon_section(primary: Mapping[str, CampaignData]) -> list[str]:
    lines = ["## Precision estimates ε (eq. 12, ours)", "",
             "ε from ‖OT‖∞ over each executed trajectory (Remark 4); it should bound the "
             f"output error ‖y1 − y2‖. The paper estimates ε ≈ {PAPER_EPSILON_STAND_M:g} m "
             "for Fig. 3 (stand).", ""]
    rows = []
    for scenario in SCENARIO_ORDER:
        camp = primary.get(scenario)
        if camp is None:
            rows.append((scenario, NOT_RUN, "—", "—", "—", "—"))
            continue
        fin = [r for r in camp.finished(OURS) if r["epsilon_estimate_m"] is not None]
        bounded = sum(1 for r in fin if r["max_output_error_m"] is not None
                      and r["max_output_error_m"] <= r["epsilon_estimate_m"])
        rows.append((scenario, len(fin),
                     _num(_median(r["epsilon_estimate_m"] for r in fin), ".4f"),
                     _num(_max(r["epsilon_estimate_m"] for r in fin), ".4f"),
                     _num(_max(r["max_output_error_m"] for r in fin), ".4f"),
                     _fraction(bounded, len(fin)) if fin else "—"))
    return lines + _table(("scenario", "trials", "median ε [m]", "max ε [m]",
                           "max ‖y1−y2‖ [m]", "‖y1−y2‖ ≤ ε"), rows)


# ============================================================================ figures
def _pyplot() -> Any:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


Series = dict[str, np.ndarray]


def _series_of(camp: CampaignData | None, controller: str,
               pick: Callable[[dict[str, Any]], bool] | None = None) -> Series | None:
    """Stored time series of the first matching trial of ``controller`` (None if absent)."""
    if camp is None:
        return None
    for row in camp.finished(controller):
        series = (row.get("extra_json") or {}).get("series")
        if series and (pick is None or pick(row)):
            return {k: np.asarray(v, dtype=float) for k, v in series.items()}
    return None


def _fig3(camp: CampaignData | None, path: Path) -> Path | None:
    """Fig. 3: standing CoM regulation under our controller (reuses :func:`plots.plot_stand`)."""
    series = _series_of(camp, OURS)
    if series is None or camp is None:
        return None
    from anchorwbc.plots import plot_stand  # noqa: PLC0415
    from anchorwbc.scenarios.stand import PAPER_TARGET  # noqa: PLC0415

    target = np.asarray(_scenario_cfg(camp.info).get("target") or PAPER_TARGET, dtype=float)
    if "output_error" not in series and "y2" in series:
        series["output_error"] = np.linalg.norm(series["y1"] - series["y2"], axis=1)
    feet_mid = 0.5 * (series["right_sole"][0] + series["left_sole"][0])
    return plot_stand(series, feet_mid + target, path)


def _push_time(series: Mapping[str, np.ndarray]) -> float | None:
    push = series.get("push")
    if push is None or push.ndim != 2:
        return None
    active = np.flatnonzero(np.linalg.norm(push, axis=1) > 0)
    return float(series["t"][active[0]]) if active.size else None


def _fig4(camp: CampaignData | None, path: Path) -> Path | None:
    """Fig. 4: V, Στ² and right-foot y for the standing push, standard (a) and ours (b)."""
    panels = [(name, _series_of(camp, name)) for name in (STANDARD, OURS)]
    panels = [(name, s) for name, s in panels if s is not None]
    if not panels or camp is None:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(3, len(panels), figsize=(5.5 * len(panels), 7.5), sharex=True,
                             sharey="row", squeeze=False, constrained_layout=True)
    for col, (name, series) in enumerate(panels):
        _fig4_column(axes[:, col], name, series, _outcome(camp, name))
    axes[0, 0].set_ylabel("V (9) [m²]")
    axes[1, 0].set_ylabel("Σ τ² [N² m²]")
    axes[2, 0].set_ylabel("right foot y [m]")
    fig.suptitle("Standing push recovery, 800 N at t = 2 s (paper Fig. 4)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _outcome(camp: CampaignData, controller: str) -> str:
    rows = camp.finished(controller)
    if not rows:
        return NOT_RUN
    return "recovered" if rows[0]["success"] else f"fell ({rows[0]['failure_reason']})"


def _fig4_column(axes: Sequence[Any], name: str, series: Mapping[str, np.ndarray],
                 outcome: str) -> None:
    t = series["t"]
    title = "(a) Standard approach" if name == STANDARD else "(b) Our approach"
    axes[0].set_title(f"{title}: {outcome}")
    if "V" in series and np.any(np.isfinite(series["V"])):
        axes[0].plot(t, series["V"])
    else:
        axes[0].text(0.5, 0.5, "no storage function (9)\nfor this controller",
                     ha="center", va="center", transform=axes[0].transAxes)
    axes[1].plot(t, series["tau_sq"], color="C1")
    axes[2].plot(t, series["right_sole"][:, 1], color="C2")
    axes[2].set_xlabel("t [s]")
    t_push = _push_time(series)
    for ax in axes:
        ax.grid(alpha=0.3)
        if t_push is not None:
            ax.axvline(t_push, color="k", lw=0.8, ls="--", alpha=0.6)


def _fig5(camp: CampaignData | None, path: Path) -> Path | None:
    """Fig. 5: CoM height of y1, y2, y3 walking with the 1.05 m CoM under our controller."""
    def is_high(row: dict[str, Any]) -> bool:
        height = _height_of(row)
        return height is not None and abs(height - FIG5_HEIGHT_M) < 1e-6

    series = _series_of(camp, OURS, is_high)
    if series is None or camp is None:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4), constrained_layout=True)
    t = series["t"]
    ax.plot(t, series["y1"][:, 2], label="y1 (true CoM)")
    if "y2" in series:
        ax.plot(t, series["y2"][:, 2], "--", label="y2 (CoM model)")
    ax.plot(t, series["y3"][:, 2], ":", label="y3 (LIP)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("CoM height [m]")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"Walking with a {FIG5_HEIGHT_M:.2f} m CoM, ours "
                 f"({_outcome_at(camp, is_high)}) (paper Fig. 5)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _outcome_at(camp: CampaignData, pick: Callable[[dict[str, Any]], bool]) -> str:
    rows = [r for r in camp.finished(OURS) if pick(r)]
    return "walked 5 s" if rows and rows[0]["success"] else "fell"


def _table_ii_chart(primary: Mapping[str, CampaignData], path: Path) -> Path | None:
    """Bar chart of Table II: success rates with 95 % Wilson error bars, ours vs. paper."""
    if not any(s in primary for s in TABLE_II_SCENARIOS):
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    x = np.arange(len(TABLE_II_SCENARIOS))
    bars = [(OURS, False), (OURS, True), (STANDARD, False), (STANDARD, True)]
    width = 0.2
    for k, (name, is_paper) in enumerate(bars):
        succ, n = zip(*[_bar_counts(primary, s, name, is_paper) for s in TABLE_II_SCENARIOS],
                      strict=True)
        _draw_bars(ax, x + (k - 1.5) * width, width, succ, n, name, is_paper, k)
    ax.set_xticks(x, [TABLE_II_TITLES[s] for s in TABLE_II_SCENARIOS])
    ax.set_ylabel("successful runs [%]")
    ax.set_ylim(0, 135)
    ax.set_yticks(range(0, 101, 20))
    ax.legend(ncols=4, fontsize=8, loc="upper center")
    ax.set_title("Table II: success rate with 95 % Wilson intervals (labels: successes/N)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _bar_counts(primary: Mapping[str, CampaignData], scenario: str, controller: str,
                is_paper: bool) -> tuple[int, int]:
    if is_paper:
        return PAPER_TABLE_II[scenario][controller], PAPER_TABLE_II[scenario]["n"]
    camp = primary.get(scenario)
    if camp is None:
        return 0, 0
    outcomes = camp.outcomes(controller)
    return sum(outcomes.values()), len(outcomes)


def _draw_bars(ax: Any, xs: np.ndarray, width: float, succ: Sequence[int], n: Sequence[int],
               name: str, is_paper: bool, k: int) -> None:
    rate = np.array([100.0 * s / m if m else 0.0 for s, m in zip(succ, n, strict=True)])
    ci = [wilson_interval(s, m) if m else (0.0, 0.0) for s, m in zip(succ, n, strict=True)]
    err = np.array([[r - 100 * lo, 100 * hi - r] for r, (lo, hi) in zip(rate, ci, strict=True)])
    err = np.where(np.array(n)[:, None] > 0, err, 0.0)
    label = f"{LABELS[name]} ({'paper' if is_paper else 'this run'})"
    color = "C0" if name == OURS else "C3"
    ax.bar(xs, rate, width, yerr=err.T, capsize=3, label=label, color=color,
           alpha=0.45 if is_paper else 0.9, hatch="//" if is_paper else None)
    for xpos, top, s, m in zip(xs, rate + err[:, 1], succ, n, strict=True):
        ax.text(xpos, top + 1.5, f"{s}/{m}" if m else NOT_RUN, ha="center", va="bottom",
                fontsize=7, rotation=90)


def _figures_section(primary: Mapping[str, CampaignData], fig_dir: Path) -> list[str]:
    fig_dir.mkdir(parents=True, exist_ok=True)
    specs = [
        ("Fig. 3 — standing CoM regulation (ours)", "stand", "fig3_stand.png", _fig3),
        ("Fig. 4 — standing push recovery, 800 N", "stand_push", "fig4_stand_push.png",
         _fig4),
        (f"Fig. 5 — CoM height walking with a {FIG5_HEIGHT_M:.2f} m CoM (ours)", "high_com",
         "fig5_high_com.png", _fig5),
    ]
    lines = ["## Figures", ""]
    for title, scenario, name, draw in specs:
        path = draw(primary.get(scenario), fig_dir / name)
        lines += _figure_lines(title, scenario, path, fig_dir)
    chart = _table_ii_chart(primary, fig_dir / "table2_success.png")
    lines += _figure_lines("Table II — success rates", "push/terrain/model_error", chart,
                           fig_dir)
    return lines


def _figure_lines(title: str, scenario: str, path: Path | None, fig_dir: Path) -> list[str]:
    lines = [f"### {title}", ""]
    if path is None:
        return lines + [f"{NOT_RUN}: no stored `{scenario}` time series in the database.", ""]
    return lines + [f"![{title}]({fig_dir.name}/{path.name})", ""]


# ============================================================================ entry point
def _load(db: Path, campaign: str | None) -> list[CampaignData]:
    """The campaigns to report (all, or the one named), read-only."""
    campaigns = read_store(db, load_campaigns)
    return campaigns if campaign is None else [select_campaign(campaigns, campaign, db)]


def build_report(db: str | Path, out_dir: str | Path, campaign: str | None = None) -> str:
    """The report's markdown text (figures are written to ``out_dir/figures``).

    Args:
        campaign: Report only this campaign (id or unique id prefix).
    """
    return _report_text(_load(Path(db), campaign), Path(db), Path(out_dir))


def _report_text(campaigns: Sequence[CampaignData], db: Path, out_dir: Path) -> str:
    lines = ["# anchorwbc — Sec. IV reproduction report", "",
             f"Generated {utc_now()} from the result database alone (no simulation). "
             "Ours = proposed controller (interface (8) + QP (15)); Standard = the standard "
             "whole-body QP (22).", ""]
    groups = campaigns_by_robot(campaigns)
    if list(groups) in ([], ["valkyrie"]):
        lines += _robot_sections(campaigns, db, out_dir / "figures")
    else:
        for robot, group in groups.items():
            lines += [f"# Robot: {robot}", "",
                      f"Campaigns of `robot: {robot}` (the paper's figures are Valkyrie's).", ""]
            lines += _robot_sections(group, db, out_dir / "figures" / _slug(robot))
    return "\n".join(lines).rstrip() + "\n"


def campaign_robot(camp: CampaignData) -> str:
    """The robot of a campaign's tree (stores written before robots: ``valkyrie``)."""
    tree = _config(camp.info).get("tree")
    return str(tree.get("robot", "valkyrie")) if isinstance(tree, dict) else "valkyrie"


def campaigns_by_robot(campaigns: Sequence[CampaignData]) -> dict[str, list[CampaignData]]:
    """Campaigns grouped by robot, Valkyrie first, then by name."""
    groups: dict[str, list[CampaignData]] = {}
    for camp in campaigns:
        groups.setdefault(campaign_robot(camp), []).append(camp)
    return dict(sorted(groups.items(), key=lambda kv: (kv[0] != "valkyrie", kv[0])))


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in Path(name).stem)


def _robot_sections(campaigns: Sequence[CampaignData], db: Path, fig_dir: Path) -> list[str]:
    """Tables, figures and the campaign list of one robot's campaigns."""
    primary = primary_campaigns(campaigns)
    lines = _table_i(primary.get("noise"))
    lines += _table_ii(primary)
    lines += _table_iii(primary.get("high_com"))
    lines += _failure_section(primary)
    lines += _solve_time_section(primary)
    lines += _epsilon_section(primary)
    from anchorwbc.experiments.report_passivity import passivity_sections  # noqa: PLC0415

    lines += passivity_sections(primary)  # three controllers, certificate audit
    lines += _figures_section(primary, fig_dir)
    lines += _campaigns_section(campaigns, primary, db)
    return lines


def write_report(db: str | Path, out_dir: str | Path, campaign: str | None = None) -> Path:
    """Write ``out_dir/report.md`` (and ``out_dir/figures/*.png``) from ``db``.

    The database is read and checked (and ``campaign`` found) before anything is written.

    Raises:
        FileNotFoundError: ``db`` does not exist (it is never created here).
        StoreError: ``db`` is not a result store, or ``campaign`` is not in it.
    """
    db = Path(db)
    if not db.exists():
        raise FileNotFoundError(f"result database {db} does not exist")
    campaigns = _load(db, campaign)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "report.md"
    path.write_text(_report_text(campaigns, db, out), encoding="utf-8")
    return path
