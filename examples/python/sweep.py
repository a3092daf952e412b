"""A parameter sweep: the oscillator scene for every (dt, stiffness), energy drift and
largest energy error of each, as a table and a heat map. Runs on threads, or on Ray with
--ray (pip install 'sprung[ray]').

    python examples/python/sweep.py [--out out/python] [--integrator leapfrog] [--ray]

Needs matplotlib (pip install matplotlib); pandas makes the table a DataFrame.
"""

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sprung  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "out" / "python"))
    ap.add_argument("--integrator", default="symplectic_euler", choices=sprung.INTEGRATORS)
    ap.add_argument("--ray", action="store_true", help="run on Ray (ray.init() on this machine)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    dts = [2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3]
    ks = [10.0, 40.0, 160.0, 640.0, 2560.0, 10240.0, 40960.0, 163840.0]   # ω·dt up to 3.2: some blow up
    scene = sprung.Scene.from_file(ROOT / "scenes" / "oscillator.toml").with_values({"integrator": args.integrator})
    rows = sprung.sweep(scene, {"dt": dts, "stiffness": ks}, metric=["energy_drift", "max_energy_error"],
                        duration=2.0, backend="ray" if args.ray else "local", as_frame=False)
    print(f"{'dt':>8} {'k':>8} {'ω·dt':>6} {'drift':>10} {'max error':>10}  status")
    grid = np.full((len(ks), len(dts)), np.nan)
    for r in rows:
        wdt = math.sqrt(r["stiffness"]) * r["dt"]
        print(f"{r['dt']:8.1e} {r['stiffness']:8.0f} {wdt:6.2f} {r['energy_drift']:+10.2e} "
              f"{r['max_energy_error']:10.2e}  {r['status']}")
        grid[ks.index(r["stiffness"]), dts.index(r["dt"])] = r["max_energy_error"]

    fig, ax = plt.subplots(figsize=(7, 4.5))
    im = ax.imshow(np.log10(np.maximum(grid, 1e-16)), origin="lower", cmap="magma", aspect="auto")
    ax.set_xticks(range(len(dts)), [f"{d:g}" for d in dts])
    ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
    ax.set_xlabel("dt (s)")
    ax.set_ylabel("stiffness (N/m)")
    ax.set_title(f"{args.integrator}: log10 largest energy error (white: blew up)")
    fig.colorbar(im, ax=ax)
    fig.tight_layout()
    path = out / "sweep.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
