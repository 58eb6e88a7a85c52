# Run time against error: `snakemake --cores 2 bench`.
# Not part of `all` and not a test: it measures the solver settings on the quick layer (330
# grains, 3 packings x 2 scenes, benchmarks/runtime_vs_error.py, whose docstring gives the
# design): ~25 min of one core per scene on the AMD EPYC of 2026-12-17 (the whole target 14.5 min
# on 2 cores with part of the cohesive runs cached). The runs are cached under
# results/bench/runs/ (one file per scene, seed and setting), so a killed target resumes with
# the runs it has. Independent of the preset; results/bench/ is shared by all presets.
BENCH = "results/bench"
BENCH_SCENES = ["noncohesive", "cohesive"]
BENCH_SEEDS = [1, 2, 3]


rule bench_packings:
    output:
        expand(f"{BENCH}/runs/packing_seed{{seed}}.h5", seed=BENCH_SEEDS),
    log:
        f"{BENCH}/logs/packings.log",
    params:
        seeds=" ".join(str(s) for s in BENCH_SEEDS),
        runs_dir=lambda wc, output: os.path.dirname(output[0]),
    conda:
        "../envs/chuteflow.yaml"
    shell:
        "python -m benchmarks.runtime_vs_error --packings-only --seeds {params.seeds} "
        "--runs-dir {params.runs_dir} --out {params.runs_dir} > {log} 2>&1"


rule bench_scene:
    input:
        rules.bench_packings.output,
    output:
        f"{BENCH}/{{scene}}/runtime_vs_error_runs.csv",
    log:
        f"{BENCH}/logs/{{scene}}.log",
    wildcard_constraints:
        scene="|".join(BENCH_SCENES),
    params:
        seeds=" ".join(str(s) for s in BENCH_SEEDS),
        runs_dir=lambda wc, input: os.path.dirname(input[0]),
        out=lambda wc, output: os.path.dirname(output[0]),
    threads: 1
    conda:
        "../envs/chuteflow.yaml"
    shell:
        "python -m benchmarks.runtime_vs_error --scenes {wildcards.scene} --seeds {params.seeds} "
        "--runs-dir {params.runs_dir} --out {params.out} > {log} 2>&1"


rule bench:
    input:
        expand(f"{BENCH}/{{scene}}/runtime_vs_error_runs.csv", scene=BENCH_SCENES),
    output:
        runs=f"{BENCH}/runtime_vs_error_runs.csv",
        errors=f"{BENCH}/runtime_vs_error.csv",
        summary=f"{BENCH}/runtime_vs_error_summary.csv",
        figure=f"{BENCH}/runtime_vs_error.png",
    log:
        f"{BENCH}/logs/bench.log",
    params:
        out=lambda wc, output: os.path.dirname(output.runs),
    conda:
        "../envs/chuteflow.yaml"
    shell:
        "python -m benchmarks.runtime_vs_error --combine {input} --out {params.out} > {log} 2>&1"
