"""The built ShipPendulum.fmu through real FMI importers: fmpy and libcosim."""

import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from helpers import FmuSession, joint_names, random_ship, relative_error, run_libcosim
from shippendulum import ShipPendulum
from shippendulum.integrate import DEFAULT_RTOL
from shippendulum.variables import JOINTS, LINKS, SHIP_SIGNALS, VARIABLES

CONTRACT = Path(__file__).resolve().parents[2] / "shared" / "model-contract.md"
LOCKED = ("waist",)
THETA0 = np.radians([[3.0, -2.0, 1.0], [0.0, 4.0, 0.0], [1.0, -3.0, 0.5], [0.0, 5.0, 2.0]])


def _md(fmu):
    with zipfile.ZipFile(fmu) as z:
        return ElementTree.fromstring(z.read("modelDescription.xml"))


def test_fmpy_validation_reports_no_problem(ship_pendulum_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(ship_pendulum_fmu)) == []


def _contract_names(text: str) -> set[str]:
    """Variable names of the contract: table rows, `<joint>.tau_x|y|z` patterns, parameters."""
    tokens = set(re.findall(r"parameter `([^`]+)`", text))
    for line in text.splitlines():
        for token in re.findall(r"`([^`\s]+)`", line):
            if re.fullmatch(r"(<joint>|<link>|ship|deck|body)\.[A-Za-z0-9_|]+", token) and (
                line.startswith("|") or "<" in token or "|" in token
            ):
                tokens.add(token)
    names = set()
    for token in tokens:
        scope = next((s for s in ("<joint>", "<link>") if token.startswith(s)), None)
        for item in {"<joint>": JOINTS, "<link>": LINKS}.get(scope, [None]):
            t = token.replace(scope, item) if scope else token
            head, dot, alts = t.rpartition(".")
            first, *rest = alts.split("|")
            for alt in [first, *rest]:
                names.add(f"{head}{dot}{first[: len(first) - len(alt)]}{alt}")
    return names


@pytest.mark.skipif(not CONTRACT.exists(), reason="shared/model-contract.md is not beside")
def test_variables_are_exactly_the_contract_s(ship_pendulum_fmu):
    fmu_names = {sv.get("name") for sv in _md(ship_pendulum_fmu).iter("ScalarVariable")}
    contract = _contract_names(CONTRACT.read_text())
    assert len(contract) > 150 and "g" in contract and "neck.theta_z0" in contract
    assert contract - fmu_names == set()
    # the contract names no mass variable, yet every mass property must stay settable
    assert fmu_names - contract == {f"{link}.mass" for link in LINKS}


def test_every_real_has_a_declared_unit_and_every_variable_a_description(ship_pendulum_fmu):
    root = _md(ship_pendulum_fmu)
    declared = {u.get("name") for u in root.iter("Unit")}
    for sv in root.iter("ScalarVariable"):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in declared, sv.get("name")
    assert float(root.find("DefaultExperiment").get("tolerance")) == DEFAULT_RTOL
    assert float(root.find("DefaultExperiment").get("stepSize")) > 0


def test_feedthrough_outputs_declare_input_dependencies(ship_pendulum_fmu):
    root = _md(ship_pendulum_fmu)
    svs = root.find("ModelVariables").findall("ScalarVariable")
    inputs = {str(i + 1) for i, sv in enumerate(svs) if sv.get("causality") == "input"}
    for unk in root.find("ModelStructure/Outputs"):
        name = svs[int(unk.get("index")) - 1].get("name")
        deps = set(unk.get("dependencies").split())
        if re.search(r"\.(omegadot|F|M)_", name):
            assert deps == inputs, name
        else:
            assert deps == set(), name


def _python_run(ship, tau, steps, dt, locked=LOCKED, rtol=DEFAULT_RTOL):
    model = ShipPendulum(locked=locked)
    theta, omega, h = THETA0.copy(), np.zeros((4, 3)), None
    for _ in range(steps):
        theta, omega, h = model.advance(theta, omega, ship, tau, dt, rtol=rtol, h0=h)
    return theta, omega, model.evaluate(theta, omega, ship, tau)


def _start_parameters(locked=LOCKED):
    p = {f"{j}.locked": True for j in locked}
    for j, joint in enumerate(JOINTS):
        for a, ax in enumerate("xyz"):
            p[f"{joint}.theta_{ax}0"] = THETA0[j, a]
    return p


SHIP = random_ship(np.random.default_rng(42))
SHIP = {k: v * 0.2 for k, v in SHIP.items()}
TAU = np.random.default_rng(43).normal(0, 5, (4, 3))


