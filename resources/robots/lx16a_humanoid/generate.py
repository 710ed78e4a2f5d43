"""Write robot.xml and robot.toml of the Hiwonder LX-16A / HTD-45H small humanoid preset: 20
Hiwonder bus servos on one half-duplex bus at 115200 baud (the only rate they speak), positions
0-1000 over 240 degrees with 500 in the middle (1500 ticks a turn), in the OP3's joint layout
(``../bus_humanoid.py``).  UNTESTED ON HARDWARE.

The LX-16A and the stronger HTD-45H (for hips, knees and ankles) share the protocol, the units and
the 240 degrees, so one robot.toml serves either in any joint.  The simulated actuators are the
LX-16A's (17 kg*cm, 1.67 N*m stall torque at 7.4 V; 0.16 s per 60 degrees, 6.5 rad/s), the
weaker of the two: an HTD-45H leg is stronger than simulated.  Every range is cut to the servos'
120 degrees either side of the middle.  Before a real robot moves, run ``main.py setup-servos
hiwonder:/dev/ttyUSB0 --robot resources/robots/lx16a_humanoid`` (ids, zeros, directions).

    python resources/robots/lx16a_humanoid/generate.py
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from bus_humanoid import BusPreset, write  # noqa: E402

PRESET = BusPreset(
    name="lx16a_humanoid",
    title="Small humanoid with 20 Hiwonder LX-16A / HTD-45H (OP3 layout, cuboid links; UNTESTED ON HARDWARE)",
    protocol="hiwonder", baud=115_200, ticks_per_turn=1500, ticks_comment="LX-16A, HTD-45H: 1000 over 240 degrees",
    travel_deg=120, stall_torque_nm=1.67, no_load_speed_rad_s=6.5)

if __name__ == "__main__":
    write(PRESET, HERE)
