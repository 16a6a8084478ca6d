"""Plain data for one figure: the series of a curve, their axes and scales.

The functions in :mod:`qubo_bench.report.curves` compute these from results; the functions in
:mod:`qubo_bench.report.figures` draw them. Neither knows about the other (BenchOpt's split of
plot data from plotting).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Series", "Curve"]


@dataclass
class Series:
    """One labelled series.

    Parameters
    ----------
    label : str
        Legend entry (a solver, a method, a family).
    x, y : (m,) float
        The points.
    lo, hi : (m,) float, optional
        A confidence band around ``y``.
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None

    def __post_init__(self):
        self.x = np.asarray(self.x, dtype=np.float64)
        self.y = np.asarray(self.y, dtype=np.float64)
        if self.x.shape != self.y.shape:
            raise ValueError(f"series {self.label!r}: x has shape {self.x.shape}, y {self.y.shape}")
        for name in ("lo", "hi"):
            band = getattr(self, name)
            if band is not None:
                band = np.asarray(band, dtype=np.float64)
                if band.shape != self.y.shape:
                    raise ValueError(f"series {self.label!r}: {name} has shape {band.shape}")
                setattr(self, name, band)

    def to_rows(self) -> list:
        """The series as tidy rows (``label, x, y, lo, hi``) for a CSV next to the figure."""
        rows = []
        for k in range(len(self.x)):
            rows.append(
                {
                    "label": self.label,
                    "x": float(self.x[k]),
                    "y": float(self.y[k]),
                    "lo": None if self.lo is None else float(self.lo[k]),
                    "hi": None if self.hi is None else float(self.hi[k]),
                }
            )
        return rows


@dataclass
class Curve:
    """Everything needed to draw one figure, and nothing about how.

    Parameters
    ----------
    name : str
        File stem (``tts_vs_n`` gives ``tts_vs_n.png``, ``.pdf`` and ``.csv``).
    title, xlabel, ylabel : str
        Axis labels carry units in brackets, e.g. ``"TTS99 [s]"``.
    series : list of Series
    kind : {"line", "step", "scatter"}
        ``step`` for empirical distribution functions and performance profiles.
    xscale, yscale : {"linear", "log", "symlog"}
    ylim : tuple, optional
    note : str
        One line printed under the axes: what was measured and how the band was obtained.
    """

    name: str
    title: str
    xlabel: str
    ylabel: str
    series: list = field(default_factory=list)
    kind: str = "line"
    xscale: str = "linear"
    yscale: str = "linear"
    ylim: tuple | None = None
    note: str = ""

    @property
    def empty(self) -> bool:
        return not any(len(s.x) for s in self.series)

    def to_rows(self) -> list:
        rows = []
        for s in self.series:
            rows.extend(s.to_rows())
        return rows
