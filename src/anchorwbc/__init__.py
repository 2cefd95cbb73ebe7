"""anchorwbc: template-based whole-body control with approximate-simulation guarantees.

Implements Kurtz, Wensing and Lin, "Approximate Simulation for Template-Based Whole-Body
Control", IEEE RA-L 2021: the LIP template (eq. 2), the CoM single integrator (eq. 3) and
its interface (eq. 4), the energy-shaping interface (eq. 8) to the whole-body dynamics
(eq. 5-6), the whole-body QP (eq. 15-21) and its certificates (eq. 9-13).
"""

import os

# The controller's linear algebra is small (n < 150): multi-threaded BLAS only adds
# synchronisation (measured here: a 63x63 Cholesky solve with 21 right-hand sides took
# 15 ms with OpenBLAS threads on a busy 2-core machine, 65 µs single-threaded).  Campaigns
# parallelise over processes instead.  Set the variables yourself to override this default;
# it only takes effect if numpy has not been imported yet.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
