"""anchorwbc: template-based whole-body control with approximate-simulation guarantees.

Implements Kurtz, Wensing and Lin, "Approximate Simulation for Template-Based Whole-Body
Control", IEEE RA-L 2021: the LIP template (eq. 2), the CoM single integrator (eq. 3) and
its interface (eq. 4), the energy-shaping interface (eq. 8) to the whole-body dynamics
(eq. 5-6), the whole-body QP (eq. 15-21) and its certificates (eq. 9-13).
"""

__version__ = "0.1.0"
