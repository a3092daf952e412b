"""Taichi: the cloth of bench/cloth.toml in the style of Taichi's own cloth examples.

Model: identical to cloth.toml. Written the way Taichi's cloth examples are (a
`ti.Vector.field` over the (i, j) grid, one `@ti.kernel` per step whose struct-for over the
particles gathers the force of each spring offset of a static list), on `ti.cpu` with
`cpu_max_num_threads` threads (default 2, this machine's cores).

Differences: a particle-centric gather, so each spring is evaluated twice (once from each
end; no atomics, the force on a is accumulated only by a), and the rest lengths are
|offset|·spacing (equal to the initial lengths, the cloth starts flat). The force is stored in
its own field and applied in a second loop (Taichi's example updates v inside the force loop,
which races with the neighbours' reads of v for the damping); so the step is exactly
symplectic Euler. Default precision f32 (Taichi's default_fp), `--precision f64` for the
double-precision check.

Run: python3 bench/peers/taichi.py [--sizes 64,128] [--steps 1000] [--threads 2] [--precision f32]
"""

import importlib.util
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_bench_common", Path(__file__).with_name("_common.py"))
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)  # loaded by path: this folder must stay off sys.path (taichi.py)

PACKAGES = ["taichi==1.7.4"]
ENGINE = "taichi"


def main() -> int:
    def extra(ap):
        ap.add_argument("--threads", type=int, default=None, help="cpu_max_num_threads (default 2)")
        ap.add_argument("--precision", default="f32", choices=["f32", "f64"])

    args, cfg = C.peer_args("The cloth benchmark in Taichi (ti.cpu).", extra)
    threads = args.threads or int(cfg.get("taichi", {}).get("threads", 2))
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        C.error_rows(ENGINE, None, args.sizes, args.steps, err, threads=threads, precision=args.precision)
        return 0
    try:
        import taichi as ti

        fp = ti.f32 if args.precision == "f32" else ti.f64
        ti.init(arch=ti.cpu, cpu_max_num_threads=threads, default_fp=fp, offline_cache=True,
                log_level=ti.WARN)
        version = ".".join(str(p) for p in ti.__version__)
    except Exception as e:  # noqa: BLE001
        C.error_rows(ENGINE, C.pkg_version("taichi"), args.sizes, args.steps, f"ti.init failed: {e}",
                     threads=threads, precision=args.precision)
        return 0
    warmup = int(cfg.get("warmup", {}).get("steps", 20))

    def one(n):
        return simulate(ti, fp, C.build_cloth(n, cfg), cfg, args.steps, warmup, threads,
                        args.precision, version)

    return C.run_sizes(ENGINE, version, args.sizes, args.steps, one, threads=threads,
                       precision=args.precision)


def simulate(ti, fp, cloth, cfg, steps, warmup, threads, prec, version):
    import numpy as np

    n = cloth.n
    h = cloth.spacing
    # every spring seen from one end: (di, dj, k, kd, rest), both directions of each family
    offsets = []
    for name, offs in C.family_offsets().items():
        p = cfg["springs"][name]
        for di, dj in offs:
            for s in (1, -1):
                rest = h * (di * di + dj * dj) ** 0.5
                offsets.append((s * di, s * dj, float(p["stiffness"]), float(p["damping"]), rest))

    x = ti.Vector.field(3, dtype=fp, shape=(n, n))  # x[i, j]
    v = ti.Vector.field(3, dtype=fp, shape=(n, n))
    f = ti.Vector.field(3, dtype=fp, shape=(n, n))
    inv_m = ti.field(dtype=fp, shape=(n, n))
    gravity = ti.Vector(list(cloth.gravity), dt=fp)
    dt = cloth.dt
    mass = cloth.mass

    @ti.kernel
    def substep():
        for I in ti.grouped(x):
            force = ti.Vector([0.0, 0.0, 0.0], dt=fp)
            if inv_m[I] > 0:
                force = gravity * mass
                for s in ti.static(range(len(offsets))):
                    di, dj, k, kd, rest = ti.static(offsets[s])
                    J = I + ti.Vector([di, dj])
                    if 0 <= J[0] < n and 0 <= J[1] < n:
                        d = x[J] - x[I]
                        length = d.norm()
                        dhat = d / length
                        force += (k * (length - rest) + kd * dhat.dot(v[J] - v[I])) * dhat
            f[I] = force
        for I in ti.grouped(x):
            v[I] += dt * inv_m[I] * f[I]
            x[I] += dt * v[I]

    npdt = np.float32 if prec == "f32" else np.float64
    # x0 is indexed j*n + i; the fields are [i, j]
    x0 = cloth.x0.reshape(n, n, 3).transpose(1, 0, 2).astype(npdt).copy()
    w = np.full((n, n), 1.0 / mass, dtype=npdt)
    for p in cloth.pinned:
        w[p % n, p // n] = 0.0
    inv_m.from_numpy(w)

    def reset():
        x.from_numpy(x0)
        v.from_numpy(np.zeros_like(x0))
        f.from_numpy(np.zeros_like(x0))

    reset()
    for _ in range(warmup):  # compiles the kernel (JIT); then start again from the initial state
        substep()
    ti.sync()
    reset()
    seconds = C.timed(substep, steps, sync=ti.sync)
    xf = x.to_numpy()
    corners = [(c % n, c // n) for c in cloth.corners]
    y0 = [float(x0[i, j, 1]) for i, j in corners]
    y1 = [float(xf[i, j, 1]) for i, j in corners]
    return C.row(
        ENGINE, version, n, steps, seconds=seconds, sag_m=C.sag(y0, y1), threads=threads,
        precision=prec,
        note="ti.cpu, one kernel per step: struct-for gather over 12 static spring offsets",
    )


if __name__ == "__main__":
    sys.exit(C.guard(ENGINE, main))
