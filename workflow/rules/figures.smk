# Figures: one rule per paper figure, results/<preset>/figures/figNN_<name>.{pdf,png}.
#
# Each rule lists its figure module and the shared style/data modules of src/chuteflow/figures/ as
# inputs, so editing (or touching) one figure's module reruns that figure only; editing the style
# reruns the figures only. Targets: `figNN`, `figures`, `tables`. A figure takes seconds: on a
# cluster it runs on the submitting host (localrule).
#
# FIGURES below is the one registry of the figures: number -> (module, inputs, options). A figure
# whose tables lack the runs it needs draws a NO DATA box naming what is missing.

T = f"{RESULTS}/tables"
F = f"{RESULTS}/fits"
PROFILES = expand(f"{RESULTS}/runs/{{rid}}/run_profiles.csv", rid=CAMPAIGN_IDS)
RUN = P["run"]

_RT = {name: expand(f"{RESULTS}/runs/{{rid}}/run_{name}.csv", rid=CAMPAIGN_IDS)
       for name in ("snapshot", "eta_pdf", "correlation")}


_RUNS_CSV = f"{T}/runs.csv"
_FITS_CSV = f"{F}/global_fits.csv"
# number -> (module, {input name: path(s)}, {plot options})
FIGURES = {
    "01": ("fig01_contact_laws", {},
           dict(mu=RUN["contact"].get("mu", 0.2), k_r=RUN["contact"].get("k_r", 5e-4))),
    "02": ("fig02_packing", {"packing": f"{T}/packing_main.csv"}, {}),
    "03": ("fig03_phase_diagram",
           {"phase": f"{T}/phase_diagram.csv", "runs": _RUNS_CSV, "profiles": PROFILES}, {}),
    "04": ("fig04_plug", {"runs": _RUNS_CSV, "profiles": PROFILES},
           dict(cutoff=CUTOFFS[0])),
    "05": ("fig05_surface_snapshots", {"runs": _RUNS_CSV, "snapshots": _RT["snapshot"]}, {}),
    "06": ("fig06_surface_pdf", {"runs": _RUNS_CSV, "eta_pdf": _RT["eta_pdf"]}, {}),
    "07": ("fig07_correlation_bog0", {"runs": _RUNS_CSV, "correlation": _RT["correlation"]},
           {}),
    "08": ("fig08_correlation_cohesive",
           {"runs": _RUNS_CSV, "correlation": _RT["correlation"]}, {}),
    "09": ("fig09_mu_of_I",
           {"runs": _RUNS_CSV, "profiles": PROFILES, "fits": _FITS_CSV}, {}),
    "10": ("fig10_bog0_profiles",
           {"runs": _RUNS_CSV, "profiles": PROFILES, "fits": _FITS_CSV}, {}),
    "11": ("fig11_cohesive_profiles",
           {"runs": _RUNS_CSV, "profiles": PROFILES, "fits": _FITS_CSV,
            "tau_c": f"{F}/tau_c_per_run.csv"},
           dict(phi=FITS.get("phi"))),
    "12": ("fig12_tau_c",
           {"tau_c": f"{F}/tau_c_per_run.csv", "local": f"{F}/local_coulomb.csv", "fits": _FITS_CSV},
           dict(cutoffs=CUTOFFS)),
    "13": ("fig13_plug_prediction", {"runs": _RUNS_CSV, "fits": _FITS_CSV},
           dict(cutoff=CUTOFFS[0], phi=FITS.get("phi"))),
    "14": ("fig14_coordination", {"runs": _RUNS_CSV}, {}),
    "15": ("fig15_slip", {"runs": _RUNS_CSV}, {}),
    "16": ("fig16_slip_length", {"runs": _RUNS_CSV, "fits": _FITS_CSV},
           dict(gdot_max=FITS.get("gdot_max", 1.6))),
    "17": ("fig17_local_coulomb",
           {"runs": _RUNS_CSV, "profiles": PROFILES, "local": f"{F}/local_coulomb.csv",
            "local_points": f"{F}/local_coulomb_points.csv"},
           dict(bog=25.0, I_targets=[float(t) for t in FITS.get("I_targets", [0.05, 0.1, 0.15])])),
    "18": ("fig18_local_rheology", {"local": f"{F}/local_coulomb.csv", "fits": _FITS_CSV}, {}),
    "19": ("fig19_restitution",
           {"runs": _RUNS_CSV,
            "timeseries": expand(f"{RESULTS}/runs/{{rid}}/run_timeseries.csv", rid=RESTITUTION_IDS),
            "profiles": expand(f"{RESULTS}/runs/{{rid}}/run_profiles.csv", rid=RESTITUTION_IDS),
            "fits": _FITS_CSV},
           dict(cutoff=CUTOFFS[0])),
}
FIGURE_CODE = [src_file(f"src/chuteflow/figures/{m}.py") for m in ("style", "data", "source_data")]
FIGURE_NUMBERS = sorted(FIGURES)
# The Bo_g colour scale of every figure spans the preset's campaign (quick: 0-7.5, paper: 0-50).
BOG_COLOUR_MAX = max([float(RUNS[r]["bog"]) for r in CAMPAIGN_IDS] + [0.0])
BOG_COLOUR_MAX = BOG_COLOUR_MAX if BOG_COLOUR_MAX > 0 else 50.0

