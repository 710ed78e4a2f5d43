"""The amplitude and phase rules of thesis 5.3 on the output m_j = Re z_j + o_j of Eq. 5.1, as
the thesis writes them: a medium press changes mu by sgn(rho m) Delta_A, and a tap adds
-angle(m z) to the phase, with z and m taken at the push.  ``robot.cpg_touch`` takes both on the
swing Re z about the offset instead (with an offset far from 0, sgn(m) is the offset's sign
whatever the swing is doing); the other rules (offset, frequency multiple, base frequency) are
the same and are left to it.  Qt-free.
"""

from __future__ import annotations

import numpy as np

from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import (
    THETA_A,
    THETA_O,
    CpgTouch,
    amplitude_rule,
    apply_cpg_touch,
    is_torso,
    phase_rule,
    touched_joint,
)


def apply_cpg_touch_on_output(motion: CpgMotion, robot, sim_or_model, touch: CpgTouch, posture,
                              state: CpgState) -> tuple[CpgMotion, str]:
    """``robot.cpg_touch.apply_cpg_touch`` with the medium-press and tap rules on m (module
    docstring)."""
    if is_torso(robot, touch.sensor) or touch.double or touch.phase_advance > THETA_O:
        return apply_cpg_touch(motion, robot, sim_or_model, touch, posture, state)
    found = touched_joint(robot, sim_or_model, touch.sensor, posture)
    if found is None:
        return apply_cpg_touch(motion, robot, sim_or_model, touch, posture, state)
    j, rho = found
    network = touch.push_state or state
    z = network.value(j)
    output = float(network.output(motion)[j])  # m_j of Eq. 5.1
    if touch.phase_advance > THETA_A:
        return amplitude_rule(motion, j, int(np.sign(rho * output)), ", on m")
    return phase_rule(motion, j, z, output, ", on m")
