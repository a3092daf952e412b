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
