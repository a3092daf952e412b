"""The stiff-cloth benchmark: sprung's XPBD cloth against Jolt's and Newton's, on bench/stiff_cloth.toml.

    python3 bench/stiff_cloth.py [--sizes 64,128,256] [--engines sprung,jolt,newton]
    python3 bench/stiff_cloth.py --quick        # sizes 8,16, 10 frames: a smoke test
    python3 bench/stiff_cloth.py --self-test    # the scene, strain and rows against closed forms

Runs sprung (target/release/sprung bench stiff-cloth ...), Jolt (bench/peers/jolt.py: its
WebAssembly build in Node.js) and Newton (bench/peers/newton_stiff.py: SolverXPBD, SolverVBD,
SolverStyle3D on the CPU), each configuration `[timing] repeats` times in its own process,
keeping the fastest run, and writes bench/results/<machine>/stiff_cloth.csv, stiff_cloth.md,
stiff_cloth.png and stiff_cloth.machine.txt (a --quick run: bench/results/<machine>/quick/).
Rows already in stiff_cloth.csv for other sizes or configurations are kept, so sizes can be
run one at a time; --fresh starts the file over.

The peer scripts import this file for the scene (`grid`, `constraints`) and the row
(`result_row`), so the cloth and the strain measure are written once.
"""

from __future__ import annotations

