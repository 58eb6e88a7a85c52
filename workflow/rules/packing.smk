# One packing per geometry: free grains deposited under reduced gravity on a glued rough bottom.

# A CSV of a packing takes a second: on a cluster it runs on the submitting host, not as a job.
localrules:
    packing_table,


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
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/packing_table.py"
