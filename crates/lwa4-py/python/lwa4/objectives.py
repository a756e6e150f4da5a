"""Subtask objectives of the null-space controller (thesis §5.5).

Each class is a value: parameters are checked when it is made (``lwa4.ParameterError``
for a negative gain, a zero direction, ``influence ≤ safety``, ...), ``to_dict()`` gives
the scenario data, and ``evaluate(robot, q, qd, t)`` returns ``(f, g, ġ)``.

>>> import lwa4
>>> from lwa4 import objectives
>>> objectives.Singularity(k=50).to_dict()
{'type': 'singularity', 'k': 50.0}
>>> objectives.ImpactForce(30, u=[1, 0, 0]).maximize
True

| class | f(q) | g | thesis |
|---|---|---|---|
| ``JointMotion(k=50)`` | 0 | 0 | §5.5.1 |
| ``Singularity(k=50)`` | k det(J Jᵀ) | +∇f | §5.5.2, eq. 5.29 |
| ``ImpactForce(k, u=(1,0,0), maximize=True)`` | k uᵀ J Jᵀ u | ∓∇f | §5.5.3, eq. 5.34 |
| ``Obstacles(spheres, vm=50, law="thesis"|"soi", link_radius=0, influence, safety)`` | — | Σ J_cᵀ v_c | §5.5.4, eqs. 5.41–5.48 |
| ``JointLimits(k=1)`` | −k Σ((q_i − q̄_i)/Δ_i)² | +∇f | ch. 7 |
| ``PotentialEnergy(k=1)`` | −k P(q) | −k G(q) | ch. 7 |
| ``Sum([(w, objective), ...])`` | Σ w_i f_i | Σ w_i g_i | docs/design.md §4 |

Each class is named as its scenario type (``Singularity`` ↔ ``{"type": "singularity"}``).
``Manipulability``, the old name of ``Singularity``, still works for one release and raises
a ``DeprecationWarning`` (``Singularity`` computes k det(J Jᵀ), the squared
manipulability times k, not the manipulability).
"""

import warnings
from typing import Any

from lwa4._lwa4 import (
    ImpactForce as ImpactForce,
    JointLimits as JointLimits,
    JointMotion as JointMotion,
    Objective as Objective,
    Obstacles as Obstacles,
    PotentialEnergy as PotentialEnergy,
    Singularity as Singularity,
    Sum as Sum,
)

_DEPRECATED = {"Manipulability": "Singularity"}


def __getattr__(name: str) -> Any:
    """The deprecated old names (``Manipulability``), with a ``DeprecationWarning``."""
    new = _DEPRECATED.get(name)
    if new is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"lwa4.objectives.{name} is deprecated and will be removed in the next release; "
        f"use lwa4.objectives.{new} (the same class)",
        DeprecationWarning,
        stacklevel=2,
    )
    return globals()[new]


__all__ = [
    "ImpactForce",
    "JointLimits",
    "JointMotion",
    "Objective",
    "Obstacles",
    "PotentialEnergy",
    "Singularity",
    "Sum",
]
