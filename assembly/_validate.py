"""Input checks shared by the public assembly functions; each failure is one clear ValueError."""

from __future__ import annotations

import numpy as np

from assembly.constants import MAX_EPS_REL


def vertices_array(vertices, dim: int | None = None) -> np.ndarray:
    """(V, d) C-contiguous float64, finite, d ∈ {2, 3} (or exactly ``dim``)."""
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    dims = (2, 3) if dim is None else (dim,)
    if vertices.ndim != 2 or vertices.shape[1] not in dims:
        shapes = " or ".join(f"(V, {d})" for d in dims)
        raise ValueError(f"vertices must have shape {shapes}, got {vertices.shape}")
    if not np.all(np.isfinite(vertices)):
        raise ValueError("vertices contain NaN or infinite coordinates")
    return vertices


def index_array(values, name: str, *, shape_tail: tuple = (), upper: int) -> np.ndarray:
    """C-contiguous int64 array of shape (m, *shape_tail) with entries in [0, upper)."""
    array = np.asarray(values)
    if array.size == 0:
        array = array.reshape((0,) + shape_tail)
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail:
        tail = "".join(f", {s}" for s in shape_tail)
        raise ValueError(f"{name} must have shape (m{tail}), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise ValueError(f"{name} must hold integers, got dtype {array.dtype}")
    array = np.ascontiguousarray(array, dtype=np.int64)
    if array.size and (array.min() < 0 or array.max() >= upper):
        raise ValueError(f"{name} has entries outside [0, {upper}): {array.min()}..{array.max()}")
    return array


def same_length(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    if len(a) != len(b):
        raise ValueError(f"{name_a} and {name_b} must have the same length, got {len(a)} and {len(b)}")


def patch_count(n_patches) -> int:
    if isinstance(n_patches, bool) or int(n_patches) != n_patches or n_patches < 0:
        raise ValueError(f"n_patches must be a non-negative integer, got {n_patches!r}")
    return int(n_patches)


def positive_eps(eps) -> float:
    """ε relative to the bounding-box diagonal: a float in (0, MAX_EPS_REL] (the one check of ε)."""
    try:
        eps = float(eps)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"eps must be a number, got {eps!r}") from None
    if not np.isfinite(eps) or eps <= 0.0:
        raise ValueError(f"eps must be a finite number > 0 (relative to the bounding-box diagonal), got {eps!r}")
    if eps > MAX_EPS_REL:
        raise ValueError(f"eps must be at most {MAX_EPS_REL:g} (relative to the bounding-box diagonal), got {eps!r}")
    return eps


def number_in_range(value, name: str, bounds: tuple) -> float:
    """A float in [lo, hi]."""
    lo, hi = bounds
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a number in [{lo:g}, {hi:g}], got {value!r}") from None
    if isinstance(value, bool) or not lo <= number <= hi:
        raise ValueError(f"{name} must be a number in [{lo:g}, {hi:g}], got {value!r}")
    return number


def integer_in_range(value, name: str, bounds: tuple) -> int:
    lo, hi = bounds
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def finite_matrix(Q: np.ndarray, what: str) -> None:
    """Raise naming the first patch pair whose entry of ``Q`` is NaN or infinite."""
    bad = np.argwhere(~np.isfinite(Q))
    if len(bad):
        i, j = (int(x) for x in bad[0])
        raise ValueError(
            f"{what}: entry for patches ({i}, {j}) is {Q[i, j]!r} "
            f"({len(bad)} non-finite entries); refusing to return it"
        )
