"""The standard controller's per-step CoM arithmetic in one call each (issue #24: the glue).

* :func:`com_acc_des`: the desired CoM acceleration of (22),
  ẍ_des = a_lip + K_v (v_lip − ẋ_com) + K_p (p_lip − x_com) [m/s²];
* :func:`com_acceleration`: the CoM acceleration of a solution by Newton,
  ẍ_com = Σ_j f_cj / m − g e_z [m/s²] (the corner forces f_cj [N] summed in order).

Both are element-wise and perform the NumPy form's operations in its order (the sum from 0
through the forces in turn, as ``sum(axis=0)`` adds them), so their results are bit-identical to
:class:`~anchorwbc.controllers.standard.StandardController`'s NumPy form
(``tests/test_kernels.py``).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import jit


@jit
def com_acc_des(a_lip: np.ndarray, v_lip: np.ndarray, p_lip: np.ndarray, vel: np.ndarray,
                com: np.ndarray, kv: float, kp: float, out: np.ndarray) -> bool:
    """Write ẍ_des of (22) into ``out`` (3,); False (nothing written) when a reference is
    not a 3-vector (the NumPy form then raises its error)."""
    if a_lip.shape[0] != 3 or v_lip.shape[0] != 3 or p_lip.shape[0] != 3:
        return False
    for i in range(3):
        out[i] = (a_lip[i] + kv * (v_lip[i] - vel[i])) + kp * (p_lip[i] - com[i])
    return True


@jit
def com_acceleration(forces: np.ndarray, mass: float, gravity: float,
                     out: np.ndarray) -> None:
    """Write Σ f / m − (0, 0, g) into ``out`` (3,); ``forces`` the 3k stacked corner forces
    (k = 0 in flight: the sum is 0)."""
    for j in range(3):
        total = 0.0  # NumPy's sum starts from its identity: Σ of −0 forces is +0
        for i in range(0, forces.shape[0], 3):
            total += forces[i + j]
        out[j] = total / mass - (gravity if j == 2 else 0.0)


def warmup() -> None:
    z = np.zeros(3)
    com_acc_des(z, z, z, z, z, 1.0, 1.0, np.empty(3))
    com_acceleration(np.ones(6), 1.0, 1.0, np.empty(3))
