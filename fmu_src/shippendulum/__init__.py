"""shippendulum: the spatial 18-DOF ship–inverted-pendulum (Bourgeois & Langlois) as FMUs."""

from .body import BodyParameters, ParameterError
from .dynamics import DynamicsResult
from .model import InputError, ShipPendulum, SingularityError

__all__ = [
    "BodyParameters",
    "DynamicsResult",
    "InputError",
    "ParameterError",
    "ShipPendulum",
    "SingularityError",
]
__version__ = "0.1.0"
