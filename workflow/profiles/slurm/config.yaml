# The workflow on a SLURM cluster, with the official executor plugin
# (snakemake-executor-plugin-slurm, pinned in environment-lock.txt). From the repository root:
#
#   snakemake --profile workflow/profiles/slurm [--config preset=paper]
#
# Do not combine it with a workflow profile: a --workflow-profile overrides a --profile key by
# key (cores, default-resources: the partition would be lost). workflow/profiles/default/ is not
# loaded implicitly here (with the Snakefile at the repository root, Snakemake looks for
# profiles/default/), so the command above uses this file alone.
#
# Each job is one sbatch submission. Simulations and packings ask for the runtime (minutes),
# mem_mb and threads (cpus-per-task) of their rules' resources: estimates that scale with the
# preset's n_steps and number of grains, capped by the preset's `resources` in config.yaml (see
# workflow/rules/common.smk). A retried job asks for more (x attempt); a simulation that hit its
# time limit resumes from its last checkpoint.
#
# A real cluster: set slurm_partition below to one of your partitions (`sinfo -s` lists them;
# delete the line to use the cluster's default partition), add slurm_account if your site wants
# one (`sacctmgr show assoc user=$USER format=account`), and check that the preset's
# resources.runtime fits the partition's MaxTime. Or leave this file alone and give
#   --default-resources slurm_partition=<name> runtime=30 mem_mb=2000
# (a command-line value replaces this file's whole default-resources list).
# The local test cluster (workflow/cluster/local-slurm.sh) has the partition `debug`.
executor: slurm
jobs: 100                     # jobs queued or running at once
default-resources:
  slurm_partition: debug
  # slurm_account: my_project
  runtime: 30                 # minutes, for the rules that set none (analysis, fits, figures)
  mem_mb: 2000
# Safety: redo the jobs an interrupted run left incomplete; retry a failed job twice (with
# resources x attempt); on a shared file system, wait for outputs written on a compute node.
rerun-incomplete: true
retries: 2
latency-wait: 60
keep-going: true              # one failed simulation does not stop the others
printshellcmds: true
local-cores: 1                # for the aggregate rules that run on the submitting host
# The plugin's first sacct poll comes this long after a submission; every later round waits
# 10 s longer while nothing finished. 40 is the plugin's default, right for a busy cluster; the
# local test cluster uses 2 (tests/test_workflow_slurm.py).
slurm-init-seconds-before-status-checks: 40
# Status comes from sacct (the plugin's default when sacct exists), so the cluster must run
# accounting (slurmdbd). Without it sacct fails and the plugin polls forever: then add
#   slurm-status-command: squeue
# (trusted only with MinJobAge >= 3 x the init seconds above). Always run unattended snakemake
# under `timeout -s INT`: if polling breaks, SIGTERM only waits for the running jobs.
