"""A cloth pinned at two corners falls and swings: built in Python, run, saved to
trajectory .npz, and drawn (side views of a few frames and the energy account).

    python examples/python/cloth.py [--out out/python] [--duration 2]

Needs matplotlib (pip install matplotlib).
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
    ap.add_argument("--duration", type=float, default=2.0)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    w = sprung.World(integrator="symplectic_euler", dt=2.5e-4, dtype="float32", damping=0.2)
    n = 24
    cloth = w.add_cloth(width=n, height=n, spacing=0.05, origin=(-0.575, 1.5, -0.3), plane="xz",
                        particle_mass=0.005, structural=(5000.0, 1.5), shear=(1000.0, 0.3),
                        bending=(50.0, 0.05), pins=[0, n - 1])
    w.add_force(sprung.Gravity())
    traj = w.run(duration=args.duration, record_every=80)
    npz = out / "cloth.npz"
    traj.to_npz(npz)
    print(f"{cloth.count} particles, {w.n_springs} springs, {traj.frames} frames -> {npz}")

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    picks = np.linspace(0, traj.frames - 1, 5).astype(int)
    for k, f in enumerate(picks):
        grid = traj.x[f, cloth.slice].reshape(n, n, 3)
        c = plt.cm.viridis(k / max(len(picks) - 1, 1))
        for i in range(0, n, n // 6):           # columns: particles (i, 0..n-1), along z at t = 0
            a.plot(grid[:, i, 2], grid[:, i, 1], color=c, lw=0.8)
        a.plot([], [], color=c, label=f"t = {traj.t[f]:.2f} s")
    a.set_xlabel("z (m)")
    a.set_ylabel("y (m)")
    a.set_aspect("equal")
    a.set_title("side view (every 4th column)")
    a.legend(fontsize=8)
    e = traj.energy
    for name in ("kinetic", "spring", "gravity", "dissipated", "balance"):
        if name in e:
            b.plot(traj.t, e[name] - (e[name][0] if name in ("gravity", "balance") else 0), label=name)
    b.set_xlabel("t (s)")
    b.set_ylabel("J (gravity, balance: change)")
    b.set_title("energy")
    b.legend(fontsize=8)
    fig.tight_layout()
    path = out / "cloth.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
