"""``sprung.World``: the Pythonic layer over the extension's World (``sprung._sprung.World``)."""

from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import os

import numpy as np

from . import _inputs, _sprung
from ._body import Body, cloth_pins
from ._forces import Callback, Force
from ._trajectory import Trajectory

ArrayLike = Any


_DEFAULTS = {
    "cloths": {"origin": [0.0, 0.0, 0.0], "particle_mass": 0.01, "structural": {"stiffness": 1000.0, "damping": 1.0}},
    "ropes": {"segments": 10, "particle_mass": 0.01, "stiffness": 1000.0},
    "soft_bodies": {"particle_mass": 0.01},
    "hair": {"particle_mass": 0.001, "structural": {"stiffness": 100.0, "damping": 0.05}},
}
_FAMILIES = ("structural", "shear", "bending")


class World(_sprung.World):
    """A simulation: particles, springs, bodies, forces and an integrator.

    ``World(integrator="leapfrog", dt=1e-3, dtype="float64", damping=None,
    damping_model="exact", energy_tracking=True)``. ``dtype`` "float32" runs the engine in
    single precision (arrays are float32 too).

    The model (particles, springs, bodies) is collected first and built at the first step or
    state access (``step``, ``run``, ``x``, ``v``, ``energy``, ...). After that adding
    particles, springs or bodies raises ``sprung.ModelFrozenError``; forces, colliders,
    attachments and events can be added at any time.
    """

    # ---- snapshots and checkpoint files ----

    @classmethod
    def load(cls, path: Any) -> "World":
        """The World a checkpoint file written by ``save`` holds: its scene rebuilt, then its
        state restored, so that stepping goes on bit for bit. A checkpoint of a World built
        in Python (not from a scene) is refused: build the same World and call
        ``load_state(path)``."""
        w = cls.__new__(cls)
        w._load_checkpoint(os.fspath(path))
        return w

    # ---- building ----

    def add_particles(self, x: ArrayLike, v: ArrayLike = None, mass: ArrayLike = 1.0,
                      radius: ArrayLike = _sprung.DEFAULT_RADIUS, pinned: ArrayLike = False,
                      charge: ArrayLike = 0.0) -> np.ndarray:
        """Adds N particles at the rows of ``x`` (N, 3), metres; returns their indices.

        ``v`` (N, 3) m/s (default rest); ``mass`` kg (> 0), ``radius`` m, ``pinned`` (bool)
        and ``charge`` C: each a number or an (N,) array.
        """
        x = _inputs.vectors("add_particles x", x)
        n = x.shape[0]
        v = None if v is None else _inputs.vectors("add_particles v", v, n)
        mass = _inputs.per_item("add_particles mass", mass, n)
        radius = _inputs.per_item("add_particles radius", radius, n)
        pinned = _inputs.per_item("add_particles pinned", pinned, n, dtype=bool)
        charge = _inputs.per_item("add_particles charge", charge, n)
        first = self._add_particles(x, v, mass, radius, pinned, charge)
        return np.arange(first, first + n)

    def add_particle(self, x: ArrayLike, v: ArrayLike = None, mass: float = 1.0,
                     radius: float = _sprung.DEFAULT_RADIUS, pinned: bool = False,
                     charge: float = 0.0) -> int:
        """Adds one particle; returns its index (see ``add_particles``)."""
        v = None if v is None else [_inputs.vector("add_particle v", v)]
        return int(self.add_particles([_inputs.vector("add_particle x", x)], v, mass, radius, pinned, charge)[0])

    def add_springs(self, pairs: ArrayLike, stiffness: ArrayLike, rest_length: ArrayLike = None,
                    damping: ArrayLike = 0.0) -> np.ndarray:
        """Adds a spring between each row (a, b) of ``pairs`` (M, 2); returns their indices.

        ``stiffness`` N/m, ``damping`` N·s/m, ``rest_length`` m (None, or NaN entries: the
        current distance): each a number or an (M,) array.
        """
        pairs = _inputs.as_real_array("add_springs pairs", pairs, dtype=np.float64)
        if pairs.ndim == 1 and pairs.shape[0] == 2:
            pairs = pairs.reshape(1, 2)
        if pairs.ndim != 2 or pairs.shape[1] != 2:
            raise ValueError(f"add_springs pairs: expected an array of shape (M, 2), got shape {pairs.shape}")
        if not np.all(np.mod(pairs, 1) == 0):
            raise TypeError("add_springs pairs: expected integer particle indices")
        pairs = pairs.astype(np.int64)
        m = pairs.shape[0]
        rest = np.full(m, np.nan) if rest_length is None else _inputs.per_item("add_springs rest_length", rest_length, m)
        first = self._add_springs(pairs, _inputs.per_item("add_springs stiffness", stiffness, m), rest,
                                  _inputs.per_item("add_springs damping", damping, m))
        return np.arange(first, first + m)

    def add_spring(self, a: int, b: int, stiffness: float, rest_length: Optional[float] = None,
                   damping: float = 0.0) -> int:
        """Adds one spring; returns its index (see ``add_springs``)."""
        return int(self.add_springs([[a, b]], stiffness, rest_length, damping)[0])

    def _body(self, section: str, what: str, keys: Dict[str, Any]) -> Body:
        table = {**_DEFAULTS.get(section, {}), **{k: v for k, v in keys.items() if v is not None}}
        for fam in _FAMILIES:
            if fam in table:
                table[fam] = _inputs.family(f"{what} {fam}", table[fam])
        if "name" not in table:
            kind = {"ropes": "rope", "cloths": "cloth", "soft_bodies": "soft", "hair": "hair"}[section]
            taken = {b["name"] for b in self._bodies()}
            k = 0
            while f"{kind}{k}" in taken:
                k += 1
            table["name"] = f"{kind}{k}"
        return Body(**self._add_body(section, table, what))

    def add_rope(self, *, start: ArrayLike, end: ArrayLike, **keys: Any) -> Body:
        """Adds a rope of ``segments + 1`` particles from ``start`` to ``end``: the keys of a
        ``[[ropes]]`` table (segments=10, particle_mass=0.01, stiffness=1000.0, damping,
        bending, pin=["start"], radius, name, yield_strain, break_strain, ...)."""
        return self._body("ropes", "add_rope", {"start": start, "end": end, **keys})

    def add_cloth(self, *, width: int, height: int, spacing: float, pins: Any = None, **keys: Any) -> Body:
        """Adds a ``width × height`` cloth, particle (i, j) at origin + spacing·(i·u + j·v):
        the keys of a ``[[cloths]]`` table (origin=(0, 0, 0), plane="xz" or "xy" or u/v,
        particle_mass=0.01, structural=(1000.0, 1.0), shear, bending, radius, name).

        A family is a stiffness, (stiffness, damping) or a dict (with plasticity keys).
        ``pins``: local indices (j·width + i), (i, j) pairs, or named sets ("corners",
        "first_row", "corners_first_row").
        """
        if pins is not None:
            pins = cloth_pins(pins, width)
        if "plane" not in keys and "u" not in keys and "v" not in keys:
            keys["plane"] = "xz"
        return self._body("cloths", "add_cloth", {"width": width, "height": height, "spacing": spacing,
                                                   "pins": pins, **keys})

    def add_soft_body(self, type: str, **keys: Any) -> Body:  # noqa: A002 - the scene key
        """Adds a ``[[soft_bodies]]`` entry: ``type`` "lattice" or "mesh" (an OBJ ``path``)."""
        return self._body("soft_bodies", "add_soft_body", {"type": type, **keys})

    def add_lattice(self, *, origin: ArrayLike, size: Sequence[int], spacing: float, **keys: Any) -> Body:
        """Adds an nx × ny × nz lattice soft body (structural, shear, bending, jitter, pins
        as faces "x_min", ... or (i, j, k), velocity, particle_mass=0.01, radius, name)."""
        return self._body("soft_bodies", "add_lattice", {"type": "lattice", "origin": origin, "size": size,
                                                          "spacing": spacing, **keys})

    def add_mesh(self, vertices: ArrayLike = None, triangles: ArrayLike = None, tetrahedra: ArrayLike = None,
                 *, path: Optional[str] = None, structural: Any = (1000.0, 1.0), bending: Any = None,
                 particle_mass: float = 0.01, radius: float = _sprung.DEFAULT_RADIUS,
                 velocity: ArrayLike = (0.0, 0.0, 0.0), pressure: Optional[Dict[str, Any]] = None,
                 name: Optional[str] = None, **keys: Any) -> Body:
        """Adds a mesh soft body whose edges are springs: from ``vertices`` (V, 3) with
        ``triangles`` (T, 3) and/or ``tetrahedra`` (K, 4), or from an OBJ file ``path``
        (then also ``scale``, ``offset``). ``pressure={"nrt": J, "ambient": Pa or "rest"}``
        inflates a closed surface."""
        if path is not None:
            return self._body("soft_bodies", "add_mesh", {
                "type": "mesh", "path": str(path), "structural": structural, "bending": bending,
                "particle_mass": particle_mass, "radius": radius, "velocity": list(velocity),
                "pressure": pressure, "name": name, **keys})
        if keys:
            raise TypeError(f"add_mesh: unexpected keys {sorted(keys)} (scale and offset need path=)")
        if vertices is None:
            raise TypeError("add_mesh: give vertices (with triangles and/or tetrahedra) or path")
        v = _inputs.vectors("add_mesh vertices", vertices)

        def elements(a: Any, k: int, what: str) -> np.ndarray:
            if a is None:
                return np.zeros((0, k), dtype=np.int64)
            arr = _inputs.as_real_array(f"add_mesh {what}", a)
            if arr.ndim != 2 or arr.shape[1] != k or not np.all(np.mod(arr, 1) == 0):
                raise ValueError(f"add_mesh {what}: expected integer vertex indices of shape (M, {k}), got shape {arr.shape}")
            return arr.astype(np.int64)

        s = _inputs.family("add_mesh structural", structural)
        b = _inputs.family("add_mesh bending", bending)
        if name is None:
            taken = {x["name"] for x in self._bodies()}
            name = next(f"mesh{k}" for k in range(len(taken) + 1) if f"mesh{k}" not in taken)
        p = None if pressure is None else (float(pressure["nrt"]), pressure.get("ambient", 0.0))
        info = self._add_mesh(v, elements(triangles, 3, "triangles"), elements(tetrahedra, 4, "tetrahedra"),
                              name, float(particle_mass), float(radius), _inputs.vector("add_mesh velocity", velocity),
                              (float(s["stiffness"]), float(s.get("damping", 0.0))),
                              None if b is None else (float(b["stiffness"]), float(b.get("damping", 0.0))), p)
        return Body(**info)

    def add_hair(self, *, strands: int, segments: int, length: float, **keys: Any) -> Body:
        """Adds hair: ``strands`` strands of ``segments`` segments rooted on a ``scalp``
        {center, radius, cap} or a ``line`` {start, end, direction}; structural, bending,
        curl {radius, turns}, keyframes (a path the roots follow), particle_mass, radius."""
        return self._body("hair", "add_hair", {"strands": strands, "segments": segments, "length": length, **keys})

    def set_spring_limits(self, body: Union[str, Body], family: Optional[str] = None, **limits: float) -> None:
        """Gives a body's springs (of ``family``, or all) ``yield_strain``, ``creep_rate``,
        ``max_plastic_strain`` and ``break_strain`` (before the model is built)."""
        super().set_spring_limits(body.name if isinstance(body, Body) else body, family, **limits)

    @property
    def bodies(self) -> List[Body]:
        """The bodies, in the order they were added."""
        return [Body(**b) for b in self._bodies()]

    def body(self, name: str) -> Body:
        """The body called ``name``."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"no body called '{name}'; the bodies are: {', '.join(b.name for b in self.bodies) or '(none)'}")

    # ---- forces, contact, control ----

    def add_force(self, force: Union[Force, Callable[..., Any]]) -> None:
        """Adds a force: ``sprung.Gravity()``, ``sprung.Force(type="wind", ...)``,
        ``sprung.Control(...)``, or ``sprung.Callback(fn)`` (a bare function is a Callback)."""
        if isinstance(force, Force):
            force._add_to(self)
        elif callable(force):
            Callback(force)._add_to(self)
        else:
            raise TypeError(f"add_force: expected a sprung.Force or a function, got {type(force).__name__}")

    def add_collider(self, type: str, **keys: Any) -> None:  # noqa: A002
        """Adds a collider: the keys of a ``[[colliders]]`` table — type "plane" (point,
        normal), "sphere" (center, radius), "box" (center, half_extents, rotation) or
        "capsule" (a, b, radius); restitution, friction, keyframes, name."""
        self._add_collider({"type": type, **keys}, "add_collider")

    def set_collisions(self, enabled: bool = True, **keys: Any) -> None:
        """Turns particle–particle collisions on (thickness, restitution, friction, iterations)
        or off (``enabled=False``)."""
        if not enabled:
            self._set_collisions(None, "set_collisions")
        else:
            self._set_collisions({"particles": True, **keys}, "set_collisions")

    def _targets(self, what: str, particles: Any = None, body: Any = None, indices: Any = None) -> np.ndarray:
        n = self.n_particles
        if (particles is None) == (body is None):
            raise ValueError(f"{what}: give either particles= (global indices) or body= (a body or its name)")
        if particles is not None:
            if indices is not None:
                raise ValueError(f"{what}: indices are local to a body: give body= with them")
            return _inputs.index_array(f"{what} particles", particles, n)
        b = body if isinstance(body, Body) else self.body(body)
        if indices is None:
            return b.particles
        if isinstance(indices, (int, np.integer)) or (isinstance(indices, tuple) and b.kind in ("cloth", "lattice")
                                                      and all(isinstance(c, (int, np.integer)) for c in indices)):
            indices = [indices]
        return np.array([b.index(i) for i in indices], dtype=np.int64)

    def attach(self, particles: Any = None, *, body: Any = None, indices: Any = None, point: ArrayLike = None,
               to: Optional[int] = None, path: ArrayLike = None, release: Optional[float] = None) -> None:
        """Pins or attaches particles: at ``point`` (default: where each is), to particle
        ``to`` (at their present offset), or along ``path`` keyframes [[t, dx, dy, dz], ...]
        (offsets from where it is); let go at ``release`` seconds."""
        p = self._targets("attach", particles, body, indices)
        if sum(x is not None for x in (point, to, path)) > 1:
            raise ValueError("attach: give at most one of point, to, path")
        kind = "particle" if to is not None else "path" if path is not None else "point"
        self._attach(p.tolist(), kind, None if point is None else _inputs.vector("attach point", point),
                     None if to is None else _inputs.index("attach to", to, self.n_particles),
                     None if path is None else _inputs.keyframes("attach path", path),
                     None if release is None else _inputs.finite_scalar("attach release", release))

    def schedule_impulse(self, time: float, impulse: ArrayLike, particles: Any = None, *, body: Any = None,
                         indices: Any = None) -> None:
        """Gives each particle the impulse J (N·s) at the end of the first step reaching ``time``."""
        p = self._targets("schedule_impulse", particles, body, indices)
        self._schedule("impulse", _inputs.finite_scalar("schedule_impulse time", time), p.tolist(),
                       _inputs.vector("schedule_impulse impulse", impulse))

    def schedule_teleport(self, time: float, offset: ArrayLike, particles: Any = None, *, body: Any = None,
                          indices: Any = None) -> None:
        """Moves each particle by ``offset`` (m), keeping its velocity, at ``time``."""
        p = self._targets("schedule_teleport", particles, body, indices)
        self._schedule("teleport", _inputs.finite_scalar("schedule_teleport time", time), p.tolist(),
                       _inputs.vector("schedule_teleport offset", offset))

    def add_explosion(self, *, centre: ArrayLike, time: float, speed: float, strength: float, **keys: Any) -> None:
        """A shock wave from ``centre`` at ``time`` (front speed m/s, strength N·s·m²,
        shell_width, min_radius): each particle gets one radial impulse."""
        self._add_explosion({"type": "explosion", "centre": centre, "time": time, "speed": speed,
                             "strength": strength, **keys}, "add_explosion")

    # ---- state ----

    def step(self, steps: int = 1, *, stop: Optional[_sprung.StopToken] = None) -> None:
        """Advances ``steps`` fixed steps in Rust with the GIL released (other Python threads
        run meanwhile). Ctrl-C, or ``stop.stop()`` (a ``sprung.StopToken``) from another
        thread, stops it between two steps (KeyboardInterrupt); a blow-up raises
        ``InstabilityError`` naming the step and the particle.

        While it steps, other threads can read ``x`` (a copy of the positions between two
        steps: the reader waits for the step under way), ``t``, ``steps``, ``dt`` and the
        counts; anything else raises RuntimeError ("this World is being stepped") until it
        returns."""
        super().step(_inputs.count("step steps", steps), _stop_token(stop))

    def apply_impulse(self, i: int, impulse: ArrayLike) -> None:
        """Applies an impulse J (N·s) to particle ``i`` now: v += J/m (a pinned one stays)."""
        super().apply_impulse(_inputs.index("apply_impulse", i, self.n_particles), _inputs.vector("impulse", impulse))

    def teleport(self, i: int, offset: ArrayLike) -> None:
        """Moves particle ``i`` by ``offset`` metres now, keeping its velocity."""
        super().teleport(_inputs.index("teleport", i, self.n_particles), _inputs.vector("offset", offset))

    def queue_impulse(self, i: int, impulse: ArrayLike) -> None:
        """Queues an impulse J (N·s) on particle ``i`` for the end of the next step."""
        super().queue_impulse(_inputs.index("queue_impulse", i, self.n_particles), _inputs.vector("impulse", impulse))

    def queue_teleport(self, i: int, offset: ArrayLike) -> None:
        """Queues a teleport of particle ``i`` by ``offset`` metres for the end of the next step."""
        super().queue_teleport(_inputs.index("queue_teleport", i, self.n_particles), _inputs.vector("offset", offset))

    def set_x(self, x: ArrayLike) -> None:
        """Replaces all positions (N, 3), keeping whole-step velocities; views from ``x`` see it."""
        self._set_x(_inputs.vectors("set_x", x, self.n_particles, dtype=self.dtype))

    def set_v(self, v: ArrayLike) -> None:
        """Replaces all whole-step velocities (N, 3); pinned particles keep zero."""
        self._set_v(_inputs.vectors("set_v", v, self.n_particles, dtype=self.dtype))

    def run(self, duration: Optional[float] = None, steps: Optional[int] = None,
            record_every: Optional[int] = None, *, stop: Optional[_sprung.StopToken] = None) -> Trajectory:
        """Runs ``duration`` seconds (or ``steps`` steps; a scene's own length by default),
        recording frame 0, every ``record_every`` steps and the last; returns a Trajectory.

        The GIL is released while it runs (other threads may read ``x``, ``t`` and ``steps``,
        as during ``step``). Ctrl-C or ``stop.stop()`` stops it with KeyboardInterrupt, and on
        a blow-up it raises ``InstabilityError``: either exception's ``trajectory`` holds the
        frames recorded until then. A recording that the memory available cannot hold raises
        ``MemoryError`` (with the estimated bytes) before anything is allocated.
        """
        info = self.scene_info or {}
        if duration is not None and steps is not None:
            raise ValueError("run: give either duration or steps, not both")
        if duration is not None:
            d = _inputs.finite_scalar("run duration", duration)
            if d < 0:
                raise ValueError(f"run duration: must be >= 0 seconds, got {d}")
            n = d / self.dt
            steps = int(round(n)) if abs(n - round(n)) <= 1e-9 * max(n, 1.0) else int(np.ceil(n))
        elif steps is None:
            if "steps" not in info:
                raise ValueError("run: give duration= (seconds) or steps=")
            steps = info["steps"]
        steps = _inputs.count("run steps", steps)
        every = _inputs.count("run record_every", record_every if record_every is not None
                              else info.get("record_every", 1), 1)
        data, err = self._run(steps, every, _stop_token(stop))
        traj = Trajectory(data["t"], data["x"], data["v"], dict(data["energy"]))
        if err is not None:
            if isinstance(err, _sprung.InstabilityError):
                traj.status = "unstable"
            elif isinstance(err, KeyboardInterrupt):
                traj.status = "interrupted"
            else:
                traj.status = "error"
            traj.error = str(err)
            if isinstance(err, (_sprung.InstabilityError, KeyboardInterrupt)):
                err.trajectory = traj
            raise err
        return traj



def _stop_token(stop: Any) -> Optional[_sprung.StopToken]:
    if stop is not None and not isinstance(stop, _sprung.StopToken):
        raise TypeError(f"stop: expected a sprung.StopToken, got {type(stop).__name__}")
    return stop
