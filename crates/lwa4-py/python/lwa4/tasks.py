"""Tasks of a task stack (docs/design.md §12): ``Position``, ``Orientation``, ``Pose``,
``Posture``, and ``Level`` for a level of several tasks or with its own pseudo-inverse.

Each class is a value named as its scenario type (``Pose`` ↔ ``{"type": "pose"}``); its
keywords are that type's fields in a scenario's ``controller.tasks``, read by the same
Rust code as a file, with the same defaults and checks (``lwa4.ScenarioError`` for a value
of the wrong shape or a bad reference, ``lwa4.ParameterError`` for a bad axis string or a
negative gain, ``lwa4.NonFiniteError`` for NaN). ``to_dict()`` gives the scenario data
with every default filled in; tasks pickle through it. Link names and joint counts are
checked when a controller or a run builds the stack for its robot.

>>> import lwa4
>>> from lwa4 import tasks
>>> tasks.Position("link_4", axes="z").to_dict()["axes"]
'z'
>>> r = lwa4.Robot.lwa4()
>>> c = lwa4.Controller(r, tasks=[tasks.Pose(), tasks.Position("link_4", axes="z")],
...                     objective=lwa4.objectives.Singularity(k=50))
>>> tau, diag = c.step(0.0, lwa4.LWA4_Q0, [0.0] * 7)
>>> [level["rank"] for level in diag["levels"]], diag["null_dim"]
([6, 0], 1)

(At q0 the arm lies in a vertical plane: the one self-motion the pose leaves swings the
elbow sideways, so the elbow height has no direction left there: rank 0.)

| class | rows | error | reference (None: the default) |
|---|---|---|---|
| ``Position(frame="tool", axes="xyz", reference, kp, kv)`` | 1–3 | ``x_d − x`` (m) | the thesis's path for the tool, the point held for a link; trajectory data or a point (3,) |
| ``Orientation(frame="tool", reference, kp, kv)`` | 3 | ``2 sgn(η̃) ε̃`` (rad) | the start held; roll-pitch-yaw (3,), ``{"type": "keyframes", ...}`` or ``{"type": "samples", ...}`` |
| ``Pose(frame="tool", position, orientation, kp, kv, kp_rot, kv_rot)`` | 6 | both | both |
| ``Posture(reference, kp, kv)`` | n | ``q_ref − q`` (rad) | q0 held; ``q`` (n,) or ``{"type": "keyframes", ...}`` |

``frame`` is ``"tool"``, a link name, or a link with ``offset=`` (3,) m and ``rpy=`` (3,)
rad in its frame. A ``lwa4.Controller(robot, tasks=[...])`` takes a list of levels,
highest priority first: a task (a level of one), a ``Level``, or a list of tasks.
"""

from lwa4._lwa4 import (
    Level as Level,
    Orientation as Orientation,
    Pose as Pose,
    Position as Position,
    Posture as Posture,
    Task as Task,
)

__all__ = ["Level", "Orientation", "Pose", "Position", "Posture", "Task"]
