"""step releases the GIL; Ctrl-C stops it; callbacks run from the step loop."""

import _thread
import threading
import time

import numpy as np
import pytest

import sprung
from conftest import oscillator


def big_world():
    w = sprung.World(integrator="symplectic_euler", dt=2e-4)
    w.add_cloth(width=40, height=40, spacing=0.025, structural=(500.0, 0.5), pins=[0, 39])
    w.add_force(sprung.Gravity())
    w.build()
    return w


def test_gil_is_released_during_step():
    w = big_world()
    t0 = time.perf_counter()
    w.step(steps=200)
    per_step = (time.perf_counter() - t0) / 200
    steps = max(200, int(0.4 / per_step))       # a step call of about 0.4 s

    done = threading.Event()
    counter = [0]

    def count():
        while not done.is_set():
            counter[0] += 1

    th = threading.Thread(target=count)
    th.start()
    time.sleep(0.02)
    before = counter[0]
    w.step(steps=steps)                          # the main thread is in Rust here
    during = counter[0] - before
    done.set()
    th.join()
    # With the GIL held the counting thread would barely run (a handful of switches).
    assert during > 10_000, during


def test_step_in_a_thread_lets_the_main_thread_run():
    w = big_world()
    th = threading.Thread(target=w.step, kwargs={"steps": 3000})
    th.start()
    n = 0
    t0 = time.perf_counter()
    while th.is_alive() and time.perf_counter() - t0 < 10:
        n += 1
    th.join()
    assert n > 10_000 and w.steps == 3000


def test_ctrl_c_stops_a_long_step_between_steps():
    w = big_world()
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        w.step(steps=10**9)
    timer.join()
    assert time.perf_counter() - t0 < 5
    assert 0 < w.steps < 10**9
    x = w.x.copy()
    w.step()                                     # still usable
    assert np.isfinite(w.x).all() and not np.array_equal(x, w.x)


def test_callback_equals_the_same_control_force():
    push = np.array([0.0, 0.0, 0.5])
    a = oscillator("velocity_verlet")
    a.add_force(sprung.Control(particles=[0, 1], force=push))
    calls = [0]

    def f(t, x, v):
        calls[0] += 1
        assert x.shape == v.shape == (2, 3)
        return np.tile(push, (2, 1))

    b = oscillator("velocity_verlet")
    b.add_force(sprung.Callback(f))
    a.step(steps=200)
    b.step(steps=200)
    np.testing.assert_array_equal(a.x, b.x)
    assert 200 <= calls[0] <= 402                # once per force evaluation (cached per state)


def small_cloth():
    w = sprung.World(integrator="symplectic_euler", dt=5e-4)
    w.add_cloth(width=16, height=16, spacing=0.05, structural=(400.0, 0.2), pins=[0, 15])
    w.add_force(sprung.Gravity())
    return w


def test_x_t_and_steps_read_from_another_thread_during_step_are_consistent():
    w = small_cloth()
    w.build()
    seen = []                                    # (steps before, x, steps after, t)
    errors = []
    th = threading.Thread(target=lambda: w.step(steps=40_000))
    th.start()
    while th.is_alive() and len(seen) < 200:
        try:
            before = w.steps
            x = w.x                              # a copy between two steps
            seen.append((before, x, w.steps, w.t))
        except Exception as e:                   # noqa: BLE001 - "Already borrowed" before
            errors.append(e)
            break
    th.join()
    assert not errors, errors
    assert w.steps == 40_000 and len(seen) > 3
    assert all(s[1].shape == (256, 3) and s[1].dtype == np.float64 for s in seen)
    assert all(a <= b for a, b in zip([s[0] for s in seen], [s[0] for s in seen][1:]))
    # Each copy is the state after a whole step between the two counts read around it: replay.
    ref = small_cloth()
    for before, x, after, _ in seen[:: max(1, len(seen) // 4)][:4]:
        ref.step(steps=before - ref.steps)
        for _ in range(after - before + 2):
            if np.array_equal(ref.x, x):
                break
            ref.step()
        else:
            pytest.fail(f"the copy read between steps {before} and {after} is no state after a whole step")
    # Everything else says the world is busy, and works again once step returns.
    stop = sprung.StopToken()
    stopped = []

    def endless():
        try:
            w.step(steps=10**9, stop=stop)
        except KeyboardInterrupt:
            stopped.append(True)

    th = threading.Thread(target=endless)
    start = w.steps
    th.start()
    while w.steps == start:
        time.sleep(0.001)
    for call in (w.energy, lambda: w.v, lambda: w.set_x(np.zeros((256, 3))), lambda: w.step(1)):
        with pytest.raises(RuntimeError, match=r"this World is being stepped \(step or run, in another thread\)"):
            call()
    assert w.n_particles == 256 and w.dt == 5e-4 and w.t > 0
    stop.stop()
    th.join()
    assert stopped and np.isfinite(w.energy()["total"])


def test_a_callback_reading_its_own_world_gets_a_clear_error():
    w = oscillator()
    w.add_force(lambda t, x, v: np.zeros((2, 3)) + w.x[0])
    with pytest.raises(RuntimeError, match=r"a callback force cannot read or change the World it acts on \(use its t, x, v arguments\)"):
        w.step(steps=3)


def test_a_stop_token_ends_step_and_run_from_another_thread():
    w = small_cloth()
    stop = sprung.StopToken()
    threading.Timer(0.2, stop.stop).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt, match="StopToken"):
        w.step(steps=10**9, stop=stop)
    assert time.perf_counter() - t0 < 5 and 0 < w.steps < 10**9 and stop.stopped
    stop = sprung.StopToken()
    threading.Timer(0.2, stop.stop).start()
    with pytest.raises(KeyboardInterrupt) as e:
        w.run(steps=10**8, record_every=1000, stop=stop)
    traj = e.value.trajectory
    assert traj.status == "interrupted" and 1 <= traj.frames < 10**5
    with pytest.raises(TypeError, match="stop: expected a sprung.StopToken, got bool"):
        w.step(steps=1, stop=True)
