"""PDController FMU: per joint and axis PD with set points, neural delay and saturation.

A thin wrapper over :class:`shippendulum.control.JointFeedback`; the interface is
:data:`shippendulum.variables.PD_VARIABLES`.  Inputs are ShipPendulum's joint
angles and rates, outputs its joint moments (connect by name).  Default gains
are :func:`shippendulum.control.default_pd_gains` for the default body.
"""

from __future__ import annotations

from shippendulum.control import JointFeedback, default_pd_gains
from shippendulum.fmus_common import JointControllerSlave
from shippendulum.variables import PD_VARIABLES


class PDController(JointControllerSlave):
    """Independent joint PD: tau = sat(-kp (theta(t-d) - theta_ref) - kd omega(t-d))."""

    description = ("Joint PD controller for ShipPendulum: per joint and axis gains, set "
                   "points, a neural time delay and torque saturation.")
    variable_table = PD_VARIABLES

    def __init__(self, **kwargs) -> None:
        kp, kd = default_pd_gains()
        super().__init__(extra={"kp": kp, "kd": kd}, **kwargs)

    def feedback(self) -> JointFeedback:
        v = self.values
        return JointFeedback(JointFeedback.pd_matrix(v["kp"], v["kd"]), self.reference(),
                             v["tau_max"], float(v["delay"]))
