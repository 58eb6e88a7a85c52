# Local runs on this machine: `snakemake` picks this profile up via --workflow-profile
# (snakemake uses workflow/profiles/default automatically).
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
default-resources:
  mem_mb: 2000
  runtime: 60
