"""Scene files from Python: ``load_scene`` (exactly what ``sprung run`` builds) and ``Scene``,
a scene as a TOML document that can be changed (for sweeps) before it is built."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Tuple, Union

try:
    import tomllib  # Python >= 3.11
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

from ._world import World

PathLike = Union[str, "os.PathLike[str]"]

#: Shortcut keys of ``Scene.with_values`` that mean ``simulation.<key>``.
SIMULATION_KEYS = ("integrator", "dt", "duration", "steps", "record_every", "precision")


def load_scene(path: PathLike, dtype: Optional[str] = None) -> World:
    """The World of the scene file at ``path``, built by the same code as ``sprung run``, in
    the scene's precision unless ``dtype`` is given. ``World.run()`` then runs the scene's
    duration with its ``record_every``. Errors name the file, line and column."""
    w = World.__new__(World)
    w._load_scene(os.fspath(path), dtype)
    return w


class Scene:
    """A scene as its TOML document (a dict), with where it came from.

    ``Scene.from_file(path)``, ``Scene.from_text(text)``; ``scene.with_values({...})`` is a
    changed copy; ``scene.build(dtype=None)`` makes the World. Errors name the line and
    column in the file or text the scene was read from (a key changed since has none).
    """

    def __init__(self, table: Mapping[str, Any], origin: str = "scene.toml",
                 _source: Optional[Tuple[str, str]] = None):
        self.table: Dict[str, Any] = copy.deepcopy(dict(table))
        self.origin = origin
        # ("file", path) or ("text", text): where errors are located (see build).
        self._source = _source

    @classmethod
    def from_file(cls, path: PathLike) -> "Scene":
        """Reads a scene file (mesh paths are made absolute, relative to the file)."""
        p = Path(path)
        try:
            table = tomllib.loads(p.read_text(encoding="utf-8"))
        except OSError as e:
            raise ValueError(f"{p}: cannot read the scene file: {e}") from None
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{p}: TOML syntax error: {e}") from None
        table.setdefault("name", p.stem)
        for body in table.get("soft_bodies", []):
            if isinstance(body, dict) and isinstance(body.get("path"), str) and not Path(body["path"]).is_absolute():
                body["path"] = str((p.parent / body["path"]).resolve())
        return cls(table, str(p), ("file", str(p)))

    @classmethod
    def from_text(cls, text: str, origin: str = "scene.toml") -> "Scene":
        """Parses scene text; ``origin`` names it in messages."""
        try:
            return cls(tomllib.loads(text), origin, ("text", text))
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{origin}: TOML syntax error: {e}") from None

    @property
    def name(self) -> str:
        """The scene's name."""
        return str(self.table.get("name", Path(self.origin).stem))

    def with_values(self, values: Mapping[str, Any]) -> "Scene":
        """A copy with keys set:

        - ``integrator``, ``dt``, ``duration``, ``steps``, ``record_every``, ``precision``:
          those of ``[simulation]`` (``steps`` replaces ``duration`` and the other way round);
        - a dotted path (``"cloths.0.structural.stiffness"``, ``"forces.1.g"``): that key;
        - any other key (``"stiffness"``): every key of that name anywhere outside
          ``[simulation]`` (all springs, ropes and cloth families).
        """
        t = copy.deepcopy(self.table)
        for key, value in values.items():
            if key in SIMULATION_KEYS:
                sim = t.setdefault("simulation", {})
                other = {"steps": "duration", "duration": "steps"}.get(key)
                if other:
                    sim.pop(other, None)
                sim[key] = value
            elif "." in key:
                _set_path(t, key, value)
            elif _set_everywhere({k: v for k, v in t.items() if k != "simulation"}, key, value) == 0:
                raise KeyError(f"'{key}' is not a key of scene '{self.name}'; give a dotted path "
                               f"such as 'cloths.0.structural.stiffness'")
        return Scene(t, self.origin, self._source)

    def build(self, dtype: Optional[str] = None) -> World:
        """The World of this scene (in its precision unless ``dtype`` is given)."""
        w = World.__new__(World)
        w._load_scene_table(self.table, self.origin, dtype, self._source)
        return w

    def __repr__(self) -> str:
        return f"sprung.Scene({self.name!r}, origin={self.origin!r})"


def _set_path(t: Any, path: str, value: Any) -> None:
    parts = path.split(".")
    node = t
    for i, p in enumerate(parts[:-1]):
        try:
            node = node[int(p)] if isinstance(node, list) else node[p]
        except (KeyError, IndexError, ValueError):
            raise KeyError(f"'{'.'.join(parts[:i + 1])}' is not in the scene (setting '{path}')") from None
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise KeyError(f"'{path}': '{'.'.join(parts[:-1])}' is not a table")


def _set_everywhere(node: Any, key: str, value: Any) -> int:
    n = 0
    if isinstance(node, dict):
        for k in list(node):
            if k == key:
                node[k] = value
                n += 1
            else:
                n += _set_everywhere(node[k], key, value)
    elif isinstance(node, list):
        for e in node:
            n += _set_everywhere(e, key, value)
    return n
