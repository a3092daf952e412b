"""Shared helpers of the sprung Python tests."""

from pathlib import Path

import numpy as np
import pytest

import sprung

ROOT = Path(__file__).resolve().parents[3]
SCENES = ROOT / "scenes"


def oscillator(integrator="leapfrog", dt=1e-3, dtype="float64", k=4 * np.pi**2, stretch=0.2):
    """A pinned anchor and a 1 kg mass on a spring (rest 1 m) pulled out by `stretch`."""
    w = sprung.World(integrator=integrator, dt=dt, dtype=dtype)
    w.add_particles(x=[[0.0, 0.0, 0.0], [1.0 + stretch, 0.0, 0.0]], mass=[1.0, 1.0], pinned=[True, False])
    w.add_springs([[0, 1]], stiffness=k, rest_length=1.0)
    return w


@pytest.fixture
def scenes_dir():
    return SCENES