def test_fmu2slave_agrees_with_python_face(ship_pendulum_fmu):
    s = FmuSession(ship_pendulum_fmu, parameters=_start_parameters())
    for name in SHIP_SIGNALS:
        s.set(f"ship.{name}", SHIP[name])
    for name, value in zip(joint_names("tau"), TAU.ravel()):
        s.set(name, value)
    for _ in range(50):
        s.step(0.01)
    theta, omega, out = _python_run(SHIP, TAU, 50, 0.01)
    assert relative_error(s.get(joint_names("theta")), theta.ravel()) < 1e-12
    assert relative_error(s.get(joint_names("omega")), omega.ravel()) < 1e-12
    assert relative_error(s.get(joint_names("M")), out.joint_M.ravel()) < 1e-12
    assert relative_error(s.get([f"deck.F_{a}" for a in "xyz"]), out.deck_F) < 1e-12
    s.close()


def test_accelerations_and_loads_are_direct_feedthrough(ship_pendulum_fmu):
    s = FmuSession(ship_pendulum_fmu, parameters=_start_parameters())
    s.step(0.01)
    theta = s.get(joint_names("theta")).reshape(4, 3)
    omega = s.get(joint_names("omega")).reshape(4, 3)
    before = s.get(joint_names("omegadot"))
    for name in SHIP_SIGNALS:
        s.set(f"ship.{name}", SHIP[name])
    after = s.get(joint_names("omegadot") + [f"deck.M_{a}" for a in "xyz"])
    expected = ShipPendulum(locked=LOCKED).evaluate(theta, omega, SHIP, np.zeros((4, 3)))
    assert np.abs(after[:12] - before).max() > 1e-3  # the new inputs changed them ...
    assert relative_error(after[:12], expected.omegadot.ravel()) < 1e-12  # ... to these values
    assert relative_error(after[12:], expected.deck_M) < 1e-12
    s.close()


def test_simulate_fmu_agrees_with_python_face(ship_pendulum_fmu):
    from fmpy import simulate_fmu

    names = [f"ship.{n}" for n in SHIP_SIGNALS] + joint_names("tau")
    values = [SHIP[n] for n in SHIP_SIGNALS] + list(TAU.ravel())
    signals = np.array([(0.0, *values), (1.0, *values)],
                       dtype=[("time", float)] + [(n, float) for n in names])
    res = simulate_fmu(ship_pendulum_fmu, stop_time=0.5, step_size=0.01, output_interval=0.01,
                       start_values=_start_parameters(), input=signals,
                       output=joint_names("theta") + ["deck.F_z"])
    theta, _, out = _python_run(SHIP, TAU, 50, 0.01)
    final = np.array([res[n][-1] for n in joint_names("theta")])
    assert res["time"][-1] == pytest.approx(0.5)
    assert relative_error(final, theta.ravel()) < 1e-12
    assert res["deck.F_z"][-1] == pytest.approx(out.deck_F[2], rel=1e-12)


def test_fmu_state_rollback_reproduces_the_run(ship_pendulum_fmu):
    s = FmuSession(ship_pendulum_fmu, parameters=_start_parameters())
    s.set("ship.pdot", 0.3)
    for _ in range(5):
        s.step(0.02)
    state = s.slave.getFMUstate()
    blob = s.slave.serializeFMUstate(state)
    t0 = s.time
    for _ in range(5):
        s.step(0.02)
    first = s.get(joint_names("theta") + joint_names("omega"))
    s.slave.setFMUstate(state)
    s.time = t0
    for _ in range(5):
        s.step(0.02)
    np.testing.assert_array_equal(s.get(joint_names("theta") + joint_names("omega")), first)
    s.slave.setFMUstate(s.slave.deSerializeFMUstate(blob))
    s.time = t0
    for _ in range(5):
        s.step(0.02)
    np.testing.assert_array_equal(s.get(joint_names("theta") + joint_names("omega")), first)
    s.slave.freeFMUstate(state)
    s.close()


@pytest.mark.parametrize("steps", [(1, 0.2), (20, 0.01), (200, 0.001)])
def test_result_does_not_depend_on_communication_step(ship_pendulum_fmu, steps):
    n, dt = steps
    s = FmuSession(ship_pendulum_fmu, tolerance=1e-9, parameters=_start_parameters())
    s.set("ship.ay", 0.5)
    s.set("ship.pdot", 0.2)
    for _ in range(n):
        s.step(dt)
    theta = s.get(joint_names("theta"))
    ship = dict.fromkeys(SHIP_SIGNALS, 0.0) | {"ay": 0.5, "pdot": 0.2}
    ref, _, _ = _python_run(ship, np.zeros((4, 3)), 1, 0.2, rtol=1e-12)
    assert np.abs(theta - ref.ravel()).max() < 1e-7


