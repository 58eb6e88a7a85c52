# chuteflow: the Snakemake workflow reproducing Ma, Deboeuf, Lagrée, Staron, Phys. Rev. Fluids (2026).
#
# config -> packing (one per geometry) -> one simulation per (theta, Bo_g[, e]) -> per-run tables
#        -> global fits -> figures.   See config.yaml for the presets and workflow/rules/ for the stages.
#
#   snakemake --cores 2                         # default preset (quick), every figure and table
#   snakemake --cores 2 --config preset=smoke   # seconds
#   snakemake --cores 2 fig03                   # one figure; also `figures`, `tables`
#   snakemake --cores 2 bench                   # run time against error of the solver settings
#   snakemake publish --config preset=paper     # ended runs into published/paper/
#   snakemake --cores 2 --config preset=paper from_published=published/paper   # no simulation
#   snakemake --cores 2 phase_boundaries        # theta_start, theta_acc (Bo_g) by bisection
from snakemake.utils import min_version

min_version("8.0")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/packing.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/fits.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/bench.smk"
include: "workflow/rules/publish.smk"
include: "workflow/rules/boundaries_common.smk"
include: "workflow/rules/boundaries.smk"


rule all:
    input:
        rules.figures.input,
        rules.tables.input,
    default_target: True
