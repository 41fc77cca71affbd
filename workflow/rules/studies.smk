# Monte Carlo studies of the reference report's Chapter 5, the Cramer-Rao bound and the
# efficiency of the weighted least-squares intersection (config section `studies`), and the
# paper-comparison report. No raw input: every study is declared in the config.
from sightline.adapters import studies as studies_adapter

SIM = f"{REPORTS}/simulations"
STUDY_DATA = f"{INTER}/studies"
STUDY_FIGS = studies_adapter.study_outputs(REPORTS, config["studies"])


rule mc2d_static:
    output:
        csv=f"{SIM}/mc2d_static.csv",
        html=f"{SIM}/mc2d_static.html",
        parquet=f"{STUDY_DATA}/mc2d_static.parquet",
        cloud=f"{SIM}/mc2d_static_cloud.png",
        x_hist=f"{SIM}/mc2d_static_x_hist.png",
        y_hist=f"{SIM}/mc2d_static_y_hist.png",
        radial_hist=f"{SIM}/mc2d_static_radial_hist.png",
        radial_zero_orientation=f"{SIM}/mc2d_static_radial_zero_orientation.png",
        radial_zero_orientation_90deg=f"{SIM}/mc2d_static_radial_zero_orientation_90deg.png",
    log:
        f"{INTER}/logs/studies/mc2d_static.log",
    params:
        study=config["studies"]["mc2d_static"],
    run:
        studies_adapter.run_mc2d_static(input, output, params, log)


rule mc2d_distance:
    output:
        csv=f"{SIM}/mc2d_distance.csv",
        bias_csv=f"{SIM}/mc2d_distance_bias.csv",
        html=f"{SIM}/mc2d_distance.html",
        parquet=f"{STUDY_DATA}/mc2d_distance.parquet",
        bias_parquet=f"{STUDY_DATA}/mc2d_distance_bias.parquet",
        fig_first=f"{SIM}/mc2d_distance_first_series.png",
        fig_all=f"{SIM}/mc2d_distance_all_runs.png",
        fig_bias=f"{SIM}/mc2d_distance_bias.png",
        fig_share=f"{SIM}/mc2d_distance_bias_share.png",
    log:
        f"{INTER}/logs/studies/mc2d_distance.log",
    params:
        study=config["studies"]["mc2d_distance"],
    run:
        studies_adapter.run_mc2d_distance(input, output, params, log)


rule angle_sweep_2d:
    output:
        csv=f"{SIM}/angle_sweep_2d.csv",
        html=f"{SIM}/angle_sweep_2d.html",
        parquet=f"{STUDY_DATA}/angle_sweep_2d.parquet",
        fig_both=f"{SIM}/angle_sweep_2d_both.png",
        fig_position=f"{SIM}/angle_sweep_2d_position_only.png",
        fig_orientation=f"{SIM}/angle_sweep_2d_orientation_only.png",
        fig_compare=f"{SIM}/angle_sweep_2d_position_vs_orientation.png",
    log:
        f"{INTER}/logs/studies/angle_sweep_2d.log",
    params:
        study=config["studies"]["angle_sweep_2d"],
    run:
        studies_adapter.run_angle_sweep_2d(input, output, params, log)


rule mc3d_static:
    input:
        paper=config["paths"]["paper_values"],
    output:
        csv=f"{SIM}/mc3d_static.csv",
        html=f"{SIM}/mc3d_static.html",
        parquet=f"{STUDY_DATA}/mc3d_static.parquet",
        figs=STUDY_FIGS["mc3d_static"],
    log:
        f"{INTER}/logs/studies/mc3d_static.log",
    params:
        study=config["studies"]["mc3d_static"],
    run:
        studies_adapter.run_mc3d_static(input, output, params, log)


rule mc3d_noise_sweep:
    output:
        csv=f"{SIM}/mc3d_noise_sweep.csv",
        html=f"{SIM}/mc3d_noise_sweep.html",
        parquet=f"{STUDY_DATA}/mc3d_noise_sweep.parquet",
        figs=STUDY_FIGS["mc3d_noise_sweep"],
    log:
        f"{INTER}/logs/studies/mc3d_noise_sweep.log",
    params:
        study=config["studies"]["mc3d_noise_sweep"],
    run:
        studies_adapter.run_mc3d_noise_sweep(input, output, params, log)


rule mc3d_moving:
    output:
        csv=f"{SIM}/mc3d_moving.csv",
        html=f"{SIM}/mc3d_moving.html",
        parquet=f"{STUDY_DATA}/mc3d_moving.parquet",
        fig_both=f"{SIM}/mc3d_moving_both.png",
        fig_location=f"{SIM}/mc3d_moving_location_only.png",
        fig_orientation=f"{SIM}/mc3d_moving_orientation_only.png",
        fig_bounds=f"{SIM}/mc3d_moving_bounds.png",
    log:
        f"{INTER}/logs/studies/mc3d_moving.log",
    params:
        study=config["studies"]["mc3d_moving"],
    run:
        studies_adapter.run_mc3d_moving(input, output, params, log)


rule covariance_mapping:
    input:
        sweep=f"{STUDY_DATA}/angle_sweep_2d.parquet",
        static3d=f"{STUDY_DATA}/mc3d_static.parquet",
        moving=f"{STUDY_DATA}/mc3d_moving.parquet",
    output:
        csv=f"{SIM}/covariance_mapping.csv",
        csv_3d=f"{SIM}/covariance_mapping_3d.csv",
        html=f"{SIM}/covariance_mapping.html",
        parquet=f"{STUDY_DATA}/covariance_mapping.parquet",
        parquet_3d=f"{STUDY_DATA}/covariance_mapping_3d.parquet",
        fig_predicted=f"{SIM}/covariance_mapping_predicted.png",
        fig_diff=f"{SIM}/covariance_mapping_diff.png",
        fig_3d=f"{SIM}/covariance_mapping_3d.png",
    log:
        f"{INTER}/logs/studies/covariance_mapping.log",
    params:
        study=config["studies"]["covariance_mapping"],
    run:
        studies_adapter.run_covariance_mapping(input, output, params, log)


rule efficiency:
    output:
        csv=f"{SIM}/efficiency.csv",
        html=f"{SIM}/efficiency.html",
        parquet=f"{STUDY_DATA}/efficiency.parquet",
        fig=f"{SIM}/efficiency.png",
    log:
        f"{INTER}/logs/studies/efficiency.log",
    params:
        study=config["studies"]["efficiency"],
    run:
        studies_adapter.run_efficiency(input, output, params, log)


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
        csv=f"{REPORTS}/paper_comparison.csv",
        html=f"{REPORTS}/paper_comparison.html",
        parquet=f"{STUDY_DATA}/paper_comparison.parquet",
    log:
        f"{INTER}/logs/studies/paper_comparison.log",
    params:
        comparison=config["studies"]["paper_comparison"],
        zero_error_2d_tolerance_m=config["zero_error"]["max_error_2d_m"],
        efficiency=config["studies"]["efficiency"],
    run:
        studies_adapter.run_paper_comparison(input, output, params, log)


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
        f"{REPORTS}/paper_comparison.csv",
        f"{REPORTS}/paper_comparison.html",
    ]
)
