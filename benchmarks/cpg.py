"""CPG motions (issue 14): the cost of the CPG policy per control step, and the simulation's
real-time factor while a CPG drives it.

1. Per control step (10 ms), 22 joints: ``CpgState.step`` (the running network the editor ticks)
   and ``CpgMotion.sample_many`` (the open-loop targets of a whole run, per tick), against a bare
   numpy evaluation of the closed-form steady state o + r cos(p theta + phi) for one tick (what a
   precomputed sine table would cost: the floor for any per-tick policy in numpy).
2. ``run_policy`` of the bundled crawl (``crawl.cpg.json``, prone, 10 s after 0.5 s of settling,
   targets sampled from the CPG) against a bare ``mj_step`` loop of the same model with sensors
   off driven by the same targets precomputed (pure physics).

The machine is shared, so the runs alternate for ``ROUNDS`` rounds, each figure is the best round,
and time is CPU time of this process.  Run: ``python benchmarks/cpg.py``."""

from __future__ import annotations

import copy
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from robot.cpg import CpgState, steady_radius  # noqa: E402
from robot.formats.cpg_file import load_cpg  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.run import CONTROL_PERIOD_S, run_policy, sample_postures  # noqa: E402
from sim.simulation import Simulation  # noqa: E402

ROUNDS = 5
TICKS = 2000
SIM_SECONDS = 10.0
SETTLE_S = 0.5


def best(fn, rounds: int = ROUNDS) -> float:
    times = []
    for _ in range(rounds):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def main() -> int:
    robot = load_robot("vision4g")
    motion = load_cpg(ROOT / "resources" / "motions" / "crawl.cpg.json", robot.joint_names)
    offset = np.array([o.offset for o in motion.oscillators])
    radius = steady_radius(np.array([o.amplitude for o in motion.oscillators]))
    phase = np.array([o.phase for o in motion.oscillators])
    multiple = np.array([o.multiple for o in motion.oscillators], dtype=float)

    def closed_form():
        theta = 0.0
        for _ in range(TICKS):
            theta += motion.base_frequency * CONTROL_PERIOD_S
            offset + radius * np.cos(multiple * theta + phase)

    def state_steps():
        state = CpgState(motion)
        for _ in range(TICKS):
            state.step(motion, CONTROL_PERIOD_S)

    def sampled():
        fresh = load_cpg(ROOT / "resources" / "motions" / "crawl.cpg.json", robot.joint_names)  # no cache
        fresh.sample_many(np.arange(TICKS) * CONTROL_PERIOD_S)

    bare_s, step_s, sample_s = [best(fn) for fn in (closed_form, state_steps, sampled)]
    per = 1e6 / TICKS
    print(f"CPG policy per 10 ms control step, 22 joints (best of {ROUNDS}, CPU time):")
    print(f"  closed-form numpy baseline   {bare_s * per:7.1f} us")
    print(f"  CpgState.step                {step_s * per:7.1f} us  ({step_s / bare_s:.1f}x the baseline)")
    print(f"  CpgMotion.sample_many        {sample_s * per:7.1f} us  ({sample_s / bare_s:.1f}x the baseline)")

    sim = Simulation(robot)
    steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    ticks = round(SIM_SECONDS / (steps * sim.timestep_s))
    targets = robot.clamp(sample_postures(motion, [k * steps * sim.timestep_s for k in range(ticks)]))
    sim.reset(motion.sample(0.0), motion.start)
    for _ in range(round(SETTLE_S / sim.timestep_s / steps)):
        sim.step(steps)
    model = copy.copy(sim.model)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    settled_qpos, settled_ctrl = sim.data.qpos.copy(), sim.data.ctrl.copy()

    def bare_physics():
        data = mujoco.MjData(model)
        data.qpos[:], data.ctrl[:] = settled_qpos, settled_ctrl
        mujoco.mj_forward(model, data)
        for target in targets:
            data.ctrl[sim.actuator] = target
            for _ in range(steps):
                mujoco.mj_step(model, data)

    results = []

    def with_cpg():
        cpg = load_cpg(ROOT / "resources" / "motions" / "crawl.cpg.json", robot.joint_names)  # samples afresh
        results.append(run_policy(sim, cpg, SIM_SECONDS, cpg.start, settle_s=SETTLE_S))

    physics_s = best(bare_physics, 3)
    cpg_s = best(with_cpg, 3)
    simulated = SIM_SECONDS + SETTLE_S
    print(f"simulation of the bundled crawl, {SIM_SECONDS:g} s (+{SETTLE_S:g} s settling), best of 3, CPU time:")
    print(f"  bare mj_step loop, sensors off  {SIM_SECONDS / physics_s:6.1f}x real time")
    bare_factor, cpg_factor = SIM_SECONDS / physics_s, simulated / cpg_s
    print(f"  run_policy with the CPG          {cpg_factor:6.1f}x real time  "
          f"({cpg_factor / bare_factor:.2f}x the bare loop)")
    print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (figures measured under that load)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
