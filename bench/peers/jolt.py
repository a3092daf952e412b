"""Jolt Physics (the jolt-physics npm package, WebAssembly in Node.js): the stiff cloth of
bench/stiff_cloth.toml as one soft body.

    python3 bench/peers/jolt.py [--sizes 64,128] [--build wasm|wasm-multithread] [--threads 2]
                                [--constraints edges|CreateConstraints] [--frames 180]

Install: the first run copies bench/peers/jolt/package.json and package-lock.json (jolt-physics
pinned at 1.1.0) into bench/.jolt and runs `npm ci` there (again whenever the lock file
changes). Jolt's code is never committed. The multithreaded loader is checked for the
unparenthesised `await import("node:worker_threads").workerData`, which keeps it from
starting in Node (the property is read from the promise, so the workers never see
"em-pthread"; Node 20 ends with status 13, an unsettled top-level await, at the first step);
where it is found, a patched copy of the package's dist/ goes into bench/.jolt/patched/ and is
loaded instead, said in the row's notes.

What runs (bench/peers/jolt.mjs): one SoftBodySharedSettings with a vertex per particle
(inverse mass 1/m, 0 at the two pins) and either the toml's distance constraints with their
compliances as mEdgeConstraints (`--constraints edges`: structural, shear 0, bending i to i+2
0.01 m/N, rest lengths from CalculateEdgeLengths) or the grid's triangles handed to Jolt's
CreateConstraints with those three compliances (`--constraints CreateConstraints`: Jolt
chooses the edges; the row's notes give the counts it made). Optimize(), then a soft body with
mNumIterations = substeps (Jolt's soft-body "iterations" are substeps: each one integrates and
applies every constraint once, so 20 is the peers' 20 substeps x 1 iteration), no damping, no
sleeping, vertex radius 0, no other bodies. `--tethers on` adds Jolt's long-range attachments
(mLRAConstraints) from every free vertex to its nearest pin, at most its initial distance:
Jolt's counterpart of sprung's tethers. Each frame is JoltInterface.Step(1/60, 1).
Timed: the `frames` frames of a fresh body, after warm-up frames on a separate world (which
also give the pace for the time budget); building is not timed. The final vertex positions
come back as f32 and the strains are computed here, as for every engine.

Jolt's WebAssembly build is slower than native Jolt (a C++ library, SIMD and a real job
system): these numbers are a lower bound on what Jolt does natively.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("_bench_stiff", HERE.parent / "stiff_cloth.py")
S = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(S)
C = S.C

ENGINE = "jolt"
VERSION = "1.1.0"
PACKAGES = ["numpy>=1.26"]
JOLT_DIR = S.BENCH / ".jolt"
PIN_DIR = HERE / "jolt"
LOADERS = {  # --build -> the package's file (its exports "./wasm", "./wasm-multithread")
    "wasm": "jolt-physics.wasm.js",
    "wasm-multithread": "jolt-physics.multithread.wasm.js",
}
HANG = re.compile(r"""await import\((["'])node:worker_threads\1\)\.(\w+)""")


def extra(ap):
    ap.add_argument("--build", choices=sorted(LOADERS), default="wasm", help="which jolt-physics build")
    ap.add_argument("--threads", type=int, default=1, help="threads (multithreaded build: workers = threads - 1)")
    ap.add_argument("--constraints", choices=["edges", "CreateConstraints"], default="edges")
    ap.add_argument("--tethers", choices=["on", "off"], default="off",
                    help="on: LRA constraints from each free vertex to its nearest pin")


def install() -> str | None:
    """npm ci into bench/.jolt from the pinned package.json + package-lock.json; error or None."""
    lock = (PIN_DIR / "package-lock.json").read_bytes()
    have = JOLT_DIR / "package-lock.json"
    pkg = JOLT_DIR / "node_modules" / "jolt-physics" / "package.json"
    if pkg.exists() and have.exists() and have.read_bytes() == lock:
        return None
    if shutil.which("npm") is None:
        return "npm not found (Jolt runs in Node.js 20: install node and npm)"
    JOLT_DIR.mkdir(parents=True, exist_ok=True)
    for name in ("package.json", "package-lock.json"):
        shutil.copyfile(PIN_DIR / name, JOLT_DIR / name)
    print("[jolt] npm ci in bench/.jolt", file=sys.stderr, flush=True)
    r = subprocess.run(["npm", "ci", "--ignore-scripts", "--no-audit", "--no-fund"], cwd=JOLT_DIR,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
        return f"npm ci failed in bench/.jolt: {lines[-1] if lines else r.returncode}"
    shutil.rmtree(JOLT_DIR / "patched", ignore_errors=True)
    return None


def loader(build: str) -> tuple[Path, str]:
    """The loader to import and a note: a patched copy where the worker_threads hang is there."""
    dist = JOLT_DIR / "node_modules" / "jolt-physics" / "dist"
    path = dist / LOADERS[build]
    if "multithread" not in build:
        return path, ""
    text = path.read_text(encoding="utf-8")
    if not HANG.search(text):
        return path, "loader needed no worker_threads patch (no unparenthesised await import(...).workerData)"
    patched = JOLT_DIR / "patched"
    if not (patched / LOADERS[build]).exists():
        shutil.rmtree(patched, ignore_errors=True)
        shutil.copytree(dist, patched)
        fixed, count = HANG.subn(lambda m: f"(await import({m.group(1)}node:worker_threads{m.group(1)})).{m.group(2)}",
                                 text)
        (patched / LOADERS[build]).write_text(fixed, encoding="utf-8")
        print(f"[jolt] patched {count} worker_threads import(s) in bench/.jolt/patched/{LOADERS[build]}",
              file=sys.stderr, flush=True)
    return patched / LOADERS[build], "loader patched: (await import(\"node:worker_threads\")).workerData"


def faces(n: int):
    import numpy as np

    j, i = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    v00 = (j * n + i).ravel()
    v10, v01, v11 = v00 + 1, v00 + n, v00 + n + 1
    return np.stack([np.stack([v00, v11, v10], 1), np.stack([v00, v01, v11], 1)], 1).reshape(-1, 3)


def tethers(n: int, cfg: dict):
    """(pin, vertex) pairs, one per free vertex to its nearest pin, and the initial distance
    (Jolt's LRA: the vertex may come no further from the pin than that)."""
    import numpy as np

    x = S.grid(n, cfg)
    pins = np.array(S.pin_indices(n, cfg))
    free = np.setdiff1d(np.arange(n * n), pins)
    d = np.linalg.norm(x[free][:, None, :] - x[pins][None, :, :], axis=2)
    near = d.argmin(axis=1)
    return np.stack([pins[near], free], 1), d[np.arange(free.size), near]


def main() -> int:
    args, cfg = S.peer_args("The stiff cloth in Jolt Physics (WebAssembly, Node.js).", extra)
    jc = cfg.get("jolt", {})
    substeps, iterations = int(jc.get("substeps", 20)), int(jc.get("iterations", 1))
    solver = f"SoftBody {args.build} {args.constraints}" + (" + LRA tethers" if args.tethers == "on" else "")
    base = dict(engine=ENGINE, version=VERSION, solver=solver, substeps=substeps, iterations=iterations,
                threads=args.threads)
    err = C.bootstrap(PACKAGES)
    C.claim_stdout()
    err = err or install()
    if err:
        for n in args.sizes:
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=err))
        return 0
    if iterations != 1:
        for n in args.sizes:
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=(
                "Jolt's soft body applies each constraint once per substep: iterations must be 1")))
        return 0
    path, patch_note = loader(args.build)
    for n in args.sizes:
        try:
            S.emit(one(n, cfg, args, path, patch_note, base, substeps))
        except Exception as e:  # noqa: BLE001 - every failure is a row
            import traceback

            traceback.print_exc(file=sys.stderr)
            S.emit(S.result_row(**base, n=n, status=S.ERROR, notes=f"{type(e).__name__}: {e}"))
    return 0