import argparse
import csv
import datetime as _dt
import importlib.util
import io
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(name: str, path: Path):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = sys.modules[name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


C = _load("_bench_common", HERE / "peers" / "_common.py")  # venv bootstrap, stdout, rows
K = _load("_bench_cloth", HERE / "cloth.py")  # the machine, subprocess runner (soft harness)
from report import atomic_write, fmt, num  # noqa: E402 (cloth.py put bench/ on sys.path)

BENCH = C.BENCH
REPO = BENCH.parent
CONFIG = BENCH / "stiff_cloth.toml"
# cargo's output: $CARGO_TARGET_DIR when set (a shared target folder), else target/ here
SPRUNG = Path(os.environ.get("CARGO_TARGET_DIR") or (REPO / "target")) / "release" / "sprung"
ENGINES = ["sprung", "jolt", "newton"]
PACKAGES = ["numpy>=1.26", "matplotlib>=3.7"]
REPORTED = ["numpy", "matplotlib", "newton", "warp-lang"]

COLUMNS = ["engine", "version", "solver", "n", "substeps", "iterations", "threads",
           "ms_per_frame", "max_strain", "mean_strain", "status", "notes"]
OK, BLEW_UP, SKIPPED, ERROR = "ok", "blew up", "skipped", "error"


def log(msg: str) -> None:
    print(f"[stiff] {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# the scene (the peer scripts use these)


def load_config(path=None) -> dict:
    return C.load_config(path or CONFIG)


def pin_indices(n: int, cfg: dict) -> list[int]:
    return C.pin_indices(n, cfg)


def grid(n: int, cfg: dict):
    """(n*n, 3) float64 initial positions, index j*n + i, at (i*h, 0, j*h): flat, horizontal."""
    import numpy as np

    h = float(cfg["spacing"])
    jj, ii = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = np.zeros((n * n, 3))
    x[:, 0] = (ii * h).ravel()
    x[:, 2] = (jj * h).ravel()
    return x


def inverse_masses(n: int, cfg: dict):
    import numpy as np

    w = np.full(n * n, 1.0 / float(cfg["mass"]))
    w[pin_indices(n, cfg)] = 0.0
    return w


def constraints(n: int, cfg: dict):
    """(a, b, rest, compliance, family) of every distance constraint, structural first.

    family: 0 structural, 1 shear, 2 bending (the order of C.FAMILIES); a = (i, j),
    b = (i + di, j + dj) with the offsets of bench/cloth.toml's springs.
    """
    import numpy as np

    x = grid(n, cfg)
    idx = np.arange(n * n).reshape(n, n)  # [j, i]
    a_all, b_all, c_all, f_all = [], [], [], []
    for f, (name, offs) in enumerate(C.family_offsets().items()):
        comp = float(cfg["constraints"][name]["compliance"])
        for di, dj in offs:
            i0, i1 = max(0, -di), n - max(0, di)
            j0, j1 = max(0, -dj), n - max(0, dj)
            a = idx[j0:j1, i0:i1].ravel()
            b = idx[j0 + dj: j1 + dj, i0 + di: i1 + di].ravel()
            a_all.append(a)
            b_all.append(b)
            c_all.append(np.full(a.size, comp))
            f_all.append(np.full(a.size, f, dtype=np.int8))
    a = np.concatenate(a_all)
    b = np.concatenate(b_all)
    rest = np.linalg.norm(x[b] - x[a], axis=1)
    assert a.size == C.spring_count(n), (a.size, C.spring_count(n))
    return a, b, rest, np.concatenate(c_all), np.concatenate(f_all)


def structural_strain(x, n: int, cfg: dict) -> tuple[float | None, float | None, bool]:
    """(max, mean) of (L − l)/l over the structural edges of final positions x, and whether
    every position is finite. Non-finite positions give (None, None, False)."""
    import numpy as np

    x = np.asarray(x, dtype=np.float64).reshape(n * n, 3)
    if not np.all(np.isfinite(x)):
        return None, None, False
    g = x.reshape(n, n, 3)  # [j, i]
    h = float(cfg["spacing"])
    along_i = np.linalg.norm(g[:, 1:] - g[:, :-1], axis=2).ravel()
    along_j = np.linalg.norm(g[1:, :] - g[:-1, :], axis=2).ravel()
    strain = (np.concatenate([along_i, along_j]) - h) / h
    return float(strain.max()), float(strain.mean()), True


def blew_up(max_strain, mean_strain, finite: bool, cfg: dict) -> str | None:
    limit = float(cfg.get("check", {}).get("blowup_strain", 1.0))
    if not finite:
        return "non-finite positions"
    if max_strain is not None and abs(max_strain) > limit:
        return f"max strain {max_strain:.3g} over {limit:.0%}"
    return None


def line(text, limit: int = 900) -> str:
    """One line of at most `limit` characters (the CSV's notes)."""
    return " ".join(str(text).split())[:limit]


def result_row(engine: str, version, solver: str, n: int, substeps: int, iterations: int, threads,
               *, seconds=None, frames=None, x=None, cfg=None, status=None, notes="") -> dict:
    """One CSV row. With x (final positions) and seconds: timing and strains, "blew up" when
    they say so. Without: an error or skipped row (status given, notes say why)."""
    r = {"engine": engine, "version": version, "solver": solver, "n": n, "substeps": substeps,
         "iterations": iterations, "threads": threads, "ms_per_frame": None, "max_strain": None,
         "mean_strain": None, "status": status or ERROR, "notes": line(notes) if notes else ""}
    if x is None:
        return r
    mx, mean, finite = structural_strain(x, n, cfg)
    why = blew_up(mx, mean, finite, cfg)
    r["max_strain"] = C._round(mx)
    r["mean_strain"] = C._round(mean)
    if seconds is not None and frames:
        r["ms_per_frame"] = C._round(seconds / frames * 1e3)
    if why:
        r["status"] = BLEW_UP
        r["notes"] = line("; ".join(s for s in (f"blew up: {why}", notes) if s))
    else:
        r["status"] = status or OK
    return r


def budget_check(cfg: dict, seconds_per_frame: float, frames: int) -> str | None:
    """The skip reason when `frames` frames at this pace pass [budget] seconds_per_run."""
    limit = float(cfg.get("budget", {}).get("seconds_per_run", 300))
    estimate = seconds_per_frame * frames
    if estimate > limit:
        return (f"skipped: {frames} frames would take about {estimate:.0f} s at the warm-up's "
                f"{seconds_per_frame * 1e3:.4g} ms/frame, over the {limit:.0f} s budget "
                "(stiff_cloth.toml [budget] seconds_per_run)")
    return None


def resolve_sizes_and_frames(ap, args):
    """Loads args.config and fills args.sizes and args.frames from it (or its [quick] table
    with --quick) where the command line left them out; returns the config."""
    cfg = load_config(args.config)
    if args.quick:
        args.sizes = args.sizes or list(cfg["quick"]["sizes"])
        args.frames = int(cfg["quick"]["frames"]) if args.frames is None else args.frames
    args.sizes = args.sizes or list(cfg["sizes"])
    args.frames = int(cfg["frames"]) if args.frames is None else args.frames
    if args.frames < 1:
        ap.error("--frames must be at least 1")
    return cfg


def peer_args(description: str, extra=None):
    """The command line every stiff-cloth peer takes; returns (args, cfg)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--config", default=str(CONFIG), help="the scene (default bench/stiff_cloth.toml)")
    ap.add_argument("--sizes", type=C.parse_sizes, help="comma-separated n (default: the toml's sizes)")
    ap.add_argument("--frames", type=int, help="timed frames (default: the toml's frames)")
    ap.add_argument("--quick", action="store_true", help="the [quick] sizes and frames")
    if extra:
        extra(ap)
    args = ap.parse_args()
    cfg = resolve_sizes_and_frames(ap, args)
    return args, cfg


def emit(r: dict) -> None:
    C.emit(r)


# ---------------------------------------------------------------------------------------------
# configurations


def configs(engines: list[str], cfg: dict) -> list[dict]:
    """Every configuration to run at each size: engine, the command's extra arguments, and the
    row fields an error row needs."""
    out = []
    for e in engines:
        if e == "sprung":
            for r in cfg.get("sprung", {}).get("runs", []):
                chains = str(r.get("chains", "off"))
                label = f"xpbd, tethers {r['tethers']}" + (", chains on" if chains == "on" else "")
                out.append({"engine": "sprung", "substeps": int(r["substeps"]),
                            "iterations": int(r["iterations"]), "threads": int(r["threads"]),
                            "tethers": str(r["tethers"]), "chains": chains, "solver": label})
        elif e == "jolt":
            j = cfg.get("jolt", {})
            for b in j.get("builds", []):
                for how in j.get("constraints", ["edges"]):
                    out.append({"engine": "jolt", "substeps": int(j["substeps"]),
                                "iterations": int(j["iterations"]), "threads": int(b["threads"]),
                                "solver": f"SoftBody {b['build']} {how}",
                                "args": ["--build", b["build"], "--threads", str(b["threads"]),
                                         "--constraints", how]})
            for b in j.get("tether_runs", []):
                out.append({"engine": "jolt", "substeps": int(j["substeps"]),
                            "iterations": int(j["iterations"]), "threads": int(b["threads"]),
                            "solver": f"SoftBody {b['build']} {b['constraints']} + LRA tethers",
                            "args": ["--build", b["build"], "--threads", str(b["threads"]),
                                     "--constraints", b["constraints"], "--tethers", "on"]})
        elif e == "newton":
            for r in cfg.get("newton", {}).get("runs", []):
                out.append({"engine": "newton", "substeps": int(r["substeps"]),
                            "iterations": int(r["iterations"]), "threads": 1,
                            "solver": {"xpbd": "SolverXPBD", "vbd": "SolverVBD",
                                       "style3d": "SolverStyle3D"}.get(r["solver"], r["solver"]),
                            "args": ["--solver", r["solver"], "--substeps", str(r["substeps"]),
                                     "--iterations", str(r["iterations"])]})
    return out


def key(r: dict) -> tuple:
    return (r.get("engine"), str(r.get("solver")), str(r.get("substeps")), str(r.get("iterations")),
            str(r.get("threads")), int(r["n"]))


def label(r: dict) -> str:
    return f"{r.get('engine')} {r.get('solver')} {r.get('substeps')}x{r.get('iterations')} {r.get('threads')}t"


# ---------------------------------------------------------------------------------------------
# running


class Sprung:
    """target/release/sprung bench stiff-cloth."""

    def __init__(self, path: str, build: bool):
        self.path = Path(path)
        self.error = None
        self.version = None
        if not self.path.exists() and build and self.path == SPRUNG:
            log("target/release/sprung is missing: cargo build --release -p sprung-cli --locked")
            try:
                p = subprocess.run(["cargo", "build", "--release", "-p", "sprung-cli", "--locked"], cwd=REPO)
                if p.returncode != 0:
                    self.error = f"cargo build --release -p sprung-cli --locked failed (exit status {p.returncode})"
            except OSError as e:
                self.error = f"cannot run cargo: {e}"
        if not self.path.exists():
            self.error = self.error or (f"{self.rel()} not found (build: cargo build --release -p "
                                        "sprung-cli --locked)")
            return
        try:
            v = subprocess.run([str(self.path), "--version"], capture_output=True, text=True, timeout=60)
            self.version = (v.stdout.strip().split() or [None])[-1]
        except (OSError, subprocess.SubprocessError) as e:
            self.error = f"cannot run {self.rel()}: {e}"

    def rel(self) -> str:
        try:
            return str(self.path.relative_to(REPO))
        except ValueError:
            return str(self.path)

    def command(self, c: dict, n: int, frames: int, precision: str) -> list[str]:
        return [str(self.path), "bench", "stiff-cloth", "--n", str(n), "--substeps", str(c["substeps"]),
                "--iterations", str(c["iterations"]), "--tethers", c["tethers"], "--chains", c.get("chains", "off"),
                "--frames", str(frames),
                "--precision", precision, "--threads", str(c["threads"]), "--json"]

    def run(self, c: dict, n: int, frames: int, precision: str, timeout: float) -> dict:
        base = dict(engine="sprung", version=self.version, solver=c["solver"], n=n,
                    substeps=c["substeps"], iterations=c["iterations"], threads=c["threads"])
        if self.error:
            return result_row(**base, status=ERROR, notes=self.error)
        cmd = self.command(c, n, frames, precision)
        shown = " ".join([self.rel(), *cmd[1:]])
        rows, tail, err = K.run_json(cmd, timeout)
        if err and err.startswith("timed out"):
            err = f"timed out after {timeout:.0f} s (stiff_cloth.toml [budget] timeout_per_run)"
        elif err:  # clap's own words ("error: unrecognized subcommand ...") say more than its last line
            said = [ln.strip() for ln in tail.splitlines() if ln.strip().lower().startswith("error")]
            if said:
                err = f"{err.split(':', 1)[0]}: {said[-1]}"
        rows = [r for r in rows if r.get("engine", "sprung") == "sprung" and r.get("n", n) == n]
        if err or not rows:
            return result_row(**base, status=ERROR,
                              notes=f"`{shown}` failed: {err or 'no JSON object on stdout'}")
        return self.adopt(rows[-1], base, c)

    def adopt(self, got: dict, base: dict, c: dict) -> dict:
        """sprung's own row, checked: the columns it lacks are filled from what was asked, and
        the notes say so; a non-finite or over-limit strain it reports is a blow-up."""
        r = {k: got.get(k) for k in COLUMNS}
        notes = [str(got.get("notes") or "")]
        missing = [k for k in COLUMNS if k not in got and k not in ("notes", "status")]
        for k in missing:
            r[k] = base.get(k)
        if missing:
            notes.append("not in sprung's JSON: " + ", ".join(missing))
        for k in ("substeps", "iterations", "threads"):
            if str(r.get(k)) != str(base[k]):
                notes.append(f"{k} {r.get(k)} asked {base[k]}")
        solver = str(r.get("solver") or "xpbd")
        r["solver"] = solver if "tether" in solver else c["solver"]
        mx, mean = num(r.get("max_strain")), num(r.get("mean_strain"))
        status = str(r.get("status") or OK)
        if status == OK and (mx is None or mean is None):
            status, why = BLEW_UP, "non-finite strain"
            notes.append(f"blew up: {why}")
        elif status == OK and abs(mx) > float(CFG.get("check", {}).get("blowup_strain", 1.0)):
            status = BLEW_UP
            notes.append(f"blew up: max strain {mx:.3g}")
        r["status"] = status
        r["notes"] = line("; ".join(x for x in notes if x))
        return r


CFG: dict = {}


def run_peer(c: dict, n: int, frames: int, config: str, timeout: float) -> dict:
    script = BENCH / "peers" / ("jolt.py" if c["engine"] == "jolt" else "newton_stiff.py")
    cmd = [str(C.venv_python()), str(script), "--sizes", str(n), "--frames", str(frames),
           "--config", config, *c.get("args", [])]
    rows, tail, err = K.run_json(cmd, timeout)
    if err and err.startswith("timed out"):
        err = (f"skipped: timed out after {timeout:.0f} s (stiff_cloth.toml [budget] timeout_per_run)")
    rows = [r for r in rows if r.get("engine") == c["engine"] and r.get("n") == n]
    if rows:
        r = rows[-1]
        if err:
            r["notes"] = line("; ".join(x for x in (r.get("notes"), f"process: {err}") if x))
        return r
    base = dict(engine=c["engine"], version=None, solver=c["solver"], n=n, substeps=c["substeps"],
                iterations=c["iterations"], threads=c["threads"])
    status = SKIPPED if (err or "").startswith("skipped") else ERROR
    return result_row(**base, status=status, notes=err or "the script printed no row")


def keep_fastest(runs: list[dict]) -> dict:
    ok = [r for r in runs if r.get("status") == OK and num(r.get("ms_per_frame")) is not None]
    if not ok:
        return runs[-1]
    best = dict(min(ok, key=lambda r: num(r["ms_per_frame"])))
    if len(runs) > 1:
        times = ", ".join(fmt(r.get("ms_per_frame")) or r.get("status", "?") for r in runs)
        strains = {fmt(r.get("max_strain"), 6) for r in ok}
        extra = f"fastest of {len(runs)} runs ({times} ms/frame)"
        if len(strains) > 1:
            extra += f"; max strain differed between runs: {', '.join(sorted(strains))}"
        best["notes"] = line("; ".join(x for x in (best.get("notes"), extra) if x))
    return best


# ---------------------------------------------------------------------------------------------
# results


def load_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = [dict(r) for r in csv.DictReader(f)]
    out = []
    for r in rows:
        try:
            r["n"] = int(r["n"])
        except (KeyError, ValueError):
            continue
        out.append(r)
    return out


def sorted_rows(rows: list[dict]) -> list[dict]:
    order = {e: i for i, e in enumerate(ENGINES)}
    return sorted(rows, key=lambda r: (order.get(r.get("engine"), 99), label(r), int(r["n"])))


def write_csv(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in sorted_rows(rows):
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    atomic_write(path, buf.getvalue().encode())


def pct(x) -> str:
    v = num(x)
    return "" if v is None else f"{v * 100:.3g} %"


def write_md(path: Path, rows: list[dict], machine: str, cfg: dict, frames: int) -> None:
    rows = sorted_rows(rows)
    sizes = sorted({int(r["n"]) for r in rows})
    labels = list(dict.fromkeys(label(r) for r in rows))
    fps = float(cfg["fps"])
    out = [f"# Stiff-cloth benchmark: sprung and its peers ({machine})", "",
           f"The cloth of `bench/stiff_cloth.toml`: n x n particles {float(cfg['spacing']) * 100:g} cm "
           f"apart, {float(cfg['mass']):g} kg each, flat, two corners pinned; compliance "
           f"{cfg['constraints']['structural']['compliance']:g} (structural), "
           f"{cfg['constraints']['shear']['compliance']:g} (shear) and "
           f"{cfg['constraints']['bending']['compliance']:g} m/N (bending, i to i+2); {frames} frames at {fps:g} Hz from "
           "rest. Per cell: ms per frame (every substep and iteration), then the maximum structural "
           "strain (L − l)/l after the last frame. Configuration: engine, solver, substeps x "
           "iterations per frame, threads. See `bench/README.md` for what each engine runs.", ""]
    head = "| configuration | " + " | ".join(f"n = {n}" for n in sizes) + " |"
    out += [head, "|---" + "|---:" * len(sizes) + "|"]
    for lab in labels:
        cells = []
        for n in sizes:
            r = next((x for x in rows if label(x) == lab and int(x["n"]) == n), None)
            if r is None:
                cells.append("")
            elif r.get("status") == OK:
                cells.append(f"{fmt(r.get('ms_per_frame'))} ms, {pct(r.get('max_strain'))}")
            elif r.get("status") == BLEW_UP:
                ms = fmt(r.get("ms_per_frame"))
                cells.append(f"**blew up**{f' ({ms} ms)' if ms else ''}")
            else:
                cells.append(str(r.get("status") or ""))
        out.append(f"| {lab} | " + " | ".join(cells) + " |")
    out += ["", "## All rows", "",
            "| engine | version | solver | n | substeps | iterations | threads | ms/frame | max strain | mean strain | status |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        out.append(f"| {r.get('engine')} | {r.get('version') or ''} | {r.get('solver')} | {r['n']} | "
                   f"{r.get('substeps')} | {r.get('iterations')} | {r.get('threads')} | "
                   f"{fmt(r.get('ms_per_frame'))} | {pct(r.get('max_strain'))} | "
                   f"{pct(r.get('mean_strain'))} | {r.get('status')} |")
    noted = [r for r in rows if r.get("notes")]
    if noted:
        out += ["", "## Notes", ""]
        for r in noted:
            out.append(f"- {label(r)}, n = {r['n']}: {r['notes']}")
    out.append("")
    atomic_write(path, "\n".join(out).encode())


def write_png(path: Path, rows: list[dict], machine: str, frames: int) -> str | None:
    """Two panels against n: ms per frame (a cross where the run blew up: its time still
    counts) and max strain (blown-up runs as crosses along the top, side by side); the
    configurations with no measurement at all (errors, skips) are named under the legend."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # noqa: BLE001
        return f"no stiff_cloth.png: matplotlib unavailable ({e})"
    rows = sorted_rows(rows)
    labels = list(dict.fromkeys(label(r) for r in rows))
    fig, (ax_t, ax_s) = plt.subplots(1, 2, figsize=(13, 6), dpi=110)
    blown, missing = [], []
    timed = [lab for lab in labels if any(label(r) == lab and num(r.get("ms_per_frame")) for r in rows)]
    for k, lab in enumerate(labels):
        mine = [r for r in rows if label(r) == lab]
        sprung = lab.startswith("sprung")
        style = dict(linestyle="-" if sprung else "--", linewidth=2.2 if sprung else 1.4)
        # One colour per configuration (tab20 has twenty; the default cycle only ten).
        color = plt.get_cmap("tab20")(k % 20)
        times = sorted((int(r["n"]), num(r["ms_per_frame"]), r.get("status") == OK)
                       for r in mine if num(r.get("ms_per_frame")))
        if not times:
            why = sorted({str(r.get("status")) for r in mine})
            missing.append(f"{lab} ({', '.join(why)})")
            continue
        ns, ms, ok = zip(*times)
        ax_t.plot(ns, ms, color=color, label=lab, **style)
        ax_t.plot([a for a, o in zip(ns, ok) if o], [b for b, o in zip(ms, ok) if o], "o", color=color)
        ax_t.plot([a for a, o in zip(ns, ok) if not o], [b for b, o in zip(ms, ok) if not o], "x",
                  color=color, markersize=9, mew=2.2)
        good = sorted((int(r["n"]), num(r["max_strain"])) for r in mine
                      if r.get("status") == OK and num(r.get("max_strain")) is not None)
        if good:
            gn, gs = zip(*good)
            ax_s.plot(gn, [max(v, 1e-7) for v in gs], marker="o", color=color, **style)
        slot = timed.index(lab) - (len(timed) - 1) / 2
        for r in mine:
            if r.get("status") == BLEW_UP:
                blown.append((int(r["n"]) * 1.035 ** slot, color))
    limit = float(CFG.get("check", {}).get("blowup_strain", 1.0)) if CFG else 1.0
    top = limit * 1.6
    if blown:
        xs, cs = zip(*blown)
        ax_s.scatter(xs, [top] * len(xs), marker="x", s=80, linewidths=2.2, c=list(cs), zorder=3)
    ax_s.axhline(limit, color="0.4", linewidth=0.8, linestyle=":")
    ax_s.text(0.01, limit, f" {limit:.0%}: blew up above", transform=ax_s.get_yaxis_transform(),
              va="bottom", fontsize=8, color="0.3")
    fps = float(CFG.get("fps", 60)) if CFG else 60.0
    ax_t.axhline(1e3 / fps, color="0.4", linewidth=0.8, linestyle=":")
    ax_t.text(0.01, 1e3 / fps, f" {1e3 / fps:.1f} ms: one frame at {fps:g} Hz",
              transform=ax_t.get_yaxis_transform(), va="bottom", fontsize=8, color="0.3")
    ax_t.set_yscale("log")
    ax_t.set_ylabel("ms per frame (all substeps; x: the run blew up)")
    ax_t.set_title("time per frame")
    ax_s.set_yscale("log")
    lo = min([num(r["max_strain"]) for r in rows if r.get("status") == OK and num(r.get("max_strain"))]
             or [1e-2])
    ax_s.set_ylim(max(lo / 2, 1e-7), top * 1.6)
    ax_s.set_ylabel("max structural strain after the last frame")
    ax_s.set_title("max strain (x along the top: blew up)")
    sizes = sorted({int(r["n"]) for r in rows})
    for ax in (ax_t, ax_s):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("n (cloth of n x n particles)")
        ax.grid(True, which="both", alpha=0.3)
        if sizes:
            ax.set_xticks(sizes)
            ax.set_xticklabels([f"{n}" for n in sizes])
            ax.set_xlim(sizes[0] / 1.3, sizes[-1] * 1.3)
    handles, names = ax_t.get_legend_handles_labels()
    rows_of_legend = (len(names) + 2) // 3 + (1 if missing else 0)
    if handles:
        fig.legend(handles, names, fontsize=8, loc="lower center", ncol=3, frameon=False,
                   bbox_to_anchor=(0.5, 0.03 if missing else 0.0))
    if missing:
        fig.text(0.5, 0.005, "no measurement: " + "; ".join(missing), ha="center", va="bottom",
                 fontsize=7.5, color="0.3", wrap=True)
    fig.suptitle(f"Stiff cloth (bench/stiff_cloth.toml, {frames} frames at 60 Hz), {machine}")
    fig.tight_layout(rect=(0, 0.05 + 0.033 * rows_of_legend, 1, 1))
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write(path, buf.getvalue())
    return None


def machine_txt(args, sprung_version, started: str, load0, previous: str) -> str:
    from importlib import metadata

    lines = [
        f"date: {started}",
        f"cpu: {K.cpu_model()}",
        f"cores: {os.cpu_count()} (os.cpu_count)",
        f"memory: {K.mem_total()}",
        f"os: {K.os_name()}",
        f"python: {platform.python_version()} ({sys.executable})",
        f"node: {node_version() or 'not found'}",
        f"load average at start: {' '.join(f'{x:.2f}' for x in load0)}",
        f"sprung: {sprung_version or 'not available'}; repository commit {K.git_commit()}",
        "packages (bench/.venv; jolt-physics in bench/.jolt):",
    ]
    for name in REPORTED:
        try:
            lines.append(f"  {name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            lines.append(f"  {name} not installed")
    lines.append(f"  jolt-physics {jolt_version() or 'not installed'}")
    runs = [ln for ln in previous.splitlines() if ln.startswith("run: ")]
    command = " ".join(shlex.quote(a) for a in sys.argv[1:])
    runs.append(f"run: {started} python3 bench/stiff_cloth.py {command} (sizes "
                f"{','.join(map(str, args.sizes))}; frames {args.frames}; engines {','.join(args.engines)}; "
                f"load {load0[0]:.2f})")
    lines.append("runs whose rows stiff_cloth.csv holds (a later run replaces the rows it re-measures):")
    lines += runs
    return "\n".join(lines) + "\n"


def node_version() -> str | None:
    try:
        return subprocess.run(["node", "--version"], capture_output=True, text=True, timeout=30).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def jolt_version() -> str | None:
    p = BENCH / ".jolt" / "node_modules" / "jolt-physics" / "package.json"
    try:
        return json.loads(p.read_text()).get("version")
    except (OSError, ValueError):
        return None


def write_all(out: Path, rows: list[dict], machine: str, frames: int) -> None:
    write_csv(out / "stiff_cloth.csv", rows)
    write_md(out / "stiff_cloth.md", rows, machine, CFG, frames)
    why = write_png(out / "stiff_cloth.png", rows, machine, frames)
    if why:
        log(why)


# ---------------------------------------------------------------------------------------------


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=C.parse_sizes, help="comma-separated n (default: the toml's sizes)")
    ap.add_argument("--frames", type=int, help="timed frames (default: the toml's frames, 180)")
    ap.add_argument("--engines", default=",".join(ENGINES), help=f"comma-separated, from {','.join(ENGINES)}")
    ap.add_argument("--only", help="run only configurations whose label contains this text")
    ap.add_argument("--quick", action="store_true", help="smoke test: the toml's [quick] sizes and frames")
    ap.add_argument("--repeats", type=int, help="runs per configuration (default: [timing] repeats)")
    ap.add_argument("--config", default=str(CONFIG), help="the scene (default bench/stiff_cloth.toml)")
    ap.add_argument("--out", help="results folder (default bench/results/<machine>[/quick])")
    ap.add_argument("--sprung", default=str(SPRUNG), help="the sprung binary (default $CARGO_TARGET_DIR/release/sprung, else target/release/sprung)")
    ap.add_argument("--no-build", action="store_true", help="never run cargo build for a missing sprung")
    ap.add_argument("--fresh", action="store_true", help="drop the rows already in stiff_cloth.csv")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: rewrite stiff_cloth.md and stiff_cloth.png from stiff_cloth.csv")
    args = ap.parse_args()
    cfg = resolve_sizes_and_frames(ap, args)
    args.repeats = int(cfg.get("timing", {}).get("repeats", 2)) if args.repeats is None else args.repeats
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    args.engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    unknown = [e for e in args.engines if e not in ENGINES]
    if unknown:
        ap.error(f"unknown engine(s) {', '.join(unknown)}; choose from {', '.join(ENGINES)}")
    return args, cfg


def main() -> int:
    global CFG
    args, cfg = parse_args()
    CFG = cfg
    err = C.bootstrap(PACKAGES)  # re-executes inside bench/.venv
    if err:
        log(f"{err}; the peers cannot run without bench/.venv")
        return 1
    started = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    load0 = os.getloadavg()
    machine = K.machine_slug()
    out = Path(args.out) if args.out else BENCH / "results" / machine / ("quick" if args.quick else "")
    out.mkdir(parents=True, exist_ok=True)
    timeout = float(cfg.get("budget", {}).get("timeout_per_run", 900))
    rows = [] if args.fresh else load_csv(out / "stiff_cloth.csv")
    if args.report_only:
        write_md(out / "stiff_cloth.md", rows, machine, cfg, args.frames)
        why = write_png(out / "stiff_cloth.png", rows, machine, args.frames)
        log(why or f"wrote {out / 'stiff_cloth.md'} and stiff_cloth.png from {len(rows)} rows")
        return 0

    def put(r: dict) -> None:
        k = key(r)
        rows[:] = [x for x in rows if key(x) != k]
        rows.append(r)

    sprung = Sprung(args.sprung, build=not args.no_build) if "sprung" in args.engines else None
    if sprung and sprung.error:
        log(f"sprung: {sprung.error}")
    mt = out / "stiff_cloth.machine.txt"
    previous = mt.read_text(errors="replace") if rows and mt.exists() else ""
    atomic_write(mt, machine_txt(args, sprung.version if sprung else None, started, load0, previous).encode())
    todo = [c for c in configs(args.engines, cfg) if not args.only or args.only in label(dict(c, n=0))]
    log(f"machine {machine}; sizes {args.sizes}; frames {args.frames}; {len(todo)} configurations; "
        f"results in {out}")
    for n in args.sizes:
        for c in todo:
            got = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                load = os.getloadavg()[0]
                if c["engine"] == "sprung":
                    r = sprung.run(c, n, args.frames, str(cfg.get("precision", "f32")), timeout)
                else:
                    r = run_peer(c, n, args.frames, args.config, timeout)
                r["notes"] = line("; ".join(x for x in (r.get("notes"), f"load {load:.2f}") if x))
                got.append(r)
                wall = time.perf_counter() - t0
                log(f"n={n} {label(r)}: {r.get('status')} {fmt(r.get('ms_per_frame'))} ms/frame, "
                    f"max strain {fmt(r.get('max_strain'))} ({wall:.0f} s)"
                    + (f": {r.get('notes')}" if r.get("status") != OK else ""))
                if r.get("status") != OK:
                    break  # an error, a blow-up or a skip says the same the second time
            put(keep_fastest(got))
            write_all(out, rows, machine, args.frames)
    write_all(out, rows, machine, args.frames)
    print((out / "stiff_cloth.md").read_text())
    log(f"wrote {out / 'stiff_cloth.csv'}, stiff_cloth.md, stiff_cloth.png, stiff_cloth.machine.txt")
    return 0


def self_test() -> int:
    """`python3 bench/stiff_cloth.py --self-test`: the scene, the strain measure, the blow-up
    rule, the sprung error rows and the CSV, checked against closed forms; prints
    'N passed, M failed' and exits non-zero on a failure."""
    import tempfile

    import numpy as np

    global CFG
    cfg = CFG = load_config()
    h = float(cfg["spacing"])
    results = []

    def check(name, cond, detail=""):
        results.append(bool(cond))
        if not cond:
            print(f"FAIL {name} {detail}", file=sys.stderr)

    for n in range(3, 10):
        a, b, rest, comp, fam = constraints(n, cfg)
        counts = [int((fam == f).sum()) for f in range(3)]
        check(f"counts n={n}", counts == [2 * n * (n - 1), 2 * (n - 1) ** 2, 2 * n * (n - 2)], counts)
        pairs = {(min(x, y), max(x, y)) for x, y in zip(a.tolist(), b.tolist())}
        check(f"no repeated pair n={n}", len(pairs) == a.size)
        want = {0: h, 1: h * math.sqrt(2.0), 2: 2 * h}
        check(f"rest lengths n={n}", all(np.allclose(rest[fam == f], L, rtol=1e-12) for f, L in want.items()))
        check(f"compliances n={n}", np.all(comp[fam == 2] == cfg["constraints"]["bending"]["compliance"])
              and np.all(comp[fam < 2] == 0.0))
    n = 6
    x = grid(n, cfg)
    mx, mean, finite = structural_strain(x, n, cfg)
    check("rest grid: zero strain", finite and abs(mx) < 1e-12 and abs(mean) < 1e-12, (mx, mean))
    mx, mean, _ = structural_strain(1.5 * x, n, cfg)
    check("grid scaled 1.5: strain 0.5", abs(mx - 0.5) < 1e-12 and abs(mean - 0.5) < 1e-12, (mx, mean))
    y = x.copy()
    y[n * n - 1, 0] += h  # corner (n-1, n-1) one spacing further along x
    mx, mean, _ = structural_strain(y, n, cfg)
    edges = 2 * n * (n - 1)  # its edge along i doubles (strain 1), along j becomes sqrt(2) h
    check("one corner moved: max 1", abs(mx - 1.0) < 1e-12, mx)
    check("one corner moved: mean", abs(mean - math.sqrt(2.0) / edges) < 1e-12, (mean, math.sqrt(2.0) / edges))
    check("strain 100 % is not a blow-up, above it is", blew_up(1.0, 0.0, True, cfg) is None
          and blew_up(1.0 + 1e-9, 0.0, True, cfg) and blew_up(-1.0 - 1e-9, 0.0, True, cfg))
    y[n * n - 1, 0] += 0.5 * h
    r = result_row("e", "1", "s", n, 20, 1, 1, seconds=1.8, frames=180, x=y, cfg=cfg)
    check("strain 150 %: blew up", r["status"] == BLEW_UP and "max strain 1.5" in r["notes"], r)
    check("ms per frame", r["ms_per_frame"] == 10.0, r["ms_per_frame"])
    y[3, 1] = float("nan")
    r = result_row("e", "1", "s", n, 20, 1, 1, seconds=1.0, frames=180, x=y, cfg=cfg)
    check("NaN: blew up", r["status"] == BLEW_UP and r["max_strain"] is None and "non-finite" in r["notes"], r)
    c = {"substeps": 20, "iterations": 1, "threads": 2, "tethers": "on", "solver": "xpbd, tethers on"}
    r = Sprung("/nonexistent/sprung", build=False).run(c, 64, 180, "f32", 60)
    check("missing sprung: error row", r["status"] == ERROR and "not found" in r["notes"]
          and r["solver"] == "xpbd, tethers on" and r["threads"] == 2, r)
    with tempfile.TemporaryDirectory() as tmp:
        fake = Path(tmp) / "sprung"
        fake.write_text("#!/bin/sh\n[ \"$1\" = --version ] && { echo 'sprung 0.1.0'; exit 0; }\n"
                        "echo \"error: unrecognized subcommand 'stiff-cloth'\" >&2\n"
                        "echo \"For more information, try '--help'.\" >&2\nexit 2\n")
        fake.chmod(0o755)
        r = Sprung(str(fake), build=False).run(c, 64, 180, "f32", 60)
        check("failing sprung: its message", r["status"] == ERROR and r["version"] == "0.1.0"
              and "exit status 2: error: unrecognized subcommand 'stiff-cloth'" in r["notes"]
              and "--tethers on" in r["notes"], r)
        good = Path(tmp) / "sprung-ok"
        row = {"engine": "sprung", "version": "0.2.0", "solver": "xpbd", "n": 64, "substeps": 20,
               "iterations": 1, "threads": 2, "ms_per_frame": 1.5, "max_strain": 0.01,
               "mean_strain": 0.001, "status": "ok", "notes": ""}
        good.write_text(f"#!/bin/sh\necho '{json.dumps(row)}'\n")
        good.chmod(0o755)
        r = Sprung(str(good), build=False).run(c, 64, 180, "f32", 60)
        check("sprung's row adopted", r["status"] == OK and r["ms_per_frame"] == 1.5
              and r["solver"] == "xpbd, tethers on", r)
        row.update(max_strain=2.0)
        good.write_text(f"#!/bin/sh\necho '{json.dumps(row)}'\n")
        r = Sprung(str(good), build=False).run(c, 64, 180, "f32", 60)
        check("sprung's 200 % strain: blew up", r["status"] == BLEW_UP, r)
        runs = [dict(row, status=OK, ms_per_frame=v, max_strain=0.01) for v in (3.0, 2.0)]
        best = keep_fastest(runs)
        check("fastest kept", best["ms_per_frame"] == 2.0 and "fastest of 2 runs (3, 2 ms/frame)" in best["notes"],
              best)
        path = Path(tmp) / "stiff_cloth.csv"
        write_csv(path, runs[:1] + [dict(row, n=128)])
        with open(path, newline="") as f:
            got = list(csv.reader(f))
        check("csv columns", got[0] == COLUMNS and len(got) == 3, got[0])
        check("csv reads back", [int(r["n"]) for r in load_csv(path)] == [64, 128])
    failed = results.count(False)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    if "--self-test" in sys.argv[1:]:
        err = C.bootstrap(PACKAGES)  # numpy, inside bench/.venv
        sys.exit(1 if err else self_test())
    sys.exit(main())
