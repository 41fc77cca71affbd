# Report family: the comparison with the reference report (reports/paper_comparison.*) and
# the index page, reports/index.html, which links every report under reports/. Included
# last, so that the index's input (every target the other rule files registered in TARGETS)
# is complete; the index is registered last, which puts it in `rule all`.
INDEX_HTML = f"{REPORTS}/index.html"
FIELD_SUMMARY_CSV = f"{FIELD_REPORTS}/summary.csv"


# cheap rules (they read every other result, or only what planning found): on a cluster they
# run on the submitting host
localrules:
    all,
    index,
    check_session,


rule paper_comparison:
    input:
        paper=config["paths"]["paper_values"],
        mc2d_static=f"{STUDY_DATA}/mc2d_static.parquet",
        mc2d_distance=f"{STUDY_DATA}/mc2d_distance.parquet",
        mc2d_distance_bias=f"{STUDY_DATA}/mc2d_distance_bias.parquet",
        angle_sweep_2d=f"{STUDY_DATA}/angle_sweep_2d.parquet",
        covariance_mapping=f"{STUDY_DATA}/covariance_mapping.parquet",
        mc3d_static=f"{STUDY_DATA}/mc3d_static.parquet",
        mc3d_noise_sweep=f"{STUDY_DATA}/mc3d_noise_sweep.parquet",
        mc3d_moving=f"{STUDY_DATA}/mc3d_moving.parquet",
        efficiency=f"{STUDY_DATA}/efficiency.parquet",
        zero_error_2d=f"{REPORTS}/validation/zero_error_2d.csv",
        zero_error_3d=f"{REPORTS}/validation/zero_error_3d.csv",
        field_summary=f"{REPORTS}/field_tests/summary.csv",
    output:
        **with_record(
            csv=reported(f"{REPORTS}/paper_comparison.csv", "paper_comparison")
        ),
        html=reported(f"{REPORTS}/paper_comparison.html", "paper_comparison"),
        parquet=f"{STUDY_DATA}/paper_comparison.parquet",
    log:
        f"{INTER}/logs/studies/paper_comparison.log",
    threads: 1
    resources:
        mem_mb=700,
        runtime=10,
    params:
        comparison=config["studies"]["paper_comparison"],
        zero_error=config["zero_error"],
        efficiency=config["studies"]["efficiency"],
        code=code_of("sightline.adapters.report:run_paper_comparison"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.extend([f"{REPORTS}/paper_comparison.csv", f"{REPORTS}/paper_comparison.html"])


rule index:
    input:
        summary=FIELD_SUMMARY_CSV,
        reports=lambda wildcards: sorted(
            set(all_targets()) - {INDEX_HTML, FIELD_SUMMARY_CSV}
        ),
    output:
        INDEX_HTML,
    log:
        f"{INTER}/logs/report/index.log",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        # the sessions whose stages this run plans: the index lists their outputs only, and
        # names as orphaned the report folders of any other session (removed from raw/, or
        # whose session.yaml can no longer be used); a change of this list reruns the index
        sessions=sorted(sid for sid, s in SESSIONS.items() if s.ok),
        plans=sorted(PLANS),
        failed_sessions=lambda wildcards: failed_sessions(),
        simulated_sessions=lambda wildcards: simulated_sessions(),
        code=code_of("sightline.adapters.report:run_index"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


TARGETS.append(INDEX_HTML)
