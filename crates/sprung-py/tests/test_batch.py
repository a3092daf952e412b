"""A Batch steps worlds in parallel; results equal single runs bit for bit."""

import numpy as np
import pytest

import sprung


def cloth_world(k, integrator):
    w = sprung.World(integrator=integrator, dt=5e-4)
    w.add_cloth(width=12, height=12, spacing=0.05, structural=(k, 0.5), shear=k / 4, pins=[0, 11])
    w.add_force(sprung.Gravity())
    w.add_force(sprung.Drag(linear=0.01))
    return w


CASES = [(300.0 + 100 * i, sprung.INTEGRATORS[i % len(sprung.INTEGRATORS)]) for i in range(8)]


def test_batch_of_8_equals_8_single_runs_bit_for_bit():
    singles = [cloth_world(k, integ) for k, integ in CASES]
    for w in singles:
        w.step(steps=400)
    batch = sprung.Batch([cloth_world(k, integ) for k, integ in CASES])
    batch.step(steps=150)
    batch.step(steps=250)
    x = batch.x
    assert x.shape == (8, 144, 3)
    for i, w in enumerate(singles):
        assert np.array_equal(x[i], w.x), f"world {i} differs"
        assert np.array_equal(batch.v[i], w.v)
        assert batch.worlds[i].t == w.t
    np.testing.assert_array_equal(batch.t, [w.t for w in singles])


def test_batch_run_equals_world_run():
    batch = sprung.Batch([cloth_world(k, integ) for k, integ in CASES[:3]])
    trajs = batch.run(steps=100, record_every=25)
    for (k, integ), tr in zip(CASES[:3], trajs):
        alone = cloth_world(k, integ).run(steps=100, record_every=25)
        assert tr.frames == alone.frames == 5
        assert np.array_equal(tr.x, alone.x) and np.array_equal(tr.v, alone.v)
        assert np.array_equal(tr.energy["total"], alone.energy["total"])


def test_batch_reports_the_world_that_blew_up():
    good = cloth_world(300.0, "leapfrog")
    bad = sprung.World(integrator="euler", dt=0.1)
    bad.add_particles([[0, 0, 0], [1, 0, 0]] * np.array([[1.0], [1.0]]), pinned=[True, False])
    bad.add_springs([[0, 1]], 1e8, rest_length=0.5)
    bad2 = cloth_world(300.0, "leapfrog")
    with pytest.raises(sprung.InstabilityError) as e:
        sprung.Batch([good, bad]).step(steps=1000)
    assert e.value.world == 1 and e.value.particle == 1
    trajs = sprung.Batch([bad2, cloth_world(1.0, "rk4")]).run(steps=10)
    assert [t.status for t in trajs] == ["ok", "ok"]
