"""The rest state and the integrator lab from Python: ``sprung.solve`` and ``sprung.lab``
return the tables ``sprung solve`` and ``sprung lab`` print, as lists of dicts."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

from ._scene import Scene, load_scene
from ._world import World

WorldOrScene = Union[World, Scene, str, "os.PathLike[str]"]

#: The methods ``sprung.solve`` takes.
SOLVE_METHODS = ("damped", "newton", "both")


class SolveRows(list):
    """The rows of ``sprung.solve`` (one dict per method run), with ``table`` (the text
    ``sprung solve`` prints), ``refused`` ([(method, reason)] for a method that refused the
    scene while another ran), ``max_difference`` (the largest distance between two methods'
    rest states, m, or None) and ``world`` (the World, left at the last rest state)."""

    table: str
    refused: List[Tuple[str, str]]
    max_difference: Optional[float]
    world: World

    def __str__(self) -> str:
        return self.table


class LabRows(list):
    """The rows of ``sprung.lab`` (one dict per integrator), with ``table`` (the text
    ``sprung lab`` prints)."""

    table: str

    def __str__(self) -> str:
        return self.table


def _world(world_or_scene: Any, what: str) -> World:
    if isinstance(world_or_scene, World):
        return world_or_scene
    if isinstance(world_or_scene, Scene):
        return world_or_scene.build(dtype="float64")
    if isinstance(world_or_scene, (str, os.PathLike)):
        return load_scene(world_or_scene, dtype="float64")
    raise TypeError(
        f"{what}: expected a World, a sprung.Scene or a scene file path, got {type(world_or_scene).__name__}"
    )


def solve(world_or_scene: WorldOrScene, method: str = "both", tol: float = 1e-6,
          max_iterations: Optional[int] = None, check: bool = True) -> SolveRows:
    """The rest state of a pinned structure (physics.md §8): the positions where the net
    force on every free particle is at most ``tol`` newtons.

    ``method``: ``"damped"`` (explicit steps with critical damping; handles colliders),
    ``"newton"`` (Newton's method on the potential energy with a line search; fixed
    colliders as frictionless one-sided constraints, moving ones refused) or ``"both"`` (Newton first, each from the same start). A World is solved in
    its own precision and left at the rest state with zero velocities (its time, integrator,
    dt and damping unchanged); a Scene or a path is built in float64. ``max_iterations`` caps
    Newton's iterations or the damped steps (default 200 and 1,000,000).

    Returns a ``SolveRows``: per method a dict with ``method``, ``converged``, ``iterations``
    (Newton iterations or damped steps), ``linear_iterations`` (conjugate-gradient ones),
    ``residual`` (N), ``residual_particle``, ``frictionless_residual`` (N, every collider
    taken as frictionless), ``potential_energy`` (J), ``dt`` (the damped
    step, s, or None), ``wall_seconds`` and ``positions`` ((N, 3) float64). Raises
    ValueError for a scene with no rest state (nothing pinned, no collider, under gravity)
    or one the only method asked for refuses, and RuntimeError naming the residual reached
    when a method does not converge within the cap (unless ``check=False``).
    """
    w = _world(world_or_scene, "solve")
    if method not in SOLVE_METHODS:
        raise ValueError(f"method: unknown method '{method}'; expected one of: {', '.join(SOLVE_METHODS)}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)):
        raise TypeError(f"tol: expected a number of newtons, got {type(tol).__name__}")
    if max_iterations is not None and (isinstance(max_iterations, bool) or not isinstance(max_iterations, int)):
        raise TypeError(f"max_iterations: expected an int, got {type(max_iterations).__name__}")
    if max_iterations is not None and max_iterations < 1:
        raise ValueError(f"max_iterations: must be at least 1, got {max_iterations}")
    rows, refused, max_difference, table, failure = w._solve(method, float(tol), max_iterations)
    out = SolveRows(rows)
    out.table = table
    out.refused = list(refused)
    out.max_difference = max_difference
    out.world = w
    if check and failure is not None:
        raise RuntimeError(failure)
    return out


def lab(world_or_scene: WorldOrScene, integrators: Optional[Sequence[str]] = None,
        duration: Optional[float] = None) -> LabRows:
    """The integrator lab (``sprung lab``) on a scene: per integrator a dict with
    ``integrator``, ``expected_order``, ``observed_order``, ``errors`` ([(dt, error)]),
    ``energy_drift_per_second``, ``reversibility_error``, ``reversal_steps``, ``stable_dt``,
    ``predicted_dt`` and ``note`` (None where a measurement is missing). ``integrators``:
    names (default every one but xpbd); ``duration``: the end time of the convergence runs
    (default the scene's). A World must come from a scene (``sprung.load_scene`` or
    ``Scene.build``): the lab builds fresh worlds from it."""
    w = _world(world_or_scene, "lab")
    if isinstance(integrators, str):
        integrators = [integrators]
    names = None if integrators is None else [str(n) for n in integrators]
    rows, table = w._lab(names, duration)
    out = LabRows(rows)
    out.table = table
    return out
