"""Closed forms from Python, every integrator, both precisions."""

import numpy as np
import pytest

import sprung
from conftest import oscillator

RUST_INTEGRATORS = ["euler", "symplectic_euler", "leapfrog", "velocity_verlet", "verlet", "rk4", "boris"]


def test_integrators_come_from_the_core():
    # The list is the core's IntegratorKind::names(); every name the core had when this test
    # was written is there, and each one steps.
    assert set(RUST_INTEGRATORS) <= set(sprung.INTEGRATORS)
    for name in sprung.INTEGRATORS:
        info = sprung.integrator_info(name)
        assert info["name"] == name and info["order"] >= 1


@pytest.mark.parametrize("integrator", sprung.INTEGRATORS)
def test_oscillator_matches_closed_form(integrator):
    # x(t) = 1 + 0.2·cos(2πt): ω = sqrt(k/m) = 2π, one period per second.
    w = oscillator(integrator, dt=1e-3)
    traj = w.run(duration=1.0, record_every=50)
    x = traj.x[:, 1, 0]
    exact = 1.0 + 0.2 * np.cos(2 * np.pi * traj.t)
    order = sprung.integrator_info(integrator)["order"]
    tol = {1: 2e-2, 2: 1e-4, 4: 1e-8}[order]
    assert np.max(np.abs(x - exact)) < tol, integrator
    assert w.integrator == integrator
    assert w.steps == 1000 and w.t == pytest.approx(1.0)


@pytest.mark.parametrize("integrator", ["velocity_verlet", "rk4", "leapfrog"])
def test_projectile_matches_closed_form(integrator):
    # Under uniform gravity every second-order method is exact: x = x0 + v0·t + g·t²/2.
    w = sprung.World(integrator=integrator, dt=0.01)
    v0 = np.array([[8.660254037844387, 5.0, 0.0], [5.0, 8.660254037844387, 0.0]])
    w.add_particles(x=np.zeros((2, 3)), v=v0, mass=0.1)
    w.add_force(sprung.Gravity((0.0, -9.81, 0.0)))
    traj = w.run(duration=1.5, record_every=10)
    g = np.array([0.0, -9.81, 0.0])
    t = traj.t[:, None, None]
    exact = v0[None] * t + 0.5 * g * t**2
    np.testing.assert_allclose(traj.x, exact, atol=1e-9)
    np.testing.assert_allclose(traj.v, v0[None] + g * t, atol=1e-9)


def test_float32_world_runs_in_single_precision():
    w = oscillator(dtype="float32")
    w.step(steps=500)
    assert w.dtype == "float32" and w.x.dtype == np.float32 and w.v.dtype == np.float32
    assert abs(float(w.x[1, 0]) - (1.0 + 0.2 * np.cos(np.pi))) < 1e-3
    traj = w.run(steps=10, record_every=5)
    assert traj.x.dtype == np.float32 and traj.x.shape == (3, 2, 3)


def test_energy_report_and_balance():
    w = oscillator("velocity_verlet")
    e0 = w.energy()
    assert set(["kinetic", "spring", "total", "dissipated", "injected", "balance"]) <= set(e0)
    assert e0["spring"] == pytest.approx(0.5 * 4 * np.pi**2 * 0.04)
    w.step(steps=250)
    e1 = w.energy()
    assert e1["total"] == pytest.approx(e0["total"], rel=1e-5)
    assert e1["kinetic"] > 0.5 * e0["spring"]


def test_damping_dissipates_and_is_accounted():
    w = sprung.World(integrator="symplectic_euler", dt=1e-3, damping=0.5)
    w.add_particle([0, 0, 0], v=[1, 0, 0], mass=2.0)
    w.step(steps=1000)
    e = w.energy()
    assert e["kinetic"] == pytest.approx(0.5 * 2.0 * 0.5**2, rel=1e-6)   # |v| = (1 − 0.5)^1
    assert e["dissipated"] == pytest.approx(1.0 - e["kinetic"], rel=1e-3)


def test_set_dt_integrator_and_reverse():
    w = oscillator("leapfrog")
    w.step(steps=300)
    x0 = w.x.copy()
    w.reverse()
    w.step(steps=300)
    np.testing.assert_allclose(w.x, oscillator().x, atol=1e-12)   # leapfrog is reversible
    w.integrator = "rk4"
    w.dt = 5e-4
    assert w.integrator == "rk4" and w.dt == 5e-4
    w.step(steps=10)
    assert not np.array_equal(w.x, x0)


@pytest.mark.parametrize("integrator", ["leapfrog", "velocity_verlet", "verlet", "symplectic_euler", "rk4"])
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_set_x_and_set_v_book_their_energy_as_injected(integrator, dtype):
    w = oscillator(integrator, dtype=dtype)
    w.add_force(sprung.Gravity((0.0, -9.81, 0.0)))
    w.step(steps=100)
    tol = 1e-12 if dtype == "float64" else 1e-5
    e0 = w.energy()
    w.set_x(w.x + np.array([0.0, 0.1, 0.0], dtype=dtype))   # 0.981 J of gravity, and the spring
    e1 = w.energy()
    assert abs(e1["total"] - e0["total"]) > 0.5
    assert abs(e1["injected"] - e0["injected"] - (e1["total"] - e0["total"])) < tol
    assert abs(e1["balance"] - e0["balance"]) < tol
    w.set_v(np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 1.0]], dtype=dtype))   # ½·1·5 J of kinetic
    e2 = w.energy()
    assert abs(e2["kinetic"] - 2.5) < 10 * tol
    assert abs(e2["balance"] - e0["balance"]) < tol
    w.step(steps=200)                           # the balance stays as the integrator keeps it
    assert abs(w.energy()["balance"] - e0["balance"]) < 0.05
    w.energy_tracking = False                   # without the account nothing is booked
    injected = w.energy()["injected"]
    w.set_x(w.x + np.array([0.0, 0.1, 0.0], dtype=dtype))
    assert w.energy()["injected"] == injected
