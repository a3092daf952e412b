"""The side-by-side cloth benchmark: sprung against its peers, on the cloth of bench/cloth.toml.

    python3 bench/cloth.py [--sizes 64,128,256] [--steps 1000] [--engines sprung,numpy,...]
    python3 bench/cloth.py --quick          # sizes 16,32, 50 steps: a smoke test

Runs sprung (target/release/sprung bench cloth ...) and every peer (bench/peers/<engine>.py,
each in its own process, inside bench/.venv) one after another at each size, checks each
sag against sprung f32's, and writes bench/results/<machine>/cloth.csv, cloth.md, cloth.png
and machine.txt (a --quick run writes into bench/results/<machine>/quick/). Rows already in
cloth.csv for other sizes or engines are kept (same step count), so sizes can be run one at
a time; --fresh starts the file over.
"""

from __future__ import annotations

import argparse
import csv
import datetime as _dt
import importlib.util
import io
import json
import os
import platform
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "_bench_common", Path(__file__).resolve().parent / "peers" / "_common.py")
C = sys.modules[_spec.name] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report import (  # noqa: E402 (bench/ on the path first)
    CSV_COLUMNS,
    ENGINES,
    key,
    label,
    num,
    reference,
    check_sags,
    load_csv,
    atomic_write,
    fmt,
    write_csv,
    sorted_rows,
    speedup_base,
    write_md,
    write_png,
    write_all,
)

PEERS = ENGINES[1:]

BENCH = C.BENCH
REPO = BENCH.parent
SPRUNG = REPO / "target" / "release" / "sprung"
PACKAGES = ["numpy>=1.26", "matplotlib>=3.7"]
# versions reported in machine.txt (pip names)
REPORTED = ["numpy", "matplotlib", "taichi", "newton", "warp-lang", "mujoco", "rapier3d"]



def log(msg: str) -> None:
    print(f"[cloth] {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# command line


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=C.parse_sizes, help="comma-separated n (default: cloth.toml sizes)")
    ap.add_argument("--steps", type=int, help="timed steps (default: cloth.toml steps)")
    ap.add_argument("--engines", default=",".join(ENGINES),
                    help=f"comma-separated, from {','.join(ENGINES)} (default: all)")
    ap.add_argument("--quick", action="store_true", help="smoke test: cloth.toml [quick] sizes and steps")
    ap.add_argument("--config", default=str(C.CONFIG), help="the cloth (default bench/cloth.toml)")
    ap.add_argument("--out", help="results folder (default bench/results/<machine>[/quick])")
    ap.add_argument("--sprung", default=str(SPRUNG), help="the sprung binary (default target/release/sprung)")
    ap.add_argument("--no-build", action="store_true", help="never run cargo build for a missing sprung")
    ap.add_argument("--fresh", action="store_true", help="drop the rows already in cloth.csv")
    args = ap.parse_args()
    cfg = C.load_config(args.config)
    if args.quick:
        args.sizes = args.sizes or list(cfg["quick"]["sizes"])
        args.steps = args.steps or int(cfg["quick"]["steps"])
    args.sizes = args.sizes or list(cfg["sizes"])
    args.steps = args.steps or int(cfg["steps"])
    args.engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    unknown = [e for e in args.engines if e not in ENGINES]
    if unknown:
        ap.error(f"unknown engine(s) {', '.join(unknown)}; choose from {', '.join(ENGINES)}")
    return args, cfg


# ---------------------------------------------------------------------------------------------
# the machine


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown-cpu"


def machine_slug() -> str:
    model = cpu_model().lower()
    model = re.sub(r"\((r|tm)\)", "", model)
    model = re.sub(r"\b(cpu|processor)\b", " ", model) if len(model.split()) > 2 else model
    model = re.sub(r"@.*$", "", model)
    slug = re.sub(r"[^a-z0-9]+", "-", model).strip("-") or "cpu"
    return f"{slug}-{os.cpu_count()}c"


def mem_total() -> str:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                kb = int(line.split()[1])
                return f"{kb / 1024 / 1024:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def os_name() -> str:
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                return f"{line.split('=', 1)[1].strip(chr(34))}, kernel {platform.release()}"
    except OSError:
        pass
    return f"{platform.system()} {platform.release()}"


