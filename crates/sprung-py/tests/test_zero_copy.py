"""w.x is a read-only view of the engine's buffer; w.v is a copy; writes go through the API."""

import numpy as np
import pytest

import sprung
from conftest import oscillator


def data_pointer(a):
    return a.__array_interface__["data"][0]


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_x_is_a_view_that_follows_the_state(dtype):
    w = oscillator(dtype=dtype)
    x = w.x
    assert x.shape == (2, 3) and x.dtype == np.dtype(dtype)
    assert x.base is w                      # the array keeps the World alive
    assert not x.flags.writeable and not x.flags.owndata
    before = x.copy()
    ptr = data_pointer(x)
    w.step(steps=100)
    assert data_pointer(w.x) == ptr         # the same buffer, no copy
    assert not np.array_equal(x, before)    # the old view shows the new state
    np.testing.assert_array_equal(x, w.x)


def test_view_cannot_be_written_or_made_writeable():
    w = oscillator()
    x = w.x
    with pytest.raises(ValueError):
        x[1, 0] = 5.0
    with pytest.raises(ValueError):
        x.flags.writeable = True


def test_view_outlives_the_name_of_its_world():
    x = oscillator().x
    import gc

    gc.collect()
    assert x[1, 0] == pytest.approx(1.2)    # the World is alive through x.base


def test_writes_through_the_api_change_the_next_step():
    w = oscillator("velocity_verlet")
    x = w.x
    new = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])   # at rest length: no force
    w.set_x(new)
    np.testing.assert_array_equal(x, new)   # the view sees the write
    w.step(steps=10)
    np.testing.assert_allclose(x[1], [1.0, 0.0, 0.0], atol=1e-15)
    w.set_v([[0, 0, 0], [0, 2.0, 0]])
    w.step(steps=1)
    assert x[1, 1] > 0                      # moving up now
    w.teleport(1, (0.5, 0.0, 0.0))
    assert x[1, 0] == pytest.approx(1.5, abs=1e-3)
    w.apply_impulse(1, (0.0, 0.0, 3.0))
    assert w.v[1, 2] == pytest.approx(3.0)


def test_v_is_a_fresh_whole_step_copy():
    w = oscillator("leapfrog")              # leapfrog stores half-step velocities
    w.step(steps=10)
    v = w.v
    assert v.base is not w and v.flags.writeable   # its own memory, not the engine's
    v[:] = 99.0                             # does not touch the world
    assert w.v[1, 1] == 0.0
    x_dot = (w.x[1, 0] - 1.0)               # a sanity check of the whole-step velocity
    assert abs(w.v[1, 0] - (-0.2 * 2 * np.pi * np.sin(2 * np.pi * w.t))) < 1e-4 and x_dot > 0


def test_model_arrays():
    w = oscillator()
    assert w.mass.tolist() == [1.0, 1.0] and w.pinned.tolist() == [True, False]
    s = w.springs
    assert s["pairs"].tolist() == [[0, 1]] and s["rest_length"].tolist() == [1.0]
    assert s["family"] == ["custom"]
    cloth = sprung.World()
    cloth.add_cloth(width=3, height=3, spacing=0.1)
    assert cloth.triangles.shape == (8, 3)


def test_buffer_stays_put_through_every_stage():
    # Contacts, attachments, breaking springs, dt and integrator changes, reversal, set_x:
    # none of them may move the position buffer a view points at.
    w = sprung.World(integrator="symplectic_euler", dt=1e-3)
    c = w.add_cloth(width=8, height=8, spacing=0.05, origin=(0, 0.3, 0), pins=[0, 7],
                    structural={"stiffness": 1000.0, "damping": 1.0, "break_strain": 0.05})
    w.add_force(sprung.Gravity())
    w.add_collider("sphere", center=(0.175, 0.0, 0.175), radius=0.2)
    w.set_collisions(thickness=0.01)
    w.attach(body=c, indices=[(3, 0)], path=[[0, 0, 0, 0], [1, 0, 0.3, 0]], release=0.5)
    x = w.x
    ptr = data_pointer(x)
    w.step(steps=600)
    w.dt = 5e-4
    w.integrator = "verlet"
    w.reverse()
    w.set_x(w.x.copy())
    w.teleport(5, (0, 0.01, 0))
    w.run(steps=50, record_every=10)
    assert data_pointer(w.x) == ptr and data_pointer(x) == ptr
    np.testing.assert_array_equal(x, w.x)


def test_springs_keep_their_ids_when_others_break():
    # The same breaking cloth: after the tear, every spring left has its id from the build,
    # with the ends that id had then; the broken ones have theirs, and together they are
    # every id once.
    w = sprung.World(integrator="symplectic_euler", dt=1e-3)
    w.add_cloth(width=8, height=8, spacing=0.05, origin=(0, 0.3, 0), pins=[0, 7],
                structural={"stiffness": 1000.0, "damping": 1.0, "break_strain": 0.05})
    w.add_force(sprung.Gravity())
    w.add_collider("sphere", center=(0.175, 0.0, 0.175), radius=0.2)
    w.set_collisions(thickness=0.01)
    before = w.springs
    np.testing.assert_array_equal(before["id"], np.arange(len(before["id"])))
    w.step(steps=600)
    broken = w.broken_springs
    assert len(broken) > 0, "the cloth should tear"
    after = w.springs
    ids = after["id"]
    assert np.all(np.diff(ids) > 0)
    np.testing.assert_array_equal(after["pairs"], before["pairs"][ids])
    for b in broken:
        assert (b["a"], b["b"]) == tuple(before["pairs"][b["id"]])
    every = np.sort(np.concatenate([ids, [b["id"] for b in broken]]))
    np.testing.assert_array_equal(every, np.arange(len(before["id"])))
