"""Scene files from Python, Trajectory files, sweeps on the local and Ray backends."""

import _thread
import math
import threading
import time

import numpy as np
import pytest

import sprung
from conftest import SCENES, oscillator


def test_scene_equals_the_same_world_built_in_python():
    w = sprung.load_scene(SCENES / "oscillator.toml")
    assert w.integrator == "leapfrog" and w.dt == 1e-3 and w.scene_info["steps"] == 5000
    mine = oscillator("leapfrog", k=39.47841760435743)
    w.step(steps=700)
    mine.step(steps=700)
    np.testing.assert_array_equal(w.x, mine.x)


def test_scene_errors_name_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[simulation]\nintegrator = "leapfrog"\ndt = -1.0\nsteps = 10\n')
    with pytest.raises(ValueError, match=r"bad.toml:3:6: .*dt"):
        sprung.load_scene(bad)
    with pytest.raises(ValueError, match=r"cannot read the scene file"):
        sprung.load_scene(tmp_path / "missing.toml")


def test_run_defaults_to_the_scene_and_saves_npz(tmp_path):
    w = sprung.load_scene(SCENES / "projectile.toml")
    traj = w.run()
    assert traj.frames == 91 and traj.x.shape == (91, 3, 3)   # 180 steps, every 2
    path = tmp_path / "traj.npz"
    traj.to_npz(path)
    back = sprung.Trajectory.from_npz(path)
    np.testing.assert_array_equal(back.x, traj.x)
    assert set(np.load(path).files) >= {"t", "positions", "velocities", "energy_total"}
    assert abs(traj.energy_drift()) < 1e-9


def test_scene_with_values():
    s = sprung.Scene.from_file(SCENES / "oscillator.toml")
    s2 = s.with_values({"dt": 2e-3, "stiffness": 10.0, "particles.1.mass": 2.0, "steps": 100})
    assert s2.table["simulation"]["dt"] == 2e-3 and "duration" not in s2.table["simulation"]
    assert s2.table["springs"][0]["stiffness"] == 10.0 and s2.table["particles"][1]["mass"] == 2.0
    assert s.table["simulation"]["dt"] == 1e-3                 # the original is unchanged
    w = s2.build()
    assert w.dt == 2e-3 and w.scene_info["steps"] == 100 and w.mass.tolist() == [1.0, 2.0]
    with pytest.raises(KeyError, match="'colour' is not a key"):
        s.with_values({"colour": 1})


GRID = {"dt": [1e-3, 2e-3], "stiffness": [30.0, 40.0]}


def final_x(traj):
    return float(traj.x[-1, 1, 0])


def test_local_sweep_rows():
    rows = sprung.sweep(SCENES / "oscillator.toml", GRID, metric=["energy_drift", "max_energy_error"],
                        steps=500, as_frame=False)
    assert [(r["dt"], r["stiffness"]) for r in rows] == [(1e-3, 30.0), (1e-3, 40.0), (2e-3, 30.0), (2e-3, 40.0)]
    assert all(r["status"] == "ok" and abs(r["energy_drift"]) < 1e-3 for r in rows)
    again = sprung.sweep(SCENES / "oscillator.toml", GRID, metric=["energy_drift", final_x], steps=500,
                         workers=1, as_frame=False)
    assert [r["energy_drift"] for r in again] == [r["energy_drift"] for r in rows]
    w = sprung.Scene.from_file(SCENES / "oscillator.toml").with_values({"dt": 2e-3, "stiffness": 40.0}).build()
    assert again[3]["final_x"] == w.run(steps=500).x[-1, 1, 0]


def test_sweep_marks_unstable_runs():
    rows = sprung.sweep(SCENES / "oscillator.toml", {"dt": [1e-3, 0.5], "stiffness": [1e6]}, steps=2000,
                        as_frame=False)
    assert [r["status"] for r in rows] == ["ok", "unstable"]
    assert math.isnan(rows[1]["energy_drift"])
    assert "unstable" in rows[1]["error"] or "ran away" in rows[1]["error"]


def test_ray_backend_equals_local():
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'sprung[ray]')")
    local = sprung.sweep(SCENES / "oscillator.toml", GRID, metric=["energy_drift", "final_kinetic"], steps=500,
                         as_frame=False)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = sprung.sweep(SCENES / "oscillator.toml", GRID, metric=["energy_drift", "final_kinetic"],
                              steps=500, backend="ray", as_frame=False)
    finally:
        ray.shutdown()
    assert remote == local


def test_ctrl_c_stops_a_local_sweep_and_returns_the_finished_rows():
    grid = {"steps": [10, 20, 10**10, 10**10]}     # two quick combinations, two endless ones
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    t0 = time.perf_counter()
    with pytest.warns(RuntimeWarning, match=r"sweep interrupted: 2 of 4 combinations finished"):
        rows = sprung.sweep(SCENES / "oscillator.toml", grid=grid, record_every=10**6, workers=2, as_frame=False)
    timer.join()
    assert time.perf_counter() - t0 < 5
    assert isinstance(rows, sprung.SweepRows) and not rows.complete and rows.finished == [0, 1]
    assert [r["status"] for r in rows] == ["ok", "ok", "interrupted", "interrupted"]
    assert all(math.isfinite(r["energy_drift"]) for r in rows[:2])
    assert all(math.isnan(r["energy_drift"]) for r in rows[2:])
    assert [r["steps"] for r in rows] == grid["steps"]
    full = sprung.sweep(SCENES / "oscillator.toml", grid={"steps": [10, 20]}, as_frame=False)
    assert full.complete and full.finished == [0, 1]
    assert [r["energy_drift"] for r in full] == [r["energy_drift"] for r in rows[:2]]


class _FakeRay:
    """Stands in for Ray (so that this runs where Ray is not installed): tasks whose scene
    runs at most 100 steps finish at the first wait, the others never do, and the third
    wait is interrupted by Ctrl-C."""

    def __init__(self):
        self.waits, self.cancelled, self.results = 0, [], {}

    def is_initialized(self):
        return True

    def remote(self, f):
        ray = self

        class Remote:
            def remote(self, task):
                ref = object()
                ray.results[ref] = (f, task)
                return ref

        return Remote()

    def wait(self, pending, num_returns, timeout):
        self.waits += 1
        if self.waits == 3:
            raise KeyboardInterrupt
        ready = [r for r in pending if self.results[r][1]["params"]["steps"] <= 100]
        return ready, [r for r in pending if r not in ready]

    def get(self, ref):
        f, task = self.results[ref]
        return f(task)

    def cancel(self, ref, force=False):
        self.cancelled.append((self.results[ref][1]["params"]["steps"], force))


def test_ctrl_c_stops_a_ray_sweep_keeping_the_finished_rows(monkeypatch):
    fake = _FakeRay()
    monkeypatch.setitem(__import__("sys").modules, "ray", fake)
    grid = {"steps": [10, 10**10, 20, 10**10]}
    with pytest.warns(RuntimeWarning, match=r"sweep interrupted: 2 of 4 combinations finished"):
        rows = sprung.sweep(SCENES / "oscillator.toml", grid=grid, backend="ray", as_frame=False)
    assert [r["status"] for r in rows] == ["ok", "interrupted", "ok", "interrupted"]
    assert not rows.complete and rows.finished == [0, 2]
    assert fake.cancelled == [(10**10, True), (10**10, True)]
    local = sprung.sweep(SCENES / "oscillator.toml", grid={"steps": [10, 20]}, as_frame=False)
    assert [rows[0]["energy_drift"], rows[2]["energy_drift"]] == [r["energy_drift"] for r in local]
