"""Drive the ShipPendulum FMU through fmpy from a ship-motion record, ankle PD in the loop.

A small fixed-step master for the demo and the benchmark (the full
co-simulation master with controller FMUs lives in ``scenarios/``): at every
communication point it sets the twelve ship signals from the record, computes
the ankle moments of a PD law from the current ankle angles and rates, reads
the deck loads, and steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .ports import RealPort
from .variables import JOINTS, SHIP_SIGNALS

#: ankle PD gains per axis x, y, z: N m/rad and N m s/rad.  With knee, waist and neck
#: locked the default body is one rigid body whose gravity stiffness about the ankle
#: (m g h) is about 690 N m/rad on x and y: Kp is 1.45 times that, Kd gives a damping
#: ratio near 0.6 with the ~80 kg m^2 inertia about the ankle.  On z (yaw) the whole
#: body's inertia is about 1.5 kg m^2: small gains, well inside the 10 ms hold.
ANKLE_KP = np.array([1000.0, 1000.0, 50.0])
ANKLE_KD = np.array([300.0, 300.0, 15.0])
PSM3D_LOCKS = ("knee", "waist", "neck")
LOAD_NAMES = [f"deck.{q}_{a}" for q in "FM" for a in "xyz"]


@dataclass
class PlaybackResult:
    """Time (n,), ankle angles (n, 3) rad, deck loads (n, 6) N and N m, S components."""

    time: np.ndarray
    ankle: np.ndarray
    loads: np.ndarray


def play_record(
    fmu: str | Path,
    signals: Callable[[int], np.ndarray] | np.ndarray,
    n_steps: int,
    step: float = 0.01,
    locked=PSM3D_LOCKS,
    kp: np.ndarray = ANKLE_KP,
    kd: np.ndarray = ANKLE_KD,
    tolerance: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> PlaybackResult:
    """Run ``n_steps`` communication steps of ``step`` s.

    Parameters
    ----------
    fmu : path of ShipPendulum.fmu
    signals : (n_steps + 1, 12) array of the ship inputs at each communication
        point, or a function of the step index returning one row (for records
        too long to hold).
    locked : joints locked (default: the PSM3D stance)
    kp, kd : ankle PD gains per axis
    tolerance : relative tolerance for the FMU (None: its default)
    progress : called as ``progress(i, n_steps)`` every 1 % of the run
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="ShipPendulum",
                      instanceName="playback")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, tolerance=tolerance)
    slave.enterInitializationMode()
    if locked:
        slave.setBoolean([vr[f"{j}.locked"] for j in locked], [True] * len(locked))
    slave.exitInitializationMode()
    unknown = set(locked) - set(JOINTS)
    if unknown:
        raise ValueError(f"unknown joints {sorted(unknown)}")

    row = signals if callable(signals) else (lambda i: signals[i])
    ship = RealPort(slave, [vr[f"ship.{s}"] for s in SHIP_SIGNALS])
    tau = RealPort(slave, [vr[f"ankle.tau_{a}"] for a in "xyz"])
    state = RealPort(slave, [vr[f"ankle.{q}_{a}"] for q in ("theta", "omega") for a in "xyz"])
    deck = RealPort(slave, [vr[n] for n in LOAD_NAMES])
    time = np.arange(n_steps + 1) * step
    ankle = np.empty((n_steps + 1, 3))
    loads = np.empty((n_steps + 1, 6))
    every = max(1, n_steps // 100)
    try:
        for i in range(n_steps + 1):
            ship.set(row(i))
            s = state.get()
            tau.set(-kp * s[:3] - kd * s[3:])
            ankle[i], loads[i] = s[:3], deck.get()
            if i < n_steps:
                slave.doStep(currentCommunicationPoint=time[i], communicationStepSize=step)
            if progress and i % every == 0:
                progress(i, n_steps)
    finally:
        slave.terminate()
        slave.freeInstance()
    return PlaybackResult(time, ankle, loads)
