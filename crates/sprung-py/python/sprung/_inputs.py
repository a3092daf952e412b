"""Checked conversions of user input to the arrays the extension takes.

Wrong types raise TypeError, wrong shapes and values ValueError, bad indices IndexError; each
message says what was expected.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

_REAL_KINDS = "biuf"  # bool, signed, unsigned, float


def as_real_array(name: str, value: Any, dtype: Any = np.float64) -> np.ndarray:
    """``value`` as an array of real numbers of ``dtype`` (TypeError for anything else)."""
    if value is None:
        raise TypeError(f"{name}: expected numbers, got None")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as e:  # ragged lists
        raise ValueError(f"{name}: expected a rectangular array of numbers ({e})") from None
    if arr.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"{name}: expected real numbers, got an array of dtype {arr.dtype}")
    return np.asarray(arr, dtype=dtype, order="C")


def _first_bad_row(arr: np.ndarray) -> int:
    bad = ~np.isfinite(arr)
    if arr.ndim > 1:
        bad = bad.reshape(arr.shape[0], -1).any(axis=1)
    return int(np.flatnonzero(bad)[0])


def vectors(name: str, value: Any, n: Optional[int] = None, dtype: Any = np.float64) -> np.ndarray:
    """An (N, 3) array of finite numbers (a single (3,) vector becomes (1, 3))."""
    arr = as_real_array(name, value, dtype)
    if arr.ndim == 1 and arr.shape[0] == 3 and n in (None, 1):
        arr = arr.reshape(1, 3)
    want = "N" if n is None else str(n)
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        raise ValueError(f"{name}: expected an array of shape ({want}, 3), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        i = _first_bad_row(arr)
        raise ValueError(f"{name}: row {i} is not finite: {arr[i].tolist()}")
    return arr


def vector(name: str, value: Any) -> tuple:
    """Three finite numbers as a tuple."""
    arr = as_real_array(name, value)
    if arr.shape != (3,):
        raise ValueError(f"{name}: expected 3 numbers [x, y, z], got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite, got {arr.tolist()}")
    return tuple(float(c) for c in arr)


def per_item(name: str, value: Any, n: int, dtype: Any = np.float64) -> np.ndarray:
    """A scalar broadcast to (n,), or an (n,) array."""
    arr = as_real_array(name, value, dtype)
    if arr.ndim == 0:
        return np.full(n, arr[()], dtype=dtype)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected a number or an array of shape ({n},), got shape {arr.shape}")
    return arr


def finite_scalar(name: str, value: Any) -> float:
    """A finite float."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    x = float(value)
    if not np.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {x}")
    return x


def count(name: str, value: Any, minimum: int = 0) -> int:
    """A whole number >= minimum."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < minimum:
        raise ValueError(f"{name}: must be at least {minimum}, got {value}")
    return int(value)


def index_array(name: str, value: Any, n: int) -> np.ndarray:
    """Particle indices (an int, or a list/array of ints) checked against ``n`` particles."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected particle indices ({e})") from None
    if arr.size == 0:
        raise ValueError(f"{name}: must name at least one particle")
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.mod(arr, 1) == 0):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"{name}: expected integer particle indices, got dtype {arr.dtype}")
    arr = np.atleast_1d(arr).astype(np.int64).ravel()
    bad = (arr < 0) | (arr >= n)
    if bad.any():
        i = int(arr[np.flatnonzero(bad)[0]])
        raise IndexError(f"{name}: particle index {i} is out of range (there are {n} particles)")
    return arr


def index(name: str, value: Any, n: int) -> int:
    """One particle index."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected a particle index (an integer), got {type(value).__name__}")
    if not 0 <= value < n:
        raise IndexError(f"{name}: particle index {value} is out of range (there are {n} particles)")
    return int(value)


def family(name: str, value: Any) -> Any:
    """A spring family table: a number (stiffness), (stiffness, damping) or a dict."""
    if value is None or isinstance(value, dict):
        return value
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return {"stiffness": value[0], "damping": value[1]}
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return {"stiffness": value}
    raise TypeError(
        f"{name}: expected a stiffness (N/m), (stiffness, damping) or a dict "
        f"{{'stiffness': .., 'damping': .., ...}}, got {type(value).__name__}"
    )


def keyframes(name: str, value: Any) -> list:
    """``[[t, x, y, z], ...]`` as a list of 4-lists of finite floats."""
    arr = as_real_array(name, value)
    if arr.ndim != 2 or arr.shape[1] != 4 or arr.shape[0] == 0:
        raise ValueError(f"{name}: expected keyframes [[t, x, y, z], ...] (shape (K, 4)), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: keyframe {_first_bad_row(arr)} is not finite")
    return arr.tolist()
