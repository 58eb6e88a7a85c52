"""Snakemake adapter: copy the preset's fits, tables and figure data into the published tree
(chuteflow.publish.publish_results)."""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "a", buffering=1)  # noqa: F821

from chuteflow.publish import publish_results  # noqa: E402

p = snakemake.params  # noqa: F821
written = publish_results(p.results, p.dest, preset=p.preset, selection_note=p.selection)
print(f"{p.dest}: {len(written)} files (tables, fits, figure data, RESULTS.md)")