def git_commit() -> str:
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return f"{head}{' (with uncommitted changes)' if dirty else ''}" if head else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine_txt(args, sprung_version: str | None, started: str, load0, previous: str = "") -> str:
    """The machine now, and one `run:` line per run whose rows cloth.csv holds."""
    from importlib import metadata

    lines = [
        f"date: {started}",
        f"cpu: {cpu_model()}",
        f"cores: {os.cpu_count()} (os.cpu_count)",
        f"memory: {mem_total()}",
        f"os: {os_name()}",
        f"python: {platform.python_version()} ({sys.executable})",
        f"load average at start: {' '.join(f'{x:.2f}' for x in load0)}",
        f"sprung: {sprung_version or 'not available'}; repository commit {git_commit()}",
        "packages (bench/.venv):",
    ]
    for name in REPORTED:
        try:
            lines.append(f"  {name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            lines.append(f"  {name} not installed")
    runs = [ln for ln in previous.splitlines() if ln.startswith("run: ")]
    command = " ".join(shlex.quote(a) for a in sys.argv[1:])
    runs.append(f"run: {started} python3 bench/cloth.py {command} (sizes {','.join(map(str, args.sizes))}; "
                f"steps {args.steps}; engines {','.join(args.engines)}; load {load0[0]:.2f})")
    lines.append("runs whose rows cloth.csv holds (a later run replaces the rows it re-measures):")
    lines += runs
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# running things


def run_json(cmd: list[str], timeout: float, cwd=REPO) -> tuple[list[dict], str, str | None]:
    """Run cmd; returns (JSON objects on stdout, last stderr lines, error line or None)."""
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        tail = (e.stderr or b"")
        tail = tail.decode(errors="replace") if isinstance(tail, bytes) else tail
        rows = parse_rows(e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or ""))
        return rows, tail[-2000:], f"timed out after {timeout:.0f} s (cloth.toml [budget] timeout_per_run)"
    except OSError as e:
        return [], "", f"cannot run {cmd[0]}: {e}"
    rows = parse_rows(p.stdout)
    err = None
    if p.returncode != 0:
        if p.returncode < 0:
            err = f"killed by signal {-p.returncode}" + (" (out of memory?)" if p.returncode == -9 else "")
        else:
            err = f"exit status {p.returncode}"
        last = [ln for ln in p.stderr.strip().splitlines() if ln.strip()]
        if last:
            err += f": {last[-1].strip()}"
    return rows, p.stderr[-2000:], err


def parse_rows(text: str) -> list[dict]:
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("{"):
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(obj, dict):
            rows.append(obj)
    return rows


def error_row(engine, n, steps, why, **kw) -> dict:
    return C.row(engine, kw.pop("version", None), n, steps, error=why, **kw)


# --- sprung --------------------------------------------------------------------------------


