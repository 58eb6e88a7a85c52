# The phase diagram as boundaries (Fig. 3a): theta_start(Bo_g), the lowest angle at which a pile
# at rest flows, and theta_acc(Bo_g), above which steady flow gives way to acceleration, each by
# bisection on the angle (chuteflow.boundaries) for every Bo_g and packing seed of the preset's
# phase_boundaries section (docs/phase-boundaries.md).
#
#   snakemake --cores 2 phase_boundaries                  # tables + figure (the quick preset)
#   snakemake --cores 2 phase_boundaries_check            # the bracket ends rerun 2x longer
#   snakemake --cores 2 phase_boundaries_comparison       # k from the onset beside the fits' k
#
# The DAG depends on the data: the angle of a search's next run depends on the regimes of its
# runs so far. Each run's regime is the output of a checkpoint (boundary_regime); a search's input
# function asks chuteflow.boundaries.search_state for the next angle, requests that run's regime
# and, while it does not exist, stops there (Snakemake runs it and evaluates the function again).
# So the loop is Snakemake's own, and an interrupted search resumes from the runs on disk.
#
# Layout, under results/<preset>/boundaries/:
#   packings/<geometry>_seed<s>.h5       packings of the seeds other than the geometry's own
#                                        (that one is the campaign's packings/<geometry>.h5)
#   runs/<geometry>_seed<s>/bog<b>/theta<t>/{run.h5,regime.json}     the searches' runs
#   check/<geometry>_seed<s>/bog<b>/theta<t>/{run.h5,regime.json}    the same, length_factor x
#   runs_<boundary>/..., check_<boundary>/...  the same for a boundary with its own run keys
#                                        (phase_boundaries.<boundary>.run, e.g. theta_acc's length)
#   searches/<geometry>_seed<s>/bog<b>/<theta_start|theta_acc>.json  a search's final state
#   boundaries.csv/.md, boundary_searches.csv, boundary_runs.csv, boundary_check.csv,
#   onset_comparison.csv/.md, phase_boundaries.{pdf,png,data.csv}
#
# A search's runs are the preset's run section with the phase_boundaries.run keys over it, at
# (theta, Bo_g, e), with the regime rule's early stops: a pile at rest stops once it has been at
# rest over two windows, an accelerating flow once its rise does not slow down. The campaign's
# runs are untouched: nothing here enters RUNS or their tracked parameters.


rule boundary_packing:
    """A packing of the search's geometry with another seed (same rule as the campaign's)."""
    output:
        f"{BRES}/packings/{{geometry}}_seed{{seed}}.h5",
    params:
        geometry=lambda wc: boundary_geometry(wc.seed),
    log:
        f"{BRES}/logs/packing/{{geometry}}_seed{{seed}}.log",
    benchmark:
        f"{BRES}/benchmarks/packing/{{geometry}}_seed{{seed}}.tsv"
    resources:
        runtime=lambda wc, attempt: packing_runtime(types.SimpleNamespace(geometry=wc.geometry),
                                                    attempt),
        mem_mb=packing_mem_mb,
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/packing.py"


rule boundary_simulate:
    """One run of a search (stage runs, or runs_<boundary> for a boundary with its own run keys)
    or of the check (stage check / check_<boundary>, longer), from rest, with the campaign's
    simulation script."""
    input:
        packing=lambda wc: boundary_packing(wc.seed),
        start=[],
    output:
        f"{BRES}/{{stage}}/{{geometry}}_seed{{seed}}/bog{{bog}}/theta{{theta}}/run.h5",
    params:
        run=lambda wc: boundary_physics(wc.theta, wc.bog, wc.stage),
        io=lambda wc: types.SimpleNamespace(
            checkpoint_every=int(stage_run_section(wc.stage)["checkpoint_every"])),
        geometry=lambda wc: boundary_geometry(wc.seed),
    log:
        f"{BRES}/logs/{{stage}}/{{geometry}}_seed{{seed}}_bog{{bog}}_theta{{theta}}.log",
    benchmark:
        f"{BRES}/benchmarks/{{stage}}/{{geometry}}_seed{{seed}}_bog{{bog}}_theta{{theta}}.tsv"
    threads: lambda wc: int(stage_run_section(wc.stage)["solver"].get("threads", 1))
    resources:
        runtime=_boundary_sim_runtime,
        mem_mb=lambda wc, attempt: _capped(2000, P["resources"]["mem_mb"], attempt),
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/simulate.py"


