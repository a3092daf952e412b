"""``sprung.sweep``: run a scene for every combination of parameter values, on threads
("local": stepping releases the GIL) or on a Ray cluster ("ray", ``pip install sprung[ray]``).
Both give the same rows: each run is deterministic and independent. Ctrl-C stops a local
sweep within a step of each running combination (a Ray sweep cancels its unfinished tasks)
and returns the rows so far, marked incomplete."""

from __future__ import annotations

import itertools
import math
import os
import warnings
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from ._scene import Scene
from ._sprung import InstabilityError, StopToken
from ._trajectory import Trajectory

Metric = Union[str, Callable[[Trajectory], Any]]

#: Built-in metrics (names for ``metric=``): each a function of the Trajectory.
METRICS: Dict[str, Callable[[Trajectory], float]] = {
    "energy_drift": Trajectory.energy_drift,
    "max_energy_error": Trajectory.max_energy_error,
    "final_energy": lambda tr: float(tr.energy["total"][-1]),
    "final_kinetic": lambda tr: float(tr.energy["kinetic"][-1]),
    "max_speed": lambda tr: float(np.max(np.linalg.norm(tr.v, axis=-1))) if tr.v.size else 0.0,
}


def _metric_values(metrics: Sequence[Metric], traj: Optional[Trajectory]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for m in metrics:
        name = m if isinstance(m, str) else getattr(m, "__name__", "metric")
        if traj is None:
            out[name] = math.nan
            continue
        value = METRICS[m](traj) if isinstance(m, str) else m(traj)
        if isinstance(value, Mapping):
            out.update(value)
        else:
            out[name] = value
    return out


#: The statuses of a row whose combination ran to its end.
FINISHED = ("ok", "unstable")


class SweepRows(list):
    """The rows of a sweep (a list of dicts), with ``complete`` (False when Ctrl-C stopped
    the sweep) and ``finished`` (the indices, in grid order, of the combinations that ran to
    their end: status "ok" or "unstable"; the others are "interrupted" or "not run", with NaN
    metrics). A DataFrame has the same two in ``df.attrs``."""

    def __init__(self, rows: Sequence[Dict[str, Any]] = ()):
        super().__init__(rows)
        self.finished: List[int] = [i for i, r in enumerate(self) if r.get("status") in FINISHED]
        self.complete: bool = len(self.finished) == len(self)


def _row(task: Dict[str, Any], traj: Optional[Trajectory], status: str, error: Optional[str]) -> Dict[str, Any]:
    row: Dict[str, Any] = dict(task["params"])
    row.update(_metric_values(task["metrics"], traj))
    row["status"] = status
    row["error"] = error
    return row


def _run_task(task: Dict[str, Any], stop: Optional[StopToken] = None) -> Dict[str, Any]:
    """One combination: build, run, measure. Module-level so that Ray can ship it."""
    scene = Scene(task["table"], task["origin"], task.get("source"))
    world = scene.build(task["dtype"])
    try:
        traj: Optional[Trajectory] = world.run(duration=task["duration"], steps=task["steps"],
                                               record_every=task["record_every"], stop=stop)
        status, error = "ok", None
    except InstabilityError as e:
        traj, status, error = None, "unstable", str(e)
    except KeyboardInterrupt as e:
        if stop is None or not stop.stopped:
            raise
        traj, status, error = None, "interrupted", f"the sweep was interrupted ({e})"
    return _row(task, traj, status, error)


def _run_local(tasks: List[Dict[str, Any]], workers: Optional[int]) -> SweepRows:
    """Every task on threads; on Ctrl-C, stops the running ones within a step (their rows
    "interrupted"), starts no other ("not run") and returns what finished."""
    stop = StopToken()
    pool = ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1)
    futures = [pool.submit(_run_task, t, stop) for t in tasks]
    interrupted = False
    try:
        pending = set(futures)
        while pending:
            # A bounded wait: the main thread gets back to Python (and sees Ctrl-C) often.
            _, pending = wait(pending, timeout=0.05)
    except KeyboardInterrupt:
        interrupted = True
        stop.stop()
        for f in futures:
            f.cancel()
    finally:
        pool.shutdown(wait=True)
    rows = [_row(t, None, "not run", "the sweep was interrupted before it started")
            if f.cancelled() else f.result() for t, f in zip(tasks, futures)]
    return _finish(rows, interrupted)


