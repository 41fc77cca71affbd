# Calibrate family (report Section 4.1): magnetometer sweeps -> hard/soft-iron calibration,
# stationary gyroscope logs -> bias, and per observer of every field test the pre-filtered,
# calibrated streams on one time grid. A field test names its calibration sessions in
# session.yaml `calibration:`; without them it is calibrated without (and says so).
from sightline.adapters import calibrate as calibrate_adapter

CAL_REPORTS = f"{REPORTS}/calibration"
MAG_SWEEPS = sessions_of_kind("magnetometer_sweep")
GYRO_STILLS = sessions_of_kind("gyro_stationary")
NEVER = "(?!x)x"  # a wildcard pattern that matches nothing (no session of that kind)


def named_calibration(session, sensor, kind):
    """(id or None, problem or None) of the calibration session `session` names for `sensor`."""
    cal = (SESSIONS[session].spec.get("calibration") or {}).get(sensor)
    if cal is None:
        return None, None
    where = f"{RAW}/{session}/session.yaml: key 'calibration.{sensor}'"
    if cal not in SESSIONS:
        return None, f"{where}: no session folder {RAW}/{cal}"
    if not SESSIONS[cal].ok:
        return None, f"{where}: session {cal} is invalid ({SESSIONS[cal].error})"
    if SESSIONS[cal].kind != kind:
        return (
            None,
            f"{where}: session {cal} is a {SESSIONS[cal].kind}, expected a {kind}",
        )
    return cal, None


def calibration_input(sensor, kind, name):
    def inner(w):
        cal, _ = named_calibration(w.session, sensor, kind)
        return [f"{INTER}/{cal}/main/{name}"] if cal else []

    return inner


def calibration_names(w):
    """The calibration sessions a field test names, and any problem with them."""
    out = {"problems": []}
    for sensor, kind in (
        ("magnetometer", "magnetometer_sweep"),
        ("gyroscope", "gyro_stationary"),
    ):
        cal, problem = named_calibration(w.session, sensor, kind)
        out[sensor] = cal
        if problem:
            out["problems"].append(problem)
    return out


def calibrate_targets():
    out = []
    for cal in MAG_SWEEPS:
        out += [
            f"{INTER}/{cal}/main/mag_calibration.json",
            f"{CAL_REPORTS}/{cal}/magnetometer.html",
        ]
    for cal in GYRO_STILLS:
        out += [
            f"{INTER}/{cal}/main/gyro_bias.json",
            f"{CAL_REPORTS}/{cal}/gyroscope.html",
        ]
    return out


rule calibrate_magnetometer:
    input:
        mag=f"{INTER}/{{session}}/main/validated/mag.parquet",
        validation=f"{INTER}/{{session}}/main/validation.json",
    output:
        json=f"{INTER}/{{session}}/main/mag_calibration.json",
        csv=f"{CAL_REPORTS}/{{session}}/magnetometer.csv",
        html=f"{CAL_REPORTS}/{{session}}/magnetometer.html",
        png=f"{CAL_REPORTS}/{{session}}/magnetometer_points.png",
    log:
        f"{INTER}/{{session}}/main/logs/calibrate_magnetometer.log",
    wildcard_constraints:
        session="|".join(MAG_SWEEPS) or NEVER,
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
    run:
        calibrate_adapter.run_magnetometer(input, output, params, wildcards, log)


rule calibrate_gyroscope:
    input:
        gyr=f"{INTER}/{{session}}/main/validated/gyr.parquet",
        acc=f"{INTER}/{{session}}/main/validated/acc.parquet",
        validation=f"{INTER}/{{session}}/main/validation.json",
    output:
        json=f"{INTER}/{{session}}/main/gyro_bias.json",
        csv=f"{CAL_REPORTS}/{{session}}/gyroscope.csv",
        html=f"{CAL_REPORTS}/{{session}}/gyroscope.html",
        png=f"{CAL_REPORTS}/{{session}}/gyroscope_drift.png",
    log:
        f"{INTER}/{{session}}/main/logs/calibrate_gyroscope.log",
    wildcard_constraints:
        session="|".join(GYRO_STILLS) or NEVER,
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
    run:
        calibrate_adapter.run_gyroscope(input, output, params, wildcards, log)


rule calibrate:
    input:
        acc=f"{INTER}/{{session}}/{{observer}}/validated/acc.parquet",
        gyr=f"{INTER}/{{session}}/{{observer}}/validated/gyr.parquet",
        mag=f"{INTER}/{{session}}/{{observer}}/validated/mag.parquet",
        validation=f"{INTER}/{{session}}/{{observer}}/validation.json",
        mag_cal=calibration_input(
            "magnetometer", "magnetometer_sweep", "mag_calibration.json"
        ),
        gyro_cal=calibration_input("gyroscope", "gyro_stationary", "gyro_bias.json"),
    output:
        calibrated=f"{INTER}/{{session}}/{{observer}}/calibrated.parquet",
        applied=f"{INTER}/{{session}}/{{observer}}/calibration_applied.json",
    log:
        f"{INTER}/{{session}}/{{observer}}/logs/calibrate.log",
    params:
        calibration=lambda w: session_params(w.session, "calibration"),
        named=calibration_names,
    run:
        calibrate_adapter.run_calibrate(input, output, params, wildcards, log)


TARGETS.append(calibrate_targets)
