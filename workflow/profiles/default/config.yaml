# Local runs on a workstation: `snakemake --workflow-profile workflow/profiles/default`.
# (Snakemake loads a workflow profile automatically only from profiles/default next to the
# Snakefile; this one is opt-in so that it never overrides --profile workflow/profiles/slurm.)
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
default-resources:
  mem_mb: 2000
  runtime: 60
