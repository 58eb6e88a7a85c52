"""Snakemake adapter: the per-run tables of one run (chuteflow.analysis.one_run.analyse_run, the
code `chuteflow analyse` runs too).

See workflow/rules/analyse.smk for which runs are measured; the others get a scalar row with
their regime, the reason and NaN measurements, and header-only profile/correlation/PDF tables.
A run file that cannot be read fails the rule, naming the file and the dataset.
"""
import sys

sys.stdout = sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821

from chuteflow.analysis.health import RunFileError  # noqa: E402
from chuteflow.analysis.one_run import RUN_TABLES, analyse_run  # noqa: E402

sm = snakemake  # noqa: F821
try:
    analyse_run(sm.input.run, {name: sm.output[name] for name in RUN_TABLES},
                meta=dict(sm.params.meta), analysis=dict(sm.params.analysis),
                window_star=sm.params.window_star, health=dict(sm.params.health))
except RunFileError as exc:  # one line in the log and on the console, no traceback
    print(f"error: {exc}")
    print(f"error: {exc}", file=sys.__stderr__)
    sys.exit(1)