def test_tolerance_from_setup_experiment_is_honoured(ship_pendulum_fmu):
    ship = dict.fromkeys(SHIP_SIGNALS, 0.0) | {"ay": 0.5, "pdot": 0.2}
    ref, _, _ = _python_run(ship, np.zeros((4, 3)), 1, 0.5, rtol=1e-12)
    errors = {}
    for tol in (1e-3, 1e-9):
        s = FmuSession(ship_pendulum_fmu, tolerance=tol, parameters=_start_parameters())
        s.set("ship.ay", 0.5)
        s.set("ship.pdot", 0.2)
        s.step(0.5)
        errors[tol] = np.abs(s.get(joint_names("theta")) - ref.ravel()).max()
        assert f"relative tolerance {tol:g}" in s.log_text()
        s.close()
    assert errors[1e-9] < 1e-8
    assert errors[1e-3] > 100 * errors[1e-9]


def test_libcosim_runs_the_fmu_and_agrees_with_python_face(ship_pendulum_fmu):
    pytest.importorskip("libcosimpy")
    inputs = {f"ship.{n}": SHIP[n] for n in SHIP_SIGNALS}
    inputs |= dict(zip(joint_names("tau"), TAU.ravel()))
    res = run_libcosim(ship_pendulum_fmu, _start_parameters(), inputs, 50, 0.01,
                       joint_names("theta") + ["deck.F_x", "deck.F_y", "deck.F_z"])
    assert res["ok"]
    theta, _, out = _python_run(SHIP, TAU, 50, 0.01)
    assert relative_error(res["values"][:12], theta.ravel()) < 1e-12
    assert relative_error(res["values"][12:], out.deck_F) < 1e-12


def test_fmu_carries_its_own_copy_of_the_package(ship_pendulum_fmu):
    with zipfile.ZipFile(ship_pendulum_fmu) as z:
        names = z.namelist()
    assert "resources/shippendulum/dynamics.py" in names
    assert not any("__pycache__" in n for n in names)


def test_variable_table_and_fmu_agree(ship_pendulum_fmu):
    svs = _md(ship_pendulum_fmu).find("ModelVariables").findall("ScalarVariable")
    assert [sv.get("name") for sv in svs] == [v.name for v in VARIABLES]


ISOLATED_SCRIPT = r"""
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, free)
fmu = sys.argv[1]
md = read_model_description(fmu)
log = []
cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(lambda e, i, s, c, m: log.append(m.decode()))
cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
unzip = str(extract(fmu))
s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="ShipPendulum",
              instanceName="away")
s.instantiate(loggingOn=True, callbacks=cb)
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
s.doStep(0.0, 0.01)
print(unzip)
print("\n".join(log))
assert "shippendulum" not in sys.modules or sys.modules["shippendulum"].__file__.startswith(unzip)
"""


def test_fmu_runs_on_its_own_copy_away_from_the_checkout(ship_pendulum_fmu, tmp_path):
    """In a fresh process, started elsewhere, the FMU imports the package from its resources."""
    proc = subprocess.run([sys.executable, "-c", ISOLATED_SCRIPT, str(ship_pendulum_fmu)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    unzip, *log = proc.stdout.splitlines()
    line = next(x for x in log if "model code from" in x)
    origin = line.split("model code from ", 1)[1].split(",")[0]
    assert origin.startswith(unzip) and origin.endswith("resources/shippendulum")


@pytest.mark.parametrize("choice, expected", [(None, "compiled core"), ("numpy", "numpy core")])
def test_fmu_says_which_core_it_uses(ship_pendulum_fmu, tmp_path, choice, expected):
    import os

    env = dict(os.environ)
    env.pop("SHIPPENDULUM_CORE", None)
    if choice:
        env["SHIPPENDULUM_CORE"] = choice
    proc = subprocess.run([sys.executable, "-c", ISOLATED_SCRIPT, str(ship_pendulum_fmu)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = next(x for x in proc.stdout.splitlines() if "model code from" in x)
    assert expected in line
    if expected == "compiled core":
        assert "resources/shippendulum/_ccore" in line  # the FMU's own copy of the library
