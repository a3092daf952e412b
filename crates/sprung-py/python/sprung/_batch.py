"""``sprung.Batch``: independent worlds stepped in parallel in Rust."""

from __future__ import annotations

from typing import List, Optional

from . import _inputs, _sprung
from ._trajectory import Trajectory


class Batch(_sprung.Batch):
    """``Batch([world, ...])``: distinct Worlds stepped together on all cores (rayon), with
    the GIL released. Each world takes exactly the steps it would alone, so the results are
    bit-identical to stepping each by itself. ``x``, ``v``: (B, N, 3) stacked copies (same N
    and dtype needed); ``t``: (B,). A blow-up raises ``InstabilityError`` with ``world`` set.
    """

    def run(self, duration: Optional[float] = None, steps: Optional[int] = None,
            record_every: int = 1) -> List[Trajectory]:
        """Runs every world ``duration`` seconds (of the first world's dt) or ``steps`` steps
        in parallel, recording as ``World.run``; returns one Trajectory per world. A world that
        blows up stops there (its Trajectory has status "unstable"); the others run on."""
        if (duration is None) == (steps is None):
            raise ValueError("Batch.run: give either duration= (seconds) or steps=")
        if duration is not None:
            worlds = self.worlds
            if not worlds:
                return []
            steps = int(round(_inputs.finite_scalar("Batch.run duration", duration) / worlds[0].dt))
        steps = _inputs.count("Batch.run steps", steps)
        every = _inputs.count("Batch.run record_every", record_every, 1)
        out = []
        for data, err in self._run(steps, every):
            tr = Trajectory(data["t"], data["x"], data["v"], dict(data["energy"]))
            if err is not None:
                if not isinstance(err, _sprung.InstabilityError):
                    raise err
                tr.status, tr.error = "unstable", str(err)
            out.append(tr)
        return out

    def energy(self) -> list:
        """The energy of each world (see ``World.energy``)."""
        return [w.energy() for w in self.worlds]

    def __repr__(self) -> str:
        return f"sprung.Batch({len(self)} worlds)"
