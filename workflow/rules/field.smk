# Field tests (report Chapter 6): poses -> paired epochs -> intersections -> metrics per
# session -> the Figure 6-29 summary; and the GPS-on-a-marker reports (Figures 6-2/6-3).
# Every tunable reaches a rule through params (config sections pose, pairing, intersection,
# metrics as seen by the session, and the session.yaml values the stage reads).
FIELD_SESSIONS = sessions_of_kind("field_test")
GPS_STATIC_SESSIONS = sessions_of_kind("gps_static")
FIELD_REPORTS = f"{REPORTS}/field_tests"
PAPER_VALUES = config["paths"]["paper_values"]
# (session, artifact) of the sessions that are not field tests: the summary lists any that
# failed (a failure record in place of the artifact), so that no session fails silently
OTHER_RESULTS = (
    [
        (s, f"{INTER}/{s}/main/mag_calibration.json")
        for s in sessions_of_kind("magnetometer_sweep")
    ]
    + [
        (s, f"{INTER}/{s}/main/gyro_bias.json")
        for s in sessions_of_kind("gyro_stationary")
    ]
    + [(s, f"{REPORTS}/gps_static/{s}/gps_static.csv") for s in GPS_STATIC_SESSIONS]
)


rule pose:
    input:
        orientation=f"{INTER}/{{session}}/{{observer}}/orientation.parquet",
        gps=f"{INTER}/{{session}}/{{observer}}/validated/gps.parquet",
        gps_all=lambda w: dag.observer_files(
            INTER, SESSIONS[w.session], "validated/gps.parquet"
        ),
    output:
        f"{INTER}/{{session}}/{{observer}}/pose.parquet",
    log:
        f"{INTER}/{{session}}/{{observer}}/logs/pose.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(500, 10),
        runtime=5,
    params:
        pose=lambda w: session_params(w.session, "pose"),
        code=code_of("sightline.adapters.field.pose:run_pose"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule pair:
    input:
        poses=lambda w: dag.observer_files(INTER, SESSIONS[w.session], "pose.parquet"),
        validation=lambda w: (
            dag.observer_files(INTER, SESSIONS[w.session], "validation.json")
            if dag.session_info(SESSIONS[w.session], "mode")["mode"] == "clock"
            else []
        ),
    output:
        pairs=f"{INTER}/{{session}}/pairs.parquet",
        report=f"{INTER}/{{session}}/pairing.json",
    log:
        f"{INTER}/{{session}}/logs/pair.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(500, 10),
        runtime=5,
    params:
        pairing=lambda w: session_params(w.session, "pairing"),
        session=lambda w: dag.session_info(
            SESSIONS[w.session], "mode", "tolerance_s", "window_s", "clock_offset_s"
        ),
        code=code_of("sightline.adapters.field.pair:run_pair"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule intersect:
    input:
        pairs=f"{INTER}/{{session}}/pairs.parquet",
        poses=lambda w: dag.observer_files(INTER, SESSIONS[w.session], "pose.parquet"),
    output:
        intersections=f"{INTER}/{{session}}/intersections.parquet",
        counts=f"{INTER}/{{session}}/intersection_counts.json",
    log:
        f"{INTER}/{{session}}/logs/intersect.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(500, 10),
        runtime=5,
    params:
        intersection=lambda w: session_params(w.session, "intersection"),
        session=lambda w: dag.session_info(SESSIONS[w.session], "target", "surveyed"),
        code=code_of("sightline.adapters.field.intersect:run_intersect"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule field_metrics:
    input:
        intersections=f"{INTER}/{{session}}/intersections.parquet",
        pairs=f"{INTER}/{{session}}/pairs.parquet",
        poses=lambda w: dag.observer_files(INTER, SESSIONS[w.session], "pose.parquet"),
        gps=lambda w: dag.observer_files(
            INTER, SESSIONS[w.session], "validated/gps.parquet"
        ),
        fusion=lambda w: dag.observer_files(INTER, SESSIONS[w.session], "fusion.json"),
        paper_values=PAPER_VALUES,
    output:
        **with_record(
            metrics_csv=reported(
                f"{FIELD_REPORTS}/{{session}}/metrics.csv", "field_session"
            )
        ),
        **with_record(observers_csv=f"{FIELD_REPORTS}/{{session}}/observers.csv"),
        **with_record(comparison_csv=f"{FIELD_REPORTS}/{{session}}/comparison.csv"),
        metrics_html=f"{FIELD_REPORTS}/{{session}}/metrics.html",
        figure=reported(
            f"{FIELD_REPORTS}/{{session}}/intersections.png", "field_session"
        ),
        geojson=f"{FIELD_REPORTS}/{{session}}/target.geojson",
    log:
        f"{INTER}/{{session}}/logs/field_metrics.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(700, 10),
        runtime=10,
    params:
        metrics=lambda w: session_params(w.session, "metrics"),
        intersection=lambda w: session_params(w.session, "intersection"),
        session=lambda w: dag.session_info(
            SESSIONS[w.session],
            "target",
            "surveyed",
            "window_s",
            "paper_ref",
            "description",
            "calibration",
        ),
        plan=lambda w: plan_of(w.session),
        planning=config["planning"],
        code=code_of("sightline.adapters.field.reports:run_metrics"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule field_summary:
    input:
        metrics=expand(f"{FIELD_REPORTS}/{{s}}/metrics.csv", s=FIELD_SESSIONS),
        observers=expand(f"{FIELD_REPORTS}/{{s}}/observers.csv", s=FIELD_SESSIONS),
        others=[path for _, path in OTHER_RESULTS],
        paper_values=PAPER_VALUES,
    output:
        **with_record(csv=reported(f"{FIELD_REPORTS}/summary.csv", "field_summary")),
        html=f"{FIELD_REPORTS}/summary.html",
        overview=reported(f"{FIELD_REPORTS}/overview.png", "field_summary"),
    log:
        f"{INTER}/logs/field/field_summary.log",
    threads: 1
    resources:
        mem_mb=700,
        runtime=10,
    params:
        sessions=FIELD_SESSIONS,
        observers={s: SESSIONS[s].observers() for s in FIELD_SESSIONS},
        paper_refs={s: SESSIONS[s].spec.get("paper_ref") for s in FIELD_SESSIONS},
        others=[s for s, _ in OTHER_RESULTS],
        failed=failed_sessions(),
        code=code_of("sightline.adapters.field.reports:run_summary"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule gps_static:
    input:
        gps=f"{INTER}/{{session}}/main/validated/gps.parquet",
    output:
        **with_record(
            csv=reported(
                f"{REPORTS}/gps_static/{{session}}/gps_static.csv", "gps_static"
            )
        ),
        html=f"{REPORTS}/gps_static/{{session}}/gps_static.html",
        figure=reported(
            f"{REPORTS}/gps_static/{{session}}/gps_static.png", "gps_static"
        ),
    log:
        f"{INTER}/{{session}}/logs/gps_static.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=600,
        runtime=5,
    params:
        metrics=lambda w: session_params(w.session, "metrics"),
        session=lambda w: {
            **dag.session_info(SESSIONS[w.session], "truth", "description"),
            "paper": dag.gps_static_paper(SESSIONS[w.session], PAPER_VALUES),
        },
        code=code_of("sightline.adapters.field.reports:run_gps_static"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.append(
    lambda: [
        f"{FIELD_REPORTS}/summary.csv",
        f"{FIELD_REPORTS}/summary.html",
        f"{FIELD_REPORTS}/overview.png",
    ]
    + expand(f"{FIELD_REPORTS}/{{s}}/metrics.html", s=FIELD_SESSIONS)
    + expand(f"{REPORTS}/gps_static/{{s}}/gps_static.html", s=GPS_STATIC_SESSIONS)
)
