# Fuse stage: calibrated streams -> orientation per sample (quaternion device->ENU, true
# north), yaw/pitch/roll and the pointing azimuth/elevation of the observer's pointing_axis
# with their standard deviations. Method and noise from the `fusion` config section
# (overridable per session under params:).


rule fuse:
    input:
        calibrated=f"{INTER}/{{session}}/{{observer}}/calibrated.parquet",
        applied=f"{INTER}/{{session}}/{{observer}}/calibration_applied.json",
        gps=f"{INTER}/{{session}}/{{observer}}/validated/gps.parquet",
    output:
        orientation=f"{INTER}/{{session}}/{{observer}}/orientation.parquet",
        info=f"{INTER}/{{session}}/{{observer}}/fusion.json",
    log:
        f"{INTER}/{{session}}/{{observer}}/logs/fuse.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(700, 20),
        runtime=dag.runtime_min(10, 1),
    params:
        fusion=lambda w: session_params(w.session, "fusion"),
        pointing_axis=lambda w: SESSIONS[w.session]
        .observer_spec(w.observer)
        .get("pointing_axis"),
        declination_deg=lambda w: SESSIONS[w.session].spec.get("declination_deg"),
        date=lambda w: SESSIONS[w.session].spec.get("date"),
        session_file=lambda w: f"{RAW}/{w.session}/session.yaml",
        code=code_of("sightline.adapters.fusion:run"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.append(
    lambda: [
        f"{INTER}/{s}/{o}/orientation.parquet"
        for s in sessions_of_kind("field_test")
        for o in SESSIONS[s].observers()
    ]
)
