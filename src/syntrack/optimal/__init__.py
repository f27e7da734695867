"""The clairvoyant optimum of a scenario's run (`syntrack bound`): the torques, chosen knowing
the slips and the torque noise in advance, that minimise the steady-window metric the scenario
reports, under the robot's torque and wheel-speed limits; solved by CasADi and IPOPT (the
optimal extra, imported only inside the functions that need it).

One module per concept (eq. 9's RK4 step as a CasADi Function, which cascade-nmpc uses too,
is syntrack.casadi_plant, on the plant's floor): `problem` (the finite-horizon problem and
its multiple-shooting solve), `replay` (the solver's torques replayed through the simulator's
own compiled plant step), `scenario_bound` (a scenario's problem, its warm start from the
best controller, the checks), `recovery` (the recovery from one slip alone: minimum ISE and
minimum time), `report` (bound.json, trajectory.csv, recovery.json and recovery.md).
"""

# the solver's defaults (here, where the command line reads them without importing the solver)
DEFAULT_REGULARISATION = 1e-6  # [m^2 / (N^2 m^2 s)]: the effort's weight against the error
DEFAULT_TOLERANCE = 1e-9  # IPOPT's tol (its scaled NLP error)
DEFAULT_MAX_ITERATIONS = 1000
EXTRA_MISSING = "syntrack bound needs the optimal extra: pip install 'syntrack[optimal]'"
