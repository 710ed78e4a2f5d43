"""Figures of the analyses, drawn as a paper needs them: named axes with units, sensor and joint
names as tick labels, colour bars saying what the colour means, legends outside the data, 200 dpi.
Qt-free: matplotlib's Agg canvas, never pyplot (no GUI backend is chosen or imported).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

DPI = 150
STYLES = ["-", "--", "-.", ":"]
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]


def _save(figure: Figure, path: Path) -> None:
    """PNG through a temporary file and a rename, like every other file the program writes."""
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp")
    FigureCanvasAgg(figure)
    figure.savefig(temporary, dpi=DPI, format="png")
    temporary.replace(path)


def _title(title: str, note: str, width_in: float) -> str:
    """Title and note wrapped to the figure's width (about 11 characters per inch at 9-10 pt)."""
    chars = max(30, int(width_in * 11))
    lines = textwrap.wrap(title, chars) + (textwrap.wrap(note, int(chars * 1.1)) if note else [])
    return "\n".join(lines)


def _group_edges(groups: list[str] | None) -> list[float]:
    if not groups:
        return []
    return [k - 0.5 for k in range(1, len(groups)) if groups[k] != groups[k - 1]]


def heatmap(path: Path, values: np.ndarray, row_labels: list[str], col_labels: list[str], *, title: str,
            row_title: str, col_title: str, colour_label: str, row_groups: list[str] | None = None,
            col_groups: list[str] | None = None, integer: bool = False, vmax: float | None = None,
            note: str = "", hide_below: float | None = None, cell_counts: np.ndarray | None = None) -> None:
    """A matrix with one named tick per row and column; dotted lines between body parts.

    ``hide_below``: cells at or under it are left blank (white); ``cell_counts``: a number written
    in each shown cell where it is above 0 (Fig. 4.19 writes the examples behind each value).
    """
    values = np.asarray(values, float)
    shown = values if hide_below is None else np.ma.masked_less_equal(values, hide_below)
    rows, cols = values.shape
    width = min(16.0, max(6.0, 1.8 + 0.26 * cols + 0.08 * max((len(s) for s in row_labels), default=4)))
    height = min(22.0, max(4.5, 1.9 + 0.2 * rows + 0.07 * max((len(s) for s in col_labels), default=4)))
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.add_subplot()
    top = vmax if vmax is not None else (float(values.max()) if values.size and values.max() > 0 else 1.0)
    colours = matplotlib.colormaps["YlGnBu"].with_extremes(bad="white")
    image = axes.imshow(shown, aspect="auto", interpolation="nearest", cmap=colours, vmin=0, vmax=top)
    if cell_counts is not None:
        for (r, c), count in np.ndenumerate(np.asarray(cell_counts)):
            if count > 0 and not np.ma.is_masked(shown[r, c]):
                axes.text(c, r, str(int(count)), ha="center", va="center", fontsize=5,
                          color="white" if values[r, c] > 0.55 * top else "black")
    axes.set_xticks(range(cols), col_labels, rotation=90, fontsize=7)
    axes.set_yticks(range(rows), row_labels, fontsize=7)
    axes.set_xlabel(col_title)
    axes.set_ylabel(row_title)
    axes.set_title(_title(title, note, width), fontsize=9)
    for edge in _group_edges(col_groups):
        axes.axvline(edge, color="#777777", linewidth=0.6, linestyle=":")
    for edge in _group_edges(row_groups):
        axes.axhline(edge, color="#777777", linewidth=0.6, linestyle=":")
    bar = figure.colorbar(image, ax=axes, shrink=0.8)
    bar.set_label(colour_label)
    if integer:
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
    _save(figure, path)


def curves(path: Path, x: np.ndarray, series: dict[str, np.ndarray], *, title: str, xlabel: str, ylabel: str,
           ylim: tuple[float, float] | None = None, integer_x: bool = False) -> None:
    """Line plots, each with its own colour and dash pattern, the legend below the axes."""
    figure = Figure(figsize=(7.0, 4.8), layout="constrained")
    axes = figure.add_subplot()
    for k, (name, y) in enumerate(series.items()):
        axes.plot(x, y, STYLES[k % len(STYLES)], color=COLOURS[k % len(COLOURS)], linewidth=1.8, label=name,
                  marker="o" if len(x) <= 30 else None, markersize=3)
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel)
    axes.set_title(_title(title, "", 7.0), fontsize=10)
    axes.grid(True, alpha=0.3)
    if ylim is not None:
        axes.set_ylim(*ylim)
    if integer_x:
        axes.xaxis.get_major_locator().set_params(integer=True)
    figure.legend(loc="outside lower center", ncols=1, fontsize=8, frameon=False)
    _save(figure, path)


def points(path: Path, xy: np.ndarray, labels: list[str], *, title: str, note: str = "") -> None:
    """A 2-D map of labelled points (MDS) with equal scales on both axes."""
    xy = np.asarray(xy, float)
    figure = Figure(figsize=(6.0, 5.4), layout="constrained")
    axes = figure.add_subplot()
    axes.scatter(xy[:, 0], xy[:, 1], s=50, color="#d62728", zorder=3)
    span = float(np.ptp(xy, axis=0).max()) if len(xy) else 1.0
    span = span or 1.0
    for (x, y), label in zip(xy, labels, strict=True):
        axes.annotate(label, (x, y), xytext=(6, 6), textcoords="offset points", fontsize=8)
    centre = (xy.max(axis=0) + xy.min(axis=0)) / 2 if len(xy) else np.zeros(2)
    axes.set_xlim(centre[0] - 0.8 * span, centre[0] + 0.8 * span)
    axes.set_ylim(centre[1] - 0.8 * span, centre[1] + 0.8 * span)
    axes.set_aspect("equal")
    axes.set_xlabel("MDS dimension 1 (distance units: -log|mean cosine|)")
    axes.set_ylabel("MDS dimension 2 (same units)")
    axes.set_title(_title(title, note, 6.0), fontsize=9)
    axes.grid(True, alpha=0.3)
    _save(figure, path)
