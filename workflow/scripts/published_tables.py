"""Snakemake adapter: tables of a published campaign (chuteflow.publish), decompressed into the
results tree with their JSON sidecars, byte for byte as the workflow wrote them."""
import sys
from pathlib import Path

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow.publish import unpack_table  # noqa: E402

for src, dest in zip(snakemake.input, snakemake.output):  # noqa: F821
    unpack_table(src, dest)
    sidecar = Path(src[: -len(".gz")] + ".json.gz")
    if sidecar.exists():
        unpack_table(sidecar, dest + ".json")
    print(f"{src} -> {dest}")
