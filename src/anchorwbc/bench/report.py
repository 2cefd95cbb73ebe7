"""The benchmark's printed report (:func:`~anchorwbc.bench.report.format_report`) and the issue-#15
targets checked against the measured figures (:func:`~anchorwbc.bench.report.check_targets`)."""

from __future__ import annotations

from anchorwbc.bench.estimator import format_lines
from anchorwbc.bench.world_steps import format_world_steps
from anchorwbc.peers import format_peer
from anchorwbc.timing import percentile_header, percentile_row

#: The targets of issue #24 (µs, fractions, factors), checked in the JSON's ``targets``.
TARGETS = {"proposed_step_median_us": 100.0, "standard_step_median_us": 80.0,
           "step_p99_over_median": 2.5, "glue_fraction": 1.0 / 3.0,
           "compiled_share": 0.8, "realtime_factor_1khz": 6.0,
           "noisy_over_clean_step_median": 1.5, "standard_over_tsid": 0.5,
           "standard_over_placo": 0.7}


def check_targets(result: dict) -> dict:
    """Each target of :data:`TARGETS` with the measured value and whether it is met."""
    c = result["controllers"]
    found: dict[str, float] = {}
    for name in ("proposed", "standard"):
        if name in c:
            found[f"{name}_step_median_us"] = c[name]["step_us"]["median"]
    for name, entry in c.items():
        found[f"{name}:step_p99_over_median"] = (entry["step_us"]["p99"]
                                                  / entry["step_us"]["median"])
    for name, peer in result.get("peer", {}).items():
        found[f"standard_over_{name}"] = peer[f"ratio_standard_over_{name}"]
    for key in ("glue_fraction", "compiled_share", "realtime_factor_1khz"):
        for name, entry in c.items():
            value = entry.get(key)
            if isinstance(value, dict):
                value = value.get("share")
            if value is not None:
                found[f"{name}:{key}"] = value
    for name, entry in result.get("noisy", {}).get("controllers", {}).items():
        if name in c:
            found[f"{name}:noisy_over_clean_step_median"] = (
                entry["step_us"]["median"] / c[name]["step_us"]["median"])
    out = {}
    for key, value in found.items():
        base = key.split(":")[-1]
        target = TARGETS.get(base, TARGETS.get(key))
        if target is None:
            continue
        at_least = base in ("compiled_share", "realtime_factor_1khz")
        met = value >= target if at_least else value <= target
        out[key] = {"value": value, "target": target, "at_least" if at_least else "at_most":
                    True, "met": bool(met)}
    return out


def _warm_start_line(counts: dict[str, int]) -> list[str]:
    solves = sum(counts.get(k, 0) for k in ("warm_hits", "corrected", "cold_solves"))
    if not solves:
        return []
    return [f"  QP solves: {counts.get('warm_hits', 0)} from the previous active set, "
            f"{counts.get('corrected', 0)} after corrections "
            f"({counts.get('refined', 0)} of both after one refinement step), "
            f"{counts.get('cold_solves', 0)} cold "
            f"({100.0 * counts.get('cold_solves', 0) / solves:.1f} %; "
            f"{counts.get('skipped', 0)} without a warm attempt)"]


def _controller_lines(name: str, c: dict) -> list[str]:
    share = c.get("compiled_share")
    return ["", f"{name} ({c['steps']} steps, {c['qp_failures']} QP failures"
            + (f", FELL: {c['fall_reason']}" if c["fell"] else "") + ")", percentile_header(),
            percentile_row("model terms", c["model_us"]),
            percentile_row("QP assembly/update", c["assembly_us"]),
            percentile_row("QP solve", c["solve_us"]),
            percentile_row("whole control step", c["step_us"]),
            percentile_row("world step (1 ms)", c["world_step_us"]),
            percentile_row("state read-out", c["state_us"]),
            percentile_row("planner reference", c["reference_us"]),
            percentile_row("whole loop", c["loop_us"]),
            percentile_row("Python glue", c["glue_us"]),
            f"  glue = step - model - solve: {c['glue_us']['median']:.1f} µs median, "
            f"{100.0 * c['glue_fraction']:.0f} % of the step median",
            *([f"  compiled share (cProfile estimate): {100.0 * share['share']:.0f} %"]
              if share else []),
            f"  closed-loop real-time factor at 1 kHz: {c['realtime_factor_1khz']:.2f}",
            *_warm_start_line(c.get("warm_start", {}))]


def format_report(result: dict) -> str:
    """Human-readable tables of :func:`~anchorwbc.bench.run_bench`'s result."""
    m, cfg = result["machine"], result["config"]
    rates = sorted({c["control_rate"] for c in cfg["controllers"].values()})
    lines = [f"machine: {m['cpu']}, {m['logical_cores']} logical cores "
             f"({m['physical_cores']} physical, {m['usable_cores']} usable), "
             f"Python {m['python']}, {m['platform']}"
             + (f", OPENBLAS_CORETYPE={m['openblas_coretype']}" if m["openblas_coretype"]
                else "")
             + (f", OPENBLAS_NUM_THREADS={m['openblas_num_threads']}"
                if m["openblas_num_threads"] else "")
             + (", load average at start " + "/".join(f"{x:.2f}" for x in m["load_average"])
                if m["load_average"] else ""),
             "versions: " + ", ".join(f"{k} {v}" for k, v in result["versions"].items()
                                      if v is not None),
             f"run: walking plan of the tree, control {'/'.join(f'{r:g}' for r in rates)} Hz, "
             f"world {cfg['world']['rate']:g} Hz, {cfg['scenario']['warmup']:g} s warm-up "
             f"discarded, {cfg['scenario']['seconds']:g} s measured per controller"]
    for name, c in result["controllers"].items():
        lines += _controller_lines(name, c)
    noisy = result.get("noisy")
    if noisy is not None:
        sp, sr, sv = noisy["sigmas_mm_deg_mm_s"]
        lines += ["", f"--- with Table I estimation noise, level {noisy['level']} "
                      f"(sigma_p {sp:g} mm, sigma_r {sr:g} deg, sigma_v {sv:g} mm/s) ---"]
        for name, c in noisy["controllers"].items():
            clean = result["controllers"].get(name)
            lines += _controller_lines(f"{name}, noisy", c)
            if clean is not None:
                lines.append(f"  step median noisy / clean: "
                             f"{c['step_us']['median'] / clean['step_us']['median']:.2f}")
    kern = result.get("kernels")
    if kern is not None:
        first, cached = kern.get("jit_first_run_s"), kern.get("cached_load_s")
        lines += ["", "numba kernels: " + ("on" if kern.get("enabled") else "off (NumPy forms)")
                  + (f"; first-run JIT {first:.2f} s, cached load {cached:.3f} s"
                     if first is not None and cached is not None else "")
                  + (f", import {kern['import_s']:.2f} s" if "import_s" in kern else "")]
    if "world_steps" in result:
        lines += format_world_steps(result["world_steps"])
    if result.get("estimator_step"):
        lines += format_lines(result["estimator_step"])
    targets = result.get("targets")
    if targets:
        lines += ["", "targets (issue #24):"]
        for key, t in targets.items():
            rel = ">=" if t.get("at_least") else "<="
            lines.append(f"  {key:40s} {t['value']:10.3f}  {rel} {t['target']:.3g}: "
                         + ("met" if t["met"] else "NOT met"))
    for name, peer in result.get("peer", {}).items():
        lines += ["", *format_peer(name, peer)]
    return "\n".join(lines)
