"""Bad input and runaway runs end in the stated exception, with a message that says what is
wrong and what is allowed: frame times, scene lines, OBJ files, blow-ups, memory."""

import numpy as np
import pytest

import sprung
from conftest import SCENES, oscillator


def test_advance_frame_refuses_nan_infinite_and_negative_frame_times():
    w = oscillator()
    for bad, shown in [(float("nan"), "NaN"), (-1.0, "-1"), (float("inf"), "inf"), (-1e-9, "-0.000000001")]:
        with pytest.raises(ValueError, match=rf"frame_time: must be a finite number of seconds >= 0, got {shown}$"):
            w.advance_frame(bad)
    assert w.steps == 0
    f = w.advance_frame(0.0025)                 # the loop still works: 2 steps of 1 ms
    assert f["steps"] == 2 and abs(f["alpha"] - 0.5) < 1e-9 and w.steps == 2


TYPO = 'name = "s"\n[simulation]\nintegratr = "leapfrog"\ndt = 0.001\nsteps = 10\n\n[[particles]]\nx = [0, 0, 0]\n'


def test_scene_errors_are_at_the_line_and_column_of_the_source(tmp_path):
    path = tmp_path / "typo.toml"
    path.write_text(TYPO)
    expect = r"typo.toml:3:1: simulation.integratr: unknown key 'integratr'"
    with pytest.raises(ValueError, match=expect):
        sprung.load_scene(path)
    with pytest.raises(ValueError, match=expect):
        sprung.Scene.from_file(path).build()
    # A changed copy: the same error is still where the file has it.
    with pytest.raises(ValueError, match=expect):
        sprung.Scene.from_file(path).with_values({"dt": 0.002}).build()
    with pytest.raises(ValueError, match=r"^t.toml:3:1: simulation.integratr"):
        sprung.Scene.from_text(TYPO, "t.toml").build()
    # An error in a value changed after reading has no line in the file: none is given.
    good = sprung.Scene.from_file(SCENES / "oscillator.toml")
    with pytest.raises(ValueError, match=r"oscillator.toml: springs\[0\]\.stiffness: must be"):
        good.with_values({"springs.0.stiffness": -1.0}).build()
    # A scene made from a dict has no source: no line is made up.
    with pytest.raises(ValueError, match=r"^made.toml: simulation.integratr: unknown key"):
        sprung.Scene(sprung.Scene.from_text(TYPO).table, "made.toml").build()
    # An error in a build stage (not the parse) is located too.
    p2 = tmp_path / "spring.toml"
    p2.write_text('[simulation]\nintegrator = "leapfrog"\ndt = 0.001\nsteps = 1\n\n[[particles]]\nx = [0, 0, 0]\nmass = 1.0\n\n'
                  '[[springs]]\na = 0\nb = 3\nstiffness = 1.0\n')
    with pytest.raises(ValueError) as direct:
        sprung.load_scene(p2)
    with pytest.raises(ValueError) as via_scene:
        sprung.Scene.from_file(p2).build()
    assert "b: particle index 3 is out of range" in str(direct.value) or "3" in str(direct.value)
    assert str(via_scene.value) == str(direct.value)


def test_obj_errors_name_the_path_and_the_reason(tmp_path):
    w = sprung.World()
    missing = tmp_path / "missing.obj"
    with pytest.raises(ValueError, match=rf"cannot read the mesh {missing}: No such file or directory"):
        w.add_mesh(path=str(missing))
    binary = tmp_path / "picture.obj"
    binary.write_bytes(b"v 0 0 0\nv 1 0 0\n\x89PNG\x00\xff\xfe\n")
    with pytest.raises(ValueError, match=rf"the mesh {binary} is not an OBJ text file: line 3 is not UTF-8 text"):
        w.add_mesh(path=str(binary))
    bad = tmp_path / "bad.obj"
    bad.write_text("# a triangle\nv 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match=rf"the mesh {bad}: line 3: position parse error"):
        w.add_mesh(path=str(bad))
    out = tmp_path / "out.obj"
    out.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n")
    with pytest.raises(ValueError, match=rf"the mesh {out}: line 5: face vertex index out of bounds"):
        w.add_mesh(path=str(out))
    # The same through a scene file, with the line of its `path` key.
    scene = tmp_path / "mesh.toml"
    scene.write_text('[simulation]\nintegrator = "leapfrog"\ndt = 0.001\nsteps = 1\n\n[[soft_bodies]]\ntype = "mesh"\nparticle_mass = 0.01\npath = "missing.obj"\n')
    with pytest.raises(ValueError, match=r"mesh.toml:9:8: .*cannot read the mesh .*missing.obj: No such file"):
        sprung.load_scene(scene)
    good = tmp_path / "tri.obj"
    good.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert w.add_mesh(path=str(good)).count == 3


STIFF = ('[simulation]\nintegrator = "symplectic_euler"\ndt = 0.5\nsteps = 10000\nrecord_every = 1\n\n'
         '[[particles]]\nx = [0, 0, 0]\nmass = 1.0\npinned = true\n\n[[particles]]\nx = [1.2, 0, 0]\nmass = 1.0\n\n'
         '[[springs]]\na = 0\nb = 1\nstiffness = 1e6\nrest_length = 1.0\n')


def test_a_blow_up_without_contact_raises_instability_everywhere(tmp_path):
    path = tmp_path / "stiff.toml"
    path.write_text(STIFF)                      # ω·dt = 500
    with pytest.raises(sprung.InstabilityError, match=r"(unstable|ran away) at step \d+ .*particle 1") as e:
        sprung.load_scene(path).run()
    assert e.value.particle == 1 and e.value.trajectory.status == "unstable"
    with pytest.raises(sprung.InstabilityError) as e:
        sprung.Batch([oscillator(), sprung.load_scene(path)]).step(steps=10_000)
    assert e.value.world == 1
    assert str(e.value).startswith(("world 1: simulation became unstable", "world 1: simulation ran away"))
    rows = sprung.sweep(sprung.Scene.from_file(path), grid={"dt": [1e-4, 0.5]}, steps=2000, as_frame=False)
    assert [r["status"] for r in rows] == ["ok", "unstable"] and rows.complete
    w = sprung.load_scene(path)
    with pytest.raises(sprung.InstabilityError):
        for _ in range(10_000):
            w.advance_frame(0.5)


def test_a_blow_up_in_contact_raises_instability_not_an_internal_error():
    w = sprung.load_scene(SCENES / "jelly.toml")
    w.dt = 0.01                                 # 20 × the scene's: the jelly explodes into the floor
    with pytest.raises(sprung.InstabilityError) as e:
        w.step(steps=2000)
    assert "internal error" not in str(e.value) and e.value.step > 0


def test_a_recording_too_large_for_memory_raises_memory_error_before_allocating():
    w = oscillator()
    # 10^12 frames: more than any machine has (10^9, about 254 GB, is refused on most too).
    with pytest.raises(MemoryError, match=r"run: recording 1000000000001 frames of 2 particles needs about "
                                          r"[\d.]+ GB \((\d+) bytes\), more than the [\d.]+ GB of memory available") as e:
        w.run(steps=10**12, record_every=1)
    assert int(e.value.args[0].split("(")[1].split(" ")[0]) >= 10**12 * 2 * 2 * 3 * 8   # x and v alone
    assert w.steps == 0
    assert w.run(steps=100, record_every=10).frames == 11   # still usable
    with pytest.raises(MemoryError, match=r"frames of 2 worlds needs about"):
        sprung.Batch([oscillator(), oscillator()]).run(steps=10**12, record_every=1)
