# Snakemake profile for a SLURM cluster (docs/cluster.md): `snakemake --profile profiles/slurm`
# or `make run-slurm`. The workflow profile profiles/default is read as well (keep-going,
# rerun-incomplete, and force-use-threads, which makes the jobs of one group job run in threads of
# the job's own Snakemake process instead of one new interpreter each).
executor: slurm
# jobs: most jobs submitted or running at once (one job per session, chunk or report)
jobs: 50
# latency-wait: seconds to wait for output files on a shared file system after a job ends
latency-wait: 60
# what a rule that declares nothing gets (every rule declares threads, mem_mb and runtime)
default-resources:
  mem_mb: 1000
  runtime: 30
  # slurm_partition: main        # your site's partition (or set it per rule)
  # slurm_account: my_project    # your site's account (then drop slurm-no-account below)
# status of jobs from squeue (works without SLURM accounting; use sacct where it is on)
slurm-status-command: squeue
# submit without --account (a site with accounting sets slurm_account instead)
slurm-no-account: true
# SLURM's own logs of each job: .snakemake/slurm_logs/
slurm-keep-successful-logs: true
