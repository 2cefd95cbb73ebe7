"""Peer implementations of our controllers in other libraries, for comparison only.

The peers are optional (``pip install -e .[peers]``, see docs/performance.md); importing
this package never imports them.  :mod:`anchorwbc.peers.tsid_peer` formulates the standard
controller's task-space inverse-dynamics QP in TSID (Stack of Tasks, on pinocchio).
"""

from __future__ import annotations


class PeerUnavailable(RuntimeError):
    """A peer library is not installed (or not importable); the message says how to fix it."""


__all__ = ["PeerUnavailable"]
