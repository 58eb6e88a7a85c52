"""Snakemake adapter: build and deposit the packing of one geometry (chuteflow.engine.packing)."""
import sys
import time

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow.config import geometry_from_dict  # noqa: E402
from chuteflow.engine.packing import make_packing, write_packing  # noqa: E402

geom = geometry_from_dict(snakemake.params.geometry)  # noqa: F821
t0 = time.time()
packing = make_packing(geom)
write_packing(packing, snakemake.output[0])  # noqa: F821
d = geom.d_mean
print(f"{snakemake.output[0]}: {packing.n_free} free + {packing.n_fixed} glued grains, "  # noqa: F821
      f"L = {packing.box_length / d:.2f} d, H = {packing.height / d:.2f} d; {time.time() - t0:.1f} s")
