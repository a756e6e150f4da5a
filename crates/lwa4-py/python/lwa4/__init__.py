"""lwa4: self-motion (null-space) control of kinematically redundant arms.

The SCHUNK LWA4 7-DOF arm is built in; any serial chain can be loaded from a DH table or
a URDF file. Kinematics and dynamics take and return numpy float64 arrays (int arrays and
lists are accepted), and every ``*_batch`` method takes ``(N, n)`` arrays, releases the
GIL and uses all cores.

>>> import lwa4
>>> r = lwa4.Robot.lwa4()
>>> r.jacobian(lwa4.LWA4_Q0).shape
(6, 7)

The thesis's controller (eq. 5.9 with the null-space subtask of eq. 5.14) and its
objectives (``lwa4.objectives``, thesis §5.5):

>>> traj = lwa4.ReferenceTrajectory(r, lwa4.LWA4_Q0)
>>> ctrl = lwa4.Controller(r, traj, kp=100, kv=100, kn=100,
...                        objective=lwa4.objectives.Singularity(k=50))
>>> tau, diag = ctrl.step(0.0, lwa4.LWA4_Q0, [0.0] * 7)
>>> tau.shape, sorted(diag)[:3]
((7,), ['clearance', 'compatibility', 'damping'])

Task stacks (``lwa4.tasks``, docs/design.md §12): position, orientation, pose and posture
tasks on any link, strictly prioritised, the thesis's subtask underneath:

>>> stack = lwa4.Controller(r, tasks=[lwa4.tasks.Position(), lwa4.tasks.Orientation()],
...                         objective=lwa4.objectives.Singularity(k=50))
>>> tau, diag = stack.step(0.0, lwa4.LWA4_Q0, [0.0] * 7)
>>> [level["dim"] for level in diag["levels"]], diag["null_dim"]
([3, 3], 1)

Closed-loop simulations of the thesis experiments and the task-stack ones
(``lwa4.scenarios()``):

>>> run = lwa4.run("singularity", duration=0.2)
>>> run.q.shape, run.metrics["max_abs_error_m"]["norm"] < 1e-3
((21, 7), True)

Parameter studies and Monte Carlo runs (``lwa4.Sweep``: a base scenario and its axes),
as a pandas DataFrame, on this machine's cores or a Ray cluster (``backend="ray"``):

>>> t = lwa4.sweep({"base": "singularity", "axes": [
...     {"path": "controller.objective.k", "values": [10, 50]},
...     {"path": "sim.duration", "values": [0.05]}]})
>>> len(t), bool(t["error"].isna().all())
(2, True)

Errors: every error lwa4 raises on purpose is a ``lwa4.Error`` (a ``ValueError``):
``DimensionError``, ``NonFiniteError``, ``InputError``, ``UrdfError``,
``UnknownLinkError``, ``ModelError``, ``InertiaError``, ``ParameterError``,
``SingularError``, ``ScenarioError``, ``SimulationError``; a file that cannot be read
raises ``FileNotFoundError`` (an ``OSError``).
"""

from lwa4 import objectives as objectives
from lwa4 import tasks as tasks
from lwa4._sweep import sweep as sweep, sweep_batch as sweep_batch, sweep_many as sweep_many
from lwa4._lwa4 import (
    LWA4_Q0 as LWA4_Q0,
    LWA4_TOOL as LWA4_TOOL,
    ConstantTarget as ConstantTarget,
    Controller as Controller,
    DimensionError as DimensionError,
    Error as Error,
    InertiaError as InertiaError,
    InputError as InputError,
    ModelError as ModelError,
    NonFiniteError as NonFiniteError,
    ParameterError as ParameterError,
    PathSegment as PathSegment,
    PathTrajectory as PathTrajectory,
    ReferenceTrajectory as ReferenceTrajectory,
    Robot as Robot,
    Run as Run,
    SampledTrajectory as SampledTrajectory,
    Scenario as Scenario,
    ScenarioError as ScenarioError,
    SimulationError as SimulationError,
    SingularError as SingularError,
    Sphere as Sphere,
    Sweep as Sweep,
    Trajectory as Trajectory,
    UnknownLinkError as UnknownLinkError,
    UrdfError as UrdfError,
    __version__ as __version__,
    run as run,
    run_many as run_many,
    scenario as scenario,
    scenarios as scenarios,
    urdf_info as urdf_info,
)

# Deliberate repetition: type checkers read ``__all__`` only as a literal list, so it
# names again what the import above brings in (and overlaps ``_lwa4.pyi``'s own list).
__all__ = [
    "LWA4_Q0",
    "LWA4_TOOL",
    "ConstantTarget",
    "Controller",
    "DimensionError",
    "Error",
    "InertiaError",
    "InputError",
    "ModelError",
    "NonFiniteError",
    "ParameterError",
    "PathSegment",
    "PathTrajectory",
    "ReferenceTrajectory",
    "Robot",
    "Run",
    "SampledTrajectory",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "SingularError",
    "Sphere",
    "Sweep",
    "Trajectory",
    "UnknownLinkError",
    "UrdfError",
    "__version__",
    "objectives",
    "run",
    "run_many",
    "scenario",
    "scenarios",
    "sweep",
    "sweep_batch",
    "sweep_many",
    "urdf_info",
]
