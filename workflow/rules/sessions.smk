# Sessions family: every raw/<s>/session.yaml is checked. An invalid session.yaml fails
# `check_session` (target intermediate/<s>/session.json) alone, with the file and key named.
from sightline.adapters import sessions as sessions_adapter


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
        code=code_of("sightline.adapters.sessions:run_check_session"),
    run:
        run_stage(rule, input, output, params, wildcards, log)


# session.json of every session; validation.json of every observer of every valid session
TARGETS.append(lambda: sessions_adapter.targets(SESSIONS, INTER))
