"""Cost of making any MJCF a touchable robot: loading (cuboid fit, servo gains, a second compile)
and simulation with the fitted skin, on the 1.5 m capsule humanoid the tests generate.

Each figure is printed with a baseline measured in the same process:
- load: against MuJoCo compiling the same file alone (``MjModel.from_xml_path``);
- a simulated second standing: against the same model with the skins' ground contact switched
  off (what the skin adds to the physics).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import mujoco  # noqa: E402
from generated_robots import capsule_humanoid_xml, write  # noqa: E402

from benchmarks.timing import median_ms  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.simulation import Simulation  # noqa: E402


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = write(Path(folder), "humanoid.xml", capsule_humanoid_xml())
        load = median_ms(lambda: load_robot(path), repeat=7)
        compile_only = median_ms(lambda: mujoco.MjModel.from_xml_path(str(path)), repeat=7)
        print(f"load the capsule humanoid: {load:.1f} ms; MuJoCo compile alone {compile_only:.1f} ms; "
              f"ratio {load / compile_only:.1f}x")

        robot = load_robot(path)
        skins = [p.geom_id for p in robot.parts if p.fitted]

        def second(with_skin: bool) -> None:
            sim = Simulation(robot)
            if not with_skin:
                sim.model.geom_contype[skins] = 0
            sim.reset()
            sim.step(int(1.0 / sim.timestep_s))

        with_skin = median_ms(lambda: second(True), repeat=5)
        without = median_ms(lambda: second(False), repeat=5)
        print(f"1 s of standing simulation: {with_skin:.1f} ms with the skin's ground contact, "
              f"{without:.1f} ms without; ratio {with_skin / without:.2f}x")


if __name__ == "__main__":
    main()