checkpoint boundary_regime:
    """A run's regime (the regime rule's, as the run file records it) and its numbers, as JSON:
    what the searches' input functions read."""
    input:
        f"{BRES}/{{stage}}/{{geometry}}_seed{{seed}}/bog{{bog}}/theta{{theta}}/run.h5",
    output:
        f"{BRES}/{{stage}}/{{geometry}}_seed{{seed}}/bog{{bog}}/theta{{theta}}/regime.json",
    log:
        f"{BRES}/logs/regime/{{stage}}_{{geometry}}_seed{{seed}}_bog{{bog}}_theta{{theta}}.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/boundary_regime.py"


checkpoint boundary_search:
    """The final state of one search (chuteflow.boundaries.search_state over its runs)."""
    input:
        search_inputs,
    output:
        f"{BRES}/searches/{{geometry}}_seed{{seed}}/bog{{bog}}/{{boundary}}.json",
    params:
        theta_range=lambda wc: _need_pb()["by"][wc.boundary]["theta_range"],
        tolerance=lambda wc: _need_pb()["by"][wc.boundary]["tolerance"],
    log:
        f"{BRES}/logs/search/{{geometry}}_seed{{seed}}_bog{{bog}}_{{boundary}}.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/boundary_search.py"


rule phase_boundaries_table:
    """theta_start and theta_acc per Bo_g with their spread over realisations, the searches and
    the runs behind them, the model's onset with the paper's k of each route, and the k read
    backwards from the measured onset."""
    input:
        searches=lambda wc: search_files(),
        code=src_file("src/chuteflow/boundaries.py"),
    output:
        table=f"{BRES}/boundaries.csv",
        md=f"{BRES}/boundaries.md",
        searches=f"{BRES}/boundary_searches.csv",
        runs=f"{BRES}/boundary_runs.csv",
    params:
        pb=lambda wc: {k: v for k, v in _need_pb().items() if k != "run"},
        paper_k=_paper_k(),
        preset=PRESET,
    log:
        f"{BRES}/logs/table.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/phase_boundaries.py"


rule phase_boundaries_figure:
    """The boundaries with their spread over realisations, every run behind them by regime, the
    model's onset, and the paper's steady points as a labelled reference."""
    input:
        table=f"{BRES}/boundaries.csv",
        runs=f"{BRES}/boundary_runs.csv",
        code=[src_file("src/chuteflow/figures/phase_boundaries.py")] + FIGURE_CODE,
        style_file=FIGURE_STYLE_FILES,
    output:
        **{fmt: f"{BRES}/phase_boundaries.{fmt}" for fmt in FIGURE_STYLE["formats"]},
        data=f"{BRES}/phase_boundaries.data.csv",
    params:
        style=FIGURE_STYLE,
        preset=PRESET,
        paper_k=_paper_k(),
    log:
        f"{BRES}/logs/figure.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/phase_boundaries_figure.py"


rule phase_boundaries:
    """The boundaries: table and figure (docs/phase-boundaries.md)."""
    input:
        rules.phase_boundaries_table.output,
        rules.phase_boundaries_figure.output,


rule phase_boundaries_check_table:
    """Does a bracket end keep its class when its run is made length_factor x longer?"""
    input:
        unpack(check_inputs),
        code=src_file("src/chuteflow/boundaries.py"),
    output:
        f"{BRES}/boundary_check.csv",
    params:
        pb=lambda wc: {k: v for k, v in _need_pb().items() if k != "run"},
    log:
        f"{BRES}/logs/check.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/boundary_check.py"


rule phase_boundaries_check:
    input:
        rules.phase_boundaries_check_table.output,


rule phase_boundaries_comparison_table:
    """The k read backwards from the measured onset beside the k of the fitted routes (the
    preset's campaign fits and the paper's values), and the onset each route predicts."""
    input:
        table=f"{BRES}/boundaries.csv",
        searches=f"{BRES}/boundary_searches.csv",
        fits=f"{RESULTS}/fits/global_fits.csv",
        code=src_file("src/chuteflow/boundaries.py"),
    output:
        csv=f"{BRES}/onset_comparison.csv",
        md=f"{BRES}/onset_comparison.md",
    params:
        preset=PRESET,
        selection=SELECTION_NOTE,
    log:
        f"{BRES}/logs/comparison.log",
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/phase_boundaries_comparison.py"


rule phase_boundaries_comparison:
    input:
        rules.phase_boundaries_comparison_table.output,


wildcard_constraints:
    stage="|".join(STAGES),
    seed="[0-9]+",
    bog="[0-9]+(\.[0-9]+)?",
    theta="[0-9]+\.[0-9]{3}",
    boundary="theta_start|theta_acc",
