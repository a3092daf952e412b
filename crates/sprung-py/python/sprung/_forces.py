"""Forces: ``sprung.Force(type=..., **keys)`` for every ``[[forces]]`` type of the scene
format, named classes for each (``Gravity``, ``Wind``, ...), ``Control`` (constant or
keyframed, on chosen particles) and ``Callback`` (a Python function; the slow path).

A generic force is the scene file's table: the keys, defaults and checks are the scene
format's (see the format reference in ``crates/sprung-scene/src/lib.rs``), parsed by the same
Rust code as ``sprung run``. Force types the engine gains later work through ``Force`` at once,
and get a class named after them (``air_drag`` -> ``AirDrag``) when the package is imported.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional

from . import _sprung

FORCE_TYPES = list(_sprung.FORCE_TYPES)


class Force:
    """A force of type ``type`` (one of ``sprung.FORCE_TYPES``) with its scene keys.

    ``sprung.Force(type="wind", velocity=(5, 0, 0))`` is the table
    ``[[forces]] type = "wind"  velocity = [5, 0, 0]``. Keys given as None take the scene
    default. Errors (unknown key, wrong value) are raised by ``World.add_force``.
    """

    type: str = ""

    def __init__(self, type: Optional[str] = None, **keys: Any):  # noqa: A002
        ty = type if type is not None else self.__class__.type
        if not isinstance(ty, str) or not ty:
            raise TypeError("Force: give type= one of " + ", ".join(FORCE_TYPES))
        if ty not in FORCE_TYPES:
            raise ValueError(f"Force: unknown force type '{ty}'; expected one of: {', '.join(FORCE_TYPES)}")
        self.type = ty
        self.keys: Dict[str, Any] = {k: v for k, v in keys.items() if v is not None}

    def table(self) -> Dict[str, Any]:
        """The ``[[forces]]`` table of this force."""
        return {"type": self.type, **self.keys}

    def _add_to(self, world: Any) -> None:
        if self.type == "control":  # built from particle indices, not from a scene table
            Control(**self.keys)._add_to(world)
            return
        what = f"Force(type={self.type!r})" if self.__class__ is Force else self.__class__.__name__
        world._add_force_table(self.table(), what)

    def __repr__(self) -> str:
        keys = ", ".join(f"{k}={v!r}" for k, v in self.keys.items())
        return f"sprung.{self.__class__.__name__}({keys})" if self.__class__ is not Force else (
            f"sprung.Force(type={self.type!r}{', ' if keys else ''}{keys})"
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Force) and self.table() == other.table()

    __hash__ = None  # type: ignore[assignment]


class Gravity(Force):
    """Uniform gravity: f = m·g, ``g`` in m/s² (default (0, -9.81, 0))."""

    type = "gravity"

    def __init__(self, g: Any = None):
        super().__init__(g=None if g is None else list(g))


class Drag(Force):
    """Drag f = −linear·v − quadratic·|v|·v (N·s/m and N·s²/m²; one must be > 0)."""

    type = "drag"

    def __init__(self, linear: Optional[float] = None, quadratic: Optional[float] = None):
        super().__init__(linear=linear, quadratic=quadratic)


class NBody(Force):
    """Pairwise gravity: ``G``, ``softening`` (m), ``method`` "direct" or "barnes_hut", ``theta``."""

    type = "nbody"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class Wind(Force):
    """Wind on cloth triangles and lone particles: ``velocity``, ``keyframes``, ``gusts``,
    ``density``, ``drag_coefficient``, ``particle_area``."""

    type = "wind"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class Buoyancy(Force):
    """Buoyancy below a fluid surface: ``surface`` (m), ``density`` (kg/m³), ``g``, ``drag``."""

    type = "buoyancy"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class Electric(Force):
    """f = q·E on charges (``E``, V/m) and Coulomb's law between them (``coulomb`` table)."""

    type = "electric"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class Magnetic(Force):
    """f = q·v × B: uniform ``B`` (tesla) and point ``dipoles`` [{position, moment}]."""

    type = "magnetic"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class AirDrag(Force):
    """Quadratic air drag −½·ρ·C_d·A·|v|·v: ``density``, ``drag_coefficient``, ``area``."""

    type = "air_drag"

    def __init__(self, **keys: Any):
        super().__init__(**keys)


class Control(Force):
    """A control force on chosen particles: ``force`` (N, constant) or ``keyframes``
    ``[[t, fx, fy, fz], ...]`` (linear in between, held outside). Target: ``particles``
    (global indices), or ``body`` (a name or ``Body``) with optional local ``indices``
    (an index, or (i, j) on a cloth, (i, j, k) on a lattice). Each particle gets the whole force.
    """

    type = "control"

    def __init__(self, particles: Any = None, *, body: Any = None, indices: Any = None,
                 force: Any = None, keyframes: Any = None):
        self.type = "control"
        self.keys = {k: v for k, v in dict(particles=particles, body=body, indices=indices,
                                           force=force, keyframes=keyframes).items() if v is not None}

    def _add_to(self, world: Any) -> None:
        from . import _inputs

        k = self.keys
        targets = world._targets("Control", k.get("particles"), k.get("body"), k.get("indices"))
        if ("force" in k) == ("keyframes" in k):
            raise ValueError("Control: give exactly one of force=[fx, fy, fz] (newtons) or keyframes=[[t, fx, fy, fz], ...]")
        force = _inputs.vector("Control force", k["force"]) if "force" in k else None
        keys = _inputs.keyframes("Control keyframes", k["keyframes"]) if "keyframes" in k else None
        world._add_control(targets.tolist(), force, keys)


class Callback(Force):
    """A force computed in Python: ``fn(t, x, v)`` returns the forces (N, 3) in newtons on
    every particle (``x``, ``v``: positions and velocities, (N, 3) arrays of the world's dtype).

    The slow path: each call takes the GIL. It is called at each force evaluation the
    integrator makes (once per step for most, four times for rk4) and, with energy tracking
    on, at the end of each step for the power it puts in (counted as ``injected``); a result is
    reused for the same (t, x, v). It must not call methods of the world it drives. An
    exception it raises stops ``step``/``run`` and is raised there.
    """

    type = "callback"

    def __init__(self, fn: Callable[..., Any]):
        if not callable(fn):
            raise TypeError(f"Callback: expected a function of (t, x, v), got {type(fn).__name__}")
        self.type = "callback"
        self.fn = fn
        self.keys = {}

    def table(self) -> Dict[str, Any]:
        raise TypeError("a Callback force has no scene table")

    def _add_to(self, world: Any) -> None:
        world._add_callback(self.fn)

    def __repr__(self) -> str:
        return f"sprung.Callback({getattr(self.fn, '__name__', self.fn)!r})"


def _camel(name: str) -> str:
    return "".join(p[:1].upper() + p[1:] for p in name.split("_"))


_CLASSES: Dict[str, type] = {
    c.type: c for c in (Gravity, Drag, NBody, Wind, Buoyancy, Electric, Magnetic, AirDrag, Control)
}

# Force types the engine has that have no class above get one (forward compatibility).
for _t in FORCE_TYPES:
    if _t not in _CLASSES:
        _CLASSES[_t] = type(_camel(_t), (Force,), {"type": _t, "__doc__": f"The '{_t}' force (see Force)."})


def force_class(type: str) -> type:  # noqa: A002
    """The class of the force type ``type`` (e.g. ``force_class("wind") is sprung.Wind``)."""
    try:
        return _CLASSES[type]
    except KeyError:
        raise ValueError(f"unknown force type '{type}'; expected one of: {', '.join(FORCE_TYPES)}") from None
