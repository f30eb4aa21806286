"""Rolling-deck demo: the default body on a rolling, pitching, heaving deck, through fmpy.

The knee, waist and neck are locked (the paper's PSM3D stance) and a PD law
on the ankle, evaluated by this small master at every communication step,
keeps the body upright.  The deck loads are printed and plotted.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .rotations import angular_velocity_from_rates
from .variables import SHIP_SIGNALS

#: deck motion: (amplitude, period s) of roll (rad), pitch (rad), heave acceleration (m/s^2)
ROLL = (np.radians(5.0), 8.0)
PITCH = (np.radians(2.0), 6.0)
HEAVE = (0.5, 7.0)
#: ankle PD gains per axis x, y, z: N m/rad and N m s/rad (about 1.5x and 0.3x the
#: gravity stiffness m g h of the rigid body about the ankle on x and y)
KP = np.array([1000.0, 1000.0, 50.0])
KD = np.array([300.0, 300.0, 15.0])


def deck_motion(t: float) -> dict[str, float]:
    """Ship signals at time ``t`` (s): angles, rates and accelerations consistent.

    Roll and pitch are sinusoids; the body rates ``p, q, r`` and their
    derivatives follow from the Bryant angle histories exactly.
    """
    angles, rates, accels = np.zeros(3), np.zeros(3), np.zeros(3)
    for i, (amp, period) in enumerate((ROLL, PITCH)):
        w = 2 * np.pi / period
        angles[i] = amp * np.sin(w * t)
        rates[i] = amp * w * np.cos(w * t)
        accels[i] = -amp * w * w * np.sin(w * t)
    omega, omegadot = angular_velocity_from_rates(angles, rates, accels)
    amp, period = HEAVE
    heave = [0.0, 0.0, amp * np.sin(2 * np.pi * t / period)]
    return dict(zip(SHIP_SIGNALS, [*angles, *omega, *omegadot, *heave]))


def run_demo(out: str | Path = "out/demo", stop_time: float = 20.0, step: float = 0.01,
             fmu_dir: str | Path = "build") -> Path:
    """Build the FMU, run it through fmpy's FMU2Slave, write CSV and plot; return the folder."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from .build import build_fmu

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fmu = build_fmu("ShipPendulum", fmu_dir)
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="ShipPendulum",
                      instanceName="demo")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)  # default tolerance
    slave.enterInitializationMode()
    slave.setBoolean([vr[f"{j}.locked"] for j in ("knee", "waist", "neck")], [True] * 3)
    slave.exitInitializationMode()

    ship_vr = [vr[f"ship.{s}"] for s in SHIP_SIGNALS]
    tau_vr = [vr[f"ankle.tau_{a}"] for a in "xyz"]
    ang_vr = [vr[f"ankle.theta_{a}"] for a in "xyz"] + [vr[f"ankle.omega_{a}"] for a in "xyz"]
    load_names = [f"deck.{q}_{a}" for q in "FM" for a in "xyz"]
    load_vr = [vr[n] for n in load_names]
    rows = []
    n = int(round(stop_time / step))
    print(f"rolling deck demo: {stop_time:g} s, roll {np.degrees(ROLL[0]):.0f} deg / {ROLL[1]:g} s,"
          f" pitch {np.degrees(PITCH[0]):.0f} deg / {PITCH[1]:g} s, heave {HEAVE[0]:g} m/s^2")
    for i in range(n + 1):
        t = i * step
        ship = deck_motion(t)
        slave.setReal(ship_vr, [ship[s] for s in SHIP_SIGNALS])
        ang = np.array(slave.getReal(ang_vr))
        tau = -KP * ang[:3] - KD * ang[3:]
        slave.setReal(tau_vr, list(tau))
        loads = slave.getReal(load_vr)
        rows.append([t, *ang[:3], *loads])
        if i < n:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    slave.terminate()
    slave.freeInstance()

    data = np.array(rows)
    header = ["time", "ankle.theta_x", "ankle.theta_y", "ankle.theta_z", *load_names]
    with open(out / "demo.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(data.tolist())
    print(f"{'load':>10} {'min':>10} {'max':>10} {'mean':>10}")
    for k, name in enumerate(load_names):
        col = data[:, 4 + k]
        print(f"{name:>10} {col.min():10.2f} {col.max():10.2f} {col.mean():10.2f}")
    _plot(data, load_names, out / "deck_loads.png")
    print(f"wrote {out / 'demo.csv'} and {out / 'deck_loads.png'}")
    return out


def _plot(data: np.ndarray, names: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    t = data[:, 0]
    axes[0].plot(t, np.degrees(data[:, 1:4]))
    axes[0].set_ylabel("ankle angle (deg)")
    axes[0].legend(["x (roll)", "y (pitch)", "z (yaw)"], loc="upper right")
    axes[1].plot(t, data[:, 4:7])
    axes[1].set_ylabel("deck force, S (N)")
    axes[1].legend(names[:3], loc="upper right")
    axes[2].plot(t, data[:, 7:10])
    axes[2].set_ylabel("deck moment, S (N m)")
    axes[2].legend(names[3:], loc="upper right")
    axes[2].set_xlabel("time (s)")
    fig.suptitle("ShipPendulum on a rolling deck (knee, waist, neck locked; ankle PD)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
