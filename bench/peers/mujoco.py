"""MuJoCo: the cloth of bench/cloth.toml as a flexcomp grid (a 2D flex) in MJCF.

Model: `<flexcomp type="grid" dim="2" dof="full">`, n x n vertices at the cloth's spacing,
each vertex a body with three slide joints and mass `mass` (flexcomp's `mass` is the total,
n²·mass), the two pins as flexcomp `<pin>`s (no body, never move). Contacts are disabled.
Integrator "Euler" is MuJoCo's semi-implicit Euler (v += dt·a, then q += dt·v), as in
cloth.toml; "discrete" (MuJoCo 4's implicit integrator for flex elasticity) is run as well,
since Euler is not stable for this cloth at dt = 1/600 (below).

Differences (this is not a mass-spring model):
- MuJoCo's 2D flex is a continuum membrane (`<elasticity elastic2d="stretch">`: linear
  triangles, a Green-strain (St Venant-Kirchhoff-like) energy with Young's modulus, Poisson's
  ratio and thickness), not springs: MuJoCo refuses edge springs (`<edge stiffness>`) on a
  2D flex ("edge stiffness only available for dim=1, please use <elasticity>"). The membrane
  is given the springs' small-strain in-plane stiffness along the grid axes: the springs give
  C11 = k_struct + k_shear + 4·k_bend and C12 = k_shear (N/m), so Poisson's ratio
  ν = C12/C11 and E·thickness = C11·(1 − ν²), with thickness = spacing. The lattice's shear
  stiffness (k_shear) is lower than the isotropic membrane's (E·t/(2(1+ν))), and under large
  stretch the Green-strain membrane stiffens while the springs stay linear.
- The bending springs have no counterpart beyond their in-plane stiffness (which is folded
  into C11): elastic2d="stretch" has no bending energy.
- Damping: MuJoCo's flex damping is stiffness-proportional (Rayleigh), one coefficient for
  the membrane: k_D/k of the structural springs (seconds).
- Orientation: MuJoCo's grid lies in its x-y plane, so the cloth's (x, y, z) is MuJoCo's
  (x, z, y) and gravity points along MuJoCo's −z; the sag is measured along gravity.
- Vertex (i, j) is flexcomp vertex i·n + j. Double precision (MuJoCo's mjtNum), one thread.
- With "Euler" the run blows up at about t = 0.17 s at every size (MuJoCo reports "Nan, Inf
  or huge value in QACC" and resets the state): that row is an error row.
- MuJoCo's model compiler takes O(N²) time in the vertex count (about 2 s at n = 64, 40 s
  at n = 128, 18 min at n = 256 on the 2-core reference machine); it is not timed.
- Sizes: one body per unpinned vertex, and MuJoCo's compiler requires "number of bodies
  plus flexes must be less than 65534", so n <= 255: n = 256 and up are error rows (checked
  before compiling; MuJoCo itself says so only after 18 minutes of compiling).

Run: python3 bench/peers/mujoco.py [--sizes 64,128] [--steps 1000] [--integrators Euler,discrete]
(one JSON object per size and integrator: the model is compiled once per size for all of them)
"""

import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_bench_common", Path(__file__).with_name("_common.py"))
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)  # loaded by path: this folder must stay off sys.path (mujoco.py)

PACKAGES = ["mujoco==4.0.0"]
ENGINE = "mujoco"


def main() -> int:
    def extra(ap):
        ap.add_argument("--integrators", default=None,
                        help="comma-separated MuJoCo integrators (default: cloth.toml [mujoco])")

    args, cfg = C.peer_args("The cloth benchmark in MuJoCo (flexcomp grid).", extra)
    mcfg = cfg.get("mujoco", {})
    integrators = (args.integrators.split(",") if args.integrators
                   else list(mcfg.get("integrators", ["Euler", "discrete"])))
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    if err:
        C.error_rows(ENGINE, None, args.sizes, args.steps, err, threads=1, precision="f64")
        return 0
    try:
        import mujoco

        version = mujoco.__version__
    except Exception as e:  # noqa: BLE001
        C.error_rows(ENGINE, C.pkg_version("mujoco"), args.sizes, args.steps, f"import failed: {e}",
                     threads=1, precision="f64")
        return 0
    warmup = int(cfg.get("warmup", {}).get("steps", 20))
    # MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working directory: not the repo's
    os.chdir(tempfile.gettempdir())
    body_limit = int(mcfg.get("body_limit", 65534))

    def one(n):
        # MuJoCo's compiler: "number of bodies plus flexes must be less than 65534". With
        # dof="full" every unpinned vertex is a body (plus the world body, plus the flex).
        # Checked here because at n = 256 MuJoCo says so only after its O(N^2) compile
        # (1069 s on the 2-core reference machine).
        bodies_plus_flexes = n * n - len(C.pin_indices(n, cfg)) + 1 + 1
        if bodies_plus_flexes >= body_limit:
            why = (f"MuJoCo cannot build it: {bodies_plus_flexes} bodies plus flexes (one body "
                   f"per unpinned vertex); MuJoCo's compiler: 'number of bodies plus flexes "
                   f"must be less than {body_limit}'")
            return [C.row(ENGINE, version, n, args.steps, threads=1, precision="f64", springs=None,
                          note=f"integrator {i}", variant=i, error=why) for i in integrators]
        cloth = C.build_cloth(n, cfg)
        try:  # one compile per size (the slow part); the integrator is an mjOption field
            t0 = time.perf_counter()
            model = mujoco.MjModel.from_xml_string(mjcf(cloth, cfg, integrators[0]))
            compile_s = time.perf_counter() - t0
        except Exception as e:  # noqa: BLE001
            msg = " ".join(str(e).split())
            return [C.row(ENGINE, version, n, args.steps, threads=1, precision="f64", springs=None,
                          note=f"integrator {i}", variant=i,
                          error=f"model compile failed: {type(e).__name__}: {msg}")
                    for i in integrators]
        rows = []
        for integ in integrators:
            try:
                rows.append(simulate(mujoco, model, compile_s, cloth, integ, args.steps, warmup,
                                     version))
            except Exception as e:  # noqa: BLE001
                msg = " ".join(str(e).split())
                rows.append(C.row(ENGINE, version, n, args.steps, threads=1, precision="f64",
                                  springs=None, note=f"integrator {integ}", variant=integ,
                                  error=f"{type(e).__name__}: {msg}"))
        return rows

    return C.run_sizes(ENGINE, version, args.sizes, args.steps, one, threads=1, precision="f64")


