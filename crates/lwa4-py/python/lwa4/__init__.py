"""lwa4: self-motion (null-space) control of kinematically redundant arms.

The SCHUNK LWA4 7-DOF arm is built in; any serial chain can be loaded from a DH table or
a URDF file. Kinematics and dynamics take and return numpy float64 arrays (int arrays and
lists are accepted), and every ``*_batch`` method takes ``(N, n)`` arrays, releases the
GIL and uses all cores.

>>> import lwa4
>>> r = lwa4.Robot.lwa4()
>>> r.jacobian(lwa4.LWA4_Q0).shape
(6, 7)

Errors: every error lwa4 raises on purpose is a ``lwa4.Error`` (a ``ValueError``):
``DimensionError``, ``NonFiniteError``, ``InputError``, ``UrdfError``,
``UnknownLinkError``, ``ModelError``, ``InertiaError``, ``ParameterError``,
``SingularError``; a file that cannot be read raises ``FileNotFoundError`` (an
``OSError``).
"""

from lwa4._lwa4 import (
    LWA4_Q0 as LWA4_Q0,
    LWA4_TOOL as LWA4_TOOL,
    DimensionError as DimensionError,
    Error as Error,
    InertiaError as InertiaError,
    InputError as InputError,
    ModelError as ModelError,
    NonFiniteError as NonFiniteError,
    ParameterError as ParameterError,
    Robot as Robot,
    SingularError as SingularError,
    UnknownLinkError as UnknownLinkError,
    UrdfError as UrdfError,
    __version__ as __version__,
)

__all__ = [
    "LWA4_Q0",
    "LWA4_TOOL",
    "DimensionError",
    "Error",
    "InertiaError",
    "InputError",
    "ModelError",
    "NonFiniteError",
    "ParameterError",
    "Robot",
    "SingularError",
    "UnknownLinkError",
    "UrdfError",
    "__version__",
]
