"""Everything the core has is reachable from Python: forces, builders, contact, control, events."""

import numpy as np
import pytest

import sprung
from conftest import SCENES

# One table of keys for each force type (control is given by particles, below). A force type
# added to the core and the scene format must get an entry here: the test below fails until then.
SAMPLE_KEYS = {
    "gravity": {"g": (0.0, -9.81, 0.0)},
    "drag": {"linear": 0.1},
    "nbody": {"G": 1.0, "softening": 0.01, "method": "barnes_hut", "theta": 0.5},
    "wind": {"velocity": (2.0, 0.0, 0.0), "gusts": [{"amplitude": (0, 0, 1), "frequency": 0.5}]},
    "buoyancy": {"surface": 0.0, "density": 1000.0},
    "electric": {"E": (0.0, 0.0, 1.0), "coulomb": {"k": 1.0, "softening": 0.01}},
    "magnetic": {"B": (0.0, 1.0, 0.0), "dipoles": [{"position": (0, -1, 0), "moment": (0, 1, 0)}]},
    "air_drag": {"density": 1.2, "drag_coefficient": 0.47},
}


def test_python_exposes_every_scene_force_type():
    assert sorted(sprung.FORCE_TYPES) == sorted(sprung.SCENE_FORCE_TYPES)


@pytest.mark.parametrize("ty", sprung.FORCE_TYPES)
def test_each_force_type_has_a_class_and_steps(ty):
    cls = sprung.force_class(ty)
    assert issubclass(cls, sprung.Force) and cls.type == ty
    assert getattr(sprung, cls.__name__) is cls
    w = sprung.World(integrator="boris", dt=1e-3)
    w.add_particles(x=np.random.default_rng(0).normal(size=(6, 3)), mass=1.0, charge=1e-3, radius=0.05)
    if ty == "control":
        w.add_force(sprung.Control(particles=[0, 1], force=(1.0, 0.0, 0.0)))
        w.add_force(sprung.Force(type="control", particles=[2], keyframes=[[0, 0, 0, 0], [1, 0, 1, 0]]))
    else:
        assert ty in SAMPLE_KEYS, f"add sample keys for the new force type '{ty}'"
        w.add_force(cls(**SAMPLE_KEYS[ty]))
        w.add_force(sprung.Force(type=ty, **SAMPLE_KEYS[ty]))   # the generic path
    w.step(steps=20)
    assert np.isfinite(w.x).all()


def test_force_objects():
    assert sprung.Gravity().table() == {"type": "gravity"}
    assert sprung.Force(type="drag", linear=0.5) == sprung.Drag(linear=0.5)
    assert "Wind" in repr(sprung.Wind(velocity=(1, 0, 0)))


def test_every_builder():
    w = sprung.World(dt=1e-4)
    rope = w.add_rope(start=(0, 2, 0), end=(1, 2, 0), segments=8, bending={"stiffness": 2.0}, pin=["start"],
                      break_strain=0.5)
    cloth = w.add_cloth(width=5, height=4, spacing=0.1, origin=(0, 1, 0), shear=(100.0, 0.1),
                        bending=10.0, pins="corners_first_row")
    lat = w.add_lattice(origin=(2, 0, 0), size=(3, 3, 3), spacing=0.1, structural=500.0, shear=200.0,
                        pins=["y_min"])
    tri = w.add_mesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                     triangles=[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], structural=(200.0, 0.5),
                     pressure={"nrt": 1.0, "ambient": "rest"})
    tet = w.add_mesh(vertices=[[5, 0, 0], [6, 0, 0], [5, 1, 0], [5, 0, 1]], tetrahedra=[[0, 1, 2, 3]])
    obj = w.add_mesh(path=str(SCENES / "meshes" / "icosphere.obj"), scale=0.2, offset=(0, 3, 0)) \
        if (SCENES / "meshes" / "icosphere.obj").exists() else None
    hair = w.add_hair(strands=3, segments=4, length=0.2, line={"start": (0, 0, 1), "end": (1, 0, 1)},
                      curl={"radius": 0.01, "turns": 2}, keyframes=[[0, 0, 0, 0], [1, 0.1, 0, 0]])
    w.set_spring_limits(cloth, family="structural", yield_strain=0.1, creep_rate=1.0)
    # Each kind the scene format has is built above; a new one must be added here.
    assert set(sprung.SOFT_BODY_TYPES) == {"lattice", "mesh"}
    assert [b.name for b in w.bodies][:4] == ["rope0", "cloth0", "soft0", "mesh0"]
    assert rope.count == 9 and cloth.shape == [5, 4] and lat.count == 27 and tri.kind == "mesh"
    assert tet.count == 4 and hair.count == 15 and hair.kind == "hair"
    assert obj is None or obj.kind == "mesh"
    assert w.pinned[rope.first] and w.pinned[cloth.index((4, 0))] and w.pinned[lat.index((1, 0, 1))]
    w.add_force(sprung.Gravity())
    w.step(steps=20)
    assert np.isfinite(w.x).all()


