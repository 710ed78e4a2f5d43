"""The amplitude and phase rules of thesis 5.3 on the output m_j = Re z_j + o_j of Eq. 5.1, as
the thesis writes them: a medium press changes mu by sgn(rho m) Delta_A, and a tap adds
-angle(m z) to the phase, with z and m taken at the push.  ``robot.cpg_touch`` takes both on the
swing Re z about the offset instead (with an offset far from 0, sgn(m) is the offset's sign
whatever the swing is doing); the other rules (offset, frequency multiple, base frequency) are
the same and are left to it.  Qt-free.
"""

from __future__ import annotations

import math

import numpy as np

from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import DELTA_A, THETA_A, THETA_O, CpgTouch, apply_cpg_touch, is_torso, touched_joint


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
    name, oscillator = motion.joint_names[j], motion.oscillators[j]
    z = (touch.push_state or state).value(j)
    output = z.real + oscillator.offset  # m_j of Eq. 5.1
    if touch.phase_advance > THETA_A:
        sign = int(np.sign(rho * output))
        amplitude = max(0.0, oscillator.amplitude + sign * DELTA_A)
        if sign == 0 or amplitude == oscillator.amplitude:
            return motion, f"{name} amplitude stays {oscillator.amplitude:.2f}"
        return (motion.with_oscillator(j, amplitude=amplitude),
                f"{name} amplitude {'+' if sign > 0 else '-'}{DELTA_A:.2f} (mu {amplitude:.2f}, on m)")
    shift = -float(np.angle(output * z)) if output != 0 else -float(np.angle(z))
    phase = float((oscillator.phase + shift) % (2 * math.pi))
    return motion.with_oscillator(j, phase=phase), f"{name} phase {math.degrees(shift):+.0f}° ({phase:.2f} rad, on m)"
