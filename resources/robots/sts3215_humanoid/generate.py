"""Write robot.xml and robot.toml of the FEETECH STS3215 small humanoid preset: 20 STS3215 (7.4 V)
on one TTL bus at 1 Mbaud (the servos' factory rate), 4096 ticks a turn with 2048 in the middle,
in the OP3's joint layout (``../bus_humanoid.py``).  UNTESTED ON HARDWARE.

The STS3215's figures are the 7.4 V version's: 19.5 kg*cm (1.9 N*m) stall torque, 0.192 s per
60 degrees (5.45 rad/s) with no load.  Its 360 degrees of travel leave the OP3's ranges as they
are.  Before a real robot moves, run ``main.py setup-servos feetech:/dev/ttyUSB0 --robot
resources/robots/sts3215_humanoid`` (ids, zeros, directions).

    python resources/robots/sts3215_humanoid/generate.py
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from bus_humanoid import BusPreset, write  # noqa: E402

PRESET = BusPreset(
    name="sts3215_humanoid",
    title="Small humanoid with 20 FEETECH STS3215 (OP3 layout, cuboid links; UNTESTED ON HARDWARE)",
    protocol="feetech", baud=1_000_000, ticks_per_turn=4096, ticks_comment="STS3215: 4096 over 360 degrees",
    travel_deg=180, stall_torque_nm=1.9, no_load_speed_rad_s=5.45)

if __name__ == "__main__":
    write(PRESET, HERE)
