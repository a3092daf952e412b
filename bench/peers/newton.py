"""Newton (NVIDIA's Warp-based engine): the cloth of bench/cloth.toml with SolverSemiImplicit on the CPU.

Model: built with newton.ModelBuilder from particles (`add_particle`, mass 0 = the two pins,
which Newton treats as kinematic: no gravity, never moved) and damped springs (`add_spring`,
rest length = initial length). Newton's spring kernel (eval_spring) is the same force as
cloth.toml's: f = [ke(|d| − l) + kd·d̂·(v_b − v_a)]·d̂. SolverSemiImplicit integrates
v += dt·(f/m + g), x += dt·v: symplectic Euler. Device "cpu" (warp's CPU backend: each
kernel launch runs on one thread), float32.

Differences: particle radius 0, so Newton builds no particle hash grid and computes no
particle-particle contacts (cloth.toml has no collisions); no shapes, no triangles, so no
contact or FEM kernels either. Newton clamps particle speeds at particle_max_velocity
(1e5 m/s: never reached here). Each step is one solver.step (several kernel launches from
Python) plus state.clear_forces and a swap of the two states, as in Newton's examples.
Build time (1 Python call per particle and per spring) and warp's kernel compilation (on the
warm-up steps) are excluded from the timing.

Run: python3 bench/peers/newton.py [--sizes 64,128] [--steps 1000]
"""

import importlib.util
import sys
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_bench_common", Path(__file__).with_name("_common.py"))
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)  # loaded by path: this folder must stay off sys.path (newton.py)

PACKAGES = ["newton==1.8.0", "warp-lang==1.19.0"]
ENGINE = "newton"


def main() -> int:
    args, cfg = C.peer_args("The cloth benchmark in Newton (SolverSemiImplicit, device cpu).")
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        C.error_rows(ENGINE, None, args.sizes, args.steps, err, threads=1, precision="f32")
        return 0
    try:
        import warp as wp

        wp.config.quiet = True
        import newton

        wp.init()
        version = f"{newton.__version__} (warp {wp.__version__})"
    except Exception as e:  # noqa: BLE001
        C.error_rows(ENGINE, C.pkg_version("newton"), args.sizes, args.steps,
                     f"import failed: {e}", threads=1, precision="f32")
        return 0
    warmup = int(cfg.get("warmup", {}).get("steps", 20))

    def one(n):
        return simulate(wp, newton, C.build_cloth(n, cfg), args.steps, warmup, version)

    return C.run_sizes(ENGINE, version, args.sizes, args.steps, one, threads=1, precision="f32")


def simulate(wp, newton, cloth, steps, warmup, version):
    import numpy as np

    device = "cpu"
    builder = newton.ModelBuilder(up_axis=newton.Axis.Y, gravity=cloth.gravity)
    pinned = set(cloth.pinned)
    for p in range(cloth.particles):
        builder.add_particle(
            pos=wp.vec3(*cloth.x0[p]),
            vel=wp.vec3(0.0, 0.0, 0.0),
            mass=0.0 if p in pinned else cloth.mass,
            radius=0.0,
        )
    for a, b, k, kd in zip(cloth.a.tolist(), cloth.b.tolist(), cloth.k.tolist(), cloth.kd.tolist()):
        builder.add_spring(a, b, ke=k, kd=kd, control=0.0)
    model = builder.finalize(device=device)
    model.particle_grid = None  # no particle-particle contact (radius 0 already gives None)
    g = model.gravity.numpy()
    if not np.allclose(g[0], cloth.gravity):
        raise RuntimeError(f"gravity is {g[0].tolist()}, expected {list(cloth.gravity)}")
    solver = newton.solvers.SolverSemiImplicit(model)
    control = model.control()
    state = {}

    def reset():
        state["s0"] = model.state()
        state["s1"] = model.state()

    def step():
        s0, s1 = state["s0"], state["s1"]
        s0.clear_forces()
        solver.step(s0, s1, control, None, cloth.dt)
        state["s0"], state["s1"] = s1, s0

    reset()
    for _ in range(warmup):  # compiles/loads warp's kernels; then start again
        step()
    wp.synchronize_device(device)
    reset()
    seconds = C.timed(step, steps, sync=lambda: wp.synchronize_device(device))
    xf = state["s0"].particle_q.numpy()
    y0 = [float(cloth.x0[c, 1]) for c in cloth.corners]
    y1 = [float(xf[c, 1]) for c in cloth.corners]
    return C.row(
        ENGINE, version, cloth.n, steps, seconds=seconds, sag_m=C.sag(y0, y1), threads=1,
        precision="f32", springs=int(model.spring_count), particles=int(model.particle_count),
        note="ModelBuilder add_particle/add_spring, SolverSemiImplicit, device cpu",
    )


if __name__ == "__main__":
    sys.exit(C.guard(ENGINE, main))
