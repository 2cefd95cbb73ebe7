"""The real-time figures of a run: fixed-memory latency histograms and the reports built
from them.

:class:`Histogram` counts durations in 1 µs bins up to :data:`HISTOGRAM_CAP_US` (longer ones
in an overflow bin, their maximum kept exactly), so a run of any length keeps a constant
memory and adding a sample allocates nothing; its percentiles are exact to the bin (the
upper edge of the bin holding the rank is reported, a 1 µs resolution).

The loopback report (:func:`~anchorwbc.runtime.metrics.format_report`) prints, per run: the control
rate achieved, the controller's step time p50/p99/max, its missed deadlines, the command age p50/p99
(the round trip from the robot's state publication to its receipt of the command answering it),
the state age the controller used, the watchdog trips and the walk's result.
"""

from __future__ import annotations

import numpy as np

#: Upper edge [µs] of the histograms' bins.
HISTOGRAM_CAP_US = 200_000  # µs; longer samples share the overflow bin (max kept exactly)


class Histogram:
    """Counts of durations in 1 µs bins (module docstring)."""

    def __init__(self, cap_us: int = HISTOGRAM_CAP_US) -> None:
        self.cap = int(cap_us)
        self.counts = np.zeros(self.cap + 1, dtype=np.int64)
        self.n = 0
        self.max_ns = 0
        self.total_ns = 0

    def add(self, ns: int) -> None:
        """One sample of ``ns`` nanoseconds (negative ones count as 0)."""
        ns = ns if ns > 0 else 0
        us = ns // 1000
        self.counts[us if us < self.cap else self.cap] += 1
        self.n += 1
        self.total_ns += ns
        if ns > self.max_ns:
            self.max_ns = ns

    def percentile_us(self, p: float) -> float | None:
        """The ``p``-th percentile [µs] (upper edge of its bin, at most the maximum), None
        without samples."""
        if self.n == 0:
            return None
        rank = max(1, int(np.ceil(p / 100.0 * self.n)))
        idx = int(np.searchsorted(np.cumsum(self.counts), rank))
        return min(float(idx + 1), self.max_ns / 1e3) if idx < self.cap else self.max_ns / 1e3

    def count_above(self, us: float) -> int:
        """Samples longer than ``us`` microseconds (to the bin)."""
        return int(self.counts[min(int(us), self.cap):].sum())

    def figures(self) -> dict[str, float | int | None]:
        """``{"n", "p50_us", "p99_us", "max_us", "mean_us"}``."""
        return {"n": self.n, "p50_us": self.percentile_us(50.0),
                "p99_us": self.percentile_us(99.0),
                "max_us": self.max_ns / 1e3 if self.n else None,
                "mean_us": self.total_ns / self.n / 1e3 if self.n else None}


class Phases:
    """One :class:`Histogram` per named phase of a loop (``cap_us`` each, 50 ms: the
    phases of one step are short), filled with :meth:`~Phases.add` -- nothing allocated per
    sample; :meth:`~Phases.figures` gives each phase's figures, in the phases' order."""

    def __init__(self, names: tuple[str, ...], cap_us: int = 50_000) -> None:
        self.names = tuple(names)
        self.hist = [Histogram(cap_us) for _ in self.names]

    def add(self, i: int, ns: int) -> None:
        """A sample of ``ns`` nanoseconds for phase number ``i``."""
        self.hist[i].add(ns)

    def figures(self) -> dict[str, dict[str, float | int | None]]:
        return {name: h.figures() for name, h in zip(self.names, self.hist, strict=True)}


def rate_hz(count: int, seconds: float) -> float | None:
    """``count`` events over ``seconds`` of wall time [Hz]."""
    return count / seconds if seconds > 0 else None


def rss_slope(samples: list[tuple[float, float]]) -> float | None:
    """Least-squares slope [MB/min] of (wall s, RSS MB) samples; None with fewer than 3."""
    if len(samples) < 3:
        return None
    t, rss = np.asarray(samples, dtype=float).T
    return float(np.polyfit(t / 60.0, rss, 1)[0])


def _ms(us: float | None) -> str:
    return "-" if us is None else f"{us / 1e3:.3f}"


