"""Snakemake adapter: publish the preset's ended runs (chuteflow.publish.publish_campaign)."""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "a", buffering=1)  # noqa: F821

from chuteflow.publish import publish_campaign  # noqa: E402

p = snakemake.params  # noqa: F821
table = publish_campaign(p.results, p.dest, p.run_ids, preset=p.preset, packings=p.packings)
counts = table["status"].value_counts().to_dict()
print(f"{p.dest}/campaign.csv: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
