"""The user's path from Python against the command's benchmark, side by side in one run.

The benchmark cloth of `sprung bench cloth` (bench/cloth.toml, `scenes/bench_cloth.toml`) at
n x n, stepped through a Python `sprung.World` built four ways, and through
`sprung bench cloth` at the same settings, one after another, `--repeats` times, alternating:

  scene         sprung.load_scene("scenes/bench_cloth.toml"): the scene's settings
                (symplectic Euler, f32, energy books on)
  scene, off    the same with w.energy_tracking = False
  bench         World(integrator="symplectic_euler", dtype="float32", energy_tracking=False)
                with add_cloth: the settings docs/performance.md names as the benchmark's
  default       World() with add_cloth: leapfrog, float64, energy books on

and `sprung bench cloth --n N` with `--energy off` (the benchmark), `--energy on` (the
scene's books), and `--integrator leapfrog --precision f64 --energy on` (the default's
settings). Each measurement is the wall time per step of `steps` steps after one warm-up step,
building not timed; the table gives the median over the repeats and its ratio to the command
at the same settings.

    python3 bench/python_world.py --n 256 --steps 400 --repeats 3

It needs the Python package installed in the interpreter that runs it (a release build:
`pip install ./crates/sprung-py`) and target/release/sprung.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "scenes" / "bench_cloth.toml"


def cloth(w, n: int):
    """The benchmark cloth (ClothDesc::bench) on `w`, with gravity."""
    import sprung

    w.add_cloth(width=n, height=n, spacing=0.01, particle_mass=0.001, radius=0.0, origin=(0.0, 0.0, 0.0),
                plane="xz", structural={"stiffness": 50.0, "damping": 0.01},
                shear={"stiffness": 20.0, "damping": 0.005}, bending={"stiffness": 5.0, "damping": 0.0},
                pins="corners_first_row")
    w.add_force(sprung.Gravity((0.0, -9.81, 0.0)))
    return w


def python_world(how: str, n: int):
    import sprung

    dt = 1.0 / 600.0
    if how in ("scene", "scene, off"):
        text = SCENE.read_text().replace("width = 256", f"width = {n}").replace("height = 256", f"height = {n}")
        w = sprung.Scene.from_text(text, str(SCENE)).build()
        if how == "scene, off":
            w.energy_tracking = False
        return w
    if how == "bench":
        return cloth(sprung.World(integrator="symplectic_euler", dt=dt, dtype="float32",
                                  energy_tracking=False), n)
    if how == "default":
        return cloth(sprung.World(dt=dt), n)
    raise ValueError(how)


def time_python(how: str, n: int, steps: int) -> float:
    w = python_world(how, n)
    w.step()  # builds, and the first step
    t0 = time.perf_counter()
    w.step(steps)
    return (time.perf_counter() - t0) / steps


def time_command(sprung: Path, n: int, steps: int, extra: list[str]) -> float:
    cmd = [str(sprung), "bench", "cloth", "--n", str(n), "--steps", str(steps + 1), "--json", *extra]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    row = [json.loads(line) for line in out.splitlines() if line.strip().startswith("{")][-1]
    return float(row["ms_per_step"]) / 1e3


PAIRS = [
    ("scene", ["--dt", str(1.0 / 600.0), "--energy", "on"], "sprung bench cloth --energy on"),
    ("scene, off", ["--dt", str(1.0 / 600.0), "--energy", "off"], "sprung bench cloth --energy off"),
    ("bench", ["--dt", str(1.0 / 600.0), "--energy", "off"], "sprung bench cloth --energy off"),
    ("default", ["--dt", str(1.0 / 600.0), "--integrator", "leapfrog", "--precision", "f64", "--energy", "on"],
     "sprung bench cloth --integrator leapfrog --precision f64 --energy on"),
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=256)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sprung", default=str(Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release" / "sprung"))
    args = ap.parse_args()
    sprung_bin = Path(args.sprung)
    if not sprung_bin.exists():
        print(f"no sprung binary at {sprung_bin}: cargo build --release -p sprung-cli", file=sys.stderr)
        return 2
    try:
        import sprung  # noqa: F401
    except ImportError:
        print("the sprung Python package is not installed here: pip install ./crates/sprung-py", file=sys.stderr)
        return 2
    times: dict[str, list[float]] = {}
    for r in range(args.repeats):
        for how, extra, label in PAIRS:
            times.setdefault(how, []).append(time_python(how, args.n, args.steps))
            times.setdefault(label, []).append(time_command(sprung_bin, args.n, args.steps, extra))
            print(f"[python_world] repeat {r + 1}: {how} {1e3 * times[how][-1]:.3f} ms/step, "
                  f"{label} {1e3 * times[label][-1]:.3f} ms/step", file=sys.stderr)
    print(f"| Python World ({args.n}², {args.steps} steps, median of {args.repeats}) | ms/step | "
          f"the command at the same settings | ms/step | ratio |")
    print("|---|---:|---|---:|---:|")
    for how, _, label in PAIRS:
        p, c = statistics.median(times[how]), statistics.median(times[label])
        print(f"| {how} | {1e3 * p:.3f} | `{label}` | {1e3 * c:.3f} | {p / c:.2f}× |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