def membrane(cfg):
    """Young's modulus, Poisson's ratio, thickness, damping matching the springs' small strain."""
    s = cfg["springs"]
    k1, k2, k3 = (float(s[f]["stiffness"]) for f in ("structural", "shear", "bending"))
    c11 = k1 + k2 + 4.0 * k3
    c12 = k2
    nu = c12 / c11
    thickness = float(cfg["spacing"])
    young = c11 * (1.0 - nu * nu) / thickness
    damping = float(s["structural"]["damping"]) / k1
    return young, nu, thickness, damping


def mjcf(cloth, cfg, integrator):
    n = cloth.n
    h = cloth.spacing
    gx, gy, gz = cloth.gravity
    young, nu, thickness, damping = membrane(cfg)
    # pins: cloth (i, j) -> flexcomp vertex i*n + j
    pins = " ".join(str((p % n) * n + p // n) for p in cloth.pinned)
    return f"""<mujoco model="cloth{n}">
  <option timestep="{cloth.dt!r}" integrator="{integrator}" gravity="{gx!r} {gz!r} {gy!r}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <flexcomp name="cloth" type="grid" count="{n} {n} 1" spacing="{h!r} {h!r} {h!r}"
              mass="{cloth.mass * n * n!r}" radius="{h / 10!r}" dim="2" dof="full">
      <elasticity young="{young!r}" poisson="{nu!r}" thickness="{thickness!r}"
                  damping="{damping!r}" elastic2d="stretch"/>
      <contact contype="0" conaffinity="0" selfcollide="none"/>
      <pin id="{pins}"/>
    </flexcomp>
  </worldbody>
</mujoco>"""


def simulate(mujoco, model, compile_s, cloth, integrator, steps, warmup, version):
    n = cloth.n
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    data = mujoco.MjData(model)
    nbody = model.nbody - 1
    if model.flex_vertnum[0] != n * n:
        raise RuntimeError(f"flex has {model.flex_vertnum[0]} vertices, expected {n * n}")
    corners = [(c % n) * n + c // n for c in cloth.corners]  # cloth index j*n+i -> vertex i*n+j
    for _ in range(warmup):
        mujoco.mj_step(model, data)
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    z0 = [float(data.flexvert_xpos[c, 2]) for c in corners]

    def step():
        mujoco.mj_step(model, data)

    seconds = C.timed(step, steps)
    bad = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    mujoco.mj_forward(model, data)  # flexvert_xpos is computed at the start of a step: refresh
    z1 = [float(data.flexvert_xpos[c, 2]) for c in corners]
    note = (f"flexcomp grid dim=2 membrane (elastic2d=stretch; no springs: "
            f"{int(model.flex_elemnum[0])} triangles, {int(model.flex_edgenum[0])} edges), "
            f"integrator {integrator}, {nbody} bodies, compile {compile_s:.1f} s")
    if bad.number > 0:
        # once more, untimed, to find when it first blows up (MuJoCo resets the state then)
        mujoco.mj_resetData(model, data)
        t_bad = None
        for _ in range(steps):
            t = data.time
            mujoco.mj_step(model, data)
            if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                t_bad = t
                break
        when = f"t = {t_bad:.3g} s" if t_bad is not None else "some step"
        return C.row(ENGINE, version, n, steps, threads=1, precision="f64", note=note, springs=None,
                     variant=integrator, error=(f"unstable with integrator {integrator} at dt = {cloth.dt:.6g} s: "
                            f"MuJoCo's 'Nan, Inf or huge value in QACC' at {when} "
                            f"(MuJoCo then resets the state; {seconds / steps * 1e3:.3g} ms/step)"))
    return C.row(ENGINE, version, n, steps, seconds=seconds, sag_m=C.sag(z0, z1), threads=1,
                 precision="f64", note=note, springs=None, variant=integrator)


if __name__ == "__main__":
    sys.exit(C.guard(ENGINE, main))
