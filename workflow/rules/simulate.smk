# One simulation per run id: tilt the packing of the run's geometry and integrate.
# Resumable: an interrupted job restarts from its last checkpoint (<run.h5>.parts/).


rule simulate:
    input:
        packing=lambda wc: f"{RESULTS}/packings/{RUNS[wc.rid]['geometry']}.h5",
    output:
        f"{RESULTS}/runs/{{rid}}/run.h5",
    params:
        run=lambda wc: RUNS[wc.rid]["run"],
        geometry=lambda wc: GEOMETRIES[RUNS[wc.rid]["geometry"]],
    log:
        f"{RESULTS}/logs/simulate/{{rid}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{rid}}.tsv"
    threads: lambda wc: threads_of(wc.rid)
    resources:
        runtime=sim_runtime,  # minutes; estimate from n_steps and N, see common.smk
        mem_mb=sim_mem_mb,
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/simulate.py"
