"""Snakemake adapter: draw one figure with chuteflow.figures.<module>.plot and save PDF + PNG."""
import importlib
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow.figures import style  # noqa: E402

sm = snakemake  # noqa: F821
style.set_bog_max(float(sm.params.bog_max))
module = importlib.import_module(f"chuteflow.figures.{sm.params.module}")
inputs = {k: v for k, v in sm.input.items() if k != "code"}
fig = module.plot(inputs, **sm.params.options)
style.save(fig, sm.output.pdf, sm.output.png)
print(f"{sm.output.pdf}, {sm.output.png}")