def one(n, cfg, args, path, patch_note, base, substeps) -> dict:
    import numpy as np

    a, b, rest, comp, fam = S.constraints(n, cfg)
    budget = cfg.get("budget", {})
    with tempfile.TemporaryDirectory(prefix="jolt-") as tmp:
        t = Path(tmp)
        S.grid(n, cfg).astype("<f4").tofile(t / "x0.f32")
        S.inverse_masses(n, cfg).astype("<f4").tofile(t / "w.f32")
        np.stack([a, b], 1).astype("<i4").tofile(t / "edges.i32")
        comp.astype("<f4").tofile(t / "comp.f32")
        faces(n).astype("<i4").tofile(t / "faces.i32")
        cons = cfg["constraints"]
        spec = {
            "loader": str(path), "version": VERSION, "n": n, "threads": args.threads,
            "substeps": substeps, "collision_steps": int(cfg.get("jolt", {}).get("collision_steps", 1)),
            "fps": float(cfg["fps"]), "frames": args.frames,
            "warmup_frames": int(cfg.get("warmup", {}).get("frames", 5)),
            "budget_s": float(budget.get("seconds_per_run", 300)),
            "gravity": [float(g) for g in cfg["gravity"]], "constraints": args.constraints,
            "positions": str(t / "x0.f32"), "inverse_masses": str(t / "w.f32"),
            "edges": str(t / "edges.i32"), "compliances": str(t / "comp.f32"),
            "faces": str(t / "faces.i32"), "out": str(t / "xf.f32"),
            "create": {"compliance": float(cons["structural"]["compliance"]),
                       "shear_compliance": float(cons["shear"]["compliance"]),
                       "bend_compliance": float(cons["bending"]["compliance"])},
        }
        if args.tethers == "on":
            pairs, dist = tethers(n, cfg)
            pairs.astype("<i4").tofile(t / "tethers.i32")
            dist.astype("<f4").tofile(t / "tethers.f32")
            spec["tethers"] = {"pairs": str(t / "tethers.i32"), "distances": str(t / "tethers.f32")}
        (t / "spec.json").write_text(json.dumps(spec))
        timeout = float(budget.get("timeout_per_run", 900)) - 30
        node = shutil.which("node") or "node"
        try:
            p = subprocess.run([node, str(HERE / "jolt.mjs"), str(t / "spec.json")], capture_output=True,
                               text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return S.result_row(**base, n=n, status=S.SKIPPED,
                                notes=f"skipped: node did not finish in {timeout:.0f} s")
        got = S.K.parse_rows(p.stdout)
        info = got[-1] if got else {}
        notes = [patch_note] if patch_note else []
        if info.get("error") or p.returncode != 0 or not info:
            last = [ln for ln in p.stderr.splitlines() if ln.strip()]
            why = info.get("error") or (last[-1] if last else f"node exit status {p.returncode}")
            return S.result_row(**base, n=n, status=S.ERROR, notes="; ".join([f"node: {why}", *notes]))
        if info.get("skipped"):
            why = S.budget_check(cfg, float(info["pace_s"]), args.frames)
            return S.result_row(**base, n=n, status=S.SKIPPED, notes=why or "skipped")
        xf = np.fromfile(t / "xf.f32", dtype="<f4").astype(np.float64)
    byc = ", ".join(f"{int(v)} at {float(k):g}" for k, v in sorted(info.get("by_compliance", {}).items(),
                                                                   key=lambda kv: float(kv[0])))
    notes.insert(0, f"{info.get('built')}: {info.get('edge_constraints')} edge constraints ({byc} m/N)"
                    + (f", {info.get('dihedral')} dihedral bends" if info.get("dihedral") else "")
                    + f"; mNumIterations {info.get('iterations_per_step')} substeps per Step(1/60, 1)")
    notes.append("WebAssembly in Node " + (subprocess.run([node, "--version"], capture_output=True,
                                                        text=True).stdout.strip())
                 + ": native Jolt is faster than its WebAssembly build")
    return S.result_row(**base, n=n, seconds=float(info["seconds"]), frames=int(info["frames"]), x=xf,
                        cfg=cfg, notes="; ".join(notes))


if __name__ == "__main__":
    sys.exit(main())
