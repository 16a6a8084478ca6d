"""Drawing the picture galleries: 2D polylines over their winding-number field, 3D renders.

The panels are plain data (:class:`Panel`, :class:`Panel2D`) computed in
:mod:`qubo_bench.report.gallery`; this module only draws them, a row per instance and a column per
orientation (input | energy optimum | truth), as in the seed paper's figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from qubo_bench.mesh_measures import unit_normals
from qubo_bench.report.figures import new_figure

__all__ = ["Panel", "Panel2D", "draw_gallery_2d", "draw_gallery_3d", "WINDING_CMAP",
           "WINDING_NORM"]

# Diverging map centred on w = 0 (outside): red is w > 0 (inside, correctly oriented), blue is w < 0
# (inside-out). w = 2 (overlaps) saturates. The mapping is the same in every panel, unlike the
# paper's per-image adjustment, so panels can be compared.
WINDING_CMAP = "RdBu_r"
WINDING_NORM = dict(vmin=-1.0, vcenter=0.0, vmax=2.0)
CORRECT_COLOR = "black"
WRONG_COLOR = "#00b300"
RENDER_CORRECT = np.array([0.30, 0.62, 0.85])
RENDER_WRONG = np.array([0.90, 0.25, 0.20])


@dataclass
class Panel:
    """One panel of a gallery: an instance's faces as oriented for this panel (a 3D panel as it is).

    Parameters
    ----------
    title : str
    vertices : (V, d) float
    faces : (F, d) int
        Directed faces (segments in 2D) in the panel's orientation.
    wrong : (F,) bool
        Faces whose orientation differs from the truth: red in 3D, green in 2D.
    caption : str
        Printed below the panel (the energy).
    """

    title: str
    vertices: np.ndarray
    faces: np.ndarray
    wrong: np.ndarray
    caption: str


@dataclass
class Panel2D(Panel):
    """A 2D panel: polylines drawn over their winding-number field.

    Parameters
    ----------
    extent : (xmin, xmax, ymin, ymax)
    field : (ny, nx) float
        Winding number w_s on the grid spanning ``extent``.
    """

    extent: tuple
    field: np.ndarray


def _arrow_segments(vertices, segments, max_arrows=70):
    """Indices of the segments that get a direction arrow, spread evenly over the total length."""
    lengths = np.linalg.norm(vertices[segments[:, 1]] - vertices[segments[:, 0]], axis=1)
    total = lengths.sum()
    if total == 0:
        return np.zeros(0, np.int64)
    # An arrow whenever the running length passes a multiple of the spacing (and one per short polyline
    # at least, through the first segment rule below).
    spacing = total / max_arrows
    mid = np.cumsum(lengths) - lengths / 2
    marks = np.floor(mid / spacing)
    first = np.r_[True, marks[1:] != marks[:-1]]
    return np.flatnonzero(first & (lengths > 0))


def _draw_panel_2d(ax, panel: Panel2D, norm):
    image = ax.imshow(panel.field, extent=panel.extent, origin="lower", cmap=WINDING_CMAP, norm=norm,
                      interpolation="bilinear")
    V, S = panel.vertices, panel.faces
    for wrong, color in ((False, CORRECT_COLOR), (True, WRONG_COLOR)):
        sel = panel.wrong == wrong
        if not sel.any():
            continue
        xs = np.stack([V[S[sel, 0], 0], V[S[sel, 1], 0], np.full(sel.sum(), np.nan)], axis=1).ravel()
        ys = np.stack([V[S[sel, 0], 1], V[S[sel, 1], 1], np.full(sel.sum(), np.nan)], axis=1).ravel()
        ax.plot(xs, ys, color=color, lw=1.6 if not wrong else 2.2, solid_capstyle="round")
    arrows = _arrow_segments(V, S)
    if len(arrows):
        a, b = V[S[arrows, 0]], V[S[arrows, 1]]
        d = b - a
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        span = max(panel.extent[1] - panel.extent[0], panel.extent[3] - panel.extent[2])
        mid = (a + b) / 2
        colors = np.where(panel.wrong[arrows], WRONG_COLOR, CORRECT_COLOR)
        ax.quiver(mid[:, 0], mid[:, 1], d[:, 0], d[:, 1], color=list(colors), pivot="mid",
                  angles="xy", scale_units="xy", scale=1 / (0.045 * span), width=0.006,
                  headwidth=4.5, headlength=4.5, headaxislength=4)
    ax.set_xlim(panel.extent[0], panel.extent[1])
    ax.set_ylim(panel.extent[2], panel.extent[3])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(panel.title, fontsize=9)
    ax.set_xlabel(panel.caption, fontsize=8.5)
    return image


def draw_gallery_2d(rows, row_labels=None, *, title=""):
    """Draw 2D panels in a grid, one row per instance, with one shared winding-number colour bar.

    Parameters
    ----------
    rows : list of list of Panel2D
    row_labels : list of str, optional
        Shown at the left of each row.
    title : str

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    n_rows = len(rows)
    n_cols = max(len(r) for r in rows)
    fig = new_figure(width=3.0 * n_cols + 0.9, height=3.05 * n_rows + 0.6)
    fig.get_layout_engine().set(h_pad=0.12, hspace=0.06)
    axes = fig.subplots(n_rows, n_cols, squeeze=False)
    norm = TwoSlopeNorm(**WINDING_NORM)
    image = None
    for r, row in enumerate(rows):
        for c in range(n_cols):
            ax = axes[r, c]
            if c >= len(row):
                ax.set_axis_off()
                continue
            image = _draw_panel_2d(ax, row[c], norm)
        if row_labels:
            axes[r, 0].set_ylabel(row_labels[r], fontsize=9)
    bar = fig.colorbar(image, ax=axes, shrink=0.6, pad=0.01, extend="both")
    bar.set_label("winding number w")
    return _legend_and_title(fig, [Line2D([], [], color=CORRECT_COLOR, lw=1.6, label="as in the truth"),
                                   Line2D([], [], color=WRONG_COLOR, lw=2.2, label="opposite to the truth")], title)


