"""What every peer script shares: the venv bootstrap, bench/cloth.toml, the grid, the rows.

A peer script is run as `python3 bench/peers/<engine>.py [--sizes 64,128] [--steps 1000]`.
It calls `bootstrap([...pinned packages...])` before importing its engine: outside
bench/.venv that creates the venv when missing and re-executes the script inside it;
inside, it pip-installs whatever pinned package is missing. Then it builds the cloth of
bench/cloth.toml for each size, times `steps` steps and prints one JSON object per size on
stdout. Anything that goes wrong becomes a row with null timings and an "error".

The scripts are named after their engines (numpy.py, taichi.py, ...), so the folder they
live in must never be on sys.path when the engine is imported: `strip_script_dir()` (run on
import of this module) removes it, and the scripts load this module by file path.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
import tomllib
import traceback
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

PEERS = Path(__file__).resolve().parent
BENCH = PEERS.parent
VENV = BENCH / ".venv"
CONFIG = BENCH / "cloth.toml"
REEXEC_FLAG = "SPRUNG_BENCH_IN_VENV"

ROW_KEYS = (
    "engine",
    "version",
    "n",
    "particles",
    "springs",
    "steps",
    "ms_per_step",
    "ns_per_particle_step",
    "sag_m",
    "threads",
    "precision",
    "note",
)


def strip_script_dir() -> None:
    """Drop bench/peers (and '' when run from there) from sys.path: numpy.py would shadow numpy."""
    keep = []
    for p in sys.path:
        try:
            resolved = Path(p or os.getcwd()).resolve()
        except OSError:
            keep.append(p)
            continue
        if resolved != PEERS:
            keep.append(p)
    sys.path[:] = keep


strip_script_dir()


# ---------------------------------------------------------------------------------------------
# venv


def venv_python() -> Path:
    return VENV / "bin" / "python"


def in_venv() -> bool:
    try:
        return Path(sys.prefix).resolve() == VENV.resolve()
    except OSError:
        return False


def ensure_venv() -> str | None:
    """Create bench/.venv when missing. Returns an error line or None."""
    if venv_python().exists():
        return None
    try:
        subprocess.run(
            [sys.executable, "-m", "venv", str(VENV)],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        subprocess.run(
            [str(venv_python()), "-m", "pip", "install", "-q", "--upgrade", "pip"],
            check=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except subprocess.CalledProcessError as e:
        last = (e.stderr or "").strip().splitlines()[-1:] or ["no message"]
        return f"cannot create {VENV}: {last[0]}"
    except OSError as e:
        return f"cannot create {VENV}: {e}"
    return None


def requirement_met(req: str) -> bool:
    """`name==version` or `name>=version` or `name` is installed (in this interpreter)."""
    for op in ("==", ">="):
        if op in req:
            name, want = req.split(op, 1)
            break
    else:
        name, want, op = req, None, None
    try:
        have = metadata.version(name.strip())
    except metadata.PackageNotFoundError:
        return False
    if want is None:
        return True
    if op == "==":
        return have == want.strip()
    return _vkey(have) >= _vkey(want.strip())


def _vkey(v: str) -> tuple:
    out = []
    for part in v.split("."):
        digits = "".join(ch for ch in part if ch.isdigit())
        out.append(int(digits) if digits else 0)
    return tuple(out)


def pip_install(packages: list[str]) -> str | None:
    """pip install the missing ones into the running (venv) interpreter; error line or None."""
    missing = [p for p in packages if not requirement_met(p)]
    if not missing:
        return None
    print(f"[bench] pip install {' '.join(missing)}", file=sys.stderr, flush=True)
    r = subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", *missing],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    if r.returncode != 0:
        lines = [ln for ln in r.stdout.strip().splitlines() if ln.strip()]
        why = lines[-1] if lines else f"exit status {r.returncode}"
        return f"pip install {' '.join(missing)} failed: {why}"
    # make the fresh installs importable in this process
    import importlib

    importlib.invalidate_caches()
    return None


def bootstrap(packages: list[str]) -> str | None:
    """Run inside bench/.venv with `packages` installed. Re-executes; returns an error line.

    Outside the venv this never returns unless the venv cannot be made (then: the error).
    """
    if not in_venv():
        if os.environ.get(REEXEC_FLAG) == "1":
            return f"re-executed in {VENV} but sys.prefix is {sys.prefix}"
        err = ensure_venv()
        if err:
            return err
        env = dict(os.environ)
        env[REEXEC_FLAG] = "1"
        script = os.path.abspath(sys.argv[0])
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(str(venv_python()), [str(venv_python()), script, *sys.argv[1:]], env)
    return pip_install(packages)


# ---------------------------------------------------------------------------------------------
# configuration and command line


def load_config(path: str | os.PathLike | None = None) -> dict:
    with open(path or CONFIG, "rb") as f:
        return tomllib.load(f)


def parse_sizes(text: str) -> list[int]:
    sizes = [int(s) for s in text.replace(" ", "").split(",") if s]
    if not sizes or any(n < 3 for n in sizes):
        raise argparse.ArgumentTypeError("sizes are integers >= 3, comma separated")
    return sizes


def peer_args(description: str, extra=None) -> tuple[argparse.Namespace, dict]:
    """The command line every peer takes; returns (args, config) with sizes/steps resolved."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--config", default=str(CONFIG), help="the cloth (default bench/cloth.toml)")
    ap.add_argument("--sizes", type=parse_sizes, help="comma-separated n (default: cloth.toml sizes)")
    ap.add_argument("--steps", type=int, help="timed steps (default: cloth.toml steps)")
    ap.add_argument("--quick", action="store_true", help="the [quick] sizes and steps of cloth.toml")
    if extra:
        extra(ap)
    args = ap.parse_args()
    cfg = load_config(args.config)
    if args.quick:
        args.sizes = args.sizes or list(cfg["quick"]["sizes"])
        args.steps = args.steps or int(cfg["quick"]["steps"])
    args.sizes = args.sizes or list(cfg["sizes"])
    args.steps = args.steps or int(cfg["steps"])
    return args, cfg


