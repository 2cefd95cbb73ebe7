"""The MuJoCo world's per-step scan of the soles' contacts in one call (issue #24: the glue).

:meth:`anchorwbc.world.mujoco_world.MujocoWorld.foot_contacts` reads, every control step,
which of MuJoCo's active contacts touch each sole and sums their normal forces [N].  With
elliptic friction cones a contact's normal force is the first row of its constraint block,
``efc_force[efc_address]`` (what :func:`mujoco.mj_contactForce` copies); a contact outside
the constraint set (address −1) counts with 0 N.

:func:`sole_loads` performs the Python form's additions in the same order (contact by
contact, for each side in turn, starting from 0.0), so its sums are bit-identical to it
(``tests/world/test_mujoco_stepping.py``).
"""

from __future__ import annotations

import numpy as np

from anchorwbc.kernels import jit


@jit
def sole_loads(pairs: np.ndarray, addresses: np.ndarray, efc_force: np.ndarray,
               geom_side: np.ndarray, counts: np.ndarray, forces: np.ndarray) -> None:
    """Write each side's number of contacts (``counts``) and summed normal force
    (``forces`` [N]) in place.

    ``pairs`` (ncon, 2): the contacts' geom ids; ``addresses`` (ncon,): their first
    constraint rows (−1: none); ``geom_side`` (ngeom,): the side index of a sole geom, −1
    for any other geom.  A contact between two soles counts for both."""
    for s in range(counts.shape[0]):
        count, force = 0, 0.0
        for i in range(pairs.shape[0]):
            if geom_side[pairs[i, 0]] == s or geom_side[pairs[i, 1]] == s:
                count += 1
                adr = addresses[i]
                force += efc_force[adr] if adr >= 0 else 0.0
        counts[s] = count
        forces[s] = force


def warmup() -> None:
    """Compile both layouts MuJoCo hands over: strided views into the contact structs
    (several contacts) and contiguous ones (none or one contact)."""
    side, counts, forces = np.zeros(1, dtype=np.int64), np.zeros(2, dtype=np.int64), np.zeros(2)
    structs = np.zeros((2, 4), dtype=np.int32)
    sole_loads(structs[:, :2], structs[:, 2], np.ones(1), side, counts, forces)
    sole_loads(structs[:1, :2], structs[:1, 2].copy(), np.ones(1), side, counts, forces)
