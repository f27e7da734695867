"""`cascade-nmpc`'s solver side: the believed model of eq. (9) in CasADi (model.py), the
receding-horizon problem and its warm-started solves (solver.py), the controller side of a
control period (period.py) and the Python-stepped runs (loop.py). The kind and its gains are
declared in syntrack.controllers.nmpc_kind. Needs the optimal extra (CasADi), imported lazily
(casadi_module.py)."""