# ---------------------------------------------------------------------------------------------
# the cloth


@dataclass
class Cloth:
    n: int
    x0: "object"  # (n*n, 3) float64 positions, index j*n + i
    a: "object"  # (S,) int64 spring ends
    b: "object"
    rest: "object"  # (S,) float64
    k: "object"
    kd: "object"
    family: "object"  # (S,) int8: 0 structural, 1 shear, 2 bending
    pinned: list[int]
    corners: list[int]  # the two free corners (0, n-1) and (n-1, n-1)
    mass: float
    dt: float
    gravity: tuple[float, float, float]
    spacing: float

    @property
    def particles(self) -> int:
        return self.n * self.n

    @property
    def springs(self) -> int:
        return len(self.a)


FAMILIES = ("structural", "shear", "bending")


def spring_count(n: int) -> int:
    return 2 * n * (n - 1) + 2 * (n - 1) ** 2 + 2 * n * (n - 2)


def family_offsets() -> dict[str, list[tuple[int, int]]]:
    """(di, dj) of each family's springs, one direction each (a = (i,j), b = (i+di, j+dj))."""
    return {
        "structural": [(1, 0), (0, 1)],
        "shear": [(1, 1), (1, -1)],
        "bending": [(2, 0), (0, 2)],
    }


def pin_indices(n: int, cfg: dict) -> list[int]:
    out = []
    for i, j in cfg["pins"]:
        i = i % n
        j = j % n
        out.append(j * n + i)
    return out


def build_cloth(n: int, cfg: dict) -> Cloth:
    import numpy as np

    h = float(cfg["spacing"])
    jj, ii = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")  # row j, column i
    x0 = np.zeros((n * n, 3))
    x0[:, 0] = (ii * h).ravel()
    x0[:, 2] = (jj * h).ravel()
    idx = (jj * n + ii)
    a_all, b_all, k_all, kd_all, fam_all = [], [], [], [], []
    for f, (name, offs) in enumerate(family_offsets().items()):
        p = cfg["springs"][name]
        for di, dj in offs:
            i0, i1 = max(0, -di), n - max(0, di)
            j0, j1 = max(0, -dj), n - max(0, dj)
            a = idx[j0:j1, i0:i1].ravel()
            b = idx[j0 + dj : j1 + dj, i0 + di : i1 + di].ravel()
            a_all.append(a)
            b_all.append(b)
            k_all.append(np.full(a.size, float(p["stiffness"])))
            kd_all.append(np.full(a.size, float(p["damping"])))
            fam_all.append(np.full(a.size, f, dtype=np.int8))
    a = np.concatenate(a_all)
    b = np.concatenate(b_all)
    rest = np.linalg.norm(x0[b] - x0[a], axis=1)
    assert a.size == spring_count(n), (a.size, spring_count(n))
    return Cloth(
        n=n,
        x0=x0,
        a=a,
        b=b,
        rest=rest,
        k=np.concatenate(k_all),
        kd=np.concatenate(kd_all),
        family=np.concatenate(fam_all),
        pinned=pin_indices(n, cfg),
        corners=[(n - 1) * n + 0, (n - 1) * n + (n - 1)],
        mass=float(cfg["mass"]),
        dt=float(cfg["dt"]),
        gravity=tuple(float(g) for g in cfg["gravity"]),
        spacing=h,
    )


