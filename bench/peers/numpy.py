"""NumPy: the cloth of bench/cloth.toml as plain vectorised NumPy, the floor any user could write.

Model: identical to the one stated in cloth.toml (the same springs, the same damping along
the spring, the same symplectic Euler), with whole-array operations per step: gather both
ends of every spring, compute the forces, scatter them back with np.bincount (one call per
component over the concatenated ends), then v += dt*f/m, x += dt*v. Pinned particles have
inverse mass 0.

Differences: none in the model. In f32 the positions, velocities and spring forces are
float32, but np.bincount sums in float64 (the per-particle totals are rounded back to
float32), so f32 results are not bit-identical to a pure-f32 engine. Single-threaded: NumPy's
element-wise kernels and bincount run on one core.

Run: python3 bench/peers/numpy.py [--sizes 64,128] [--steps 1000] [--precision f32|f64|both]
(bench/cloth.py runs it once per precision of cloth.toml [numpy] precisions)
"""

import importlib.util
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_bench_common", Path(__file__).with_name("_common.py"))
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)  # loaded by path: this folder must stay off sys.path (numpy.py)

PACKAGES = ["numpy>=1.26"]
ENGINE = "numpy"


def main() -> int:
    def extra(ap):
        ap.add_argument("--precision", default="f32", help="f32, f64, or both (two rows per size)")

    args, cfg = C.peer_args("The cloth benchmark in plain NumPy.", extra)
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        C.error_rows(ENGINE, None, args.sizes, args.steps, err, threads=1)
        return 0
    import numpy as np

    version = np.__version__
    if args.precision == "both":
        precisions = ["f32", "f64"]
    else:
        precisions = [p.strip() for p in args.precision.split(",")]
    warmup = int(cfg.get("warmup", {}).get("steps", 20))

    def one(n):
        cloth = C.build_cloth(n, cfg)
        rows = []
        for prec in precisions:
            rows.append(simulate(np, cloth, args.steps, warmup, prec, version))
        return rows

    return C.run_sizes(ENGINE, version, args.sizes, args.steps, one, threads=1)


def simulate(np, cloth, steps, warmup, prec, version):
    dtype = {"f32": np.float32, "f64": np.float64}[prec]
    N = cloth.particles
    a = cloth.a.astype(np.intp)
    b = cloth.b.astype(np.intp)
    ends = np.concatenate([a, b])
    rest = cloth.rest.astype(dtype)
    k = cloth.k.astype(dtype)
    kd = cloth.kd.astype(dtype)
    dt = dtype(cloth.dt)
    inv_m = np.full(N, 1.0 / cloth.mass, dtype=dtype)
    inv_m[cloth.pinned] = 0
    # gravity as an acceleration on the free particles only
    g = np.asarray(cloth.gravity, dtype=dtype)[None, :] * (inv_m[:, None] > 0)
    inv_m_col = inv_m[:, None]

    def fresh():
        return cloth.x0.astype(dtype), np.zeros((N, 3), dtype=dtype)

    x, v = fresh()

    def step():
        nonlocal x, v
        d = x[b] - x[a]
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        dhat = d / length[:, None]
        rel = np.einsum("ij,ij->i", dhat, v[b] - v[a])
        mag = k * (length - rest) + kd * rel
        fa = dhat * mag[:, None]  # force on end a; -fa on end b
        f = np.empty((N, 3), dtype=dtype)
        for c in range(3):
            w = np.concatenate([fa[:, c], -fa[:, c]])
            f[:, c] = np.bincount(ends, weights=w, minlength=N)
        v += dt * (f * inv_m_col + g)
        x += dt * v

    for _ in range(warmup):  # page in the arrays, warm the caches; then start again
        step()
    x, v = fresh()
    seconds = C.timed(step, steps)
    y0 = [float(cloth.x0[c, 1]) for c in cloth.corners]
    y1 = [float(x[c, 1]) for c in cloth.corners]
    return C.row(
        ENGINE, version, cloth.n, steps, seconds=seconds, sag_m=C.sag(y0, y1), threads=1,
        precision=prec,
        note="vectorised NumPy, np.bincount scatter" + (" (sums in f64)" if prec == "f32" else ""),
    )


if __name__ == "__main__":
    sys.exit(C.guard(ENGINE, main))
