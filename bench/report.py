"""The cloth benchmark's results: rows keyed by engine configuration, the sag check, and
cloth.csv, cloth.md and cloth.png written whole (temp file + rename). Used by cloth.py."""

from __future__ import annotations

import csv
import io
import os
import sys
import tempfile
import time
from pathlib import Path

ENGINES = ["sprung", "numpy", "taichi", "newton", "mujoco", "rapier3d"]

CSV_COLUMNS = [
    "engine", "version", "n", "particles", "springs", "steps", "ms_per_step",
    "ns_per_particle_step", "sag_m",
    # extras
    "threads", "precision", "variant", "sag_ratio", "sag_ok", "sag_ref", "note", "error",
]


def log(msg: str) -> None:
    print(f"[cloth] {msg}", file=sys.stderr, flush=True)


def key(r: dict) -> tuple:
    return (r.get("engine"), r.get("precision"), str(r.get("threads")), r.get("variant") or "", int(r["n"]))


def label(r: dict) -> str:
    parts = [str(r.get("engine"))]
    if r.get("variant"):
        parts.append(str(r["variant"]))
    if r.get("precision"):
        parts.append(str(r["precision"]))
    if r.get("threads") not in (None, ""):
        parts.append(f"{r['threads']}t")
    return " ".join(parts)


def num(x):
    if x is None or x == "":
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if v == v else None


def reference(rows: list[dict], n: int) -> tuple[float | None, str]:
    """sprung f32's sag at n (2 threads preferred); else NumPy f64's, said so."""
    cands = [r for r in rows if int(r["n"]) == n and r.get("engine") == "sprung"
             and r.get("precision") == "f32" and num(r.get("sag_m")) is not None]
    cands.sort(key=lambda r: -int(r.get("threads") or 0))
    if cands:
        return num(cands[0]["sag_m"]), label(cands[0])
    fb = [r for r in rows if int(r["n"]) == n and r.get("engine") == "numpy"
          and r.get("precision") == "f64" and num(r.get("sag_m")) is not None]
    if fb:
        return num(fb[0]["sag_m"]), f"{label(fb[0])} (no sprung f32 row)"
    return None, ""


def check_sags(rows: list[dict], tol: float) -> None:
    for r in rows:
        ref, what = reference(rows, int(r["n"]))
        sag = num(r.get("sag_m"))
        r["sag_ref"] = what
        if ref is None or sag is None or ref == 0:
            r["sag_ratio"] = None
            r["sag_ok"] = None
            continue
        ratio = sag / ref
        r["sag_ratio"] = float(f"{ratio:.5g}")
        r["sag_ok"] = abs(ratio - 1.0) <= tol


def load_csv(path: Path, steps: int) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = [dict(r) for r in csv.DictReader(f)]
    keep = []
    for r in rows:
        try:
            if int(r.get("steps") or -1) != steps:
                continue
            r["n"] = int(r["n"])
        except ValueError:
            continue
        r["variant"] = r.get("variant") or None
        keep.append(r)
    return keep


def atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def fmt(x, digits=4) -> str:
    v = num(x)
    if v is None:
        return ""
    return f"{v:.{digits}g}"


