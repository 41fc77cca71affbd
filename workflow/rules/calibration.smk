# Calibrate family (report Section 4.1): magnetometer sweeps -> hard/soft-iron calibration,
# stationary gyroscope logs -> bias, and per observer of every field test the pre-filtered,
# calibrated streams on one time grid. A field test names its calibration sessions in
# session.yaml `calibration:`; without them it is calibrated without (and says so). A bad
# name fails that session's calibrate job alone (params `named` carries the problem).
CAL_REPORTS = f"{REPORTS}/calibration"
MAG_SWEEPS = sessions_of_kind("magnetometer_sweep")
GYRO_STILLS = sessions_of_kind("gyro_stationary")
NEVER = "(?!x)x"  # a wildcard pattern matching nothing (no session of that kind)


rule calibrate_magnetometer:
    input:
        mag=f"{INTER}/{{session}}/main/validated/mag.parquet",
        validation=f"{INTER}/{{session}}/main/validation.json",
    output:
        **with_record(
            csv=reported(
                f"{CAL_REPORTS}/{{session}}/magnetometer.csv",
                "calibration_magnetometer",
            )
        ),
        json=f"{INTER}/{{session}}/main/mag_calibration.json",
        html=f"{CAL_REPORTS}/{{session}}/magnetometer.html",
        png=reported(
            f"{CAL_REPORTS}/{{session}}/magnetometer_points.png",
            "calibration_magnetometer",
        ),
    log:
        f"{INTER}/{{session}}/main/logs/calibrate_magnetometer.log",
    wildcard_constraints:
        session="|".join(MAG_SWEEPS) or NEVER,
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=600,
        runtime=5,
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
        code=code_of("sightline.adapters.calibration:run_magnetometer"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule calibrate_gyroscope:
    input:
        gyr=f"{INTER}/{{session}}/main/validated/gyr.parquet",
        acc=f"{INTER}/{{session}}/main/validated/acc.parquet",
        validation=f"{INTER}/{{session}}/main/validation.json",
    output:
        **with_record(
            csv=reported(
                f"{CAL_REPORTS}/{{session}}/gyroscope.csv", "calibration_gyroscope"
            )
        ),
        json=f"{INTER}/{{session}}/main/gyro_bias.json",
        html=f"{CAL_REPORTS}/{{session}}/gyroscope.html",
        png=reported(
            f"{CAL_REPORTS}/{{session}}/gyroscope_drift.png", "calibration_gyroscope"
        ),
    log:
        f"{INTER}/{{session}}/main/logs/calibrate_gyroscope.log",
    wildcard_constraints:
        session="|".join(GYRO_STILLS) or NEVER,
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=600,
        runtime=5,
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
        code=code_of("sightline.adapters.calibration:run_gyroscope"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule calibrate:
    input:
        acc=f"{INTER}/{{session}}/{{observer}}/validated/acc.parquet",
        gyr=f"{INTER}/{{session}}/{{observer}}/validated/gyr.parquet",
        mag=f"{INTER}/{{session}}/{{observer}}/validated/mag.parquet",
        validation=f"{INTER}/{{session}}/{{observer}}/validation.json",
        mag_cal=lambda w: dag.calibration_input(
            SESSIONS, RAW, INTER, w.session, "magnetometer"
        ),
        gyro_cal=lambda w: dag.calibration_input(
            SESSIONS, RAW, INTER, w.session, "gyroscope"
        ),
    output:
        calibrated=f"{INTER}/{{session}}/{{observer}}/calibrated.parquet",
        applied=f"{INTER}/{{session}}/{{observer}}/calibration_applied.json",
    log:
        f"{INTER}/{{session}}/{{observer}}/logs/calibrate.log",
    group:
        SESSION_GROUP
    threads: 1
    resources:
        mem_mb=dag.mem_mb(600, 20),
        runtime=dag.runtime_min(5, 0.5),
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
        named=lambda w: dag.named_calibrations(SESSIONS, RAW, w.session),
        code=code_of("sightline.adapters.calibration:run_calibrate"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.append(
    lambda: dag.calibration_targets(MAG_SWEEPS, GYRO_STILLS, INTER, CAL_REPORTS)
)