def _legend_and_title(fig, handles, title):
    """The legend (as in the truth | opposite) under the grid, and the gallery's title."""
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8.5, frameon=False)
    if title:
        fig.suptitle(title)
    return fig


def _shade(vertices, faces, base_colors):
    """Lambert shading (two-sided) so the shape reads in 3D; the hue still says correct or wrong."""
    normal = unit_normals(vertices, faces)
    light = np.array([0.4, -0.5, 0.75])
    light /= np.linalg.norm(light)
    lambert = np.abs(normal @ light)[:, None]
    return np.clip(base_colors * (0.45 + 0.55 * lambert), 0, 1)


def _draw_panel_3d(ax, panel: Panel, bounds):
    base = np.where(panel.wrong[:, None], RENDER_WRONG[None, :], RENDER_CORRECT[None, :])
    colors = _shade(panel.vertices, panel.faces, base)
    mesh = Poly3DCollection(panel.vertices[panel.faces], facecolors=colors, edgecolors="none",
                            linewidths=0)
    ax.add_collection3d(mesh)
    lo, hi = bounds
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.view_init(elev=22, azim=-60)
    ax.set_axis_off()
    ax.set_title(panel.title, fontsize=9)
    ax.text2D(0.5, -0.02, panel.caption, transform=ax.transAxes, ha="center", va="top", fontsize=8.5)


def draw_gallery_3d(rows, row_labels=None, *, title=""):
    """Draw 3D panels (rows of :class:`Panel`, otherwise as :func:`draw_gallery_2d`) in a grid, one row
    per instance, coloured correct (blue) or wrong (red)."""
    n_rows = len(rows)
    n_cols = max(len(r) for r in rows)
    fig = new_figure(width=3.1 * n_cols, height=3.2 * n_rows + 0.5)
    for r, row in enumerate(rows):
        vertices = np.concatenate([p.vertices for p in row])
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        pad = 0.02 * (hi - lo).max()
        bounds = (lo - pad, hi + pad)
        for c, panel in enumerate(row):
            ax = fig.add_subplot(n_rows, n_cols, r * n_cols + c + 1, projection="3d")
            _draw_panel_3d(ax, panel, bounds)
            if c == 0 and row_labels:
                ax.text2D(-0.05, 0.5, row_labels[r], transform=ax.transAxes, rotation=90,
                          ha="right", va="center", fontsize=9)
    return _legend_and_title(fig, [Patch(color=RENDER_CORRECT, label="as in the truth"),
                                   Patch(color=RENDER_WRONG, label="opposite to the truth")], title)