def test_contact_attachments_events_and_explosions():
    w = sprung.World(integrator="symplectic_euler", dt=1e-3)
    w.add_particles(x=[[0, 1, 0], [0.5, 1, 0], [1, 1, 0], [2, 2, 0]], mass=0.1, radius=0.05)
    for kind, keys in [("plane", {"point": (0, 0, 0), "normal": (0, 1, 0), "restitution": 0.5}),
                       ("sphere", {"center": (5, 0, 0), "radius": 1.0}),
                       ("box", {"center": (-5, 0, 0), "half_extents": (1, 1, 1), "rotation": (0, 45, 0)}),
                       ("capsule", {"a": (0, 0, 5), "b": (1, 0, 5), "radius": 0.2, "friction": 0.3})]:
        w.add_collider(kind, **keys)
    # Each type the scene format has is used here; a new one must be added to this test.
    assert set(sprung.COLLIDER_TYPES) == {"plane", "sphere", "box", "capsule"}
    assert set(sprung.ATTACHMENT_TYPES) == {"point", "particle", "path"}
    assert set(sprung.EVENT_TYPES) == {"impulse", "teleport", "explosion"}
    w.set_collisions(thickness=0.01, iterations=2)
    w.attach([3])                                    # pinned where it is
    w.attach([2], to=1)
    w.attach(particles=[0], path=[[0, 0, 0, 0], [1, 0.5, 0, 0]], release=0.5)
    w.schedule_impulse(0.1, (0, 1, 0), particles=[1])
    w.schedule_teleport(0.2, (0.01, 0, 0), particles=[1])
    w.add_explosion(centre=(0, 0, 0), time=0.3, speed=10.0, strength=0.01)
    w.add_force(sprung.Gravity())
    w.step(steps=1000)
    assert w.x[0, 1] >= 0.0499 and np.isfinite(w.x).all()
    assert np.allclose(w.x[3], [2, 2, 0])
    w.set_collisions(False)
    w.queue_impulse(1, (0, 0.1, 0))
    w.queue_teleport(1, (0, 0.01, 0))
    w.step()
    assert w.contact_dissipated >= 0.0 and w.adds_energy


def test_forces_after_build_and_callback():
    w = sprung.World(integrator="rk4", dt=1e-3)
    w.add_particle((0, 0, 0), mass=2.0)
    w.step()                                         # built now
    w.add_force(lambda t, x, v: np.tile([2.0, 0.0, 0.0], (len(x), 1)))  # 1 m/s² along x
    w.add_force(sprung.Control(particles=[0], force=(0.0, 2.0, 0.0)))
    w.step(steps=1000)
    np.testing.assert_allclose(w.x[0], [0.5, 0.5, 0.0], rtol=1e-9, atol=1e-12)
    assert w.energy()["injected"] == pytest.approx(w.energy()["kinetic"], rel=1e-3)


@pytest.mark.parametrize("path", sorted(SCENES.glob("*.toml")), ids=lambda p: p.stem)
def test_every_scene_loads_and_steps(path):
    w = sprung.load_scene(path)
    info = w.scene_info
    assert info["name"] and info["steps"] >= 1
    w.step(steps=2)
    assert np.isfinite(w.x).all()


def test_game_loop_and_what_a_world_holds():
    w = sprung.World(integrator="symplectic_euler", dt=0.01, damping=0.1)
    w.add_particles(x=[[0, 0, 0], [1, 0, 0]], pinned=[True, False])
    w.add_springs([[0, 1]], stiffness=10.0)
    w.add_force(sprung.Gravity())
    w.add_force(sprung.Control(particles=[1], force=(0, 1, 0)))
    f = w.advance_frame(0.035)
    assert f["steps"] == 3 and f["alpha"] == pytest.approx(0.5) and f["dropped"] == 0
    assert w.steps == 3 and w.interpolated_x(f["alpha"]).shape == (2, 3)
    f = w.advance_frame(1.0, max_steps_per_frame=4)
    assert f["steps"] == 4 and f["dropped"] > 0.9
    assert w.forces == ["spring", "gravity", "control"]
    assert w.damping == {"model": "exact", "drag": 0.1}
    w.add_collider("plane", name="floor")
    w.attach([0])
    assert w.colliders == [{"name": "floor", "type": "plane", "moving": False}]
    assert w.attachments == [{"particle": 0, "type": "point", "release": None, "active": True}]
    assert w.collisions is None
    w.set_collisions(thickness=0.01)
    assert w.collisions["thickness"] == 0.01
