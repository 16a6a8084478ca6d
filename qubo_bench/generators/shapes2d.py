"""Closed counter-clockwise outlines in 2D and their cutting into pieces with gaps."""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError

__all__ = ["OUTLINES", "outline", "torso_outline", "cut_outline"]

OUTLINES = ("circle", "star", "polygon")


def outline(kind: str, n_points: int, rng: np.random.Generator) -> np.ndarray:
    """(n_points, 2) vertices of a closed CCW outline around the origin, radius about 1.

    ``polygon`` is a random star-shaped polygon (random smooth radius), so it never self-intersects.
    """
    angle = 2 * np.pi * np.arange(n_points) / n_points
    if kind == "circle":
        radius = np.ones(n_points)
    elif kind == "star":
        radius = 1.0 + 0.4 * np.cos(5 * angle)
    elif kind == "polygon":
        modes = np.arange(1, 5)
        amplitude = rng.uniform(0.0, 0.25, size=len(modes)) / modes
        phase = rng.uniform(0, 2 * np.pi, size=len(modes))
        radius = 1.0 + (amplitude[:, None] * np.cos(modes[:, None] * angle + phase[:, None])).sum(axis=0)
    else:
        raise InputError(f"unknown shape '{kind}' (choose one of {', '.join(OUTLINES)})")
    return radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)


# Half a torso (x >= 0), counter-clockwise from the bottom centre to the top of the neck; the
# other half is its mirror image. Units: the torso is about 2 high.
_TORSO_HALF = np.array(
    [
        [0.0, -1.0],
        [0.42, -1.0],
        [0.5, -0.7],
        [0.44, -0.2],
        [0.47, 0.3],
        [0.58, 0.62],
        [0.52, 0.74],
        [0.2, 0.82],
        [0.15, 0.9],
        [0.14, 1.05],
        [0.0, 1.08],
    ]
)


def torso_outline(n_points: int) -> np.ndarray:
    """(n_points, 2) CCW torso outline (hips, waist, shoulders, neck), evenly spaced by arc length."""
    from scipy.interpolate import splev, splprep

    control = np.concatenate([_TORSO_HALF[:-1], _TORSO_HALF[:0:-1] * [-1.0, 1.0]])
    tck, _ = splprep(control.T, s=0, per=True)
    dense = np.stack(splev(np.linspace(0, 1, 20 * n_points, endpoint=False), tck), axis=1)
    step = np.linalg.norm(np.diff(dense, axis=0, append=dense[:1]), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(step)[:-1]])
    targets = np.arange(n_points) * (arc[-1] + step[-1]) / n_points
    return dense[np.searchsorted(arc, targets)]


def cut_outline(points: np.ndarray, n_pieces: int, gap: int, rng: np.random.Generator, keep=None):
    """Cut a closed outline into ``n_pieces`` open polylines, removing ``gap`` segments at each cut.

    Parameters
    ----------
    points : (N, 2) float64
        Closed outline; segment i runs from point i to point i + 1 (mod N).
    n_pieces, gap : int
        With ``gap = 0`` the outline stays closed (only ``n_pieces = 1`` is allowed then).
    keep : (N,) bool, optional
        Segments that should not be removed: a cut landing on them moves to the nearest place
        where it removes none (if there is one between its neighbours).

    Returns
    -------
    pieces : list of (L, 2) float64
        Polylines in the outline's direction.
    """
    n = len(points)
    if gap == 0:
        if n_pieces != 1:
            raise InputError("gap 0 leaves the outline closed; it needs pieces = 1")
        return [np.concatenate([points, points[:1]])]
    if n_pieces * (gap + 1) > n:
        raise InputError(f"{n_pieces} pieces with gaps of {gap} segments do not fit on {n} segments")
    # Choose cut positions spread around the outline: random offsets in equal sectors.
    sector = n / n_pieces
    cuts = np.floor(np.arange(n_pieces) * sector + rng.uniform(0, sector - gap, size=n_pieces)).astype(int)
    cuts = np.sort(cuts % n)
    if keep is not None:
        cuts = _move_cuts_off(cuts, gap, np.asarray(keep, bool))
    pieces = []
    for k in range(n_pieces):
        start = cuts[k] + gap
        stop = cuts[(k + 1) % n_pieces] + (n if k == n_pieces - 1 else 0)
        if stop - start >= 1:
            pieces.append(points[np.arange(start, stop + 1) % n])
    return pieces


def _move_cuts_off(cuts: np.ndarray, gap: int, keep: np.ndarray) -> np.ndarray:
    """Shift each cut that would remove a kept segment to the nearest allowed start.

    A cut at c removes segments c .. c + gap - 1; it must stay at least ``gap`` after the previous
    cut and ``gap`` before the next one. Deterministic: no random numbers are drawn.
    """
    n = len(keep)
    cuts = cuts.copy()
    removes_kept = lambda c: bool(keep[(c + np.arange(gap)) % n].any())  # noqa: E731
    for k in range(len(cuts)):
        if not removes_kept(cuts[k]):
            continue
        previous = cuts[k - 1] - (n if k == 0 else 0) if len(cuts) > 1 else cuts[k] - n
        following = cuts[(k + 1) % len(cuts)] + (n if k == len(cuts) - 1 else 0) if len(cuts) > 1 else cuts[k] + n
        for shift in sorted(range(-n, n + 1), key=abs):
            c = cuts[k] + shift
            if previous + gap <= c <= following - gap and not removes_kept(c):
                cuts[k] = c % n
                break
    return np.sort(cuts)
