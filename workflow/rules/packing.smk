# One packing per geometry: free grains deposited under reduced gravity on a glued rough bottom.

rule packing:
    output:
        f"{RESULTS}/packings/{{geometry}}.h5",
    params:
        geometry=lambda wc: GEOMETRIES[wc.geometry],
    log:
        f"{RESULTS}/logs/packing/{{geometry}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/packing/{{geometry}}.tsv"
    resources:
        runtime=packing_runtime,  # minutes; estimate from deposit_max_steps and N, see common.smk
        mem_mb=packing_mem_mb,
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/packing.py"


if not PUBLISHED:

    rule packing_table:
        """Grain positions of a packing as a CSV (the input of Fig. 2)."""
        input:
            f"{RESULTS}/packings/{{geometry}}.h5",
        output:
            f"{RESULTS}/tables/packing_{{geometry}}.csv",
        log:
            f"{RESULTS}/logs/packing_table/{{geometry}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/packing_table/{{geometry}}.tsv"
        # a CSV of a packing takes a second: on a cluster it runs on the submitting host
        localrule: True
        conda:
            "../envs/chuteflow.yaml"
        script:
            "../scripts/packing_table.py"

else:

    rule published_packing_table:
        """A packing's table from a published campaign (from_published)."""
        input:
            f"{PUBLISHED}/packings/packing_{{geometry}}.csv.gz",
        output:
            f"{RESULTS}/tables/packing_{{geometry}}.csv",
        log:
            f"{RESULTS}/logs/published_packing_table/{{geometry}}.log",
        localrule: True
        conda:
            "../envs/chuteflow.yaml"
        script:
            "../scripts/published_tables.py"
