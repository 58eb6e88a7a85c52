"""Snakemake adapter: the grains of a packing as a CSV (x, y, r in units of d; glued flag)."""
import json
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from chuteflow.engine.packing import read_packing  # noqa: E402

p = read_packing(snakemake.input[0])  # noqa: F821
d = p.geometry.d_mean
fixed = np.arange(len(p.x)) >= p.n_free
out = snakemake.output[0]  # noqa: F821
pd.DataFrame({"x_star": p.x / d, "y_star": p.y / d, "r_star": p.radius / d,
              "glued": fixed}).to_csv(out, index=False)
with open(out + ".json", "w") as fh:
    json.dump({"table": "packing grains", "units": {"x_star": "d", "y_star": "d", "r_star": "d"},
               "L_star": p.box_length / d, "H_star": p.height / d, "n_free": p.n_free,
               "n_fixed": p.n_fixed, "geometry": p.geometry.to_dict(),
               "source": str(snakemake.input[0])}, fh, indent=2)  # noqa: F821
print(f"{out}: {len(p.x)} grains")
