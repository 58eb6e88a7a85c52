"""The source data of a figure: every number its panels show, as one CSV beside the figure.

Many journals ask for the numbers behind each panel, and a reader can replot from them without
the workflow. They are read back from the drawn figure itself, so the file holds exactly what the
axes show (nothing is recomputed):

* each line (``Axes.plot``, reference lines included): its points, ``kind = line``;
* each scatter (``Axes.scatter``): its points, ``kind = scatter``, and the value that sets each
  point's colour, if any, in ``c``;
* each error-bar series (``Axes.errorbar``): its points with their bars, ``kind = errorbar``,
  ``y_low``/``y_high`` (and ``x_low``/``x_high``) the ends of the bars;
* each filled band (``fill_between``): its outline, ``kind = band``;
* each patch of a patch collection (e.g. a grain drawn as a circle): the centre of its extent
  in ``x``, ``y`` and the extent in ``x_low``…``y_high`` (a circle's radius is half its width),
  ``kind = patch``;
* text panels (no data, the "NO DATA" boxes) contribute nothing.

Columns: panel (the panel's label, e.g. "(a)", or its position), x_label and y_label (the axis
labels as drawn: quantity, normalisation and unit), series (the legend label; "" for an
unlabelled artist), kind, x, y, y_low, y_high, x_low, x_high, c. Lines drawn in axes coordinates
(e.g. ``axhline``) hold data coordinates on the other axis and the axes fraction (0–1) on this one,
marked in ``x_in`` (e.g. "x: axes fraction"). The CSV starts with ``#`` lines (read it with
``pandas.read_csv(path, comment="#")``): the figure, its caption, the chuteflow version, the
inputs, and the runs it draws on with their configuration hashes.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.collections import LineCollection, PathCollection, PolyCollection
from matplotlib.container import ErrorbarContainer

COLUMNS = ["panel", "x_label", "y_label", "series", "kind", "x", "y", "y_low", "y_high",
           "x_low", "x_high", "c", "x_in"]


def _label(artist) -> str:
    text = artist.get_label() or ""
    return "" if text.startswith("_") else text


def _panel_name(ax, k: int) -> str:
    title = ax.get_title(loc="left") or ax.get_title() or ""
    return title.strip() or f"axes {k}"


def figure_data(fig) -> pd.DataFrame:
    """The numbers the figure's panels show (module docstring), one row per point."""
    rows = []
    for k, ax in enumerate(fig.axes):
        base = dict(panel=_panel_name(ax, k), x_label=ax.get_xlabel(), y_label=ax.get_ylabel())
        done = set()
        for cont in ax.containers:
            if not isinstance(cont, ErrorbarContainer):
                continue
            line, _caps, barcols = cont.lines
            done.add(id(line))
            x = np.asarray(line.get_xdata(), float)
            y = np.asarray(line.get_ydata(), float)
            lo_y = hi_y = lo_x = hi_x = np.full(x.size, np.nan)
            for coll in barcols:
                done.add(id(coll))
                segs = [np.asarray(sg, float) for sg in coll.get_segments()]
                full = [sg for sg in segs if sg.shape[0] >= 2]
                if not full or len(segs) != x.size:
                    continue
                vertical = bool(np.isclose(full[0][0, 0], full[0][-1, 0]))
                axis = 1 if vertical else 0
                lo = np.array([sg[:, axis].min() if sg.shape[0] >= 2 else np.nan for sg in segs])
                hi = np.array([sg[:, axis].max() if sg.shape[0] >= 2 else np.nan for sg in segs])
                if vertical:
                    lo_y, hi_y = lo, hi
                else:
                    lo_x, hi_x = lo, hi
            for i in range(x.size):
                rows.append(dict(base, series=_label(cont), kind="errorbar", x=x[i], y=y[i],
                                 y_low=lo_y[i], y_high=hi_y[i], x_low=lo_x[i], x_high=hi_x[i]))
        for line in ax.get_lines():
            if id(line) in done:
                continue
            x = np.asarray(line.get_xdata(), float)
            y = np.asarray(line.get_ydata(), float)
            if x.size == 0:
                continue
            xd, yd = line.get_transform().contains_branch_seperately(ax.transData)
            xin = ("" if xd and yd else "x: axes fraction" if yd else
                   "y: axes fraction" if xd else "x, y: axes fraction")
            for i in range(x.size):
                rows.append(dict(base, series=_label(line), kind="line", x=x[i], y=y[i],
                                 x_in=xin))
        for coll in ax.collections:
            if id(coll) in done:
                continue
            if isinstance(coll, PathCollection):
                off = np.asarray(coll.get_offsets(), float).reshape(-1, 2)
                carr = coll.get_array()
                cval = (np.asarray(carr, float) if carr is not None and np.size(carr) == len(off)
                        else np.full(len(off), np.nan))
                for i in range(len(off)):
                    rows.append(dict(base, series=_label(coll), kind="scatter", x=off[i, 0],
                                     y=off[i, 1], c=cval[i]))
            elif isinstance(coll, PolyCollection):
                for path in coll.get_paths():
                    v = np.asarray(path.vertices, float)
                    for i in range(len(v)):
                        rows.append(dict(base, series=_label(coll), kind="band", x=v[i, 0],
                                         y=v[i, 1]))
            elif not isinstance(coll, LineCollection):  # patches, e.g. the grains as circles
                for path in coll.get_paths():
                    v = np.asarray(path.vertices, float)
                    if not len(v):
                        continue
                    (x0, y0), (x1, y1) = v.min(axis=0), v.max(axis=0)
                    rows.append(dict(base, series=_label(coll), kind="patch",
                                     x=0.5 * (x0 + x1), y=0.5 * (y0 + y1), x_low=x0, x_high=x1,
                                     y_low=y0, y_high=y1))
    return pd.DataFrame(rows, columns=COLUMNS)


def write(fig, path, header: dict) -> pd.DataFrame:
    """Write :func:`figure_data` of ``fig`` to ``path`` (CSV) under ``#`` lines from ``header``
    (key: value, one line each; a list value gives one line per item)."""
    data = figure_data(fig)
    lines = []
    for key, value in header.items():
        if isinstance(value, (list, tuple)):
            lines.append(f"# {key}:")
            lines += [f"#   {v}" for v in value]
        else:
            lines.append(f"# {key}: {value}")
    lines.append("# columns: " + ", ".join(COLUMNS) + " (chuteflow.figures.source_data)")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
        data.to_csv(fh, index=False)
    return data
