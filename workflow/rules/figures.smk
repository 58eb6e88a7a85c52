# Figures: one rule per paper figure, results/<preset>/figures/figNN_<name>.{pdf,png}.
#
# Each rule lists its figure module and the shared style/data modules of src/chuteflow/figures/ as
# inputs, so editing (or touching) one figure's module reruns that figure only; editing the style
# reruns the figures only. Targets: `figNN`, `figures`, `tables`.

for _num, (_module, _inputs, _options) in FIGURES.items():

    rule:
        name:
            f"figure_{_num}"
        input:
            **_inputs,
            code=[src_file(f"src/chuteflow/figures/{_module}.py")] + FIGURE_CODE,
        output:
            pdf=figure_outputs(_num)[0],
            png=figure_outputs(_num)[1],
        params:
            module=_module,
            options=_options,
        log:
            f"{RESULTS}/logs/figures/fig{_num}.log",
        benchmark:
            f"{RESULTS}/benchmarks/figures/fig{_num}.tsv"
        script:
            "../scripts/figure.py"

    rule:
        name:
            f"fig{_num}"
        input:
            figure_outputs(_num),


rule figures:
    input:
        [f for num in FIGURES for f in figure_outputs(num)],


rule tables:
    input:
        f"{T}/runs.csv",
        f"{T}/phase_diagram.csv",
        f"{T}/paper_comparison.csv",
        f"{T}/paper_comparison.md",
        expand(f"{T}/packing_{{geometry}}.csv", geometry=sorted(GEOMETRIES)),
        expand(f"{RESULTS}/runs/{{rid}}/run_{{name}}.csv", rid=RUN_IDS, name=RUN_TABLES),
        rules.fits.output,
