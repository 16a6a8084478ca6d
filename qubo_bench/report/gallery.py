"""Picture galleries: the data of each panel (winding-number fields, wrong faces), then drawing.

A gallery row is one instance seen in several orientations (input | energy optimum | truth). This
module computes the panels (:func:`panels_2d`, :func:`panels_3d`) from face flips; drawing is
:mod:`qubo_bench.report.gallery_draw`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from assembly import winding_numbers
from qubo_bench import scoring
from qubo_bench.report.figures import save_figure
from qubo_bench.report.gallery_draw import Panel, Panel2D, draw_gallery_2d, draw_gallery_3d

__all__ = ["Orientation", "field_2d", "panels_2d", "panels_3d", "write_gallery", "energy_caption"]

#: Grid points per side of a 2D winding-number field.
FIELD_RESOLUTION = 180
#: Energies below this print as zero: they are round-off (a closed, consistent surface has E = 0).
ZERO_ENERGY = 1e-9
#: Margin around the geometry's bounding box, relative to its larger side.
FIELD_MARGIN = 0.18


@dataclass
class Orientation:
    """One way of orienting an instance's faces.

    Parameters
    ----------
    label : str
        ``"input"``, ``"energy optimum"``, ``"truth"``, ...
    flipped : (F,) bool
        True where the face is reversed relative to the input.
    energy : float or None
        E(s) of this orientation, None when it is no spin state of the patches.
    detail : str
        A second caption line (e.g. the share of faces wrong).
    """

    label: str
    flipped: np.ndarray
    energy: float | None
    detail: str = ""


def energy_caption(orientation: Orientation) -> str:
    """``E = …`` under a panel (the paper prints the energy below each image)."""
    if orientation.energy is None:
        text = "E not defined (no spin state)"
    elif abs(orientation.energy) < ZERO_ENERGY:
        text = "E = 0 (to round-off)"
    else:
        text = f"E = {orientation.energy:.5g}"
    return text + (f"\n{orientation.detail}" if orientation.detail else "")


def _oriented(faces, flipped):
    faces = np.array(faces, copy=True)
    faces[flipped] = faces[flipped, ::-1]
    return faces


def field_2d(vertices, faces, flipped, *, resolution=FIELD_RESOLUTION, margin=FIELD_MARGIN):
    """Winding number of the polylines (faces reversed where ``flipped``) on a square grid.

    Parameters
    ----------
    vertices : (V, 2) float
    faces : (F, 2) int
    flipped : (F,) bool
    resolution : int
        Grid points per side.
    margin : float
        Margin around the bounding box, relative to its larger side.

    Returns
    -------
    extent : (xmin, xmax, ymin, ymax)
    field : (resolution, resolution) float64
        Rows go up in y (``imshow(origin="lower")``).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    center, half = (lo + hi) / 2, (hi - lo).max() * (0.5 + margin)
    axis = np.linspace(-half, half, resolution)
    # Shift the grid by a third of a cell so no grid point lies exactly on a vertex or segment.
    axis = axis + (axis[1] - axis[0]) / 3
    X, Y = np.meshgrid(center[0] + axis, center[1] + axis)  # (r, r)
    sign = np.where(np.asarray(flipped, bool), -1.0, 1.0)
    values = winding_numbers(vertices, faces, np.c_[X.ravel(), Y.ravel()], face_sign=sign)
    extent = (center[0] - half, center[0] + half, center[1] - half, center[1] + half)
    return extent, values.reshape(X.shape)


def _wrong(orientation, truth_flipped):
    return np.asarray(orientation.flipped, bool) != np.asarray(truth_flipped, bool)


def _title(instance, orientation) -> str:
    """The panel title: the orientation's label and the share of area (length) it gets wrong."""
    weights = scoring.face_measures(instance.vertices, instance.faces)
    wrong = 1.0 - scoring.orientation_accuracy(orientation.flipped, instance.truth_flipped, weights)
    measure = "length" if instance.dim == 2 else "area"
    return f"{orientation.label}\n{wrong:.0%} of {measure} wrong"


def panels_2d(instance, orientations, *, resolution=FIELD_RESOLUTION) -> list:
    """One :class:`Panel2D` per orientation of a 2D instance with ground truth."""
    panels = []
    for orientation in orientations:
        extent, field = field_2d(instance.vertices, instance.faces, orientation.flipped, resolution=resolution)
        panels.append(Panel2D(
            title=_title(instance, orientation),
            vertices=instance.vertices,
            faces=_oriented(instance.faces, orientation.flipped),
            wrong=_wrong(orientation, instance.truth_flipped),
            extent=extent,
            field=field,
            caption=energy_caption(orientation),
        ))
    return panels


def panels_3d(instance, orientations) -> list:
    """One :class:`Panel` per orientation of a 3D instance with ground truth."""
    return [Panel(
        title=_title(instance, orientation),
        vertices=instance.vertices,
        faces=_oriented(instance.faces, orientation.flipped),
        wrong=_wrong(orientation, instance.truth_flipped),
        caption=energy_caption(orientation),
    ) for orientation in orientations]


def write_gallery(rows, out_dir, name, *, title="", dim=None) -> list:
    """Draw a gallery and save it as ``NAME.png`` and ``NAME.pdf``.

    Parameters
    ----------
    rows : list of (label, instance, list of Orientation)
        One row per instance.
    out_dir : path
    name : str
    title : str
    dim : {2, 3}, optional
        Taken from the first instance when omitted; all rows must share it.

    Returns
    -------
    paths : list of str
    """
    dim = dim or rows[0][1].dim
    labels = [label for label, _, _ in rows]
    if dim == 2:
        fig = draw_gallery_2d([panels_2d(inst, orients) for _, inst, orients in rows], labels, title=title)
    else:
        fig = draw_gallery_3d([panels_3d(inst, orients) for _, inst, orients in rows], labels, title=title)
    return save_figure(fig, out_dir, name)