# The report (`snakemake --report results/<preset>/report.html`): every figure's PNG with its
# caption (workflow/report/figNN.rst) and the comparison table with the paper.
report: "../report/workflow.rst"


for _num in FIGURE_NUMBERS:
    _module, _inputs, _options = FIGURES[_num]

    rule:
        name:
            f"figure_{_num}"
        input:
            **_inputs,
            code=[src_file(f"src/chuteflow/figures/{_module}.py")] + FIGURE_CODE,
            style_file=FIGURE_STYLE_FILES,
        output:
            **{
                fmt: (report(figure_output(_num, fmt), caption=f"../report/fig{_num}.rst",
                             category="Figures",
                             labels={"figure": f"Fig. {int(_num)}",
                                     "file": Path(figure_output(_num, fmt)).name})
                      if fmt == "png" else figure_output(_num, fmt))
                for fmt in FIGURE_STYLE["formats"]
            },
            data=figure_output(_num, "data.csv"),
        params:
            module=_module,
            options=_options,
            bog_max=BOG_COLOUR_MAX,
            style=FIGURE_STYLE,
            number=_num,
            caption=src_file(f"workflow/report/fig{_num}.rst"),
        log:
            f"{RESULTS}/logs/figures/fig{_num}.log",
        benchmark:
            f"{RESULTS}/benchmarks/figures/fig{_num}.tsv"
        localrule: True
        conda:
            "../envs/chuteflow.yaml"
        script:
            "../scripts/figure.py"

    rule:
        name:
            f"fig{_num}"
        input:
            figure_outputs(_num),


rule figures:
    input:
        [f for num in FIGURE_NUMBERS for f in figure_outputs(num)],
        f"{RESULTS}/figures/README.md",


rule figure_index:
    """results/<preset>/figures/README.md: for each figure, the paper's figure number, its
    caption, its inputs, its files and its source data."""
    input:
        captions=[src_file(f"workflow/report/fig{num}.rst") for num in FIGURE_NUMBERS],
        code=src_file("workflow/scripts/figure_index.py"),
    output:
        f"{RESULTS}/figures/README.md",
    params:
        figures={num: dict(module=FIGURES[num][0],
                           inputs=sorted({str(p) for v in FIGURES[num][1].values()
                                          for p in ([v] if isinstance(v, str) else v)}),
                           files=[Path(f).name for f in figure_outputs(num)])
                 for num in FIGURE_NUMBERS},
        preset=PRESET,
    log:
        f"{RESULTS}/logs/figures/figure_index.log",
    localrule: True
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/figure_index.py"


rule report_comparison:
    """The comparison table with the paper and the trends table as one HTML page, for the report."""
    input:
        csv=f"{T}/paper_comparison.csv",
        trends=f"{T}/trends.csv",
        code=src_file("workflow/scripts/figure_comparison_html.py"),
    output:
        report(
            f"{T}/paper_comparison.html",
            caption="../report/paper_comparison.rst",
            category="Comparison with the paper",
            labels={"table": "paper comparison"},
        ),
    params:
        preset=PRESET,
    log:
        f"{RESULTS}/logs/figures/paper_comparison_html.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/paper_comparison_html.tsv"
    localrule: True
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/figure_comparison_html.py"


rule tables:
    input:
        f"{T}/runs.csv",
        f"{T}/phase_diagram.csv",
        f"{T}/paper_comparison.csv",
        f"{T}/paper_comparison.md",
        f"{T}/paper_comparison.html",
        f"{T}/trends.csv",
        f"{T}/trends.md",
        expand(f"{T}/packing_{{geometry}}.csv", geometry=sorted(GEOMETRIES)),
        expand(f"{RESULTS}/runs/{{rid}}/run_{{name}}.csv", rid=RUN_IDS, name=RUN_TABLES),
        rules.fits.output,
