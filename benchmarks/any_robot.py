"""Cost of making any MJCF a touchable robot: loading (cuboid fit, servo gains searched over
sampled postures, a second compile), simulation with the fitted skin and the divergence check,
and the self-collision check of fitted cuboids, on the 1.5 m capsule humanoid the tests generate.

Each figure is printed with a baseline measured in the same process:
- load: against MuJoCo compiling the same file alone (``MjModel.from_xml_path``);
- a simulated second standing: against the same model with the skins' ground contact switched
  off (what the skin adds to the physics), and against the same run without the divergence
  check after each control period;
- one self-collision check of the humanoid's fitted cuboids: against one of the bundled
  vision4g's box parts.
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
from robot.collision import SelfCollision  # noqa: E402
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

        def second(with_skin: bool = True, checked: bool = True) -> None:
            sim = Simulation(robot)
            if not with_skin:
                sim.model.geom_contype[skins] = 0
            if not checked:
                sim._check_health = lambda end_s: None  # the baseline: no divergence check
            sim.reset()
            steps = round(0.01 / sim.timestep_s)
            for _ in range(100):  # control periods of 10 ms, as the backend and run_policy step
                sim.step(steps)

        with_skin = median_ms(lambda: second(), repeat=5)
        without = median_ms(lambda: second(with_skin=False), repeat=5)
        unchecked = median_ms(lambda: second(checked=False), repeat=5)
        print(f"1 s of standing simulation: {with_skin:.1f} ms with the skin's ground contact, "
              f"{without:.1f} ms without; ratio {with_skin / without:.2f}x")
        print(f"  the divergence check after each 10 ms: {with_skin:.1f} ms with, {unchecked:.1f} ms without; "
              f"ratio {with_skin / unchecked:.2f}x")

        posture = robot.default_posture + 0.3
        fitted = SelfCollision(robot)
        boxes_robot = load_robot("vision4g")
        boxes = SelfCollision(boxes_robot)
        fitted_ms = median_ms(lambda: fitted.colliding(posture), repeat=300)
        boxes_ms = median_ms(lambda: boxes.colliding(boxes_robot.default_posture + 0.1), repeat=300)
        print(f"one self-collision check: {1000 * fitted_ms:.1f} us for the humanoid's {len(robot.parts)} fitted "
              f"cuboids, {1000 * boxes_ms:.1f} us for vision4g's {len(boxes_robot.parts)} boxes; "
              f"ratio {fitted_ms / boxes_ms:.2f}x")


if __name__ == "__main__":
    main()
