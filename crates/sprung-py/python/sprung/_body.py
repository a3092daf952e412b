"""``sprung.Body``: where a body's particles and springs are."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List

import numpy as np


@dataclass(frozen=True)
class Body:
    """A body a builder made: its name, kind and where its particles and springs are.

    ``w.x[body.slice]`` are its positions (a view). ``shape`` is (width, height) for a cloth,
    (nx, ny, nz) for a lattice, (strands, particles per strand) for hair, () otherwise.
    """

    name: str
    kind: str
    first: int
    count: int
    spring_first: int
    spring_count: int
    shape: tuple = field(default=())

    @property
    def slice(self) -> slice:
        """The slice of its particles in the world's arrays."""
        return slice(self.first, self.first + self.count)

    @property
    def particles(self) -> np.ndarray:
        """Global indices of its particles."""
        return np.arange(self.first, self.first + self.count)

    @property
    def springs(self) -> range:
        """Indices of its springs."""
        return range(self.spring_first, self.spring_first + self.spring_count)

    def index(self, local: Any) -> int:
        """The global index of a local index: an int, or (i, j) on a cloth, (i, j, k) on a lattice."""
        if isinstance(local, (int, np.integer)) and not isinstance(local, bool):
            if not 0 <= local < self.count:
                raise IndexError(f"body '{self.name}': index {local} is outside its {self.count} particles")
            return self.first + int(local)
        ij = tuple(int(c) for c in local)
        if self.kind == "cloth" and len(ij) == 2:
            (w, h), (i, j) = self.shape, ij
            if not (0 <= i < w and 0 <= j < h):
                raise IndexError(f"body '{self.name}': ({i}, {j}) is outside the {w} x {h} grid")
            return self.first + j * w + i
        if self.kind == "lattice" and len(ij) == 3:
            (nx, ny, nz), (i, j, k) = self.shape, ij
            if not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
                raise IndexError(f"body '{self.name}': {ij} is outside the {nx} x {ny} x {nz} lattice")
            return self.first + (k * ny + j) * nx + i
        raise ValueError(f"body '{self.name}' ({self.kind}): expected a local index, got {local!r}")


def cloth_pins(pins: Any, width: int) -> Any:
    """Cloth pins in the scene's form: local indices k become [k % width, k // width]."""
    if isinstance(pins, str):
        return pins
    out: List[Any] = []
    for p in np.asarray(pins, dtype=object).tolist() if isinstance(pins, np.ndarray) else pins:
        if isinstance(p, str):
            out.append(p)
        elif isinstance(p, (int, np.integer)) and not isinstance(p, bool):
            if p < 0:
                raise IndexError(f"add_cloth pins: local index {p} is negative")
            out.append([int(p) % width, int(p) // width])
        else:
            out.append([int(c) for c in p])
    return out
