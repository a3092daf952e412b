"""The XPBD solver from Python: World.set_xpbd (substeps, iterations, tethers, compliance
per spring family) and its errors."""

import numpy as np
import pytest

import sprung


def rope(dtype="float64"):
    """A 1 m rope of 20 segments, 10 g particles, pinned at its top, hanging straight down
    at rest under gravity, at 60 Hz (its springs are soft: k = 1000 N/m, so that under
    their own stiffness the top segment stretches 0.19 kg·g/k ≈ 1.9 mm, 3.7 %)."""
    w = sprung.World(integrator="leapfrog", dt=1 / 60, dtype=dtype)
    w.add_rope(start=(0, 0, 0), end=(0, -1, 0), segments=20, particle_mass=0.01, stiffness=1000.0,
               pin=["start"])
    w.add_force(sprung.Gravity((0.0, -9.81, 0.0)))
    return w


def max_strain(w):
    x = np.asarray(w.x, dtype=np.float64)
    seg = np.linalg.norm(x[1:] - x[:-1], axis=1)
    return float(np.max(np.abs(seg / 0.05 - 1.0)))


def worst_strain(w, steps=120):
    worst = 0.0
    for _ in range(steps):  # 2 s
        w.step()
        worst = max(worst, max_strain(w))
    return worst


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_a_compliance_zero_rope_at_60_hz_keeps_its_length(dtype):
    w = rope(dtype)
    w.set_xpbd(substeps=20, iterations=1, tethers=True, compliance={"structural": 0.0})
    assert w.integrator == "xpbd"
    assert worst_strain(w) < 1e-3
    # Without tethers one projection per substep does not carry the weight up 20 links.
    loose = rope(dtype)
    loose.set_xpbd(substeps=20, iterations=1, tethers=False, compliance={"structural": 0.0})
    assert worst_strain(loose) > 1e-3


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_chains_keep_the_rope_at_its_length_with_two_substeps(dtype):
    # The rope solved as one chain: its weight reaches the pin within each substep.
    w = rope(dtype)
    w.set_xpbd(substeps=2, chains=True, compliance={"structural": 0.0})
    assert worst_strain(w) < 1e-3
    loose = rope(dtype)
    loose.set_xpbd(substeps=2, compliance={"structural": 0.0})
    assert worst_strain(loose) > 1e-2


def test_a_swinging_compliance_zero_rope_stays_within_half_a_percent():
    w = rope()
    w.set_xpbd(substeps=20, tethers=True, compliance={"structural": 0.0})
    w.apply_impulse(20, (0.005, 0.0, 0.0))  # the free end set swinging at 0.5 m/s
    assert worst_strain(w) < 5e-3
    end = np.asarray(w.x[-1], dtype=np.float64)
    assert abs(end[0]) > 0.01 and np.linalg.norm(end) <= 1.0 + 1e-3, end


def test_without_a_compliance_the_springs_stiffness_is_used():
    # k = 1000 N/m gives α = 1e-3 m/N: the top segment stretches about 3.7 % under the
    # weight below it, far more than the compliance-0 one.
    soft = rope()
    soft.set_xpbd(substeps=20)
    stiff = rope()
    stiff.set_xpbd(substeps=20, compliance={"structural": 0.0})
    for w in (soft, stiff):
        w.step(120)
    assert max_strain(soft) > 10 * max_strain(stiff)
    assert 0.02 < max_strain(soft) < 0.08, max_strain(soft)


def test_settings_apply_after_the_build_too():
    w = rope()
    assert w.x.shape == (21, 3)  # state access builds the model (with leapfrog)
    assert w.integrator == "leapfrog"
    w.set_xpbd(substeps=20, tethers=True, compliance={"structural": 0.0})
    assert w.integrator == "xpbd"
    assert worst_strain(w, 60) < 1e-3


@pytest.mark.parametrize("keys, message", [
    (dict(substeps=0), "substeps: must be an integer from 1 to 10000, got 0"),
    (dict(iterations=-2), "iterations: must be an integer from 1 to 10000, got -2"),
    (dict(compliance={"stretch": 0.0}),
     "compliance: unknown spring family 'stretch'; the families are structural, shear, bending, custom"),
    (dict(compliance={"bending": -1.0}),
     "compliance['bending']: must be finite and >= 0 (m/N; 0 is inextensible), got -1"),
    (dict(compliance={"shear": float("nan")}),
     "compliance['shear']: must be finite and >= 0 (m/N; 0 is inextensible), got NaN"),
])
def test_bad_settings_name_what_is_wrong(keys, message):
    w = rope()
    with pytest.raises(ValueError) as e:
        w.set_xpbd(**keys)
    assert str(e.value) == message
    assert w.integrator == "leapfrog"