def _run_ray(tasks: List[Dict[str, Any]]) -> SweepRows:
    """Every task as a Ray task; on Ctrl-C, cancels those not finished (their rows
    "interrupted") and returns what finished."""
    import ray

    if not ray.is_initialized():
        ray.init()
    remote = ray.remote(_run_task)
    refs = [remote.remote(t) for t in tasks]
    done: Dict[Any, Dict[str, Any]] = {}
    interrupted = False
    try:
        pending = list(refs)
        while pending:
            # A bounded wait, as for threads: Ctrl-C is seen between two waits.
            ready, pending = ray.wait(pending, num_returns=len(pending), timeout=0.05)
            for r in ready:
                done[r] = ray.get(r)
    except KeyboardInterrupt:
        interrupted = True
        # force: a task is most likely inside a run, in Rust, where nothing would see a
        # KeyboardInterrupt raised in its worker; the worker process is ended instead.
        for r in refs:
            if r not in done:
                ray.cancel(r, force=True)
    rows = [done[r] if r in done else _row(t, None, "interrupted", "the sweep was interrupted")
            for t, r in zip(tasks, refs)]
    return _finish(rows, interrupted)


def _finish(rows: List[Dict[str, Any]], interrupted: bool) -> SweepRows:
    out = SweepRows(rows)
    if interrupted and not out.complete:
        warnings.warn(f"sweep interrupted: {len(out.finished)} of {len(out)} combinations finished "
                      f"(the rows' status says which)", RuntimeWarning, stacklevel=3)
    return out


def _table(rows: List[Dict[str, Any]], as_frame: Optional[bool]) -> Any:
    rows = rows if isinstance(rows, SweepRows) else SweepRows(rows)
    if as_frame is False:
        return rows
    try:
        import pandas as pd
    except ImportError:
        if as_frame:
            raise ImportError("sweep(as_frame=True) needs pandas: pip install pandas") from None
        return rows
    df = pd.DataFrame(list(rows))
    df.attrs["complete"] = rows.complete
    df.attrs["finished"] = list(rows.finished)
    return df


def sweep(scene: Union[Scene, str, "os.PathLike[str]"], grid: Mapping[str, Sequence[Any]],
          metric: Union[Metric, Sequence[Metric]] = "energy_drift", *, backend: str = "local",
          steps: Optional[int] = None, duration: Optional[float] = None, record_every: Optional[int] = None,
          dtype: Optional[str] = None, workers: Optional[int] = None, as_frame: Optional[bool] = None) -> Any:
    """Runs ``scene`` (a Scene, a scene file path, or scene text) for every combination of
    ``grid`` (``{"dt": [...], "stiffness": [...]}``, keys as in ``Scene.with_values``) and
    returns one row per combination, in grid order: the parameters, each metric, ``status``
    ("ok" or "unstable": its metrics are NaN) and ``error``.

    Ctrl-C during a sweep stops the running combinations (local: between two steps; Ray:
    the tasks are cancelled) and returns at once with the rows so far: those not finished have status "interrupted" (or
    "not run") and NaN metrics, and the table says ``complete`` False and which rows
    ``finished`` (attributes of the list, or ``df.attrs`` of a DataFrame).

    ``metric``: a name in ``sprung.METRICS``, a function of the Trajectory returning a number
    (or a dict of columns), or a list of those. ``steps``/``duration``/``record_every``
    override the scene's. ``backend="ray"`` runs each combination as a Ray task (connecting
    with ``ray.init()`` unless Ray is already initialised). The table is a pandas DataFrame
    when pandas is installed (``as_frame=None``), else a list of dicts.
    """
    if isinstance(scene, Scene):
        base = scene
    elif isinstance(scene, str) and "\n" in scene:
        base = Scene.from_text(scene)
    else:
        base = Scene.from_file(scene)
    metrics: List[Metric] = list(metric) if isinstance(metric, (list, tuple)) else [metric]
    for m in metrics:
        if isinstance(m, str) and m not in METRICS:
            raise ValueError(f"sweep: unknown metric '{m}'; expected one of: {', '.join(METRICS)} or a function")
        if not isinstance(m, str) and not callable(m):
            raise TypeError(f"sweep: a metric is a name or a function, got {type(m).__name__}")
    if not isinstance(grid, Mapping) or not grid:
        raise ValueError("sweep: grid must be a non-empty dict of parameter -> list of values")
    for k, vals in grid.items():
        if isinstance(vals, (str, bytes)) or not hasattr(vals, "__iter__"):
            raise TypeError(f"sweep: grid['{k}'] must be a list of values")
    if steps is not None and duration is not None:
        raise ValueError("sweep: give either steps or duration, not both")
    keys = list(grid)
    tasks = []
    for combo in itertools.product(*(list(grid[k]) for k in keys)):
        params = dict(zip(keys, combo))
        s = base.with_values(params)
        tasks.append({"params": params, "table": s.table, "origin": s.origin, "source": s._source, "dtype": dtype,
                      "steps": steps, "duration": duration, "record_every": record_every, "metrics": metrics})
    if backend == "local":
        rows = _run_local(tasks, workers)
    elif backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ImportError("sweep(backend='ray') needs Ray: pip install 'sprung[ray]'") from None
        rows = _run_ray(tasks)
    else:
        raise ValueError(f"sweep: unknown backend '{backend}'; expected 'local' or 'ray'")
    return _table(rows, as_frame)
