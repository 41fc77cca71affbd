# Sightline: raw smartphone logs -> validated streams -> calibration -> orientation fusion ->
# poses -> paired lines of sight -> intersections -> error tables and reports.
# Stage rules live in workflow/rules/*.smk; they stay thin and call the `sightline` package.
import json

from snakemake.utils import min_version, validate

from sightline.settings.checks import checked_config

min_version("9.0")


configfile: "config/config.yaml"


# --config gives nested values as text ("validation={gap_threshold_s: 0.5}"): read them as the
# schema expects; NaN, infinities and type errors stop here, naming the key
with open("workflow/schemas/config.schema.json", encoding="utf-8") as _schema:
    config.update(checked_config(config, json.load(_schema)))
validate(config, "workflow/schemas/config.schema.json")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


wildcard_constraints:
    session=r"[A-Za-z0-9_-]+",
    observer=r"[A-Za-z0-9_-]+",
    plan=r"[A-Za-z0-9_-]+",


rule all:
    default_target: True
    input:
        lambda wildcards: all_targets(),


include: "workflow/rules/sessions.smk"
include: "workflow/rules/io.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/fusion.smk"
include: "workflow/rules/field.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/benchmarks.smk"
include: "workflow/rules/plans.smk"
include: "workflow/rules/report.smk"


onsuccess:
    # one line per failed session; exit status 3 says that some sessions failed (docs/reliability.md)
    report_failed_sessions()
