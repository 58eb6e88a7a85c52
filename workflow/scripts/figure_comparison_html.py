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
    return str(v)


def table(df, column, colour):
    """df as an HTML table (pandas Styler), the cells of ``column`` coloured by colour(value)."""
    return (df.style.format(fmt, na_rep="–", escape="html").hide(axis="index")
            .map(lambda v: f"background:{colour(v)}" if colour(v) else "", subset=[column])
            .to_html())


def agree_colour(v):
    if v is None or (isinstance(v, float) and v != v) or str(v) in ("", "nan", "None"):
        return MEH  # nothing to compare: not measured, or no paper value
    return GOOD if v is True or str(v) == "True" else BAD


def verdict_colour(v):
    return GOOD if v == "agrees" else BAD if v == "opposite" else MEH


page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>chuteflow: comparison with the paper</title>
<style>body{{font-family:sans-serif;font-size:13px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left}} th{{background:#eee}}</style></head>
<body><h3>Comparison with Ma et al. (2026) — preset <code>{html.escape(str(sm.params.preset))}</code></h3>
<p><b>paper_reported</b>: the values the paper reports (chuteflow.fits.PAPER_REFERENCE_VALUES),
reference only. <b>measured</b> ± <b>uncertainty</b> (1σ): this workflow's fits of its own runs.
<b>agree</b>: |measured − paper| ≤ 2σ. <b>note</b>: why a quantity could not be fitted.</p>
{table(comp, 'agree', agree_colour)}
<h3>Trends the paper reports, measured</h3>
<p>Partial slope of an ordinary least-squares fit of each quantity on Bo_g and θ (degrees) over the
steady, analysed campaign runs (θ alone over the Bo_g = 0 runs for l_x(θ)), ± 1σ.
<b>paper_sign</b>: the sign the paper reports (reference only). <b>verdict</b>: agrees = that sign
and |slope| &gt; 2σ.</p>
{table(trends, 'verdict', verdict_colour)}
</body></html>
"""
with open(sm.output[0], "w") as fh:
    fh.write(page)
print(f"{sm.output[0]}: {len(comp)} comparison rows, {len(trends)} trends")
