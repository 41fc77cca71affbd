# Ingest family: session.yaml check -> raw log -> canonical streams -> validated streams.
# Sessions of every kind are ingested: field tests per observer, calibration sessions with the
# single observer `main` (Session.observers()). An invalid session.yaml fails `check_session`
# (target intermediate/<s>/session.json) alone; a log that cannot serve fails its own job.
from sightline.adapters import ingest as ingest_adapter
from sightline.io.canonical import STREAMS as STREAMS_ALL

SESSION_REPORTS = f"{REPORTS}/sessions"
OBS = f"{INTER}/{{session}}/{{observer}}"
STREAM_OUT = {s: f"{OBS}/streams/{s}.parquet" for s in STREAMS_ALL}
VALID_OUT = {f"v_{s}": f"{OBS}/validated/{s}.parquet" for s in STREAMS_ALL}


rule check_session:
    input:
        f"{RAW}/{{session}}/session.yaml",
    output:
        f"{INTER}/{{session}}/session.json",
    log:
        f"{INTER}/{{session}}/logs/check_session.log",
    params:
        error=lambda w: SESSIONS[w.session].error,
        spec=lambda w: SESSIONS[w.session].spec,
    run:
        ingest_adapter.run_check_session(input, output, params, wildcards, log)


rule ingest:
    input:
        log=lambda w: str(SESSIONS[w.session].log_path(w.observer)),
        # the files of a per-stream CSV folder, so that editing one re-runs ingest
        files=lambda w: ingest_adapter.log_inputs(
            SESSIONS[w.session].log_path(w.observer)
        ),
    output:
        **STREAM_OUT,
        unread=f"{OBS}/streams/unread.parquet",
        info=f"{OBS}/streams/ingest.json",
    log:
        f"{OBS}/logs/ingest.log",
    params:
        format=lambda w: SESSIONS[w.session].observer_spec(w.observer).get("format"),
    run:
        ingest_adapter.run_ingest(input, output, params, wildcards, log)


rule validate:
    input:
        **STREAM_OUT,
        unread=f"{OBS}/streams/unread.parquet",
        info=f"{OBS}/streams/ingest.json",
        log=lambda w: str(SESSIONS[w.session].log_path(w.observer)),
    output:
        **VALID_OUT,
        rejected=f"{OBS}/rejected.parquet",
        report=f"{OBS}/validation.json",
        html=f"{SESSION_REPORTS}/{{session}}/validation_{{observer}}.html",
        csv=f"{SESSION_REPORTS}/{{session}}/validation_{{observer}}.csv",
    log:
        f"{OBS}/logs/validate.log",
    params:
        validation=lambda w: session_params(w.session, "validation"),
        session=lambda w: ingest_adapter.session_info(SESSIONS[w.session]),
    run:
        ingest_adapter.run_validate(input, output, params, wildcards, log)


# validation.json of every observer of every valid session; session.json of every session
TARGETS.append(lambda: ingest_adapter.targets(SESSIONS, INTER))