class Sprung:
    """target/release/sprung and what its `bench cloth` takes."""

    def __init__(self, path: str, cfg: dict, build: bool):
        self.path = Path(path)
        self.cfg = cfg
        self.error: str | None = None
        self.version: str | None = None
        self.options: set[str] = set()
        self.extra: list[str] = []
        self.unpassed: list[str] = []
        if not self.path.exists() and build and self.path == SPRUNG:
            self.build()
        if not self.path.exists():
            self.error = self.error or f"{self.rel()} not found (build: cargo build --release -p sprung-cli --locked)"
            return
        try:
            v = subprocess.run([str(self.path), "--version"], capture_output=True, text=True, timeout=60)
            self.version = (v.stdout.strip().split() or [None])[-1]
            h = subprocess.run([str(self.path), "bench", "cloth", "--help"], capture_output=True,
                               text=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as e:
            self.error = f"cannot run {self.rel()}: {e}"
            return
        if h.returncode != 0:
            first = next((ln for ln in (h.stderr or h.stdout).splitlines() if ln.strip()), "")
            self.error = f"{self.rel()} has no `bench cloth` yet ({first.strip()})"
            return
        self.options = set(re.findall(r"--[a-z0-9][a-z0-9-]*", h.stdout))
        self.extra = self.config_options()

    def rel(self) -> str:
        try:
            return str(self.path.relative_to(REPO))
        except ValueError:
            return str(self.path)

    def build(self) -> None:
        log("target/release/sprung is missing: cargo build --release -p sprung-cli --locked")
        try:
            p = subprocess.run(["cargo", "build", "--release", "-p", "sprung-cli", "--locked"], cwd=REPO)
        except OSError as e:
            self.error = f"cannot run cargo: {e}"
            return
        if p.returncode != 0:
            self.error = f"cargo build --release -p sprung-cli --locked failed (exit status {p.returncode})"

    def config_options(self) -> list[str]:
        """cloth.toml's values as options, for those that `sprung bench cloth --help` lists."""
        c = self.cfg
        s = c["springs"]
        gx, gy, gz = (float(x) for x in c["gravity"])
        candidates = [
            (["--spacing"], c["spacing"]),
            (["--mass", "--particle-mass"], c["mass"]),
            (["--dt"], c["dt"]),
        ]
        # sprung's --gravity is the magnitude along −y
        if gx == 0.0 and gz == 0.0 and gy <= 0.0:
            candidates.append((["--gravity"], -gy))
        else:
            self.unpassed.append("gravity (not along −y)")
        for fam in ("structural", "shear", "bending"):
            candidates.append(([f"--k-{fam}", f"--{fam}-stiffness"], s[fam]["stiffness"]))
            candidates.append(([f"--kd-{fam}", f"--{fam}-damping"], s[fam]["damping"]))
        out = []
        for names, value in candidates:
            found = next((nm for nm in names if nm in self.options), None)
            if found:
                out += [found, repr(float(value))]
            else:
                self.unpassed.append(names[0].lstrip("-"))
        if [list(p) for p in c["pins"]] != [[0, 0], [-1, 0]]:
            self.unpassed.append("pins (sprung pins (0,0) and (n-1,0))")
        for flag in ("--no-stream", "--quiet"):  # not needed here: skip the bandwidth probe
            if flag in self.options:
                out.append(flag)
        return out

    def configs(self) -> list[tuple[str, int]]:
        sc = self.cfg.get("sprung", {})
        return ([("f32", int(t)) for t in sc.get("threads", [1, 2])]
                + [("f64", int(t)) for t in sc.get("f64_threads", [2])])

    def run(self, n: int, steps: int, precision: str, threads: int, timeout: float) -> dict:
        kw = dict(threads=threads, precision=precision, version=self.version)
        if self.error:
            return error_row("sprung", n, steps, self.error, **kw)
        base = [str(self.path)]
        sub = ["bench", "cloth", "--n", str(n), "--steps", str(steps), "--precision", precision]
        tail = ["--json"]
        tries = [base + sub + ["--threads", str(threads)] + self.extra + tail,
                 base + ["--threads", str(threads)] + sub + self.extra + tail]
        if self.extra:  # in case an option's value format is not the one sprung expects
            tries.append(base + ["--threads", str(threads)] + sub + tail)
        err = None
        for cmd in tries:
            rows, _, err = run_json(cmd, timeout)
            rows = [r for r in rows if r.get("engine", "sprung") == "sprung"]
            if rows and not err:
                r = dict(rows[-1])
                r.setdefault("engine", "sprung")
                r.setdefault("version", self.version)
                r.setdefault("n", n)
                r.setdefault("particles", n * n)
                r.setdefault("springs", C.spring_count(n))
                r.setdefault("steps", steps)
                r.setdefault("threads", threads)
                r.setdefault("precision", precision)
                if r.get("ns_per_particle_step") is None and r.get("ms_per_step") is not None:
                    r["ns_per_particle_step"] = float(r["ms_per_step"]) * 1e6 / (n * n)
                notes = [str(r.get("note") or "")]
                passed = [a for a in self.extra if a in cmd and a.startswith("--")
                          and a not in ("--no-stream", "--quiet")]
                if passed:
                    notes.append("cloth.toml passed as " + " ".join(passed))
                if not passed or self.unpassed:
                    left = ", ".join(self.unpassed) if passed else "all"
                    notes.append(f"cloth.toml values not passed (sprung's defaults): {left}")
                if r.get("springs") != C.spring_count(n):
                    notes.append(f"springs {r.get('springs')} != {C.spring_count(n)}")
                r["note"] = "; ".join(x for x in notes if x)
                return r
        return error_row("sprung", n, steps, err or "no JSON object on stdout", **kw)


# --- peers ---------------------------------------------------------------------------------


def peer_runs(engine: str, cfg: dict) -> list[list[str]]:
    """The extra command-line arguments of each process to run for this peer at one size."""
    if engine in ("taichi", "numpy"):
        return [["--precision", p] for p in cfg.get(engine, {}).get("precisions", ["f32"])]
    if engine == "mujoco":  # one process for all integrators: the model compile is the slow part
        return [["--integrators", ",".join(cfg.get("mujoco", {}).get("integrators", ["Euler"]))]]
    return [[]]


def run_peer(engine: str, extra: list[str], n: int, steps: int, config: str, timeout: float) -> list[dict]:
    script = BENCH / "peers" / f"{engine}.py"
    cmd = [str(C.venv_python()), str(script), "--sizes", str(n), "--steps", str(steps),
           "--config", config, *extra]
    rows, _, err = run_json(cmd, timeout)
    rows = [r for r in rows if r.get("engine") == engine and r.get("n") == n]
    if rows:
        if err:
            for r in rows:
                r.setdefault("note", "")
                r["note"] = "; ".join(x for x in (r["note"], f"process: {err}") if x)
        return rows
    return [error_row(engine, n, steps, err or "the script printed no row")]


# ---------------------------------------------------------------------------------------------
# results




def main() -> int:
    args, cfg = parse_args()
    err = C.bootstrap(PACKAGES)  # re-executes inside bench/.venv
    if err:
        log(f"{err}; the peers cannot run without bench/.venv")
        return 1
    started = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    load0 = os.getloadavg()
    machine = machine_slug()
    out = Path(args.out) if args.out else BENCH / "results" / machine / ("quick" if args.quick else "")
    out.mkdir(parents=True, exist_ok=True)
    timeout = float(cfg.get("budget", {}).get("timeout_per_run", 3600))
    rows = [] if args.fresh else load_csv(out / "cloth.csv", args.steps)

    def put(r: dict) -> None:
        k = key(r)
        rows[:] = [x for x in rows if key(x) != k]
        rows.append(r)

    sprung = Sprung(args.sprung, cfg, build=not args.no_build) if "sprung" in args.engines else None
    if sprung and sprung.error:
        log(f"sprung: {sprung.error}")
    previous = ""
    if rows and (out / "machine.txt").exists():
        previous = (out / "machine.txt").read_text(errors="replace")
    atomic_write(out / "machine.txt",
                 machine_txt(args, sprung.version if sprung else None, started, load0, previous).encode())
    log(f"machine {machine}; sizes {args.sizes}; steps {args.steps}; engines {','.join(args.engines)}")
    log(f"results in {out}")
    for n in args.sizes:
        for engine in args.engines:
            if engine == "sprung":
                runs = [("sprung", (p, t)) for p, t in sprung.configs()]
            else:
                runs = [(engine, extra) for extra in peer_runs(engine, cfg)]
            for eng, what in runs:
                t0 = time.perf_counter()
                if eng == "sprung":
                    got = [sprung.run(n, args.steps, what[0], what[1], timeout)]
                else:
                    got = run_peer(eng, what, n, args.steps, args.config, timeout)
                wall = time.perf_counter() - t0
                for r in got:
                    put(r)
                    if r.get("error"):
                        log(f"n={n} {label(r)}: error: {r['error']} ({wall:.0f} s)")
                    else:
                        log(f"n={n} {label(r)}: {fmt(r.get('ms_per_step'))} ms/step, "
                            f"sag {fmt(r.get('sag_m'), 5)} m ({wall:.0f} s)")
                write_all(out, rows, machine, cfg, args.steps)
    write_all(out, rows, machine, cfg, args.steps)
    print((out / "cloth.md").read_text())
    log(f"wrote {out / 'cloth.csv'}, cloth.md, cloth.png, machine.txt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
