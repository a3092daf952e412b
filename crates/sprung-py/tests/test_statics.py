"""sprung.solve (the rest state, physics.md §8) and sprung.lab from Python."""

import numpy as np
import pytest

import sprung

from conftest import SCENES

G = 9.81


def hanging(m=0.3, k=40.0, dtype="float64"):
    """A mass on a spring (rest 1 m) below a pin, laid out sideways: far from rest."""
    w = sprung.World(integrator="leapfrog", dt=1e-3, dtype=dtype)
    w.add_particles(x=[[0.0, 0.0, 0.0], [0.7, 0.1, 0.0]], mass=[m, m], pinned=[True, False])
    w.add_springs([[0, 1]], stiffness=k, rest_length=1.0)
    w.add_force(sprung.Gravity((0.0, -G, 0.0)))
    return w


def test_one_spring_stretches_by_mg_over_k_and_the_world_is_left_at_rest():
    m, k, tol = 0.3, 40.0, 1e-9
    w = hanging(m, k)
    rows = sprung.solve(w, method="both", tol=tol)
    assert [r["method"] for r in rows] == ["newton", "damped"]
    for r in rows:
        assert r["converged"] and r["residual"] <= tol
        x = r["positions"]
        assert x.shape == (2, 3) and x.dtype == np.float64
        assert abs(-x[1, 1] - 1.0 - m * G / k) <= 1.01 * tol / k
    assert rows.max_difference < 1e-9
    assert rows[0]["dt"] is None and rows[1]["dt"] > 0
    assert rows[0]["iterations"] < rows[1]["iterations"]
    # The world is at the last rest state, at rest, at its own time.
    np.testing.assert_array_equal(w.x, rows[-1]["positions"])
    np.testing.assert_array_equal(w.v, np.zeros((2, 3)))
    assert w.t == 0.0
    assert "newton" in rows.table and "damped" in rows.table and "converged" in rows.table
    assert str(rows) == rows.table


def test_a_scene_file_by_both_methods_agrees():
    rows = sprung.solve(SCENES / "hanging_rope.toml", tol=1e-6)
    assert all(r["converged"] for r in rows)
    assert rows.max_difference < 1e-3
    # The same potential energy to many digits: one minimum.
    u = [r["potential_energy"] for r in rows]
    assert abs(u[0] - u[1]) <= 1e-8 * abs(u[0])
    assert rows.table.startswith("solve: hanging_rope")


def test_newton_rests_the_jelly_on_the_ground_without_friction():
    scene = SCENES / "jelly.toml"
    rows = sprung.solve(scene, method="both", tol=1e-5)
    assert [r["method"] for r in rows] == ["newton", "damped"]
    assert all(r["converged"] for r in rows) and rows.refused == []
    newton, damped = rows
    # Newton's residual is the frictionless one; friction (0.6) holds the damped rest
    # state, so the two are not compared.
    assert newton["frictionless_residual"] == newton["residual"] <= 1e-5
    assert damped["frictionless_residual"] > 1e-5
    assert rows.max_difference is None
    assert "not compared: friction holds the damped rest state" in rows.table
    # Both resting on the ground (y = 0), not fallen through it, with one energy.
    for r in rows:
        assert r["positions"][:, 1].min() >= -1e-9
    assert abs(newton["potential_energy"] - damped["potential_energy"]) <= 1e-8 * abs(newton["potential_energy"])


def test_a_world_that_falls_forever_is_refused():
    w = sprung.World(dtype="float64")
    w.add_particles(x=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], mass=[1.0, 1.0])
    w.add_springs([[0, 1]], stiffness=10.0)
    w.add_force(sprung.Gravity((0.0, -G, 0.0)))
    with pytest.raises(ValueError) as e:
        sprung.solve(w)
    assert str(e.value) == (
        "solve: the scene has no pinned particle and no collider: a net force of 19.6200 N pulls it "
        "(gravity?), so it falls forever and has no rest state; pin a particle or add a collider"
    )


def test_a_capped_solve_raises_with_the_residual_unless_told_not_to():
    with pytest.raises(RuntimeError, match=r"newton: did not converge in 1 iterations: the residual reached \S+ N \(particle 1\)"):
        sprung.solve(hanging(), method="newton", tol=1e-12, max_iterations=1)
    rows = sprung.solve(hanging(), method="damped", tol=1e-12, max_iterations=3, check=False)
    assert not rows[0]["converged"] and rows[0]["iterations"] == 3 and rows[0]["residual"] > 1e-12


@pytest.mark.parametrize("kwargs, error, message", [
    ({"method": "gradient"}, ValueError, "method: unknown method 'gradient'; expected one of: damped, newton, both"),
    ({"tol": 0.0}, ValueError, "tol: must be a finite force in newtons > 0, got 0"),
    ({"tol": float("nan")}, ValueError, "tol: must be a finite force in newtons > 0, got NaN"),
    ({"tol": "small"}, TypeError, "tol: expected a number of newtons, got str"),
    ({"max_iterations": 0}, ValueError, "max_iterations: must be at least 1, got 0"),
])
def test_bad_arguments_say_what_is_allowed(kwargs, error, message):
    with pytest.raises(error) as e:
        sprung.solve(hanging(), **kwargs)
    assert str(e.value) == message


def test_solve_takes_worlds_scenes_and_paths_only():
    with pytest.raises(TypeError, match="solve: expected a World, a sprung.Scene or a scene file path, got int"):
        sprung.solve(3)
    rows = sprung.solve(sprung.Scene.from_file(SCENES / "hanging_rope.toml"), method="newton")
    assert rows[0]["converged"]


def test_lab_returns_the_table_sprung_lab_prints():
    rows = sprung.lab(SCENES / "oscillator.toml", integrators=["symplectic_euler", "leapfrog", "rk4"])
    assert [r["integrator"] for r in rows] == ["symplectic_euler", "leapfrog", "rk4"]
    for r, order in zip(rows, [1, 2, 4]):
        assert r["expected_order"] == order
        assert abs(r["observed_order"] - order) < 0.3, r
    assert rows.table.startswith("lab: oscillator")
    assert "leapfrog" in str(rows)


def test_lab_of_a_world_built_in_python_says_why_not():
    with pytest.raises(ValueError, match="lab: this World was built in Python, not loaded from a scene"):
        sprung.lab(hanging())
    with pytest.raises(ValueError, match="integrators: "):
        sprung.lab(SCENES / "oscillator.toml", integrators=["nope"])
