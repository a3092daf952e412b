"""Which integrator keeps a pendulum's energy? One world per integrator, run together in a
sprung.Batch (in parallel, in Rust), and the relative energy error of each plotted.

    python examples/python/integrators.py [--out out/python] [--duration 3]

Needs matplotlib (pip install matplotlib). The pendulum is scenes/pendulum.toml: a 1 kg bob
on a stiff spring (k = 10^4 N/m) released level with its pivot, under gravity.
"""

import argparse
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
    ap.add_argument("--duration", type=float, default=3.0)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    worlds = []
    for name in sprung.INTEGRATORS:
        w = sprung.load_scene(ROOT / "scenes" / "pendulum.toml")
        w.integrator = name
        worlds.append(w)
    trajs = sprung.Batch(worlds).run(duration=args.duration, record_every=10)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, tr in zip(sprung.INTEGRATORS, trajs):
        e = tr.energy["total"]
        err = np.abs(e - e[0]) / tr.energy_scale()
        label = f"{name} (order {sprung.integrator_info(name)['order']})"
        if tr.status != "ok":
            label += ", blew up"
        ax.semilogy(tr.t[1:], np.maximum(err[1:], 1e-16), label=label)
        print(f"{name:>17}: max |ΔE|/E = {err.max():.3e}  drift = {tr.energy_drift():+.3e}  [{tr.status}]")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|E(t) − E(0)| / energy scale")
    ax.set_title("Pendulum on a stiff spring: energy error by integrator (dt = 1 ms)")
    ax.set_ylim(1e-12, 1e3)
    ax.legend(fontsize=8, loc="upper left", ncol=2)
    fig.tight_layout()
    path = out / "integrators.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
