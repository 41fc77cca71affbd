# Validation family: canonical streams -> validated streams, rejected rows (each with its
# reason) and the validation report. A log that cannot serve fails its own job.
SESSION_REPORTS = f"{REPORTS}/sessions"
VALID_OUT = {f"v_{s}": f"{OBS}/validated/{s}.parquet" for s in STREAMS_ALL}


rule validate:
    input:
        **STREAM_OUT,
        unread=f"{OBS}/streams/unread.parquet",
        info=f"{OBS}/streams/ingest.json",
        log=lambda w: str(SESSIONS[w.session].log_path(w.observer)),
    output:
        **VALID_OUT,
        **with_record(csv=f"{SESSION_REPORTS}/{{session}}/validation_{{observer}}.csv"),
        rejected=f"{OBS}/rejected.parquet",
        report=f"{OBS}/validation.json",
        html=f"{SESSION_REPORTS}/{{session}}/validation_{{observer}}.html",
    log:
        f"{OBS}/logs/validate.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(600, 20),
        runtime=dag.runtime_min(5, 0.5),
    params:
        validation=lambda w: session_params(w.session, "validation"),
        limits=config["limits"],
        # run in a child process with this time limit (sightline.adapters.contained)
        timeout_min=config["limits"]["stage_timeout_min"],
        memory_max_mb=config["limits"]["stage_memory_max_mb"],
        session=lambda w: dag.validation_info(SESSIONS[w.session]),
        code=code_of("sightline.adapters.validation:run_validate"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)
