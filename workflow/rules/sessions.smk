# Sessions family: every raw/<s>/session.yaml is checked. An invalid session.yaml fails
# `check_session` (target intermediate/<s>/session.json) alone, with the file and key named.
# It only writes what planning found (or its failure): on a cluster it runs on the submitting
# host (localrules in report.smk), outside the session's group job.


rule check_session:
    input:
        f"{RAW}/{{session}}/session.yaml",
    output:
        f"{INTER}/{{session}}/session.json",
    log:
        f"{INTER}/{{session}}/logs/check_session.log",
    threads: 1
    resources:
        mem_mb=300,
        runtime=2,
    params:
        error=lambda w: SESSIONS[w.session].error,
        spec=lambda w: SESSIONS[w.session].spec,
        code=code_of("sightline.adapters.sessions:run_check_session"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


# session.json of every session; validation.json of every observer of every valid session
# (not of a session left out of this pass to be retried: common.smk, RETRIED)
TARGETS.append(
    lambda: dag.session_targets(
        {s: v for s, v in SESSIONS.items() if s not in RETRIED}, INTER, SESSION_ID
    )
)
