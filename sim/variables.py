"""The simulator's variables a client reads and sets while it runs (the thesis's ``ZSIM VG/VS MU``).
Qt-free; call under the backend's lock (``MujocoBackend.with_sim``).

    MU       sliding friction coefficient of every geom (MuJoCo uses the larger of a contact's two)
    SLOPE    floor slope in degrees (gravity tilted uphill towards +x, as sim.environment does)
    GRAVITY  gravity's magnitude (m/s^2)
    MASS     the robot's mass scale against the model as built
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from sim.simulation import Simulation

VARIABLES = ("MU", "SLOPE", "GRAVITY", "MASS")
_BUILT: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # simulation -> (mass, inertia, [scale])


def _check(name: str) -> str:
    name = name.upper()
    if name not in VARIABLES:
        raise ValueError(f"variable {name!r}: expected one of {', '.join(VARIABLES)}")
    return name


def _built_masses(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """The masses and inertias as the model was built (kept on first use)."""
    if sim not in _BUILT:
        _BUILT[sim] = (sim.model.body_mass.copy(), sim.model.body_inertia.copy(), [1.0])
    return _BUILT[sim]


def get_variable(sim: Simulation, name: str) -> float:
    name = _check(name)
    model = sim.model
    if name == "MU":
        return float(np.max(model.geom_friction[:, 0]))
    gravity = np.asarray(model.opt.gravity, float)
    if name == "GRAVITY":
        return float(np.linalg.norm(gravity))
    if name == "SLOPE":
        return math.degrees(math.atan2(-gravity[0], -gravity[2]))
    return float(_built_masses(sim)[2][0])


def set_variable(sim: Simulation, name: str, value: float) -> None:
    """ValueError naming the variable when the value is out of its range."""
    name = _check(name)
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, found {value!r}")
    model = sim.model
    if name == "MU":
        if not 0 <= value <= 10:
            raise ValueError(f"MU: expected a friction coefficient from 0 to 10, found {value:g}")
        model.geom_friction[:, 0] = value
    elif name in ("GRAVITY", "SLOPE"):
        magnitude, slope = get_variable(sim, "GRAVITY"), math.radians(get_variable(sim, "SLOPE"))
        if name == "GRAVITY":
            if not 0 <= value <= 100:
                raise ValueError(f"GRAVITY: expected 0 to 100 m/s^2, found {value:g}")
            magnitude = value
        else:
            if not -45 <= value <= 45:
                raise ValueError(f"SLOPE: expected -45 to 45 degrees, found {value:g}")
            slope = math.radians(value)
        model.opt.gravity[:] = (-magnitude * math.sin(slope), 0.0, -magnitude * math.cos(slope))
    else:
        if not 0.05 <= value <= 20:
            raise ValueError(f"MASS: expected a scale from 0.05 to 20, found {value:g}")
        mass, inertia, scale = _built_masses(sim)
        model.body_mass[1:] = mass[1:] * value
        model.body_inertia[1:] = inertia[1:] * value
        scale[0] = value
