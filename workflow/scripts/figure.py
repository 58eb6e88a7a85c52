"""Snakemake adapter: draw one figure with chuteflow.figures.<module>.plot in the style of the
config's figures section, save it in each of its formats, and write its source data beside it
(chuteflow.figures.source_data: the numbers every panel shows)."""
import importlib
import os
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import pandas as pd  # noqa: E402

from chuteflow import __version__  # noqa: E402
from chuteflow import selection  # noqa: E402
from chuteflow.figures import source_data, style  # noqa: E402

sm = snakemake  # noqa: F821
style.configure(**sm.params.style)
style.set_bog_max(float(sm.params.bog_max))
module = importlib.import_module(f"chuteflow.figures.{sm.params.module}")
inputs = {k: v for k, v in sm.input.items() if k not in ("code", "style_file")}
fig = module.plot(inputs, **sm.params.options)

runs = []
left_out = ""
if "runs" in inputs:  # the runs the figure draws on, with the hash of their configuration
    table = pd.read_csv(inputs["runs"])
    if "config_hash" in table:
        runs = [f"{r.run_id}: config {r.config_hash}" for r in table.itertuples()]
    else:
        runs = list(table["run_id"])
    left_out = selection.left_out_note(table)
    if left_out:  # unfit runs are drawn nowhere (chuteflow.figures.data): say which
        fig.text(0.01, 0.003, "Numerically unfit, left out: "
                 + ", ".join(selection.unfit_runs(table)["run_id"]), fontsize=5, ha="left",
                 va="bottom", color="0.3")
with open(sm.params.caption) as fh:
    caption = " ".join(fh.read().split())
files = [v for k, v in sm.input.items() if k not in ("code", "style_file")]
flat = [f for v in files for f in ([v] if isinstance(v, str) else v)]
# the inputs relative to results/<preset>/ (the data file's folder's parent): the same data gives
# the same file wherever the results folder is (the published figure data are compared byte for
# byte)
base = os.path.abspath(os.path.dirname(os.path.dirname(sm.output.data)))
flat = [os.path.relpath(os.path.abspath(f), base) if os.path.abspath(f).startswith(base + os.sep)
        else f for f in flat]
source_data.write(fig, sm.output.data, {
    "figure": f"Fig. {int(sm.params.number)} ({sm.params.module})",
    "caption": caption,
    "chuteflow": __version__,
    "inputs": flat,
    "runs": runs,
    "left_out": left_out,
})
style.save(fig, {fmt: sm.output[fmt] for fmt in sm.params.style["formats"]})
print(", ".join(sm.output))