def write_csv(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        out = {k: r.get(k) for k in CSV_COLUMNS}
        for k, v in out.items():
            if v is None:
                out[k] = ""
            elif isinstance(v, bool):
                out[k] = "true" if v else "false"
        w.writerow(out)
    atomic_write(path, buf.getvalue().encode())


def sorted_rows(rows: list[dict]) -> list[dict]:
    order = {e: i for i, e in enumerate(ENGINES)}
    return sorted(rows, key=lambda r: (int(r["n"]), order.get(r.get("engine"), 99), label(r)))


def speedup_base(rows: list[dict], n: int) -> tuple[float | None, str]:
    c = [r for r in rows if int(r["n"]) == n and r.get("engine") == "sprung"
         and r.get("precision") == "f32" and str(r.get("threads")) == "2" and num(r.get("ms_per_step"))]
    if c:
        return num(c[0]["ms_per_step"]), label(c[0])
    return None, ""


def write_md(path: Path, rows: list[dict], machine: str, cfg: dict, steps: int) -> None:
    sizes = sorted({int(r["n"]) for r in rows})
    labels = []
    for r in sorted_rows(rows):
        if label(r) not in labels:
            labels.append(label(r))
    out = [f"# Cloth benchmark: sprung and its peers ({machine})", ""]
    out.append(f"The cloth of `bench/cloth.toml`: n x n particles, {steps} steps of dt = "
               f"{float(cfg['dt']):.6g} s, symplectic Euler. Time per step in ms; in brackets "
               "the speed-up of sprung f32 with 2 threads over that configuration (how many "
               "times faster sprung is; < 1: the peer is faster). See `bench/README.md` for "
               "what each peer's model does differently. Machine: `machine.txt`.")
    out.append("")
    head = "| engine | " + " | ".join(f"n = {n} ({n * n} particles)" for n in sizes) + " |"
    out += [head, "|---" * (len(sizes) + 1) + "|"]
    for lab in labels:
        cells = []
        for n in sizes:
            r = next((x for x in rows if label(x) == lab and int(x["n"]) == n), None)
            if r is None:
                cells.append("")
                continue
            ms = num(r.get("ms_per_step"))
            if ms is None:
                cells.append("error" if r.get("error") else "")
                continue
            base, _ = speedup_base(rows, n)
            cell = f"{ms:.4g}"
            if base and not (r.get("engine") == "sprung" and r.get("precision") == "f32"
                             and str(r.get("threads")) == "2"):
                cell += f" ({ms / base:.3g}x)"
            cells.append(cell)
        out.append(f"| {lab} | " + " | ".join(cells) + " |")
    out.append("")
    tol = float(cfg.get("check", {}).get("sag_tolerance", 0.1))
    out.append("## All rows")
    out.append("")
    out.append(f"sag_ok: the corners' sag within {tol:.0%} of the reference (sprung f32 at the same n; "
               "NumPy f64 when there is no sprung row, said in `sag_ref`).")
    out.append("")
    out.append("| engine | n | particles | springs | ms/step | ns/particle/step | sag (m) | sag ratio | sag ok | speed-up of sprung f32 2t |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted_rows(rows):
        base, _ = speedup_base(rows, int(r["n"]))
        ms = num(r.get("ms_per_step"))
        sp = f"{ms / base:.3g}x" if (base and ms) else ""
        ok = r.get("sag_ok")
        ok = "" if ok in (None, "") else ("yes" if ok in (True, "true", "True") else "**no**")
        out.append(f"| {label(r)} | {r['n']} | {r.get('particles') or ''} | {r.get('springs') or ''} | "
                   f"{fmt(ms)} | {fmt(r.get('ns_per_particle_step'))} | {fmt(r.get('sag_m'), 5)} | "
                   f"{fmt(r.get('sag_ratio'))} | {ok} | {sp} |")
    errs = [r for r in sorted_rows(rows) if r.get("error")]
    if errs:
        out += ["", "## Errors", ""]
        for r in errs:
            out.append(f"- {label(r)}, n = {r['n']}: {r['error']}")
    refs = sorted({f"n = {r['n']}: {r.get('sag_ref')}" for r in rows if r.get("sag_ref")})
    if refs:
        out += ["", "Sag reference: " + "; ".join(refs) + "."]
    out.append("")
    atomic_write(path, "\n".join(out).encode())


def write_png(path: Path, rows: list[dict], machine: str, steps: int) -> str | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # noqa: BLE001
        return f"no cloth.png: matplotlib unavailable ({e})"
    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=120)
    labels = []
    for r in sorted_rows(rows):
        if label(r) not in labels:
            labels.append(label(r))
    plotted = 0
    for lab in labels:
        pts = sorted((int(r["particles"] or int(r["n"]) ** 2), num(r["ms_per_step"]))
                     for r in rows if label(r) == lab and num(r.get("ms_per_step")))
        if not pts:
            continue
        xs, ys = zip(*pts)
        style = "-" if lab.startswith("sprung") else "--"
        ax.plot(xs, ys, style, marker="o", label=lab, linewidth=2.2 if lab.startswith("sprung") else 1.4)
        plotted += 1
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles (n x n)")
    ax.set_ylabel("time per step (ms)")
    ax.set_title(f"Cloth benchmark (bench/cloth.toml, {steps} steps): time per step\n{machine}")
    ax.grid(True, which="both", alpha=0.3)
    if plotted:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write(path, buf.getvalue())
    return None


def write_all(out: Path, rows: list[dict], machine: str, cfg: dict, steps: int) -> None:
    rows = sorted_rows(rows)
    check_sags(rows, float(cfg.get("check", {}).get("sag_tolerance", 0.1)))
    write_csv(out / "cloth.csv", rows)
    write_md(out / "cloth.md", rows, machine, cfg, steps)
    why = write_png(out / "cloth.png", rows, machine, steps)
    if why:
        log(why)


# ---------------------------------------------------------------------------------------------
