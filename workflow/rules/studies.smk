# Studies family (config section `studies`, no raw input): the zero-error validation of the
# intersection geometry (report Sections 4.2, 4.3, Appendices A, B; scenario tables from the
# data file named in config `zero_error`, results in reports/validation/), the Monte Carlo
# studies of Chapter 5, the Cramer-Rao bound and the efficiency of the weighted
# least-squares intersection (reports/simulations/).
ZERO_ERROR_DIR = f"{REPORTS}/validation"
ZERO_ERROR_GROUPS = dag.zero_error_groups(config["zero_error"]["scenarios_file"])

SIM = f"{REPORTS}/simulations"
STUDY_DATA = f"{INTER}/studies"
STUDY_FIGS = dag.study_outputs(REPORTS, config["studies"])

# Chunked Monte Carlo (docs/studies.md, "Blocks and chunks"): a study's draws come in blocks
# of `block_draws`, each seeded on its own; rule <study>_chunk draws chunk {chunk} (0 ..
# CHUNKS - 1) of whole blocks and writes its partial results, one Parquet file per table;
# rule <study> gathers every chunk's tables in block order. The results are the same bytes
# for any `studies.chunks`. The chunk jobs of the compiled kernels run them on `threads:`.
# Job sizes measured on this machine (docs/performance.md, "Studies"): a chunk job that runs the
# compiled kernels peaks at 550-650 MB at any size (the sums are small), one with raw samples
# grows with its draws; runtime grows with the draws (dag.per_draws).
CHUNKS = config["studies"]["chunks"]
CHUNK_LOGS = f"{INTER}/logs/studies/chunks"


