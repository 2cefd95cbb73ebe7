"""Timing statistics shared by the benchmark and its peers: percentiles and table rows."""

from __future__ import annotations

import numpy as np


def percentiles(x: np.ndarray) -> dict[str, float]:
    """Median, p90 and p99 of a sample [same unit]."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return {"median": float("nan"), "p90": float("nan"), "p99": float("nan")}
    med, p90, p99 = np.percentile(x, [50.0, 90.0, 99.0])
    return {"median": float(med), "p90": float(p90), "p99": float(p99)}


def percentile_header(width: int = 24) -> str:
    """The header of :func:`percentile_row` tables."""
    return f"  {'[µs]':<{width}}{'median':>10}{'p90':>10}{'p99':>10}"


def percentile_row(label: str, p: dict[str, float], width: int = 24) -> str:
    """One printed table row: label, then median, p90 and p99 [µs]."""
    return f"  {label:<{width}}{p['median']:>10.1f}{p['p90']:>10.1f}{p['p99']:>10.1f}"
