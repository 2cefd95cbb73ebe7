"""PlaCo (Rhoban's task-space inverse dynamics, PyPI ``placo``) as a second peer: not yet
available.

``anchorwbc bench --peer placo`` is reserved for timing our standard controller against the
same QP in PlaCo, interleaved on the same states like :mod:`anchorwbc.peers.tsid_peer`.
It cannot be installed beside anchorwbc today: ``placo==0.10.2`` pins ``pin==3.8.0``,
whose ``cmeel-boost 1.89.0`` requires ``numpy>=2.3,<2.4``, while anchorwbc pins
``numpy==2.4.6`` (and TSID's extra pins ``pin==4.0.0``), so pip finds no resolution (see
docs/performance.md).  :func:`require` says so.
"""

from __future__ import annotations

from anchorwbc.peers import PeerUnavailable

REASON = ("the PlaCo peer is not available: placo 0.10.2 requires pin==3.8.0, whose "
          "cmeel-boost 1.89.0 requires numpy<2.4, but anchorwbc pins numpy==2.4.6 (pip finds "
          "no resolution); see docs/performance.md")


def require() -> None:
    """Raise :class:`~anchorwbc.peers.PeerUnavailable` (see the module docstring)."""
    raise PeerUnavailable(REASON)
