"""Snakemake adapter: one run (chuteflow.engine.run.simulate) on the packing of its geometry.

The run configuration comes validated from the workflow (params.run); the packing must have been
built for params.geometry (expect_geometry). A run with input.start begins from the last frame of
that run (chuteflow.engine.run.Simulation, start_from). The numba thread count is the job's thread count.
"""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "a", buffering=1)  # noqa: F821

from chuteflow.config import geometry_from_dict, run_from_dict  # noqa: E402
from chuteflow.engine.run import simulate  # noqa: E402

sm = snakemake  # noqa: F821
cfg = dict(sm.params.run, checkpoint_every=sm.params.io.checkpoint_every)
cfg["solver"] = dict(cfg["solver"], threads=int(sm.threads))
run_cfg = run_from_dict(cfg)
geom = geometry_from_dict(sm.params.geometry)
start = list(sm.input.start)
# a checkpoint left by an earlier configuration of this run id is discarded, with a line here
summary = simulate(sm.input.packing, run_cfg, sm.output[0], expect_geometry=geom,
                   start_from=start[0] if start else None, foreign_checkpoint="discard")
print(summary.line())
