"""Each error raises the stated exception with a message that says what was expected."""

import numpy as np
import pytest

import sprung
from conftest import oscillator


def raises(exc, match, fn, *args, **kwargs):
    with pytest.raises(exc, match=match):
        fn(*args, **kwargs)


def test_shapes_dtypes_and_values():
    w = sprung.World()
    raises(ValueError, r"x: expected an array of shape \(N, 3\), got shape \(2, 2\)", w.add_particles, np.zeros((2, 2)))
    raises(TypeError, r"expected real numbers, got an array of dtype <U1", w.add_particles, [["a", "b", "c"]])
    raises(TypeError, r"dtype complex128", w.add_particles, np.zeros((1, 3), dtype=complex))
    raises(ValueError, r"row 1 is not finite", w.add_particles, [[0, 0, 0], [np.nan, 0, 0]])
    raises(ValueError, r"v: expected an array of shape \(2, 3\)", w.add_particles, np.zeros((2, 3)), v=np.zeros((3, 3)))
    raises(ValueError, r"mass: must be a positive finite number of kg; entry 1 is -1", w.add_particles,
           np.zeros((2, 3)), mass=[1.0, -1.0])
    raises(ValueError, r"mass: expected a number or an array of shape \(2,\)", w.add_particles,
           np.zeros((2, 3)), mass=[1.0, 1.0, 1.0])
    w.add_particles(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]])
    raises(IndexError, r"particle index 5 is out of range \(there are 2 particles\)", w.add_springs, [[0, 5]], 1.0)
    raises(ValueError, r"joins particle 0 to itself", w.add_springs, [[0, 0]], 1.0)
    raises(ValueError, r"stiffness: must be a finite number of N/m >= 0", w.add_springs, [[0, 1]], np.nan)
    raises(ValueError, r"expected an array of shape \(M, 2\)", w.add_springs, [[0, 1, 2]], 1.0)


def test_unknown_names():
    raises(ValueError, r"unknown integrator 'rk5'; expected one of: euler, .*rk4", sprung.World, integrator="rk5")
    raises(ValueError, r"unknown dtype 'float16'", sprung.World, dtype="float16")
    raises(ValueError, r"dt: must be a positive finite number", sprung.World, dt=0.0)
    raises(ValueError, r"unknown force type 'gravityy'; expected one of: gravity", sprung.Force, type="gravityy")
    raises(ValueError, r"unknown damping model 'fast'", sprung.World, damping=0.1, damping_model="fast")
    w = oscillator()
    raises(ValueError, r"unknown integrator 'x'", setattr, w, "integrator", "x")
    raises(KeyError, r"no body called 'nope'", w.body, "nope")


def test_scene_keys_are_checked_by_the_scene_parser():
    w = sprung.World()
    raises(ValueError, r"add_cloth: colour: unknown key 'colour'; allowed keys: name, origin", w.add_cloth, width=4, height=4, spacing=0.1, colour="red")
    raises(TypeError, r"add_cloth: spacing: expected a number, found a string", w.add_cloth, width=4, height=4,
           spacing="wide")
    raises(ValueError, r"add_cloth: width: must be an integer >= 2", w.add_cloth, width=1, height=4, spacing=0.1)
    raises(ValueError, r"add_rope: .*end must differ from its start", w.add_rope, start=(0, 0, 0), end=(0, 0, 0))
    raises(ValueError, r"Wind: wind needs velocity", w.add_force, sprung.Wind())
    raises(ValueError, r"Force\(type='wind'\): wind needs velocity", w.add_force, sprung.Force(type="wind"))
    raises(ValueError, r"NBody: theta: .*give it with method = \"barnes_hut\"", w.add_force, sprung.NBody(theta=0.3))
    raises(ValueError, r"add_collider: .*unknown collider type 'cone'|expected one of: plane", w.add_collider, "cone")
    raises(ValueError, r"Gravity: g\[0\]: must be a finite number, found nan", w.add_force, sprung.Gravity((np.nan, 0, 0)))
    raises(TypeError, r"cannot be a scene value", w.add_force, sprung.Force(type="gravity", g=object()))
    w.add_cloth(width=3, height=3, spacing=0.1, name="c")
    raises(ValueError, r"a body called 'c' already exists", w.add_cloth, width=3, height=3, spacing=0.1, name="c")


