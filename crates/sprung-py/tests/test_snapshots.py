"""Snapshots and checkpoint files: rewinding and replaying gives the same bits, a saved
world loads and goes on bit for bit, and bad input is refused with a clear message."""

import numpy as np
import pytest

import sprung

from conftest import SCENES, oscillator


def steps_bits(w, n):
    w.step(n)
    return w.x.tobytes() + w.v.tobytes()


def test_rewind_and_replay_is_bit_identical():
    w = sprung.load_scene(SCENES / "tearing_cloth.toml")
    w.step(1000)
    s = w.snapshot()
    assert isinstance(s, bytes)
    first = steps_bits(w, 200)
    e1 = w.energy()
    w.restore(s)
    assert w.steps == 1000
    assert steps_bits(w, 200) == first
    assert w.energy() == e1


def test_save_and_load_go_on_bit_for_bit(tmp_path):
    w = sprung.load_scene(SCENES / "tearing_cloth.toml")
    w.step(1000)
    path = tmp_path / "cloth.ckpt"
    w.save(str(path))
    after = steps_bits(w, 200)
    back = sprung.World.load(path)
    assert back.steps == 1000
    assert back.integrator == w.integrator
    assert steps_bits(back, 200) == after
    # And a world saved after loading loads again.
    back.save(str(path))
    assert sprung.World.load(path).steps == 1200


def test_a_world_built_in_python_saves_and_loads_its_state(tmp_path):
    a = oscillator("verlet")
    a.step(37)
    path = tmp_path / "osc.ckpt"
    a.save(str(path))
    after = steps_bits(a, 50)
    with pytest.raises(ValueError, match=r"was saved from a World built in Python, not loaded from a scene: build the same World and call its load_state"):
        sprung.World.load(path)
    b = oscillator("verlet")
    b.load_state(str(path))
    assert b.steps == 37
    assert steps_bits(b, 50) == after


def test_a_world_with_callback_forces_refuses_save_but_snapshots(tmp_path):
    w = oscillator()
    w.add_force(sprung.Callback(lambda t, x, v: np.zeros_like(x)))
    with pytest.raises(ValueError, match=r"^save: this World has 1 Python callback force\(s\), which a file cannot hold; snapshot\(\) and restore\(\) keep its state in memory$"):
        w.save(str(tmp_path / "x.ckpt"))
    assert not (tmp_path / "x.ckpt").exists()
    s = w.snapshot()
    first = steps_bits(w, 20)
    w.restore(s)
    assert steps_bits(w, 20) == first


def test_bad_snapshots_and_files_are_refused(tmp_path):
    w = oscillator()
    w.step(3)
    s = w.snapshot()
    before = w.snapshot()
    with pytest.raises(ValueError, match=r"^snapshot layout: the data ends early"):
        w.restore(b"")
    with pytest.raises(ValueError, match=r"^snapshot end: 1 bytes follow the end of the data"):
        w.restore(s + b"\0")
    other = sprung.load_scene(SCENES / "tearing_cloth.toml")
    with pytest.raises(ValueError, match=r"^snapshot particles: has 280 particles but this world has 2$"):
        w.restore(other.snapshot())
    f32 = oscillator(dtype="float32")
    with pytest.raises(ValueError, match=r"^snapshot precision: is of 4-byte reals; this world is f64"):
        w.restore(f32.snapshot())
    assert w.snapshot() == before
    with pytest.raises(OSError, match=r"cannot read the checkpoint"):
        sprung.World.load(tmp_path / "missing.ckpt")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match=r"is not a sprung checkpoint \(it does not start with SPRUNGCK\)$"):
        sprung.World.load(junk)
    good = tmp_path / "good.ckpt"
    other.save(str(good))
    data = good.read_bytes()
    cut = tmp_path / "cut.ckpt"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"is truncated or corrupted: its checksum does not match"):
        sprung.World.load(cut)
    with pytest.raises(ValueError, match=r"the checkpoint was written for another scene"):
        sprung.load_scene(SCENES / "pendulum.toml").load_state(str(good))
