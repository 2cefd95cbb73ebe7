"""When the warm start tries the previous working set under noise: the probe schedule.

After ``skip_after`` consecutive failed warm attempts on a problem
(:class:`~anchorwbc.qp.active_set.ActiveSetWarmStart`, module docstring "Noisy states")
the attempt is skipped except on probe steps, at gaps that double from ``first`` up to
``cap``.
"""

from __future__ import annotations

__all__ = ["probe_due"]


def probe_due(past: int, first: int, cap: int) -> bool:
    """Whether a warm attempt is due ``past`` misses beyond the skip threshold: always
    before it (``past`` < 0), then at 0 and after gaps of ``first``, 2 ``first``, 4 ``first``
    … up to ``cap``, then every ``cap`` (``first`` = 8, ``cap`` = 64: 0, 8, 24, 56, 120,
    184, …)."""
    if past < 0:
        return True
    gap = first
    while past > 0 and gap < cap:
        past -= gap
        gap *= 2
    return past == 0 or (past > 0 and past % cap == 0)
