"""`cascade-nmpc`'s solver side: the receding-horizon problem on the believed model of eq. (9)
(casadi_plant's RK4 step, the simulator's arithmetic, with no disturbance) and its
warm-started solves (solver.py), the controller side of a control period (period.py) and the
Python-stepped runs (loop.py). The kind and its gains are declared in
syntrack.controllers.nmpc_kind. Needs the optimal extra (CasADi), imported lazily by
casadi_plant.import_casadi with EXTRA_MISSING."""

EXTRA_MISSING = ("controller kind cascade-nmpc needs the optimal extra: "
                 "pip install 'syntrack[optimal]'")
