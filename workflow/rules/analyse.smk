# Per-run tables (chuteflow.analysis) and the tables of all runs.
#
# Decision: every run gets the same set of tables, so the DAG does not depend on the outcome of a
# simulation. Runs whose regime is in analysis.regimes (default: steady) are measured over the
# steady window [steady_window_start_star sqrt(H/g), end] (or the block's window_star); the
# restitution study's runs whenever they flow (analysis_settings in common.smk). Any other run, or a steady run whose
# window is too short for a block-bootstrap error, gets its scalar row with the regime, the reason
# (column analysis_note) and NaN measurements, and header-only profile, correlation and PDF tables.
# The time series V(t) and the last-frame snapshot are written for every run.

# Concatenating the per-run rows takes a second: on a cluster it runs on the submitting host.
localrules:
    collect_runs,


if not PUBLISHED:

    rule analyse:
        input:
            run=f"{RESULTS}/runs/{{rid}}/run.h5",
            code=ANALYSIS_CODE,
        output:
            **{name: f"{RESULTS}/runs/{{rid}}/run_{name}.csv" for name in RUN_TABLES},
        params:
            meta=lambda wc: {k: RUNS[wc.rid][k] for k in ("run_id", "geometry", "study", "theta_deg", "bog", "e", "start_from")},
            analysis=lambda wc: analysis_settings(wc.rid),
            window_star=lambda wc: RUNS[wc.rid]["window_star"],
            # the thresholds of the numerical health (config `health`): the verdict only
            health=HEALTH.to_dict(),
        log:
            f"{RESULTS}/logs/analyse/{{rid}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/analyse/{{rid}}.tsv"
        resources:
            mem_mb=4000,
        conda:
            "../envs/chuteflow.yaml"
        script:
            "../scripts/analyse.py"

else:

    rule published_run_tables:
        """One run's tables from a published campaign (from_published): the analyse rule's files,
        decompressed as they were published, so that nothing downstream can tell them apart."""
        input:
            **{name: f"{PUBLISHED}/runs/{{rid}}/run_{name}.csv.gz" for name in RUN_TABLES},
        output:
            **{name: f"{RESULTS}/runs/{{rid}}/run_{name}.csv" for name in RUN_TABLES},
        log:
            f"{RESULTS}/logs/published_run_tables/{{rid}}.log",
        localrule: True
        conda:
            "../envs/chuteflow.yaml"
        script:
            "../scripts/published_tables.py"


rule collect_runs:
    """All runs' scalar rows in one table, and the phase diagram (the regime of every run)."""
    input:
        expand(f"{RESULTS}/runs/{{rid}}/run_scalars.csv", rid=RUN_IDS),
    output:
        runs=f"{RESULTS}/tables/runs.csv",
        phase=f"{RESULTS}/tables/phase_diagram.csv",
    log:
        f"{RESULTS}/logs/collect_runs.log",
    benchmark:
        f"{RESULTS}/benchmarks/collect_runs.tsv"
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/collect_runs.py"
