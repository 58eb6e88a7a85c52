# Global fits across runs (chuteflow.fits) and the comparison with the paper's reported values.


rule fits:
    input:
        runs=f"{RESULTS}/tables/runs.csv",
        profiles=expand(f"{RESULTS}/runs/{{rid}}/run_profiles.csv", rid=CAMPAIGN_IDS),
        code=FITS_CODE,
    output:
        fits=f"{RESULTS}/fits/global_fits.csv",
        tau_c=f"{RESULTS}/fits/tau_c_per_run.csv",
        local=f"{RESULTS}/fits/local_coulomb.csv",
        local_points=f"{RESULTS}/fits/local_coulomb_points.csv",
        comparison_csv=f"{RESULTS}/tables/paper_comparison.csv",
        comparison_md=f"{RESULTS}/tables/paper_comparison.md",
        trends_csv=f"{RESULTS}/tables/trends.csv",
        trends_md=f"{RESULTS}/tables/trends.md",
    params:
        fits=FITS,
        cutoffs=CUTOFFS,
        campaign_ids=CAMPAIGN_IDS,
        preset=PRESET,
        selection=SELECTION_NOTE,
    log:
        f"{RESULTS}/logs/fits.log",
    benchmark:
        f"{RESULTS}/benchmarks/fits.tsv"
    conda:
        "../envs/chuteflow.yaml"
    script:
        "../scripts/fits.py"
