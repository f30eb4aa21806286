"""StateFeedback FMU: tau = sat(-K (x(t-d) - x_ref)), the gain matrix as parameters (e.g. LQR).

A thin wrapper over :class:`shippendulum.control.JointFeedback`; the interface is
:data:`shippendulum.variables.STATE_FEEDBACK_VARIABLES` (``K_r_c``: row r of the
12 moments, column c of the 24 states in ``STATE_ORDER``).  Design K with
:func:`shippendulum.control.lqr_gains`.
"""

from __future__ import annotations

import numpy as np

from shippendulum.control import JointFeedback
from shippendulum.fmus_common import JointControllerSlave
from shippendulum.variables import STATE_FEEDBACK_VARIABLES


class StateFeedback(JointControllerSlave):
    """Full state feedback over the joint angles and rates."""

    description = ("State-feedback controller for ShipPendulum: tau = -K (x - x_ref) over "
                   "the 24 joint angles and rates, K as parameters (e.g. an LQR design).")
    variable_table = STATE_FEEDBACK_VARIABLES

    def __init__(self, **kwargs) -> None:
        super().__init__(extra={"K": np.zeros((12, 24))}, **kwargs)

    def feedback(self) -> JointFeedback:
        v = self.values
        return JointFeedback(v["K"], self.reference(), v["tau_max"], float(v["delay"]))
