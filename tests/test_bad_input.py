"""Bad input gets a clear error naming the problem, and never crashes the host."""

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from helpers import FmuSession, run_libcosim
from shippendulum import BodyParameters, ParameterError

BAD_PARAMETERS = [
    ({"shank.mass": -1.0}, "shank.mass"),
    ({"thigh.mass": 0.0}, "thigh.mass"),
    ({"trunk.Ixx": -0.5}, "not positive definite"),
    ({"head.Izz": 1.0}, "triangle inequality"),
    ({"thigh.com_z": float("nan")}, "thigh.com_z"),
    ({"head.Ixy": float("inf")}, "head.Ixy"),
    ({"g": float("nan")}, "'g'"),
    ({"knee.theta_y0": float("nan")}, "knee.theta_y0"),
]


@pytest.mark.parametrize("params, named", BAD_PARAMETERS)
def test_bad_parameter_is_refused_with_its_name(ship_pendulum_fmu, params, named):
    s = FmuSession(ship_pendulum_fmu, parameters=params)  # initialization itself survives
    assert named in s.log_text()
    with pytest.raises(FMICallException) as exc:
        s.step(0.01)
    assert exc.value.status == 2  # fmi2Discard
    assert named in s.messages[-1][1]
    assert np.isnan(s.get(["deck.F_z"])[0])  # outputs undefined, not garbage
    s.close()


def test_bad_parameter_in_libcosim_does_not_abort_the_host(ship_pendulum_fmu):
    pytest.importorskip("libcosimpy")
    res = run_libcosim(ship_pendulum_fmu, {"shank.mass": -1.0}, {}, 3, 0.01, ["deck.F_z"])
    assert res["ok"] is False


@pytest.mark.parametrize("name", ["ship.phi", "ship.az", "neck.tau_z"])
def test_non_finite_input_refuses_the_step_and_names_it(ship_pendulum_fmu, name):
    s = FmuSession(ship_pendulum_fmu)
    s.step(0.01)
    before = s.get(["ankle.theta_x", "ankle.omega_y"])
    s.set(name, float("nan"))
    with pytest.raises(FMICallException) as exc:
        s.step(0.01)
    assert exc.value.status == 2
    assert name in s.messages[-1][1]
    np.testing.assert_array_equal(s.get(["ankle.theta_x", "ankle.omega_y"]), before)  # nothing lost
    s.close()


def test_bryant_singularity_is_said_clearly(ship_pendulum_fmu):
    s = FmuSession(ship_pendulum_fmu, parameters={"knee.theta_y0": np.radians(89.99)})
    with pytest.raises(FMICallException):
        s.step(0.01)
    assert "knee.theta_y" in s.messages[-1][1] and "singular" in s.messages[-1][1]
    s.close()


def test_a_fall_ends_in_a_clear_refusal_not_garbage(ship_pendulum_fmu):
    """No control: the body falls; the FMU stops at the singularity and says so."""
    s = FmuSession(ship_pendulum_fmu, parameters={"ankle.theta_y0": 0.05})
    with pytest.raises(FMICallException):
        for _ in range(1000):
            s.step(0.01)
    assert "singular" in s.messages[-1][1]
    assert s.time < 10.0
    assert np.all(np.isfinite(s.get(["ankle.theta_y", "knee.theta_y"])))
    s.close()


def test_python_face_validation_names_the_parameter():
    base = BodyParameters.default()
    inertia = base.inertia.copy()
    inertia[1, 0, 1] = 0.3  # asymmetric
    with pytest.raises(ParameterError, match="thigh"):
        BodyParameters.from_arrays(base.mass, base.com, base.distal, inertia)
    with pytest.raises(ParameterError, match="shape"):
        BodyParameters.from_arrays(base.mass[:3], base.com, base.distal, base.inertia)
    with pytest.raises(ValueError, match="height"):
        BodyParameters.default(height=-1.0)
