# Publishing a campaign into the repository (chuteflow.publish): `snakemake publish` copies every
# ended run of the preset (its per-run tables and its provenance: identity, commit, machine, stop,
# cost, state digests) into published/<preset>/ (config publish_to) and rewrites its campaign.csv
# (every run of the preset, with its status). It reads what is there and makes nothing: a run
# still in progress or not made is listed as such. Run it as often as runs end.
#
# `--config from_published=published/<preset>` turns the published tables into the sources of the
# DAG (rules published_run_tables, published_packing_table), so that the fits, tables, figures
# and report are rebuilt with no simulation (README, "Regenerating the paper's figures").


rule publish:
    """Publish the ended runs of the preset (no output: it always runs when asked for)."""
    params:
        results=RESULTS,
        dest=PUBLISH_TO,
        run_ids=RUN_IDS,
        preset=PRESET,
        packings=[f"{RESULTS}/tables/packing_{g}.csv" for g in sorted(GEOMETRIES)],
    log:
        f"{RESULTS}/logs/publish.log",
    localrule: True
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/publish.py"


rule publish_results:
    """Copy the preset's fits, tables and figures' source data into <publish_to>/{tables,fits,
    figures}/ with RESULTS.md (commit, date, runs). Made from the published runs with
    `--config from_published=<publish_to>`, this puts the paper-scale numbers in the repository
    (the quick preset's fits.paper_scale_from reads <publish_to>/tables/paper_comparison.csv)."""
    input:
        runs=f"{RESULTS}/tables/runs.csv",
        tables=rules.tables.input,
        figures=rules.figures.input,
    params:
        # results/<preset>/, the folder of tables/runs.csv
        results=lambda wc, input: os.path.dirname(os.path.dirname(input.runs)),
        dest=PUBLISH_TO,
        preset=PRESET,
        selection=SELECTION_NOTE,
    log:
        f"{RESULTS}/logs/publish_results.log",
    localrule: True
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/publish_results.py"
