"""Newton 1.8 on the CPU: the stiff cloth of bench/stiff_cloth.toml with SolverXPBD, SolverVBD
or SolverStyle3D.

    python3 bench/peers/newton_stiff.py --solver xpbd|vbd|style3d [--substeps 20] [--iterations 1]
                                        [--sizes 64,128] [--frames 180]

The same install as bench/peers/newton.py (newton 1.8.0, warp-lang 1.19.0 in bench/.venv),
device "cpu" (warp's CPU kernels run on one thread), float32. Each frame is `substeps` calls
of solver.step with dt = 1/(60 substeps), swapping the two states, as Newton's examples do.

- xpbd, vbd: ModelBuilder.add_particle (mass 0 at the two pins: Newton's kinematic
  particles; radius 0, so no contact grid) and add_spring for every distance constraint of
  the toml. Newton's springs take a stiffness, not a compliance: ke = 1/compliance, and
  compliance 0 stands as `[newton] stiff_ke` (1e6 N/m; ke <= 0 would switch the spring off).
  Bending (0.01 m/N) is ke = 100 N/m. No damping. SolverXPBD(iterations) solves the springs
  as XPBD distance constraints (its solve_springs kernel, alpha = 1/(ke dt^2)); SolverVBD
  (iterations) does vertex block descent on the same springs, Gauss-Seidel over 9 colours
  ((i mod 3, j mod 3): ModelBuilder.color() ignores springs and would give one colour).
- style3d: SolverStyle3D has no spring term: its cloth is a triangle membrane (anisotropic
  stretch, shear) with hinge bending. The grid comes from style3d.add_cloth_grid (the same
  particles, two triangles per cell), tri_aniso_ke = stiff_ke for weft, warp and shear,
  edge_aniso_ke = ke_bend * spacing^2 for the hinges, pins made inactive (particle_flags).
  A different model: its strain is measured on the same structural edges.

Timed: `frames` frames from a fresh state after warm-up frames on another state (warp's
kernel compilation and load happen there); building and colouring are not timed.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("_bench_stiff", HERE.parent / "stiff_cloth.py")
S = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(S)
C = S.C

PACKAGES = ["newton==1.8.0", "warp-lang==1.19.0", "numpy>=1.26"]  # as bench/peers/newton.py
ENGINE = "newton"
SOLVERS = {"xpbd": "SolverXPBD", "vbd": "SolverVBD", "style3d": "SolverStyle3D"}


def extra(ap):
    ap.add_argument("--solver", choices=sorted(SOLVERS), default="xpbd")
    ap.add_argument("--substeps", type=int, default=20, help="solver steps per frame")
    ap.add_argument("--iterations", type=int, default=1, help="the solver's iterations per step")


def main() -> int:
    args, cfg = S.peer_args("The stiff cloth in Newton (CPU).", extra)
    base = dict(engine=ENGINE, version=None, solver=SOLVERS[args.solver], substeps=args.substeps,
                iterations=args.iterations, threads=1)
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        for n in args.sizes:
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=err))
        return 0
    try:
        import warp as wp

        wp.config.quiet = True
        import newton

        wp.init()
        base["version"] = f"{newton.__version__} (warp {wp.__version__})"
    except Exception as e:  # noqa: BLE001
        for n in args.sizes:
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=f"import failed: {e}"))
        return 0
    if args.substeps < 1 or args.iterations < 1:
        for n in args.sizes:
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes="substeps and iterations must be >= 1"))
        return 0
    for n in args.sizes:
        try:
            S.emit(simulate(wp, newton, n, cfg, args, base))
        except Exception as e:  # noqa: BLE001 - every failure is a row
            import traceback

            traceback.print_exc(file=sys.stderr)
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=f"{type(e).__name__}: {e}"))
    return 0


def stiffness(compliance: float, cfg: dict) -> float:
    return float(cfg["newton"]["stiff_ke"]) if compliance == 0.0 else 1.0 / compliance


def build(wp, newton, n: int, cfg: dict, solver: str):
    import numpy as np

    x0 = S.grid(n, cfg)
    pins = S.pin_indices(n, cfg)
    g = tuple(float(v) for v in cfg["gravity"])
    builder = newton.ModelBuilder(up_axis=newton.Axis.Y, gravity=g)
    h = float(cfg["spacing"])
    cons = cfg["constraints"]
    if solver == "style3d":
        from newton.solvers import style3d

        newton.solvers.SolverStyle3D.register_custom_attributes(builder)
        ke = stiffness(float(cons["structural"]["compliance"]), cfg)
        kb = stiffness(float(cons["bending"]["compliance"]), cfg) * h * h
        style3d.add_cloth_grid(
            builder, pos=wp.vec3(0.0, 0.0, 0.0),
            rot=wp.quat_from_axis_angle(wp.vec3(1.0, 0.0, 0.0), wp.pi / 2.0),
            vel=wp.vec3(0.0, 0.0, 0.0), dim_x=n - 1, dim_y=n - 1, cell_x=h, cell_y=h,
            mass=float(cfg["mass"]), tri_aniso_ke=wp.vec3(ke, ke, ke), edge_aniso_ke=wp.vec3(kb, kb, kb),
            tri_ka=0.0, tri_kd=0.0, edge_kd=0.0, particle_radius=0.0)
        note = (f"style3d.add_cloth_grid membrane: tri_aniso_ke {ke:g} (weft, warp, shear), "
                f"edge_aniso_ke {kb:g}; not distance constraints")
    else:
        for p in range(n * n):
            builder.add_particle(pos=wp.vec3(*x0[p]), vel=wp.vec3(0.0, 0.0, 0.0),
                                 mass=0.0 if p in set(pins) else float(cfg["mass"]), radius=0.0)
        a, b, rest, comp, fam = S.constraints(n, cfg)
        for i, j, c in zip(a.tolist(), b.tolist(), comp.tolist()):
            builder.add_spring(i, j, ke=stiffness(c, cfg), kd=0.0, control=0.0)
        if solver == "vbd":
            # ModelBuilder.color() builds its graph from triangles, tetrahedra and bending edges
            # only: with springs alone it puts every particle in one colour (a Jacobi sweep that
            # diverges on stiff springs). The grid's own colouring: (i mod 3, j mod 3), 9
            # colours; no constraint joins two particles of one colour (offsets are at most 2).
            i, j = np.arange(n * n) % n, np.arange(n * n) // n
            colour = (i % 3) + 3 * (j % 3)
            if np.any(colour[a] == colour[b]):
                raise RuntimeError("the 9-colouring has a constraint inside one colour")
            builder.set_coloring([np.flatnonzero(colour == c) for c in range(9)])
        note = (f"add_spring: ke {stiffness(0.0, cfg):g} N/m for compliance 0 ([newton] stiff_ke), "
                f"{stiffness(float(cons['bending']['compliance']), cfg):g} N/m bending, no damping")
        if solver == "xpbd":
            note += ("; SolverXPBD adds every spring's correction into one delta per particle "
                     "(Jacobi, summed, not averaged)")
        else:
            note += "; 9 colours (i mod 3, j mod 3) by set_coloring: color() ignores springs"
    model = builder.finalize(device="cpu")
    model.particle_grid = None
    model.set_gravity(g)
    q0 = model.particle_q.numpy()
    if not np.allclose(q0, x0, atol=1e-6):
        raise RuntimeError("Newton's particles are not the toml's grid (order or placement)")
    if solver == "style3d":
        flags = model.particle_flags.numpy()
        for p in pins:
            flags[p] = flags[p] & ~int(newton.ParticleFlags.ACTIVE)
        model.particle_flags = wp.array(flags, dtype=model.particle_flags.dtype, device="cpu")
    return model, note


def make_solver(newton, model, solver: str, iterations: int):
    if solver == "xpbd":
        return newton.solvers.SolverXPBD(model, iterations=iterations)
    if solver == "vbd":
        return newton.solvers.SolverVBD(model, iterations=iterations)
    cfg = newton.solvers.SolverStyle3D.Config(iterations=iterations)
    return newton.solvers.SolverStyle3D(model, config=cfg)


def simulate(wp, newton, n: int, cfg: dict, args, base: dict) -> dict:
    import numpy as np

    model, note = build(wp, newton, n, cfg, args.solver)
    solver = make_solver(newton, model, args.solver, args.iterations)
    control = model.control()
    # SolverStyle3D wants a Contacts object even without shapes: an empty one
    contacts = newton.CollisionPipeline(model).contacts() if args.solver == "style3d" else None
    dt = 1.0 / float(cfg["fps"]) / args.substeps
    state = {}

    def reset():
        state["s0"], state["s1"] = model.state(), model.state()

    def frame():
        for _ in range(args.substeps):
            s0, s1 = state["s0"], state["s1"]
            s0.clear_forces()
            solver.step(s0, s1, control, contacts, dt)
            state["s0"], state["s1"] = s1, s0

    reset()
    paces = []
    for _ in range(int(cfg.get("warmup", {}).get("frames", 5))):
        t0 = time.perf_counter()
        frame()
        wp.synchronize_device("cpu")
        paces.append(time.perf_counter() - t0)
        if paces[-1] * args.frames > 2 * float(cfg["budget"]["seconds_per_run"]) and len(paces) > 1:
            break  # far over budget: the first frame compiled, the second says the pace
    pace = min(paces[1:] or paces)
    why = S.budget_check(cfg, pace, args.frames)
    if why:
        return S.result_row(**base, n=n, status=S.SKIPPED, notes=f"{why}; {note}")
    reset()
    wp.synchronize_device("cpu")
    t0 = time.perf_counter()
    for _ in range(args.frames):
        frame()
    wp.synchronize_device("cpu")
    seconds = time.perf_counter() - t0
    xf = state["s0"].particle_q.numpy().astype(np.float64)
    return S.result_row(**base, n=n, seconds=seconds, frames=args.frames, x=xf, cfg=cfg,
                        notes=f"{note}; device cpu, f32")


if __name__ == "__main__":
    sys.exit(main())
