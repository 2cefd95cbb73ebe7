"""The task protocol: a weighted least-squares term  w ‖A x[cols] − b‖²  of the QP cost."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from anchorwbc.qp.context import QPContext


class Task(Protocol):
    name: str
    weight: float

    def residual(
        self, ctx: QPContext,
    ) -> tuple[slice, np.ndarray | None, np.ndarray | None] | None:
        """(cols, A, b) of the term, or ``None`` when the task is inactive this step.

        ``A`` may be ``None`` for the identity (the term is then w ‖x[cols] − b‖², and
        ``b`` may be ``None`` for b = 0)."""
