"""ShipPendulum FMU (FMI 2.0 co-simulation): the 18-DOF ship–pendulum of the paper.

A thin wrapper: the interface is :data:`shippendulum.variables.VARIABLES`,
the dynamics :class:`shippendulum.model.ShipPendulum`, the FMI plumbing
:class:`shippendulum.fmi.ContractSlave`.  Built by ``shippendulum build``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pythonfmu.default_experiment import DefaultExperiment

import shippendulum
from shippendulum.body import BodyParameters, ParameterError
from shippendulum.compiled import OUT_SLICES, core_description
from shippendulum.fmi import ContractSlave
from shippendulum.integrate import DEFAULT_RTOL, IntegrationError
from shippendulum.model import TAU_NAMES, InputError, SingularityError, check_finite
from shippendulum.model import ShipPendulum as Model
from shippendulum.variables import JOINTS, SHIP_SIGNALS, VARIABLES

SHIP_NAMES = tuple(f"ship.{n}" for n in SHIP_SIGNALS)


class ShipPendulum(ContractSlave):
    """The ship–inverted-pendulum: ship motion and joint moments in, angles and loads out."""

    author = "shippendulum developers"
    description = (
        "Spatial 18-DOF ship-inverted-pendulum (Bourgeois & Langlois): six prescribed ship DOF "
        "carrying shank, thigh, trunk and head on 3-DOF ankle, knee, waist and neck joints. "
        "Kane's method in matrix form; integration by adaptive Dormand-Prince 5(4) to the "
        f"master's relative tolerance (default {DEFAULT_RTOL:g})."
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01,
                                           tolerance=DEFAULT_RTOL)
    variable_table = VARIABLES

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        body = BodyParameters.default()
        self.values = {
            "mass": body.mass, "com": body.com, "distal": body.distal,
            "inertia": body.inertia, "g": np.array(body.g),
            "accel_includes_gravity": np.zeros((), dtype=bool),
            "locked": np.zeros(4, dtype=bool),
            "theta0": np.zeros((4, 3)), "omega0": np.zeros((4, 3)),
            "ship": np.zeros(12), "tau": np.zeros((4, 3)),
        }
        self.y = np.zeros(24)  # the state: theta (12) then omega (12), as in Eq. 28
        self.out = np.full(45, np.nan)  # accelerations and loads, layout OUT_SLICES
        self.register_table()
        self.rtol = DEFAULT_RTOL
        self.model: Model | None = None
        self.h = 0.0  # integrator's suggested next step (s), 0: none yet
        self.refused: str | None = None  # why initialization refused the parameters

    # --- lifecycle ---------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time, tolerance):
        if tolerance is not None and tolerance > 0:
            self.rtol = float(tolerance)

    def _build_model(self) -> Model:
        """A model of the current parameter values (raises ParameterError)."""
        v = self.values
        body = BodyParameters(v["mass"].copy(), v["com"].copy(), v["distal"].copy(),
                              v["inertia"].copy(), float(v["g"]))
        body.validate()
        for name in ("theta0", "omega0"):
            bad = np.argwhere(~np.isfinite(v[name]))
            if bad.size:
                j, a = bad[0]
                raise ParameterError(f"parameter '{JOINTS[j]}.{name[:-1]}_{'xyz'[a]}0' "
                                     f"is not finite ({v[name][j, a]})")
        locked = [j for j, lk in zip(JOINTS, v["locked"]) if lk]
        return Model(body, locked=locked, accel_includes_gravity=bool(v["accel_includes_gravity"]))

    def _start_state(self) -> np.ndarray:
        free = ~self.values["locked"]
        return np.concatenate([self.values["theta0"].ravel(),
                               (self.values["omega0"] * free[:, None]).ravel()])

    def exit_initialization_mode(self):
        try:
            self.model = self._build_model()
        except ParameterError as exc:
            # never raise here: libcosim aborts its host on an exception in initialization
            self.refused = f"invalid parameter: {exc}"
            self.log_error(self.refused)
            return
        self.y = self._start_state()
        self.inputs_changed = True
        self.log_info(f"initialized: locked joints {list(self.model.locked) or 'none'}, "
                      f"relative tolerance {self.rtol:g}, model code from "
                      f"{Path(shippendulum.__file__).parent}, {core_description()}")

    def _checked_inputs(self) -> tuple[np.ndarray, np.ndarray]:
        ship, tau = self.values["ship"], self.values["tau"].ravel()
        check_finite(ship, SHIP_NAMES)
        check_finite(tau, TAU_NAMES)
        return ship, tau

    def do_step(self, current_time, step_size):
        if self.model is None:
            self.log_error(self.refused or "do_step called before initialization")
            return False
        try:
            ship, tau = self._checked_inputs()
            self.y, self.h = self.model.advance_flat(self.y, ship, tau, step_size,
                                                     rtol=self.rtol, h0=self.h or None)
        except (InputError, SingularityError, IntegrationError) as exc:
            self.log_error(f"step at t = {current_time:.6g} s refused: {exc}")
            return False
        except Exception as exc:  # never let the host crash
            self.log_error(f"step at t = {current_time:.6g} s failed: {type(exc).__name__}: {exc}")
            return False
        self.inputs_changed = True  # the state changed: outputs are stale
        return True

    # --- outputs -----------------------------------------------------------------------
    def _state(self) -> np.ndarray:
        return self.y if self.model is not None else self._start_state()

    def _outputs(self) -> np.ndarray:
        """The 45 accelerations and loads for the current state and inputs (cached)."""
        if self.inputs_changed:
            self.inputs_changed = False
            try:
                model = self.model or self._build_model()
                y = self._state()
                ship, tau = self._checked_inputs()
                self.out = model.evaluate_flat(y[:12], y[12:], ship, tau).copy()
            except Exception as exc:  # an undefined output is NaN, never a crash
                self.log_error(f"outputs undefined: {exc}")
                self.out = np.full(45, np.nan)
        return self.out

    # vectorized outputs: [theta (12), omega (12), the 45 accelerations and loads]
    def output_position(self, var):
        j = 3 * var.index[0] + var.index[1] if len(var.index) == 2 else var.index[0]
        if var.group in ("theta", "omega"):
            return j + (12 if var.group == "omega" else 0)
        return 24 + OUT_SLICES[var.group].start + j

    def output_vector(self, length):
        if length <= 24:  # angles and rates only: no need to evaluate the dynamics
            return self._state()
        return np.concatenate([self._state(), self._outputs()])

    def output_getter(self, var):
        j = 3 * var.index[0] + var.index[1] if len(var.index) == 2 else var.index[0]
        if var.group == "theta":
            return lambda: float(self._state()[j])
        if var.group == "omega":
            return lambda: float(self._state()[12 + j])
        k = OUT_SLICES[var.group].start + j
        return lambda: float(self._outputs()[k])

    # --- FMU state ---------------------------------------------------------------------
    def internal_state(self):
        return {"y": self.y.tolist(), "h": self.h, "rtol": self.rtol}

    def restore_internal_state(self, state):
        if state:
            self.y = np.array(state["y"])
            self.h, self.rtol = state["h"], state["rtol"]
            self.inputs_changed = True
