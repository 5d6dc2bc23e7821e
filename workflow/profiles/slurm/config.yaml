# Snakemake 7.21 profile for `scripts/sweep.sh SWEEP --out DIR --slurm`: every job is an sbatch job
# through Snakemake's built-in SLURM executor (its logs: DIR/.snakemake/slurm_logs/rule_*/JOBID.log).
#
# Requests: the executor turns a rule's `threads` into --cpus-per-task, `resources: runtime`
# (minutes) into --time and `mem_mb` into --mem. Rule run_point takes all three from the sweep's
# cost model (workflow/sweep.py); the default-resources below are for the small rules (results,
# figures). A partition, QOS or account goes in as a resource, here or on the command line, e.g.
#   scripts/sweep.sh SWEEP --out DIR --slurm -- --default-resources runtime=10 mem_mb=1000 slurm_partition=NAME
# (a command-line --default-resources replaces this list, so repeat runtime and mem_mb), and
# slurm_extra="'--qos NAME'" for other sbatch options (no '=' inside: Snakemake splits the pair on
# every '='). Without slurm_partition Snakemake takes sinfo's default partition. slurm_account=NAME
# is checked with sacctmgr, so it needs SLURM's accounting daemon; without it Snakemake guesses the
# account with sacct, or submits without -A where that fails.
slurm: true
# At most this many SLURM jobs queued or running at once.
jobs: 100
# Job status checks per second. Snakemake 7.21 turns any value above 1 (its default is 10) into
# 0.03, one check every 33 s, which leaves a finished point waiting half a minute; 1 is the most
# it allows. Each check asks sacct, or scontrol where there is no accounting.
max-status-checks-per-second: 1
# Seconds to wait for a job's output to show up on a shared file system after the job ended.
latency-wait: 60
rerun-incomplete: true
keep-going: true
default-resources:
  - runtime=10
  - mem_mb=1000
