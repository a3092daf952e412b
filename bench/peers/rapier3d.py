"""Rapier (rapier3d Python bindings): the cloth of bench/cloth.toml as a Rapier soft body.

Model: `SoftBody.cloth_anisotropic` gives the n x n grid with structural edges (warp, weft)
and both diagonals of each cell (shear); Rapier adds the bending edges two apart along rows
and columns itself (SoftBodyEdgeKind.BEND), so the edges are exactly cloth.toml's springs.
Rest lengths are the initial lengths, the two pins are `pinned_particles`, mass per particle
`particle_mass`; no surface collider, no self contacts, no sleeping, no other bodies.

Differences (this is not a force-based mass-spring model):
- Rapier's soft-body edges are soft constraints solved by its PGS/TGS solver (substeps =
  `num_solver_iterations`, Rapier's default 4), parameterised by a natural frequency (Hz) and
  a damping ratio, not by k and k_D. They are set so that an isolated pair of particles of
  mass m behaves like the spring: ω = sqrt(2k/m), f = ω/2π, ζ = k_D/(m·ω) (reduced mass m/2).
  In the assembled cloth (and next to the pins, where the reduced mass is m) the effective
  stiffness differs, and the solver's substeps and bias make the time integration different
  from one symplectic Euler step of the spring forces.
- f32 (the bindings are rapier3d f32), Rapier's own thread pool (`set_num_threads`; default
  2 = this machine's cores).
- Each timed step is one `PhysicsWorld.step()` (broad phase, islands, solver): the
  whole pipeline, as a user would call it.
- Slow: about 350 ms/step at n = 256 on the 2-core reference machine, so n = 512 is skipped
  by cloth.toml's [budget] (the pace of two warm-up steps decides).

Run: python3 bench/peers/rapier3d.py [--sizes 64] [--steps 1000] [--threads 2]
"""

import importlib.util
import math
import sys
import time
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_bench_common", Path(__file__).with_name("_common.py"))
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)  # loaded by path: this folder must stay off sys.path (rapier3d.py)

PACKAGES = ["rapier3d==0.36.1"]
ENGINE = "rapier3d"


def main() -> int:
    def extra(ap):
        ap.add_argument("--threads", type=int, default=None, help="Rapier's worker threads (default 2)")

    args, cfg = C.peer_args("The cloth benchmark in Rapier (soft-body cloth).", extra)
    rcfg = cfg.get("rapier3d", {})
    threads = args.threads or int(rcfg.get("threads", 2))
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        C.error_rows(ENGINE, None, args.sizes, args.steps, err, threads=threads, precision="f32")
        return 0
    try:
        import rapier3d

        version = C.pkg_version("rapier3d")
        if not hasattr(rapier3d, "SoftBody"):
            C.error_rows(ENGINE, version, args.sizes, args.steps,
                         "these rapier3d bindings have no SoftBody (no cloth)", threads=threads,
                         precision="f32")
            return 0
    except Exception as e:  # noqa: BLE001
        C.error_rows(ENGINE, C.pkg_version("rapier3d"), args.sizes, args.steps,
                     f"import failed: {e}", threads=threads, precision="f32")
        return 0
    warmup = int(cfg.get("warmup", {}).get("steps", 20))
    iterations = int(rcfg.get("solver_iterations", 4))

    def one(n):
        return simulate(rapier3d, C.build_cloth(n, cfg), cfg, args.steps, warmup, threads,
                        iterations, version)

    return C.run_sizes(ENGINE, version, args.sizes, args.steps, one, threads=threads,
                       precision="f32")


def softness(rapier3d, k, kd, m):
    w = math.sqrt(2.0 * k / m)
    return rapier3d.SpringCoefficients(natural_frequency=w / (2.0 * math.pi), damping_ratio=kd / (m * w))


def make_world(rapier3d, cloth, cfg, threads, iterations):
    n, h, m = cloth.n, cloth.spacing, cloth.mass
    s = cfg["springs"]
    soft = {f: softness(rapier3d, float(s[f]["stiffness"]), float(s[f]["damping"]), m)
            for f in ("structural", "shear", "bending")}
    # Rapier's particle (I, J) is origin + I*du + J*dv with index I*n + J; with du along z and
    # dv along x that is cloth.toml's particle (i=J, j=I) at index j*n + i.
    b = rapier3d.SoftBody.cloth_anisotropic(
        [0.0, 0.0, 0.0], [0.0, 0.0, h], [h, 0.0, 0.0], n, n,
        warp=soft["structural"], weft=soft["structural"], shear=soft["shear"],
    )
    mat = b.current_material.copy()
    mat.bend_softness = soft["bending"]
    b = (b.material(mat).particle_mass(m).pinned_particles(list(cloth.pinned))
         .no_surface_collider().self_contacts(False).can_sleep(False))
    world = rapier3d.PhysicsWorld(gravity=tuple(cloth.gravity))
    world.set_num_threads(threads)
    world.integration_parameters.dt = cloth.dt
    world.integration_parameters.num_solver_iterations = iterations
    handle = world.add_soft_body(b)
    return world, handle


def simulate(rapier3d, cloth, cfg, steps, warmup, threads, iterations, version):
    import numpy as np

    n = cloth.n
    world, handle = make_world(rapier3d, cloth, cfg, threads, iterations)
    body = world.soft_bodies[handle]
    x0 = np.asarray(body.particle_positions, dtype=np.float64)
    if not np.allclose(x0, cloth.x0, atol=1e-6):
        raise RuntimeError("Rapier's cloth particles are not at cloth.toml's positions")
    edges = int(body.num_edges)
    # a throwaway world: first-touch allocations, thread pool start; the 2nd and 3rd steps'
    # pace decides whether the timed run fits the budget before the rest of the warm-up
    world.step()
    t0 = time.perf_counter()
    world.step()
    world.step()
    skip = C.over_budget(cfg, (time.perf_counter() - t0) / 2, steps)
    if skip:
        return C.row(ENGINE, version, n, steps, threads=threads, precision="f32", springs=edges,
                     error=skip)
    for _ in range(max(warmup - 3, 0)):
        world.step()
    world, handle = make_world(rapier3d, cloth, cfg, threads, iterations)
    seconds = C.timed(world.step, steps)
    xf = np.asarray(world.soft_bodies[handle].particle_positions, dtype=np.float64)
    y0 = [float(cloth.x0[c, 1]) for c in cloth.corners]
    y1 = [float(xf[c, 1]) for c in cloth.corners]
    return C.row(
        ENGINE, version, n, steps, seconds=seconds, sag_m=C.sag(y0, y1), threads=threads,
        precision="f32", springs=edges,
        note=(f"SoftBody.cloth_anisotropic: soft constraints (frequency/damping ratio), "
              f"{iterations} solver substeps, PhysicsWorld.step"),
    )


if __name__ == "__main__":
    sys.exit(C.guard(ENGINE, main))
