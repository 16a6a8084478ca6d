"""Drawing: turns :class:`~qubo_bench.report.curves_data.Curve` data into matplotlib figures.

Figures are built on :class:`matplotlib.figure.Figure` directly (the Agg canvas), never through
``pyplot``, so drawing needs no display and leaves no global state behind.
"""

from __future__ import annotations

import os

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from qubo_bench.report.curves_data import Curve
from qubo_bench.report.writers import Column, Table, short_labels, write_table

__all__ = ["new_figure", "draw_curve", "draw_panels", "finish_axes", "outside_legend", "add_note", "save_figure",
           "write_curve", "write_panels", "series_colors", "legend_overlaps"]

# One colour per label, stable across figures (tab10, colour-blind friendlier than the default cycle
# only in its order; markers make series distinguishable in grey-scale print too).
_PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
            "#7f7f7f", "#bcbd22"]
_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*", "<", ">"]


def series_colors(labels) -> dict:
    """Map each label to a (colour, marker) pair, in sorted label order so figures agree."""
    return {label: (_PALETTE[k % len(_PALETTE)], _MARKERS[k % len(_MARKERS)])
            for k, label in enumerate(sorted(set(labels)))}


def new_figure(width=7.6, height=4.2) -> Figure:
    """A blank figure with the report's size and resolution (wide enough for a legend at the right)."""
    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def draw_curve(curve: Curve, *, styles: dict | None = None) -> Figure:
    """Draw ``curve`` on a new figure.

    Parameters
    ----------
    curve : Curve
    styles : dict, optional
        Label to (colour, marker); defaults to :func:`series_colors` over the curve's labels.

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    fig = new_figure()
    ax = fig.add_subplot()
    plot_curve(ax, curve, styles=styles)
    finish_axes(fig, ax, curve)
    return fig


def plot_curve(ax, curve: Curve, *, styles: dict | None = None, names: dict | None = None) -> None:
    """The series of ``curve`` (lines, steps or points, with their bands) and its scales on ``ax``."""
    styles = styles or series_colors(s.label for s in curve.series)
    names = names or short_labels(s.label for s in curve.series)
    for axis, scale in (("x", curve.xscale), ("y", curve.yscale)):
        kwargs = {"linthresh": 1e-6} if scale == "symlog" else {}
        getattr(ax, f"set_{axis}scale")(scale, **kwargs)
    for s in curve.series:
        color, marker = styles.get(s.label, ("black", "o"))
        if curve.kind == "step":
            ax.step(s.x, s.y, where="post", color=color, label=names[s.label], lw=1.8)
        elif curve.kind == "scatter":
            ax.scatter(s.x, s.y, color=color, marker=marker, label=names[s.label], s=22, alpha=0.75,
                       edgecolors="none")
        else:
            ax.plot(s.x, s.y, color=color, marker=marker, label=names[s.label], lw=1.6, ms=5)
    # Bands are drawn after the lines so that an unbounded upper end (TTS99 = ∞ inside the
    # interval) can be clipped to the top of the axes the lines set.
    bottom, top = ax.get_ylim()
    for s in curve.series:
        if s.lo is not None and s.hi is not None:
            color, _ = styles.get(s.label, ("black", "o"))
            hi = np.where(np.isposinf(s.hi), top, s.hi)
            ok = np.isfinite(s.lo) & np.isfinite(hi)
            ax.fill_between(s.x[ok], s.lo[ok], hi[ok], color=color, alpha=0.18, lw=0)
            bottom = min(bottom, float(np.min(s.lo[ok]))) if ok.any() else bottom
    ax.set_ylim(bottom, top)
    if curve.kind == "step" and curve.xscale == "log":
        ax.set_xlim(left=1.0)
    _plain_log_ticks(ax, curve)
    if curve.ylim is not None:
        ax.set_ylim(*curve.ylim)


def draw_panels(curves, title: str, *, plot=None) -> Figure:
    """Curves side by side (up to four a row) with one legend outside at the right.

    Parameters
    ----------
    curves : list of Curve
        One panel each; their series share colours by label (:func:`series_colors` over all).
    title : str
        The figure's title; each panel keeps its curve's title.
    plot : callable, optional
        ``plot(ax, curve, styles)`` draws one panel (default :func:`plot_curve`).

    Returns
    -------
    fig : matplotlib.figure.Figure
    """
    columns = min(4, max(1, len(curves)))
    rows = -(-len(curves) // columns)
    fig = new_figure(width=3.0 * columns + 1.8, height=3.3 * rows + 0.9)
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    labels = [s.label for curve in curves for s in curve.series]
    styles = series_colors(labels)
    names = short_labels(labels)
    for ax, curve in zip(axes, curves):
        if plot is None:
            plot_curve(ax, curve, styles=styles, names=names)
        else:
            plot(ax, curve, styles)
        finish_axes(fig, ax, curve, legend=False, note=False)
        ax.title.set_fontsize(9)
    for ax in axes[len(curves):]:
        ax.set_axis_off()
    outside_legend(fig, axes[:len(curves)])
    fig.suptitle(title)
    if curves and curves[0].note:
        add_note(fig, curves[0].note)
    return fig


def legend_overlaps(fig: Figure) -> list:
    """The (legend, axes) pairs of ``fig`` whose boxes overlap, drawn as saved, and (legend, None)
    for a legend cut off at the figure's edge: [] when every legend is whole and covers no axes'
    data area. Used by the figure tests."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    overlaps = []
    for legend in legends:
        box = legend.get_window_extent(renderer)
        if box.x0 < fig.bbox.x0 - 1 or box.x1 > fig.bbox.x1 + 1 or box.y0 < fig.bbox.y0 - 1:
            overlaps.append((legend, None))  # cut off at the figure's edge
        for ax in fig.axes:
            if ax.axison and box.overlaps(ax.get_window_extent(renderer)):
                overlaps.append((legend, ax))
    return overlaps


