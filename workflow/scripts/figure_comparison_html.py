"""Snakemake adapter: tables/paper_comparison.csv and tables/trends.csv as one self-contained HTML
page for the report."""
import html
import math
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import pandas as pd  # noqa: E402

sm = snakemake  # noqa: F821
comp = pd.read_csv(sm.input.csv)
trends = pd.read_csv(sm.input.trends)
GOOD, BAD, MEH = "#d9f2d9", "#f8dcdc", "#fdf0d0"


def fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return "" if v is None else str(v)


def table(df, colour):
    """An HTML table of df; colour(column, value) -> background colour or None."""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in df.columns)
    rows = []
    for rec in df.astype(object).where(df.notna(), None).itertuples(index=False):
        cells = []
        for c, v in zip(df.columns, rec):
            bg = colour(c, v) if v is not None else None
            style = f' style="background:{bg}"' if bg else ""
            cells.append(f"<td{style}>{html.escape(fmt(v if v is not None else float('nan')))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>\n" + "\n".join(rows) + "\n</table>"


def agree_colour(c, v):
    return (GOOD if str(v) == "True" else BAD) if c == "agree" else None


def verdict_colour(c, v):
    if c != "verdict":
        return None
    return GOOD if v == "agrees" else BAD if v == "opposite" else MEH


page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>chuteflow: comparison with the paper</title>
<style>body{{font-family:sans-serif;font-size:13px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left}} th{{background:#eee}}</style></head>
<body><h3>Comparison with Ma et al. (2026) — preset <code>{html.escape(str(sm.params.preset))}</code></h3>
<p><b>paper_reported</b>: the values the paper reports (chuteflow.fits.PAPER_REFERENCE_VALUES),
reference only. <b>measured</b> ± <b>uncertainty</b> (1σ): this workflow's fits of its own runs.
<b>agree</b>: |measured − paper| ≤ 2σ. <b>note</b>: why a quantity could not be fitted.</p>
{table(comp, agree_colour)}
<h3>Trends the paper reports, measured</h3>
<p>Partial slope of an ordinary least-squares fit of each quantity on Bo_g and θ (degrees) over the
steady, analysed campaign runs (θ alone over the Bo_g = 0 runs for l_x(θ)), ± 1σ.
<b>paper_sign</b>: the sign the paper reports (reference only). <b>verdict</b>: agrees = that sign
and |slope| &gt; 2σ.</p>
{table(trends, verdict_colour)}
</body></html>
"""
with open(sm.output[0], "w") as fh:
    fh.write(page)
print(f"{sm.output[0]}: {len(comp)} comparison rows, {len(trends)} trends")
