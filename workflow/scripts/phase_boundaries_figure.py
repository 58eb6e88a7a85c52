"""Snakemake adapter: the phase-boundaries figure (chuteflow.figures.phase_boundaries) in the
style of the config's figures section, in each of its formats, with its source data beside it."""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow import __version__  # noqa: E402
from chuteflow.figures import phase_boundaries, source_data, style  # noqa: E402

sm = snakemake  # noqa: F821
style.configure(**sm.params.style)
fig = phase_boundaries.plot_files(sm.input.table, sm.input.runs, dict(sm.params.paper_k))
source_data.write(fig, sm.output.data, {
    "figure": "phase boundaries (chuteflow.figures.phase_boundaries)",
    "caption": ("theta_start and theta_acc against Bo_g with their spread over packing seeds, "
                "every run of the searches by regime, the continuum model's onset with the "
                "paper's k, and the steady flows the paper names (reference)"),
    "chuteflow": __version__,
    "inputs": [sm.input.table, sm.input.runs],
    "runs": [],
})
style.save(fig, {fmt: sm.output[fmt] for fmt in sm.params.style["formats"]})
print(", ".join(sm.output))
