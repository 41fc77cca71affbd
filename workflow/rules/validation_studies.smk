# Zero-error validation of the intersection geometry (report Sections 4.2, 4.3, Appendices A,
# B): scenario tables from the data file named in config `zero_error`, results in
# reports/validation/.
from sightline.adapters import zero_error as zero_error_adapter

ZERO_ERROR_DIR = f"{REPORTS}/validation"
ZERO_ERROR_GROUPS = zero_error_adapter.group_ids(config["zero_error"]["scenarios_file"])


rule zero_error_2d:
    input:
        scenarios=config["zero_error"]["scenarios_file"],
    output:
        csv=f"{ZERO_ERROR_DIR}/zero_error_2d.csv",
        html=f"{ZERO_ERROR_DIR}/zero_error_2d.html",
        figure=f"{ZERO_ERROR_DIR}/zero_error_2d.png",
        errors_figure=f"{ZERO_ERROR_DIR}/zero_error_2d_errors.png",
    log:
        f"{INTER}/logs/validation/zero_error_2d.log",
    params:
        zero_error=config["zero_error"],
    run:
        zero_error_adapter.run_2d(input, output, params, log)


rule zero_error_3d:
    input:
        scenarios=config["zero_error"]["scenarios_file"],
    output:
        csv=f"{ZERO_ERROR_DIR}/zero_error_3d.csv",
        html=f"{ZERO_ERROR_DIR}/zero_error_3d.html",
        figures=expand(
            f"{ZERO_ERROR_DIR}/zero_error_3d_{{group}}.png", group=ZERO_ERROR_GROUPS
        ),
    log:
        f"{INTER}/logs/validation/zero_error_3d.log",
    params:
        zero_error=config["zero_error"],
    run:
        zero_error_adapter.run_3d(input, output, params, log)


TARGETS.extend(
    [
        f"{ZERO_ERROR_DIR}/zero_error_2d.csv",
        f"{ZERO_ERROR_DIR}/zero_error_2d.html",
        f"{ZERO_ERROR_DIR}/zero_error_2d.png",
        f"{ZERO_ERROR_DIR}/zero_error_2d_errors.png",
        f"{ZERO_ERROR_DIR}/zero_error_3d.csv",
        f"{ZERO_ERROR_DIR}/zero_error_3d.html",
    ]
    + expand(f"{ZERO_ERROR_DIR}/zero_error_3d_{{group}}.png", group=ZERO_ERROR_GROUPS)
)
