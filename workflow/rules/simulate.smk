# One simulation per run id: tilt the packing of the run's geometry and integrate (or, for a
# block with start_from, continue from the last frame of its source run at the new θ and Bo_g).
# Resumable: an interrupted job restarts from its last checkpoint (<run.h5>.parts/).
# The script (workflow/scripts/simulate.py) is kept as it is: Snakemake reruns every simulation
# whose run.h5 is older than its script, so a change there would rerun whole campaigns. What a
# run does lives in chuteflow.engine.run (tests/test_workflow.py holds the script's checksum).


# The packing is an ancient() input: its modification time never reruns a finished simulation.
# A packing rebuilt, touched, copied or damaged after its runs were made would otherwise make
# Snakemake delete each of their run.h5 files (hours to days of work) before rerunning them;
# what a run depends on is the packing's geometry, a tracked parameter (params.geometry), whose
# change still reruns them, and the run checks the packing it reads (its geometry hash and its
# grains' checksum) before writing anything.


rule simulate:
    input:
        packing=lambda wc: ancient(f"{RESULTS}/packings/{RUNS[wc.rid]['geometry']}.h5"),
        # the source run of a block with start_from (its last frame is the initial state)
        start=lambda wc: ([f"{RESULTS}/runs/{RUNS[wc.rid]['start_from']}/run.h5"]
                          if RUNS[wc.rid]["start_from"] else []),
    output:
        f"{RESULTS}/runs/{{rid}}/run.h5",
    params:
        # the physics only: a changed checkpoint interval or thread count reruns nothing
        run=lambda wc: physics_params(wc.rid),
        io=lambda wc: io_params(wc.rid),
        geometry=lambda wc: GEOMETRIES[RUNS[wc.rid]["geometry"]],
    log:
        f"{RESULTS}/logs/simulate/{{rid}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{rid}}.tsv"
    threads: lambda wc: threads_of(wc.rid)
    priority: sim_priority
    resources:
        runtime=sim_runtime,  # minutes; estimate from n_steps and N, see common.smk
        mem_mb=sim_mem_mb,
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/simulate.py"
