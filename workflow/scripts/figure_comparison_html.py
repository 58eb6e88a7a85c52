"""Snakemake adapter: tables/paper_comparison.csv as a self-contained HTML table for the report."""
import html
import math
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import pandas as pd  # noqa: E402

sm = snakemake  # noqa: F821
comp = pd.read_csv(sm.input.csv)


def fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return "" if v is None else str(v)


head = "".join(f"<th>{html.escape(c)}</th>" for c in comp.columns)
rows = []
for rec in comp.astype(object).where(comp.notna(), None).itertuples(index=False):
    cells = []
    for c, v in zip(comp.columns, rec):
        style = ""
        if c == "agree" and v is not None:
            style = ' style="background:#d9f2d9"' if str(v) == "True" else ' style="background:#f8dcdc"'
        cells.append(f"<td{style}>{html.escape(fmt(v if v is not None else float('nan')))}</td>")
    rows.append("<tr>" + "".join(cells) + "</tr>")
page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>chuteflow: comparison with the paper</title>
<style>body{{font-family:sans-serif;font-size:13px}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:3px 6px;text-align:left}} th{{background:#eee}}</style></head>
<body><h3>Comparison with Ma et al. (2026) — preset <code>{html.escape(str(sm.params.preset))}</code></h3>
<p><b>paper_reported</b>: the values the paper reports (chuteflow.fits.PAPER_REFERENCE_VALUES),
reference only. <b>measured</b> ± <b>uncertainty</b> (1σ): this workflow's fits of its own runs.
<b>agree</b>: |measured − paper| ≤ 2σ. <b>note</b>: why a quantity could not be fitted.</p>
<table><tr>{head}</tr>
{chr(10).join(rows)}
</table></body></html>
"""
with open(sm.output[0], "w") as fh:
    fh.write(page)
print(f"{sm.output[0]}: {len(comp)} rows")
