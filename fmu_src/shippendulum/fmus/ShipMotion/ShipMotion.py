"""ShipMotion FMU: the twelve ship signals from a synthetic irregular sea or a recording.

A thin wrapper over :mod:`shippendulum.sea` and :mod:`shippendulum.recording`; the
interface is :data:`shippendulum.variables.SHIP_MOTION_VARIABLES`.  The outputs
are the contract's ship inputs (Bryant angles, S rates and angular
accelerations, inertial accelerations of the ankle point with gravity
excluded) at the current communication point: connect them by name to
ShipPendulum (``ship.accel_includes_gravity`` false).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pythonfmu.default_experiment import DefaultExperiment

from shippendulum.fmi import ContractSlave
from shippendulum.recording import RecordingError, read_recording
from shippendulum.sea import SEA_STATES, irregular_sea
from shippendulum.variables import SHIP_MOTION_VARIABLES

BLOCK = 512  #: communication points evaluated at once


class ShipMotion(ContractSlave):
    """Ship-motion source: irregular sea (JONSWAP, seeded) or a recorded CSV file."""

    author = "shippendulum developers"
    description = ("Ship motion source for ShipPendulum: a JONSWAP irregular sea turned into "
                   "consistent 6-DOF deck motion, or a recorded inertial-sensor CSV file.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.01)
    variable_table = SHIP_MOTION_VARIABLES

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.values = {
            "recording": [""], "sea_state": np.array(5), "hs": np.array(3.25),
            "tp": np.array(9.7), "gamma": np.array(3.3), "heading": np.array(2.35619449),
            "speed": np.array(5.0), "seed": np.array(0), "components": np.array(120),
            "deck": np.array([0.0, 0.0, 8.0]),
        }
        self.register_table()
        self.source = None
        self.time = 0.0
        self.refused: str | None = None
        self.step_size = 0.01  # last communication step: the spacing of the block cache
        self._block_t0, self._block = None, np.empty((0, 12))
        self._row_time, self._row = None, np.full(12, np.nan)

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.time = float(start_time or 0.0)

    def _build_source(self):
        """The motion source of the current parameters (raises ValueError/RecordingError)."""
        v = self.values
        if v["recording"][0]:
            path = Path(v["recording"][0])
            if not path.is_absolute() and self.resources and not path.exists():
                path = Path(self.resources) / path
            return read_recording(path), f"playing {path}"
        ss = int(v["sea_state"])
        if ss and ss not in SEA_STATES:
            raise ValueError(f"parameter 'sea_state' must be 0 or one of {sorted(SEA_STATES)},"
                             f" got {ss}")
        hs, tp = (None, None) if ss else (float(v["hs"]), float(v["tp"]))
        source = irregular_sea(hs=hs, tp=tp, sea_state=ss or None,
                               heading_deg=np.degrees(float(v["heading"])),
                               speed=float(v["speed"]), gamma=float(v["gamma"]),
                               n_components=int(v["components"]), seed=int(v["seed"]),
                               deck_offset=v["deck"].copy())
        return source, f"irregular sea: sea state {ss or 'custom'}, seed {int(v['seed'])}"

    def exit_initialization_mode(self):
        try:
            self.source, what = self._build_source()
            self.log_info(what)
        except (RecordingError, ValueError) as exc:
            self.source = None
            self.refused = str(exc)  # never raise here: libcosim aborts its host
            self.log_error(self.refused)
        self._block_t0 = self._row_time = None

    def do_step(self, current_time, step_size):
        if self.source is None:
            self.log_error(self.refused or "do_step called before initialization")
            return False
        self.time = current_time + step_size
        self.step_size = step_size
        return True

    def _signals(self) -> np.ndarray:
        if self.source is None:  # before initialization a master may already read outputs
            try:
                self.source = self._build_source()[0] if self.refused is None else None
            except (RecordingError, ValueError):
                return np.full(12, np.nan)
            if self.source is None:
                return np.full(12, np.nan)
        if self._row_time == self.time:
            return self._row
        self._row_time = self.time
        self._row = self._block_row()
        return self._row

    def _block_row(self) -> np.ndarray:
        # the signals are evaluated a block of BLOCK communication points at a time
        # (vectorized), on the grid of the last step size; any other time starts a new block
        if self._block_t0 is not None:
            k = (self.time - self._block_t0) / self.step_size
            i = int(round(k))
            if 0 <= i < len(self._block) and abs(k - i) < 1e-6:
                return self._block[i]
        self._block_t0 = self.time
        self._block = self.source.signals(self.time + self.step_size * np.arange(BLOCK))
        return self._block[0]

    def output_position(self, var):
        return var.index[0]

    def output_vector(self, length):
        return self._signals()

    def output_getter(self, var):
        k = var.index[0]
        return lambda: float(self._signals()[k])

    def internal_state(self):
        return {"time": self.time}

    def restore_internal_state(self, state):
        if state:
            self.time = state["time"]
