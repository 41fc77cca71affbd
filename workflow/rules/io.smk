# Io family: raw log -> canonical streams (unvalidated). Sessions of every kind are ingested:
# field tests per observer, calibration sessions with the single observer `main`
# (Session.observers()). A log that cannot be read fails its own job.
from sightline.layout import STREAMS as STREAMS_ALL

OBS = f"{INTER}/{{session}}/{{observer}}"
STREAM_OUT = {s: f"{OBS}/streams/{s}.parquet" for s in STREAMS_ALL}


rule ingest:
    input:
        log=lambda w: str(SESSIONS[w.session].log_path(w.observer)),
        # the files of a per-stream CSV folder, so that editing one re-runs ingest
        files=lambda w: dag.log_inputs(SESSIONS[w.session].log_path(w.observer)),
    output:
        **STREAM_OUT,
        unread=f"{OBS}/streams/unread.parquet",
        info=f"{OBS}/streams/ingest.json",
    log:
        f"{OBS}/logs/ingest.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(600, 30),
        runtime=dag.runtime_min(5, 0.5),
    params:
        format=lambda w: SESSIONS[w.session].observer_spec(w.observer).get("format"),
        # bounds on reading (config.yaml, not the session's params:), and the session folder
        # that no log may leave through a symbolic link
        limits=config["limits"],
        # run in a child process with this time limit (sightline.adapters.contained)
        timeout_min=config["limits"]["stage_timeout_min"],
        memory_max_mb=config["limits"]["stage_memory_max_mb"],
        root=lambda w: str(SESSIONS[w.session].folder),
        code=code_of("sightline.adapters.io:run_ingest"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)
