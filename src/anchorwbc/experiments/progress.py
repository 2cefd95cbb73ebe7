"""Dependency-free progress line for long campaigns (written to stderr by default).

On a TTY the line is rewritten in place with ``'\\r'`` (throttled to a few updates per
second). Otherwise (CI logs, ``nohup``) a full line is printed each time another ~10 % of
the campaign completes, or at least every ``log_every_s`` seconds, and once at the end.

Example line::

    [3f2a9c01d4e5b6a7] 120/200 (60%) | proposed 35/60 ok | standard 12/60 ok | err 1 |
    elapsed 0:10:02 | ETA 0:06:41
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TextIO

__all__ = ["ProgressReporter", "format_duration"]

TTY_MIN_INTERVAL_S = 0.2
LOG_EVERY_FRACTION = 0.1
LOG_EVERY_S = 60.0


def format_duration(seconds: float | None) -> str:
    """``H:MM:SS`` (``--:--:--`` if unknown)."""
    if seconds is None or seconds != seconds or seconds < 0 or seconds == float("inf"):
        return "--:--:--"
    total = int(round(seconds))
    hours, rest = divmod(total, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


class ProgressReporter:
    """Track and display campaign progress.

    Args:
        total: Total number of trials of the campaign (including already-recorded ones).
        controllers: Controller names, in display order.
        initial: ``{controller: (successes, done)}`` already recorded before this session
            (resume); they count towards done/total but not towards the ETA rate.
        label: Short prefix, e.g. the campaign id.
        stream: Output stream (default ``sys.stderr``).
        enabled: If False, nothing is ever written.
        is_tty: Override TTY detection (default ``stream.isatty()``).
        log_every_fraction: Non-TTY: print a line each time this fraction more is done.
        log_every_s: Non-TTY: print a line at least this often while trials complete.
        clock: Monotonic clock (injectable for tests).
    """

    def __init__(
        self,
        total: int,
        controllers: Sequence[str],
        *,
        initial: Mapping[str, tuple[int, int]] | None = None,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool = True,
        is_tty: bool | None = None,
        log_every_fraction: float = LOG_EVERY_FRACTION,
        log_every_s: float = LOG_EVERY_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = int(total)
        self.label = label
        self.enabled = enabled
        self._stream = stream if stream is not None else sys.stderr
        self._tty = _isatty(self._stream) if is_tty is None else is_tty
        self._every_fraction = log_every_fraction
        self._every_s = log_every_s
        self._clock = clock
        self._start = clock()
        self._last_write = self._start
        self._last_written_done = -1
        self._last_milestone = 0
        self._last_len = 0
        self._session_done = 0
        self.errors = 0
        self.counts: dict[str, list[int]] = {name: [0, 0] for name in controllers}
        for name, (succ, done) in (initial or {}).items():
            self.counts.setdefault(name, [0, 0])
            self.counts[name] = [int(succ), int(done)]
        self._milestone_base = self.done

    @property
    def done(self) -> int:
        """Trials recorded so far (including those recorded before this session)."""
        return sum(done for _, done in self.counts.values())

    def update(self, controller: str, success: bool, error: bool = False) -> None:
        """Register one finished trial and refresh the display if due."""
        counts = self.counts.setdefault(controller, [0, 0])
        counts[0] += int(bool(success))
        counts[1] += 1
        self.errors += int(bool(error))
        self._session_done += 1
        self._maybe_write(final=False)

    def eta_s(self) -> float | None:
        """Estimated remaining seconds from this session's completion rate."""
        remaining = max(self.total - self.done, 0)
        if remaining == 0:
            return 0.0
        if self._session_done == 0:
            return None
        return (self._clock() - self._start) / self._session_done * remaining

    def render(self) -> str:
        """The current progress line (without carriage return / newline)."""
        done = self.done
        pct = 100.0 * done / self.total if self.total else 100.0
        parts = [f"{done}/{self.total} ({pct:.0f}%)"]
        parts += [f"{name} {succ}/{n} ok" for name, (succ, n) in self.counts.items()]
        if self.errors:
            parts.append(f"err {self.errors}")
        parts.append(f"elapsed {format_duration(self._clock() - self._start)}")
        parts.append(f"ETA {format_duration(self.eta_s())}")
        prefix = f"[{self.label}] " if self.label else ""
        return prefix + " | ".join(parts)

    def message(self, text: str) -> None:
        """Print a full line (clearing the in-place progress line on a TTY)."""
        if not self.enabled:
            return
        if self._tty and self._last_len:
            self._stream.write("\r" + " " * self._last_len + "\r")
            self._last_len = 0
        self._stream.write(text + "\n")
        self._stream.flush()

    def close(self) -> None:
        """Write the final line (and a newline on a TTY)."""
        self._maybe_write(final=True)
        if self.enabled and self._tty:
            self._stream.write("\n")
            self._stream.flush()

    def _maybe_write(self, final: bool) -> None:
        if not self.enabled:
            return
        now = self._clock()
        if self._tty:
            if final or now - self._last_write >= TTY_MIN_INTERVAL_S or self.done >= self.total:
                self._write_tty(now)
        elif (final and self.done != self._last_written_done) or (not final and self._log_due(now)):
            self._write_line(now)

    def _log_due(self, now: float) -> bool:
        remaining_at_start = max(self.total - self._milestone_base, 1)
        fraction = (self.done - self._milestone_base) / remaining_at_start
        milestone = int(fraction / self._every_fraction + 1e-9)
        if milestone > self._last_milestone:
            self._last_milestone = milestone
            return True
        return now - self._last_write >= self._every_s

    def _write_tty(self, now: float) -> None:
        line = self.render()
        pad = " " * max(self._last_len - len(line), 0)
        self._stream.write("\r" + line + pad)
        self._stream.flush()
        self._last_len = len(line)
        self._last_write = now

    def _write_line(self, now: float) -> None:
        self._stream.write(self.render() + "\n")
        self._stream.flush()
        self._last_write = now
        self._last_written_done = self.done


def _isatty(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False
