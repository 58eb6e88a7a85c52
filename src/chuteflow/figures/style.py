"""Common style of every figure: journal sizes, fonts, colours per Bo_g, markers per θ, saving;
:func:`configure` applies the config's ``figures`` section (style, widths, formats, dpi)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SINGLE = 3.4   # in, single column
DOUBLE = 7.0   # in, double column

RC = {
    "font.size": 8, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 6.5,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0, "lines.markersize": 3.5,
    "axes.linewidth": 0.6, "xtick.direction": "in", "ytick.direction": "in",
    "xtick.top": True, "ytick.right": True, "legend.frameon": False, "savefig.dpi": 300,
    "pdf.fonttype": 42, "figure.constrained_layout.use": True, "mathtext.fontset": "dejavusans",
}
plt.rcParams.update(RC)

BOG_MAX = 50.0
CMAP = plt.get_cmap("viridis")
REGIME_STYLE = {
    "no_flow": dict(marker="x", color="0.3", label="no flow"),
    "steady": dict(marker="o", color="tab:blue", label="steady"),
    "accelerating": dict(marker="^", color="tab:red", label="accelerating"),
    "undetermined": dict(marker="s", color="tab:orange", label="undetermined", mfc="none"),
}
PAPER_MARK = dict(color="k", ls="--", lw=0.8)
MARKERS = "osD^vP*Xh<>"


def set_bog_max(bog_max):
    """Let the Bo_g colour scale span [0, bog_max] (the workflow passes the campaign's largest
    Bo_g; default: the paper's 50). A non-positive value keeps the current scale."""
    global BOG_MAX
    if bog_max > 0:
        BOG_MAX = float(bog_max)


def bog_color(bog):
    return CMAP(min(float(bog), BOG_MAX) / BOG_MAX * 0.9)


def theta_color(theta, lo=12.0, hi=28.0):
    return plt.get_cmap("plasma")((float(theta) - lo) / (hi - lo) * 0.85)


def figure(width="single", height=2.6, ncols=1, nrows=1, **kw):
    w = SINGLE if width == "single" else DOUBLE
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, height), squeeze=False, **kw)
    return fig, axes.ravel()


def panel_label(ax, text):
    ax.set_title(f"({text})", loc="left", fontweight="bold")


def no_data(ax, message, y=0.5, x=0.5, fontsize=7):
    """Mark a panel whose data are missing, saying what is missing."""
    ax.text(x, y, "NO DATA\n" + message, transform=ax.transAxes, ha="center", va="center",
            fontsize=fontsize, color="tab:red", wrap=True,
            bbox=dict(boxstyle="round", fc="w", ec="tab:red", lw=0.6))


def paper_hline(ax, y, label):
    ax.axhline(y, **PAPER_MARK, label=label)


FORMATS = ("pdf", "png")   # output formats of every figure (config: figures.formats)
DPI = 200                  # resolution of the raster formats (config: figures.dpi)
VECTOR_FORMATS = ("pdf", "svg", "eps")
#: the config's figures section when it is absent, i.e. today's look
DEFAULTS = dict(style=None, rc={}, single_column_in=SINGLE, double_column_in=DOUBLE,
                formats=list(FORMATS), dpi=DPI)


def configure(style=None, rc=None, single_column_in=SINGLE, double_column_in=DOUBLE,
              formats=FORMATS, dpi=DPI):
    """Apply the ``figures`` section of the config (a journal's style without touching the
    package): chuteflow's look (RC) first, then a Matplotlib ``style`` (a .mplstyle file or a
    built-in style name), then the ``rc`` overrides; the single and double column widths
    (inches) that every figure is drawn at; the output ``formats`` (any of pdf, png, svg, eps)
    and the ``dpi`` of the raster ones. Defaults: today's look (DEFAULTS)."""
    global SINGLE, DOUBLE, FORMATS, DPI
    matplotlib.rcdefaults()  # (the backend is kept) so that a second call starts afresh
    plt.rcParams.update(RC)
    if style:
        plt.style.use(style)
    if rc:
        plt.rcParams.update(dict(rc))
    SINGLE, DOUBLE = float(single_column_in), float(double_column_in)
    FORMATS, DPI = tuple(formats), int(dpi)


def save(fig, outputs: dict):
    """Save ``fig`` to every path of ``outputs`` ({format: path}), the raster formats at DPI,
    and close it."""
    for fmt, path in outputs.items():
        if fmt in VECTOR_FORMATS:
            fig.savefig(path, format=fmt)
        else:
            fig.savefig(path, format=fmt, dpi=DPI)
    plt.close(fig)


def finite(*cols):
    ok = np.ones(len(cols[0]), bool)
    for c in cols:
        ok &= np.isfinite(np.asarray(c, float))
    return ok
