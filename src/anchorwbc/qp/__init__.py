"""The whole-body QP (eq. 15-21): layout, tasks, constraints, assembly and solvers."""