def format_report(report: dict) -> str:
    """Text lines of a loopback run's figures (:func:`anchorwbc.runtime.loopback.run_loopback`)."""
    ctl, rob = report["controller"], report["robot"]
    step, age, cmd_age = ctl["step_time"], ctl["state_age"], rob["command_age"]
    load = report["load_average"]
    mode = "lock-step (no wall clock)" if report["lockstep"] else (
        f"real time, {report['control_rate_hz']:g} Hz control, world {report['world_rate_hz']:g}"
        f" Hz")
    lines = [f"loopback: {report['scenario']} with {report['controller_name']}, {mode}; "
             f"load average {load['start'][0]:.2f} at start, {load['end'][0]:.2f} at end "
             f"({report['cores']} cores); {report['scheduler']}",
             f"  control rate achieved      {_fmt(ctl['rate_hz'], 'Hz')} (commands received "
             f"by the robot: {_fmt(rob['command_rate_hz'], 'Hz')})",
             f"  step time [ms]             p50 {_ms(step['p50_us'])}  p99 {_ms(step['p99_us'])}"
             f"  max {_ms(step['max_us'])}  ({step['n']} steps)",
             f"  missed deadlines           {ctl['missed']} ({_pct(ctl['missed_fraction'])})",
             f"  command age [ms]           p50 {_ms(cmd_age['p50_us'])}  p99 "
             f"{_ms(cmd_age['p99_us'])}  max {_ms(cmd_age['max_us'])}",
             f"  state age used [ms]        p50 {_ms(age['p50_us'])}  p99 {_ms(age['p99_us'])}",
             f"  watchdog trips             {len(rob['trips'])} "
             f"({rob.get('watchdog_clock', 'wall')} clock; {rob.get('watchdog_excused', 0)} "
             f"silences over the timeout on one clock only: the robot's own stalls)"
             + "".join(f"; at t = {t['robot_time']:.3f} s after {1e3 * t['silence_s']:.1f} ms "
                       f"of silence (the robot's tick "
                       f"{1e3 * t.get('robot_late_s', 0.0):.1f} ms late)" for t in rob["trips"]),
             f"  commands                   {ctl['sent']} sent, {ctl['dropped']} dropped "
             f"(fault injection), {rob['commands_received']} received, {rob['command_gaps']} "
             f"sequence gaps; {ctl['states_skipped']} states skipped by the controller",
             f"  robot ticks                late p99 {_ms(rob['tick_lateness']['p99_us'])} ms, "
             f"max {_ms(rob['tick_lateness']['max_us'])} ms, "
             f"{rob.get('ticks_late_over_1ms', '-')} over 1 ms late, {rob['overruns']} over "
             f"their period, {rob['slips']} slips",
             f"  result                     {_result(report['summary'])}",
             f"  start-up                   kernels {_s(report.get('kernels_s'))} (launcher), "
             f"{_s(ctl.get('kernels_s'))} (controller); QP warm-up {_s(ctl.get('warmup_s'))}"]
    for who, figures in (("controller", ctl), ("robot", rob)):
        phases = figures.get("phases")
        if phases:
            lines.append(f"  {who + ' phases':27s}p50/p99 [µs]: " + ", ".join(
                f"{name} {f['p50_us']:.0f}/{f['p99_us']:.0f}" for name, f in phases.items()
                if f["n"]))
    spin = ctl.get("spin")
    if spin:
        mean = spin["mean_spin_us"]
        lines.append(f"  controller spin            {spin['setting']}" + (
            f": {spin['found_spinning']} states found spinning, {spin['arrived_before']} "
            f"before, {spin['fallbacks']} waited for after it; mean spin "
            f"{mean:.0f} µs" if mean is not None else ""))
    keep = [f"{who} {_keeper(figures)}" for who, figures in (("robot", rob), ("controller", ctl))
            if "keep_awake" in figures.get("process", {})]
    if keep:
        lines.append(f"  {'keep awake':27s}" + "; ".join(keep))
    steal = report.get("vm_steal_ms")
    if steal is not None:
        lines.append(f"  {'VM steal time [ms]':27s}" + ", ".join(
            f"cpu{k} {ms:.0f}" for k, ms in enumerate(steal))
            + " (the hypervisor running something else while a vCPU wanted to run)")
    rss = report.get("rss")
    if rss and rss.get("samples"):
        lines.append(f"  RSS [MB]                   robot {_rss(rss['robot'])}; controller "
                     f"{_rss(rss['controller'])} (every {rss['every_s']:g} s)")
    return "\n".join(lines)


def _keeper(figures: dict) -> str:
    """One process's ``keep_awake`` figures (:mod:`anchorwbc.runtime.keeper`) in words."""
    keep = figures["process"]["keep_awake"]
    if not keep.get("ran"):
        return keep["setting"]
    cpu_s = keep.get("cpu_s")
    return (f"{keep['setting']} (pid {keep.get('pid')} {keep.get('scheduler')} on CPUs "
            f"{keep.get('cpus')}"
            + (f", {cpu_s:.1f} CPU s" if cpu_s is not None else "")
            + f"; cpu_dma_latency {keep.get('cpu_dma_latency')})")


def _s(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f} s"


def _fmt(x: float | None, unit: str) -> str:
    return "-" if x is None else f"{x:.1f} {unit}"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100.0 * x:.3f} %"


def _rss(series: dict) -> str:
    slope = series.get("slope_mb_per_min")
    values = series.get("mb", [])
    return (f"{values[0]:.1f} -> {values[-1]:.1f}" if values else "-") + (
        f", slope {slope:+.3f} MB/min" if slope is not None else "")


def _result(summary: dict | None) -> str:
    if not summary:
        return "no summary"
    if "steps_planned" in summary:
        text = f"{summary['steps_completed']}/{summary['steps_planned']} steps"
    else:
        text = f"stood {summary.get('duration_s', 0.0):.2f} s"
    text += f", fell ({summary['fall_reason']})" if summary.get("fell") else ", no fall"
    return text + f", {summary.get('qp_failures', 0)} QP failures"
