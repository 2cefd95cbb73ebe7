"""A progress line for long single runs (``stand``, ``walk``): simulated time and the
real-time factor, on stderr, shown only once the run has taken a few seconds (tqdm)."""

from __future__ import annotations

import sys
import time
from typing import Any

from tqdm import tqdm

SHOW_AFTER_S = 3.0  # wall seconds before the line appears
UPDATE_EVERY_S = 0.25  # simulated seconds between updates


class RunProgress:
    """``on_step`` callback of :func:`anchorwbc.simulation.run_closed_loop`."""

    def __init__(self, total_s: float, label: str, enabled: bool = True) -> None:
        tty = sys.stderr.isatty()
        self._bar = tqdm(total=round(total_s, 3), desc=label, unit="s", delay=SHOW_AFTER_S,
                         disable=not enabled, leave=tty, dynamic_ncols=True,
                         mininterval=0.5 if tty else 10.0, file=sys.stderr,
                         bar_format="{desc}: {n:.1f}/{total:.1f} s simulated{postfix} "
                                    "[{elapsed}<{remaining}]")
        self._start = time.perf_counter()
        self._shown = 0.0

    def __call__(self, t: float, out: Any = None) -> None:
        if t - self._shown < UPDATE_EVERY_S:
            return
        wall = time.perf_counter() - self._start
        self._bar.set_postfix_str(f", real-time factor {t / wall:.1f}" if wall > 0 else "",
                                  refresh=False)
        self._bar.update(round(t - self._shown, 3))
        self._shown = t

    def close(self) -> None:
        self._bar.close()
