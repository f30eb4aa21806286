"""The Python face of the model: ``ShipPendulum`` (``model-contract.md``, *The Python face*)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from .body import BodyParameters
from .dynamics import DynamicsResult, ShipMotion, solve_dynamics
from .integrate import DEFAULT_RTOL, integrate_interval
from .rotations import bryant_rate_matrix, near_singularity
from .variables import JOINTS, SHIP_SIGNALS


class SingularityError(RuntimeError):
    """A free joint has reached the Bryant singularity (y = +-90 deg)."""


class InputError(ValueError):
    """An input is missing or not finite; the message names it."""


def ship_vector(ship: Mapping[str, float]) -> np.ndarray:
    """The twelve ship inputs in contract order, from a mapping without ``ship.`` prefixes."""
    missing = [s for s in SHIP_SIGNALS if s not in ship]
    if missing:
        raise InputError(f"ship motion lacks {', '.join('ship.' + m for m in missing)}")
    unknown = sorted(set(ship) - set(SHIP_SIGNALS))
    if unknown:
        raise InputError(f"unknown ship signals {unknown}; expected {list(SHIP_SIGNALS)}")
    return np.array([float(ship[s]) for s in SHIP_SIGNALS])


def check_finite(values: np.ndarray, names: Iterable[str]) -> None:
    """Raise :class:`InputError` naming the first non-finite value."""
    values = np.asarray(values, dtype=float).ravel()
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        name = list(names)[bad[0]]
        raise InputError(f"input '{name}' is not finite ({values[bad[0]]})")


class ShipPendulum:
    """The 18-DOF ship–inverted-pendulum (4BAR) with optional locked joints.

    Parameters
    ----------
    body : BodyParameters, default :meth:`BodyParameters.default`
    locked : iterable of joint names (``ankle``, ``knee``, ``waist``, ``neck``)
    accel_includes_gravity : bool
        Ship accelerations are an accelerometer's specific force.

    Examples
    --------
    >>> model = ShipPendulum(locked=("knee", "waist", "neck"))
    >>> out = model.evaluate(np.zeros((4, 3)), np.zeros((4, 3)),
    ...                      dict.fromkeys(SHIP_SIGNALS, 0.0), np.zeros((4, 3)))
    """

    def __init__(
        self,
        body: BodyParameters | None = None,
        locked: Iterable[str] = (),
        accel_includes_gravity: bool = False,
    ) -> None:
        self.body = body if body is not None else BodyParameters.default()
        self.body.validate()
        locked = tuple(locked)
        unknown = [j for j in locked if j not in JOINTS]
        if unknown:
            raise ValueError(f"unknown joints {unknown} in locked; joints are {JOINTS}")
        self.locked = locked
        self.free = np.array([j not in locked for j in JOINTS])
        self.accel_includes_gravity = bool(accel_includes_gravity)

    def ship_motion(self, ship: Mapping[str, float] | np.ndarray) -> ShipMotion:
        """Ship inputs (mapping, or 12-vector in contract order) as a :class:`ShipMotion`."""
        s = ship_vector(ship) if isinstance(ship, Mapping) else np.asarray(ship, dtype=float)
        check_finite(s, ("ship." + n for n in SHIP_SIGNALS))
        return ShipMotion.from_vector(s, self.accel_includes_gravity, self.body.g)

    def evaluate(self, theta, omega, ship, tau) -> DynamicsResult:
        """Instantaneous accelerations and loads (no integration).

        Parameters
        ----------
        theta : (4, 3) rad, omega : (4, 3) rad/s, tau : (4, 3) N m
            Rows ankle, knee, waist, neck; columns x, y, z (contract meanings).
        ship : mapping of the twelve ship signals (``phi`` … ``az``) or 12-vector.
        """
        theta, omega, tau = (np.asarray(a, dtype=float).reshape(4, 3) for a in (theta, omega, tau))
        check_finite(tau, (f"{j}.tau_{a}" for j in JOINTS for a in "xyz"))
        return solve_dynamics(self.body, theta, omega, self.ship_motion(ship), tau, self.free)

    def state_derivative(self, y: np.ndarray, ship: ShipMotion, tau: np.ndarray) -> np.ndarray:
        """First-order form, Eq. 28: ``y = [theta, omega]`` (24,), ``dy/dt = [T omega, omegadot]``.

        Raises :class:`SingularityError` when a free joint nears y = +-90 deg.
        """
        theta = y[:12].reshape(4, 3)
        omega = y[12:].reshape(4, 3)
        out = solve_dynamics(self.body, theta, omega, ship, tau, self.free)
        dtheta = np.zeros((4, 3))
        for j in np.flatnonzero(self.free):
            if near_singularity(theta[j]):
                raise SingularityError(
                    f"{JOINTS[j]}.theta_y = {np.degrees(theta[j, 1]):.3f} deg: Bryant angles are "
                    "singular at +-90 deg (the segment lies flat: the body has fallen)"
                )
            dtheta[j] = bryant_rate_matrix(theta[j]) @ omega[j]
        return np.concatenate([dtheta.ravel(), out.omegadot.ravel()])

    def advance(
        self,
        theta: np.ndarray,
        omega: np.ndarray,
        ship: Mapping[str, float] | np.ndarray,
        tau: np.ndarray,
        dt: float,
        rtol: float = DEFAULT_RTOL,
        h0: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Integrate ``dt`` seconds with ship inputs and controls held constant.

        Returns the new ``theta`` and ``omega`` (4, 3) and the suggested next
        internal step (s).  Locked joints keep their angles and zero rate.
        """
        sm = self.ship_motion(ship)
        tau = np.asarray(tau, dtype=float).reshape(4, 3)
        check_finite(tau, (f"{j}.tau_{a}" for j in JOINTS for a in "xyz"))
        omega = np.where(self.free[:, None], np.asarray(omega, dtype=float).reshape(4, 3), 0.0)
        y0 = np.concatenate([np.asarray(theta, dtype=float).ravel(), omega.ravel()])
        y, h, _ = integrate_interval(lambda y: self.state_derivative(y, sm, tau), y0, dt, rtol, h0)
        return y[:12].reshape(4, 3), y[12:].reshape(4, 3), h