def sag(y0: list[float], y1: list[float]) -> float:
    """Mean of (initial − final) height over the free corners."""
    return float(sum(a - b for a, b in zip(y0, y1)) / len(y0))


# ---------------------------------------------------------------------------------------------
# rows


def row(engine: str, version: str | None, n: int, steps: int, *, particles=None, springs=...,
        seconds=None, sag_m=None, threads=None, precision=None, note="", error=None,
        variant=None) -> dict:
    particles = n * n if particles is None else particles
    springs = spring_count(n) if springs is ... else springs  # None: the engine has no springs
    ms = ns = None
    if seconds is not None and error is None:
        ms = seconds / steps * 1e3
        ns = seconds / steps / particles * 1e9
    r = {
        "engine": engine,
        "version": version,
        "n": n,
        "particles": particles,
        "springs": springs,
        "steps": steps,
        "ms_per_step": _round(ms),
        "ns_per_particle_step": _round(ns),
        "sag_m": _round(sag_m, 7) if error is None else None,
        "threads": threads,
        "precision": precision,
        "note": note,
    }
    if variant is not None:
        r["variant"] = variant  # a second configuration of the same engine (MuJoCo's integrator)
    if sag_m is not None and error is None and not math.isfinite(sag_m):
        error = "the run blew up (non-finite positions)"
        r["sag_m"] = None
        r["ms_per_step"] = r["ns_per_particle_step"] = None
    if error is not None:
        r["error"] = one_line(error)
    return r


def _round(x, digits=6):
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def one_line(text) -> str:
    s = " ".join(str(text).split())
    return s[:300]


_OUT = None


def claim_stdout() -> None:
    """Keep the real stdout for the JSON rows; everything else printed (engine banners, C-level
    warnings) goes to stderr from now on."""
    global _OUT
    if _OUT is not None:
        return
    sys.stdout.flush()
    _OUT = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)


def emit(r: dict) -> None:
    out = _OUT or sys.stdout
    print(json.dumps(r), file=out, flush=True)


def error_rows(engine: str, version, sizes, steps, why, **kw) -> None:
    for n in sizes:
        emit(row(engine, version, n, steps, error=why, **kw))


def run_sizes(engine: str, version, sizes, steps, one, **kw) -> int:
    """emit(one(n)) for each size; an exception becomes an error row (traceback to stderr)."""
    for n in sizes:
        try:
            rows = one(n)
            for r in rows if isinstance(rows, list) else [rows]:
                emit(r)
        except BaseException as e:  # noqa: BLE001 - every failure is a row
            if isinstance(e, KeyboardInterrupt):
                raise
            traceback.print_exc(file=sys.stderr)
            why = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
            emit(row(engine, version, n, steps, error=why, **kw))
    return 0


def guard(engine: str, main) -> int:
    """Run main(); an exception outside the per-size loop (a broken cloth.toml, a failed
    bootstrap) still ends as JSON error rows, one per size named on the command line."""
    try:
        return main()
    except SystemExit:
        raise
    except BaseException as e:  # noqa: BLE001
        if isinstance(e, KeyboardInterrupt):
            raise
        traceback.print_exc(file=sys.stderr)
        sizes = [None]
        argv = sys.argv[1:]
        for i, a in enumerate(argv):
            text = argv[i + 1] if a == "--sizes" and i + 1 < len(argv) else (
                a.split("=", 1)[1] if a.startswith("--sizes=") else None)
            if text:
                try:
                    sizes = parse_sizes(text)
                except (argparse.ArgumentTypeError, ValueError):
                    pass
        for n in sizes:
            r = row(engine, None, n or 0, 0, error=f"{type(e).__name__}: {e}")
            r["n"] = n
            emit(r)
        return 1


def timed(step, steps: int, sync=None) -> float:
    """Seconds for `steps` calls of step(), synchronised before and after when given."""
    if sync:
        sync()
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    if sync:
        sync()
    return time.perf_counter() - t0


def over_budget(cfg: dict, seconds_per_step: float, steps: int) -> str | None:
    """An error line when `steps` steps at the warm-up's pace would pass cloth.toml's
    [budget] seconds_per_run; None otherwise."""
    limit = cfg.get("budget", {}).get("seconds_per_run")
    if limit is None:
        return None
    estimate = seconds_per_step * steps
    if estimate > float(limit):
        return (f"skipped: {steps} steps would take about {estimate:.0f} s at the warm-up's "
                f"{seconds_per_step * 1e3:.3g} ms/step, over the {float(limit):.0f} s budget "
                f"(cloth.toml [budget] seconds_per_run)")
    return None


def pkg_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def machine_line() -> str:
    return f"{platform.machine()} {os.cpu_count()} cpus, Python {platform.python_version()}"
