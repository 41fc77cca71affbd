# Snakemake's default workflow profile for Sightline (read automatically by `snakemake`).
# cores: use every core unless --cores says otherwise.
cores: all
# keep-going: one session's failure never stops the other sessions' jobs.
keep-going: true
# force-use-threads: run the thin `run:` jobs in threads of one process instead of starting a
# new interpreter (and re-parsing the workflow) per job; ~10x faster for this workflow.
force-use-threads: true
# rerun-incomplete: a run that was killed left half-written outputs; re-make them.
rerun-incomplete: true
