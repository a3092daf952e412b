"""``sprung.Trajectory``: what a run recorded."""

from __future__ import annotations

import os
from typing import Dict, Optional, Union

import numpy as np


class Trajectory:
    """Frames of a run: ``t`` (F,) seconds, ``x`` and ``v`` (F, N, 3) positions and
    whole-step velocities (in the world's dtype), ``energy`` a dict of (F,) arrays (kinetic,
    each potential term, total, dissipated, injected, balance). ``status`` is "ok", or
    "unstable" with ``error`` the message when the run blew up, or "interrupted" (Ctrl-C or
    a ``StopToken``): then the frames stop there.
    """

    def __init__(self, t: np.ndarray, x: np.ndarray, v: np.ndarray,
                 energy: Optional[Dict[str, np.ndarray]] = None, status: str = "ok",
                 error: Optional[str] = None):
        self.t = np.asarray(t)
        self.x = np.asarray(x)
        self.v = np.asarray(v)
        self.energy: Dict[str, np.ndarray] = dict(energy or {})
        self.status = status
        self.error = error

    @property
    def positions(self) -> np.ndarray:
        """Alias of ``x`` (the name in trajectory.npz)."""
        return self.x

    @property
    def velocities(self) -> np.ndarray:
        """Alias of ``v``."""
        return self.v

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.t.shape[0])

    def __len__(self) -> int:
        return self.frames

    def __repr__(self) -> str:
        n = self.x.shape[1] if self.x.ndim == 3 else 0
        span = f"t = {self.t[0]:g}..{self.t[-1]:g} s" if self.frames else "empty"
        return f"sprung.Trajectory({self.frames} frames, {n} particles, {span}, status={self.status!r})"

    def energy_scale(self) -> float:
        """The run's energy scale, J: the largest kinetic energy or change of a potential term
        (what ``sprung compare`` divides drifts by)."""
        e = self.energy
        scale = float(np.max(np.abs(e["kinetic"]))) if "kinetic" in e and len(e["kinetic"]) else 0.0
        fixed = {"kinetic", "total", "dissipated", "injected", "balance"}
        for name, col in e.items():
            if name not in fixed and len(col):
                scale = max(scale, float(np.nanmax(np.abs(col - col[0]))))
        if scale > 0:
            return scale
        total = e.get("total")
        return max(abs(float(total[0])) if total is not None and len(total) else 0.0, np.finfo(float).tiny)

    def energy_drift(self) -> float:
        """(balance at the end − at the start) / energy scale; balance = total + dissipated − injected."""
        b = self.energy["balance"]
        return float((b[-1] - b[0]) / self.energy_scale())

    def max_energy_error(self) -> float:
        """Largest |balance − balance at the start| over the run / energy scale."""
        b = self.energy["balance"]
        return float(np.max(np.abs(b - b[0])) / self.energy_scale())

    def to_npz(self, path: Union[str, os.PathLike]) -> None:
        """Writes ``t``, ``positions``, ``velocities`` (the arrays of ``sprung run``'s
        trajectory.npz) and ``energy_<name>`` for each energy column."""
        arrays = {"t": self.t, "positions": self.x, "velocities": self.v}
        arrays.update({f"energy_{k}": v for k, v in self.energy.items()})
        np.savez(path, **arrays)

    @classmethod
    def from_npz(cls, path: Union[str, os.PathLike]) -> "Trajectory":
        """Reads a file written by ``to_npz`` or by ``sprung run`` (trajectory.npz)."""
        with np.load(path) as f:
            energy = {k[len("energy_"):]: f[k] for k in f.files if k.startswith("energy_")}
            return cls(f["t"], f["positions"], f["velocities"], energy)