def finish_axes(fig: Figure, ax, curve: Curve, *, legend: bool = True, note: bool = True) -> None:
    """The curve's title, axis labels, grid, legend (or "no data") and its note under the axes.

    The legend goes outside the axes, to the right of them (:func:`outside_legend`), so it never
    covers data; ``legend=False`` leaves it to the caller (one legend for several panels), and
    ``note=False`` the note.
    """
    ax.set_title(curve.title)
    ax.set_xlabel(curve.xlabel)
    ax.set_ylabel(curve.ylabel)
    ax.grid(True, which="major", alpha=0.3)
    if curve.empty:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center", color="grey")
    elif legend:
        outside_legend(fig, [ax])
    if note and curve.note:
        add_note(fig, curve.note)


#: Labels longer than this (characters) put the legend under the axes instead of at their right.
LONG_LABEL = 28


def outside_legend(fig: Figure, axes) -> None:
    """One legend for ``axes`` (their labelled artists, each label once), outside them at the right
    (under them, in columns, when a label is longer than :data:`LONG_LABEL`).

    Constrained layout makes room for it, so the axes shrink and the legend never covers data.
    """
    handles, labels = [], []
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    if not handles:
        return
    if max(len(label) for label in labels) > LONG_LABEL:
        # Long labels would leave no room for the axes at the right: under them, in columns.
        width = max(len(label) for label in labels) + 6  # characters per column, with the marker
        columns = max(1, min(3, len(labels), int(fig.get_figwidth() * 13) // width))
        fig.legend(handles, labels, loc="outside lower center", ncols=columns, fontsize="small", frameon=False)
    else:
        fig.legend(handles, labels, loc="outside right upper", fontsize="small", frameon=False)


def add_note(fig: Figure, text: str) -> None:
    """``text`` in small grey print under the axes, in a strip the layout keeps free for it."""
    fig.text(0.01, 0.005, text, fontsize=7, color="dimgray", ha="left", va="bottom", wrap=True)
    fig.get_layout_engine().set(rect=(0, 0.075, 1, 0.925))


def _plain_log_ticks(ax, curve: Curve) -> None:
    """On log axes spanning less than three decades, ticks at 1, 2, 5 × 10^k labelled as plain numbers."""
    for axis, scale in (("x", curve.xscale), ("y", curve.yscale)):
        if scale != "log" or curve.empty:
            continue
        values = np.concatenate([getattr(s, axis) for s in curve.series])
        values = values[np.isfinite(values) & (values > 0)]
        if values.size and values.max() / values.min() < 1000:
            target = ax.xaxis if axis == "x" else ax.yaxis
            target.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            target.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            target.set_minor_formatter(NullFormatter())


def save_figure(fig: Figure, directory, name: str) -> list:
    """Save ``fig`` as ``NAME.png`` and ``NAME.pdf`` under ``directory``; returns the paths."""
    os.makedirs(directory, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = os.path.join(directory, f"{name}.{ext}")
        # A fixed creation date keeps committed PDFs byte-stable between regenerations.
        metadata = {"CreationDate": None} if ext == "pdf" else {"Software": None}
        fig.savefig(path, metadata=metadata)
        paths.append(path)
    return paths


def _curve_data_table(name: str, title: str, curves) -> Table:
    first = curves[0]
    return Table(
        name=name,
        title=title,
        columns=[Column("label", "series"), Column("x", first.xlabel), Column("y", first.ylabel),
                 Column("lo", "band low"), Column("hi", "band high")],
        rows=[row for curve in curves for row in curve.to_rows()],
    )


def write_panels(curves, name: str, title: str, directory, *, plot=None) -> list:
    """Draw ``curves`` as panels of one figure (:func:`draw_panels`) and save it as PNG, PDF and CSV
    (the CSV's series labels carry the panel's title: ``n ≈ 100: neal``)."""
    paths = save_figure(draw_panels(curves, title, plot=plot), directory, name)
    rows = []
    for curve in curves:
        for row in curve.to_rows():
            rows.append({**row, "label": f"{curve.title}: {row['label']}"})
    table = _curve_data_table(name, title, curves)
    table.rows = rows
    paths.append(write_table(table, directory, formats=("csv",))["csv"])
    return paths


def write_curve(curve: Curve, directory) -> list:
    """Draw ``curve`` and save it as PNG and PDF, with its data as ``NAME.csv`` beside them."""
    paths = save_figure(draw_curve(curve), directory, curve.name)
    paths.append(write_table(_curve_data_table(curve.name, curve.title, [curve]), directory, formats=("csv",))["csv"])
    return paths
