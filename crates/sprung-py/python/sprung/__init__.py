"""sprung: a particle and mass-spring physics engine (Rust), from Python.

    import numpy as np, sprung
    w = sprung.World(integrator="leapfrog", dt=1e-3)
    ids = w.add_particles(x=np.zeros((2, 3)), mass=[1.0, 1.0])
    w.add_springs([[0, 1]], stiffness=100.0)
    w.add_force(sprung.Gravity())
    w.step(steps=1000)          # the GIL is released; Ctrl-C stops it
    w.x                         # (N, 3) read-only view of the engine's positions
    traj = w.run(duration=2.0, record_every=10)

The rest state of a pinned structure, and the integrator lab, as the command prints them:

    rows = sprung.solve("scenes/hanging_rope.toml", method="both", tol=1e-6)
    rows[0]["positions"], rows[0]["residual"], print(rows.table)   # a list of dicts
    sprung.lab("scenes/oscillator.toml", integrators=["leapfrog", "rk4"])

See ``help(sprung.World)``, ``sprung.load_scene``, ``sprung.Batch``, ``sprung.sweep``,
``sprung.solve`` and ``sprung.lab``.
"""

from . import _sprung
from ._batch import Batch
from ._forces import (
    FORCE_TYPES,
    AirDrag,
    Buoyancy,
    Callback,
    Control,
    Drag,
    Electric,
    Force,
    Gravity,
    Magnetic,
    NBody,
    Wind,
    force_class,
)
from ._scene import Scene, load_scene
from ._sprung import (
    ATTACHMENT_TYPES,
    COLLIDER_TYPES,
    DAMPING_MODELS,
    DEFAULT_RADIUS,
    DTYPES,
    EVENT_TYPES,
    INTEGRATORS,
    LATTICE_FACES,
    NBODY_METHODS,
    PIN_SETS,
    SCENE_FORCE_TYPES,
    SOFT_BODY_TYPES,
    InstabilityError,
    ModelFrozenError,
    StopToken,
    integrator_info,
)
from ._statics import SOLVE_METHODS, LabRows, SolveRows, lab, solve
from ._sweep import METRICS, SweepRows, sweep
from ._trajectory import Trajectory
from ._body import Body
from ._world import World

__version__ = _sprung.__version__

__all__ = [
    "ATTACHMENT_TYPES", "COLLIDER_TYPES", "DAMPING_MODELS", "DEFAULT_RADIUS", "DTYPES", "EVENT_TYPES",
    "FORCE_TYPES", "INTEGRATORS", "LATTICE_FACES", "METRICS", "NBODY_METHODS", "PIN_SETS",
    "SCENE_FORCE_TYPES", "SOFT_BODY_TYPES", "SOLVE_METHODS",
    "AirDrag", "Batch", "Body", "Buoyancy", "Callback", "Control", "Drag", "Electric", "Force", "Gravity",
    "InstabilityError", "LabRows", "Magnetic", "ModelFrozenError", "NBody", "Scene", "SolveRows", "StopToken", "SweepRows",
    "Trajectory", "Wind", "World",
    "force_class", "integrator_info", "lab", "load_scene", "solve", "sweep",
]


def __getattr__(name: str):
    """Classes of force types added to the engine after this file (``sprung.Foo``)."""
    from . import _forces

    for cls in _forces._CLASSES.values():
        if cls.__name__ == name:
            return cls
    raise AttributeError(f"module 'sprung' has no attribute '{name}'")