def test_out_of_range_indices():
    w = oscillator()
    raises(IndexError, r"apply_impulse: particle index 7 is out of range \(there are 2 particles\)",
           w.apply_impulse, 7, (0, 1, 0))
    raises(IndexError, r"queue_teleport: particle index -1 is out of range", w.queue_teleport, -1, (0, 1, 0))
    raises(TypeError, r"queue_impulse: expected a particle index \(an integer\), got float", w.queue_impulse, 1.0, (0, 1, 0))
    raises(ValueError, r"step steps: must be at least 0, got -1", w.step, -1)
    raises(TypeError, r"step steps: expected an integer, got str", w.step, "10")
    raises(sprung.ModelFrozenError, r"only be loaded into a new, empty World", w._load_scene, "scenes/cloth.toml")
    raises(IndexError, r"index 2 is out of range", w.teleport, 2, (0, 1, 0))
    raises(IndexError, r"attach particles: particle index 9 is out of range", w.attach, [9])
    raises(IndexError, r"Control particles: particle index -1", w.add_force, sprung.Control(particles=[-1], force=(1, 0, 0)))
    raises(ValueError, r"impulse: must be finite", w.apply_impulse, 1, (np.nan, 0, 0))
    raises(ValueError, r"set_x: expected an array of shape \(2, 3\)", w.set_x, np.zeros((3, 3)))
    raises(ValueError, r"set_x: row 0 is not finite", w.set_x, np.full((2, 3), np.inf))


def test_model_is_frozen_after_build():
    w = oscillator()
    w.x  # builds
    raises(sprung.ModelFrozenError, r"add_particles: the model is already built", w.add_particles, np.zeros((1, 3)))
    raises(sprung.ModelFrozenError, r"already built", w.add_cloth, width=3, height=3, spacing=0.1)
    w.add_force(sprung.Gravity())   # forces are fine


def test_instability_names_step_and_particle():
    w = oscillator("symplectic_euler", dt=0.5, k=1e6)   # ω·dt = 500: blows up
    with pytest.raises(sprung.InstabilityError, match=r"(unstable|ran away) at step \d+ .*particle 1") as e:
        w.step(steps=10_000)
    err = e.value
    assert err.particle == 1 and err.step > 0 and err.quantity in ("position", "velocity", "runaway")
    assert isinstance(err, RuntimeError)
    w2 = oscillator("symplectic_euler", dt=0.5, k=1e6)
    with pytest.raises(sprung.InstabilityError) as e2:
        w2.run(steps=10_000, record_every=1)
    traj = e2.value.trajectory
    assert traj.status == "unstable" and 1 <= traj.frames < 10_000


def test_callback_errors_surface():
    w = oscillator()
    w.add_force(sprung.Callback(lambda t, x, v: np.zeros((5, 3))))
    raises(ValueError, r"callback force must return forces as an array of shape \(2, 3\).*shape \(5, 3\)", w.step, 3)

    def boom(t, x, v):
        raise RuntimeError("boom from Python")

    w2 = oscillator()
    w2.add_force(boom)
    raises(RuntimeError, r"boom from Python", w2.step, 3)
    raises(TypeError, r"Callback: expected a function", sprung.Callback, 3)
    raises(TypeError, r"add_force: expected a sprung.Force", w2.add_force, 3)


def test_batch_errors():
    a = oscillator()
    raises(ValueError, r"worlds 0 and 1 are the same World", sprung.Batch, [a, a])
    b = sprung.World()
    b.add_particle((0, 0, 0))
    raises(ValueError, r"different particle counts", lambda: sprung.Batch([a, b]).x)