rule mc2d_static_chunk:
    output:
        samples=dag.study_chunk(STUDY_DATA, "mc2d_static", "samples", CHUNKS),
    log:
        f"{CHUNK_LOGS}/mc2d_static/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 1
    resources:
        mem_mb=dag.per_draws(
            600, 200, config["studies"]["mc2d_static"]["iterations"], CHUNKS
        ),
        runtime=dag.per_draws(
            5, 5, config["studies"]["mc2d_static"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["mc2d_static"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc2d:run_mc2d_static_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc2d_static:
    input:
        samples=dag.study_chunks(STUDY_DATA, "mc2d_static", "samples", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/mc2d_static.csv"),
        html=f"{SIM}/mc2d_static.html",
        parquet=f"{STUDY_DATA}/mc2d_static.parquet",
        cloud=reported(f"{SIM}/mc2d_static_cloud.png", "mc2d_static"),
        x_hist=reported(f"{SIM}/mc2d_static_x_hist.png", "mc2d_static"),
        y_hist=reported(f"{SIM}/mc2d_static_y_hist.png", "mc2d_static"),
        radial_hist=reported(f"{SIM}/mc2d_static_radial_hist.png", "mc2d_static"),
        radial_zero_orientation=reported(
            f"{SIM}/mc2d_static_radial_zero_orientation.png", "mc2d_static"
        ),
        radial_zero_orientation_90deg=reported(
            f"{SIM}/mc2d_static_radial_zero_orientation_90deg.png", "mc2d_static"
        ),
    log:
        f"{INTER}/logs/studies/mc2d_static.log",
    threads: 1
    resources:
        mem_mb=dag.per_draws(1000, 500, config["studies"]["mc2d_static"]["iterations"]),
        runtime=dag.per_draws(30, 5, config["studies"]["mc2d_static"]["iterations"]),
    params:
        study=config["studies"]["mc2d_static"],
        code=code_of("sightline.adapters.studies.mc2d:run_mc2d_static"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc2d_distance_chunk:
    output:
        sums=dag.study_chunk(STUDY_DATA, "mc2d_distance", "sums", CHUNKS),
        hist=dag.study_chunk(STUDY_DATA, "mc2d_distance", "hist", CHUNKS),
        pairs=dag.study_chunk(STUDY_DATA, "mc2d_distance", "pairs", CHUNKS),
    log:
        f"{CHUNK_LOGS}/mc2d_distance/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 1
    resources:
        mem_mb=800,
        runtime=dag.per_draws(
            5, 40, config["studies"]["mc2d_distance"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["mc2d_distance"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc2d:run_mc2d_distance_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc2d_distance:
    input:
        sums=dag.study_chunks(STUDY_DATA, "mc2d_distance", "sums", CHUNKS),
        hist=dag.study_chunks(STUDY_DATA, "mc2d_distance", "hist", CHUNKS),
        pairs=dag.study_chunks(STUDY_DATA, "mc2d_distance", "pairs", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/mc2d_distance.csv"),
        **with_record(bias_csv=f"{SIM}/mc2d_distance_bias.csv"),
        html=f"{SIM}/mc2d_distance.html",
        parquet=f"{STUDY_DATA}/mc2d_distance.parquet",
        bias_parquet=f"{STUDY_DATA}/mc2d_distance_bias.parquet",
        fig_first=reported(f"{SIM}/mc2d_distance_first_series.png", "mc2d_distance"),
        fig_all=reported(f"{SIM}/mc2d_distance_all_runs.png", "mc2d_distance"),
        fig_bias=reported(f"{SIM}/mc2d_distance_bias.png", "mc2d_distance"),
        fig_share=reported(f"{SIM}/mc2d_distance_bias_share.png", "mc2d_distance"),
    log:
        f"{INTER}/logs/studies/mc2d_distance.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["mc2d_distance"],
        code=code_of("sightline.adapters.studies.mc2d:run_mc2d_distance"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule angle_sweep_2d_chunk:
    output:
        sums=dag.study_chunk(STUDY_DATA, "angle_sweep_2d", "sums", CHUNKS),
        hist=dag.study_chunk(STUDY_DATA, "angle_sweep_2d", "hist", CHUNKS),
    log:
        f"{CHUNK_LOGS}/angle_sweep_2d/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 2
    resources:
        mem_mb=800,
        runtime=dag.per_draws(
            5, 20, config["studies"]["angle_sweep_2d"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["angle_sweep_2d"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc2d:run_angle_sweep_2d_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule angle_sweep_2d:
    input:
        sums=dag.study_chunks(STUDY_DATA, "angle_sweep_2d", "sums", CHUNKS),
        hist=dag.study_chunks(STUDY_DATA, "angle_sweep_2d", "hist", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/angle_sweep_2d.csv"),
        html=f"{SIM}/angle_sweep_2d.html",
        parquet=f"{STUDY_DATA}/angle_sweep_2d.parquet",
        fig_both=reported(f"{SIM}/angle_sweep_2d_both.png", "angle_sweep_2d"),
        fig_position=reported(
            f"{SIM}/angle_sweep_2d_position_only.png", "angle_sweep_2d"
        ),
        fig_orientation=reported(
            f"{SIM}/angle_sweep_2d_orientation_only.png", "angle_sweep_2d"
        ),
        fig_compare=reported(
            f"{SIM}/angle_sweep_2d_position_vs_orientation.png", "angle_sweep_2d"
        ),
    log:
        f"{INTER}/logs/studies/angle_sweep_2d.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["angle_sweep_2d"],
        code=code_of("sightline.adapters.studies.mc2d:run_angle_sweep_2d"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_static_chunk:
    output:
        samples=dag.study_chunk(STUDY_DATA, "mc3d_static", "samples", CHUNKS),
    log:
        f"{CHUNK_LOGS}/mc3d_static/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 1
    resources:
        mem_mb=dag.per_draws(
            600, 400, config["studies"]["mc3d_static"]["iterations"], CHUNKS
        ),
        runtime=dag.per_draws(
            5, 5, config["studies"]["mc3d_static"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["mc3d_static"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_static_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_static:
    input:
        paper=config["paths"]["paper_values"],
        samples=dag.study_chunks(STUDY_DATA, "mc3d_static", "samples", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/mc3d_static.csv"),
        html=f"{SIM}/mc3d_static.html",
        parquet=f"{STUDY_DATA}/mc3d_static.parquet",
        figs=reported(STUDY_FIGS["mc3d_static"], "mc3d_static"),
    log:
        f"{INTER}/logs/studies/mc3d_static.log",
    threads: 1
    resources:
        mem_mb=dag.per_draws(1000, 1000, config["studies"]["mc3d_static"]["iterations"]),
        runtime=dag.per_draws(30, 5, config["studies"]["mc3d_static"]["iterations"]),
    params:
        study=config["studies"]["mc3d_static"],
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_static"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_noise_sweep_chunk:
    output:
        sums=dag.study_chunk(STUDY_DATA, "mc3d_noise_sweep", "sums", CHUNKS),
        hist=dag.study_chunk(STUDY_DATA, "mc3d_noise_sweep", "hist", CHUNKS),
    log:
        f"{CHUNK_LOGS}/mc3d_noise_sweep/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 2
    resources:
        mem_mb=800,
        runtime=dag.per_draws(
            5, 10, config["studies"]["mc3d_noise_sweep"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["mc3d_noise_sweep"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_noise_sweep_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_noise_sweep:
    input:
        sums=dag.study_chunks(STUDY_DATA, "mc3d_noise_sweep", "sums", CHUNKS),
        hist=dag.study_chunks(STUDY_DATA, "mc3d_noise_sweep", "hist", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/mc3d_noise_sweep.csv"),
        html=f"{SIM}/mc3d_noise_sweep.html",
        parquet=f"{STUDY_DATA}/mc3d_noise_sweep.parquet",
        figs=reported(STUDY_FIGS["mc3d_noise_sweep"], "mc3d_noise_sweep"),
    log:
        f"{INTER}/logs/studies/mc3d_noise_sweep.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["mc3d_noise_sweep"],
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_noise_sweep"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_moving_chunk:
    output:
        sums=dag.study_chunk(STUDY_DATA, "mc3d_moving", "sums", CHUNKS),
        hist=dag.study_chunk(STUDY_DATA, "mc3d_moving", "hist", CHUNKS),
    log:
        f"{CHUNK_LOGS}/mc3d_moving/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 2
    resources:
        mem_mb=900,
        runtime=dag.per_draws(
            5, 50, config["studies"]["mc3d_moving"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["mc3d_moving"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_moving_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule mc3d_moving:
    input:
        sums=dag.study_chunks(STUDY_DATA, "mc3d_moving", "sums", CHUNKS),
        hist=dag.study_chunks(STUDY_DATA, "mc3d_moving", "hist", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/mc3d_moving.csv"),
        html=f"{SIM}/mc3d_moving.html",
        parquet=f"{STUDY_DATA}/mc3d_moving.parquet",
        fig_both=reported(f"{SIM}/mc3d_moving_both.png", "mc3d_moving"),
        fig_location=reported(f"{SIM}/mc3d_moving_location_only.png", "mc3d_moving"),
        fig_orientation=reported(
            f"{SIM}/mc3d_moving_orientation_only.png", "mc3d_moving"
        ),
        fig_bounds=reported(f"{SIM}/mc3d_moving_bounds.png", "mc3d_moving"),
    log:
        f"{INTER}/logs/studies/mc3d_moving.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["mc3d_moving"],
        code=code_of("sightline.adapters.studies.mc3d:run_mc3d_moving"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule covariance_mapping:
    input:
        sweep=f"{STUDY_DATA}/angle_sweep_2d.parquet",
        static3d=f"{STUDY_DATA}/mc3d_static.parquet",
        moving=f"{STUDY_DATA}/mc3d_moving.parquet",
    output:
        **with_record(csv=f"{SIM}/covariance_mapping.csv"),
        **with_record(csv_3d=f"{SIM}/covariance_mapping_3d.csv"),
        html=f"{SIM}/covariance_mapping.html",
        parquet=f"{STUDY_DATA}/covariance_mapping.parquet",
        parquet_3d=f"{STUDY_DATA}/covariance_mapping_3d.parquet",
        fig_predicted=reported(
            f"{SIM}/covariance_mapping_predicted.png", "covariance_mapping"
        ),
        fig_diff=reported(f"{SIM}/covariance_mapping_diff.png", "covariance_mapping"),
        fig_3d=reported(f"{SIM}/covariance_mapping_3d.png", "covariance_mapping"),
    log:
        f"{INTER}/logs/studies/covariance_mapping.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["covariance_mapping"],
        code=code_of("sightline.adapters.studies.bounds:run_covariance_mapping"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule efficiency_chunk:
    output:
        sums=dag.study_chunk(STUDY_DATA, "efficiency", "sums", CHUNKS),
    log:
        f"{CHUNK_LOGS}/efficiency/{{chunk}}of{CHUNKS}.log",
    wildcard_constraints:
        chunk=r"\d+",
    threads: 1
    resources:
        mem_mb=800,
        runtime=dag.per_draws(
            5, 50, config["studies"]["efficiency"]["iterations"], CHUNKS
        ),
    params:
        study=config["studies"]["efficiency"],
        chunks=CHUNKS,
        code=code_of("sightline.adapters.studies.bounds:run_efficiency_chunk"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule efficiency:
    input:
        sums=dag.study_chunks(STUDY_DATA, "efficiency", "sums", CHUNKS),
    output:
        **with_record(csv=f"{SIM}/efficiency.csv"),
        html=f"{SIM}/efficiency.html",
        parquet=f"{STUDY_DATA}/efficiency.parquet",
        fig=reported(f"{SIM}/efficiency.png", "efficiency"),
    log:
        f"{INTER}/logs/studies/efficiency.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        study=config["studies"]["efficiency"],
        code=code_of("sightline.adapters.studies.bounds:run_efficiency"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule zero_error_2d:
    input:
        scenarios=config["zero_error"]["scenarios_file"],
    output:
        **with_record(csv=f"{ZERO_ERROR_DIR}/zero_error_2d.csv"),
        html=f"{ZERO_ERROR_DIR}/zero_error_2d.html",
        figure=reported(f"{ZERO_ERROR_DIR}/zero_error_2d.png", "zero_error_2d"),
        errors_figure=reported(
            f"{ZERO_ERROR_DIR}/zero_error_2d_errors.png", "zero_error_2d"
        ),
    log:
        f"{INTER}/logs/validation/zero_error_2d.log",
    threads: 1
    resources:
        mem_mb=700,
        runtime=5,
    params:
        zero_error=config["zero_error"],
        code=code_of("sightline.adapters.studies.zero_error:run_zero_error_2d"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


rule zero_error_3d:
    input:
        scenarios=config["zero_error"]["scenarios_file"],
    output:
        **with_record(csv=f"{ZERO_ERROR_DIR}/zero_error_3d.csv"),
        html=f"{ZERO_ERROR_DIR}/zero_error_3d.html",
        figures=reported(
            expand(
                f"{ZERO_ERROR_DIR}/zero_error_3d_{{group}}.png",
                group=ZERO_ERROR_GROUPS,
            ),
            "zero_error_3d",
        ),
    log:
        f"{INTER}/logs/validation/zero_error_3d.log",
    threads: 1
    resources:
        mem_mb=700,
        runtime=5,
    params:
        zero_error=config["zero_error"],
        code=code_of("sightline.adapters.studies.zero_error:run_zero_error_3d"),
    run:
        run_stage(rule, input, output, params, wildcards, log, threads)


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

TARGETS.extend(
    [
        f"{SIM}/mc2d_static.html",
        f"{SIM}/mc2d_distance.html",
        f"{SIM}/angle_sweep_2d.html",
        f"{SIM}/covariance_mapping.html",
        f"{SIM}/mc3d_static.html",
        f"{SIM}/mc3d_noise_sweep.html",
        f"{SIM}/mc3d_moving.html",
        f"{SIM}/efficiency.html",
    ]
)
