$schema: "https://json-schema.org/draft/2020-12/schema"
title: config/config.yaml
description: Every tunable of the Sightline pipeline. Each section is owned by one stage family.
type: object
required: [paths, zero_error, studies, pose, pairing, intersection, metrics, validation, calibration,
           fusion, benchmarks]
additionalProperties: false
properties:
  paths:
    type: object
    additionalProperties: false
    required: [raw_dir, intermediate_dir, reports_dir, paper_values]
    properties:
      raw_dir: {type: string, minLength: 1}
      intermediate_dir: {type: string, minLength: 1}
      reports_dir: {type: string, minLength: 1}
      paper_values: {type: string, minLength: 1}
  zero_error:
    type: object
    additionalProperties: false
    required: [scenarios_file, max_error_2d_m, max_forms_diff_m]
    properties:
      scenarios_file: {type: string, minLength: 1}
      max_error_2d_m: {type: number, exclusiveMinimum: 0}
      max_forms_diff_m: {type: number, exclusiveMinimum: 0}
  studies:
    type: object
    additionalProperties: false
    required: [mc2d_static, mc2d_distance, angle_sweep_2d, covariance_mapping, mc3d_static,
               mc3d_noise_sweep, mc3d_moving, efficiency, paper_comparison]
    $defs:
      seed: {type: integer, minimum: 0}
      iterations: {type: integer, minimum: 10}
      xy: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      xyz: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
      sig3: {type: array, items: {type: number, minimum: 0}, minItems: 3, maxItems: 3}
      pose: {type: array, items: {type: number}, minItems: 5, maxItems: 5}
      nonneg: {type: number, minimum: 0}
      pos: {type: number, exclusiveMinimum: 0}
    properties:
      mc2d_static:
        type: object
        additionalProperties: false
        required: [seed, iterations, target_m, observer_a_m, heading_a_deg, observer_b_m,
                   heading_b_deg, observer_b_90deg_m, heading_b_90deg_deg, sigma_position_m,
                   sigma_heading_deg, histogram_bins]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          target_m: {$ref: "#/properties/studies/$defs/xy"}
          observer_a_m: {$ref: "#/properties/studies/$defs/xy"}
          heading_a_deg: {type: number}
          observer_b_m: {$ref: "#/properties/studies/$defs/xy"}
          heading_b_deg: {type: number}
          observer_b_90deg_m: {$ref: "#/properties/studies/$defs/xy"}
          heading_b_90deg_deg: {type: number}
          sigma_position_m: {$ref: "#/properties/studies/$defs/nonneg"}
          sigma_heading_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          histogram_bins: {type: integer, minimum: 5, maximum: 1000}
      mc2d_distance:
        type: object
        additionalProperties: false
        required: [seed, iterations, target_m, observer_b_m, heading_a_deg, heading_b_deg,
                   distance_start_m, distance_stop_m, distance_step_m, runs, figure_5_13_run]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          target_m: {$ref: "#/properties/studies/$defs/xy"}
          observer_b_m: {$ref: "#/properties/studies/$defs/xy"}
          heading_a_deg: {type: number}
          heading_b_deg: {type: number}
          distance_start_m: {$ref: "#/properties/studies/$defs/pos"}
          distance_stop_m: {$ref: "#/properties/studies/$defs/pos"}
          distance_step_m: {$ref: "#/properties/studies/$defs/pos"}
          runs:
            type: array
            minItems: 1
            items: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
          figure_5_13_run: {type: integer, minimum: 1}
      angle_sweep_2d:
        type: object
        additionalProperties: false
        required: [seed, iterations, target_m, observer_a_bearing_deg, angle_start_deg,
                   angle_stop_deg, angle_step_deg, distance_start_m, distance_stop_m,
                   distance_step_m, sigma_position_m, sigma_heading_deg]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          target_m: {$ref: "#/properties/studies/$defs/xy"}
          observer_a_bearing_deg: {type: number}
          angle_start_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180}
          angle_stop_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180}
          angle_step_deg: {$ref: "#/properties/studies/$defs/pos"}
          distance_start_m: {$ref: "#/properties/studies/$defs/pos"}
          distance_stop_m: {$ref: "#/properties/studies/$defs/pos"}
          distance_step_m: {$ref: "#/properties/studies/$defs/pos"}
          sigma_position_m: {$ref: "#/properties/studies/$defs/nonneg"}
          sigma_heading_deg: {$ref: "#/properties/studies/$defs/nonneg"}
      covariance_mapping:
        type: object
        additionalProperties: false
        required: [exclude_distances_m]
        properties:
          exclude_distances_m: {type: array, items: {type: number}}
      mc3d_static:
        type: object
        additionalProperties: false
        required: [seed, iterations, sigma_position_m, sigma_yaw_deg, sigma_pitch_deg, scenarios]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          sigma_position_m: {$ref: "#/properties/studies/$defs/sig3"}
          sigma_yaw_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          sigma_pitch_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          scenarios:
            type: array
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [name, A, B]
              properties:
                name: {type: string, minLength: 1}
                A: {$ref: "#/properties/studies/$defs/pose"}
                B: {$ref: "#/properties/studies/$defs/pose"}
      mc3d_noise_sweep:
        type: object
        additionalProperties: false
        required: [seed, iterations, observer_a, observer_b, level_start, level_stop,
                   level_step, sweeps]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          observer_a: {$ref: "#/properties/studies/$defs/pose"}
          observer_b: {$ref: "#/properties/studies/$defs/pose"}
          level_start: {$ref: "#/properties/studies/$defs/nonneg"}
          level_stop: {$ref: "#/properties/studies/$defs/nonneg"}
          level_step: {$ref: "#/properties/studies/$defs/pos"}
          sweeps:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [xy_position_m, z_position_m, yaw_deg, pitch_deg]}
      mc3d_moving:
        type: object
        additionalProperties: false
        required: [seed, iterations, target_m, centre_bearing_deg, radius_start_m,
                   radius_stop_m, radius_step_m, angle_start_deg, angle_stop_deg,
                   angle_step_deg, sigma_position_m, sigma_yaw_deg, sigma_pitch_deg]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          target_m: {$ref: "#/properties/studies/$defs/xyz"}
          centre_bearing_deg: {type: number}
          radius_start_m: {$ref: "#/properties/studies/$defs/pos"}
          radius_stop_m: {$ref: "#/properties/studies/$defs/pos"}
          radius_step_m: {$ref: "#/properties/studies/$defs/pos"}
          angle_start_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180}
          angle_stop_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180}
          angle_step_deg: {$ref: "#/properties/studies/$defs/pos"}
          sigma_position_m: {$ref: "#/properties/studies/$defs/sig3"}
          sigma_yaw_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          sigma_pitch_deg: {$ref: "#/properties/studies/$defs/nonneg"}
      efficiency:
        type: object
        additionalProperties: false
        required: [seed, iterations, target_m, sigma_position_m, sigma_angle_deg, angles_deg,
                   layouts, efficient_angle_range_deg, max_ratio]
        properties:
          seed: {$ref: "#/properties/studies/$defs/seed"}
          iterations: {$ref: "#/properties/studies/$defs/iterations"}
          target_m: {$ref: "#/properties/studies/$defs/xyz"}
          sigma_position_m: {$ref: "#/properties/studies/$defs/nonneg"}
          sigma_angle_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          angles_deg:
            type: array
            minItems: 1
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180}
          layouts:
            type: array
            minItems: 1
            items:
              type: object
              additionalProperties: false
              required: [name, dims, ranges_m, bearing_factors, bearing_offsets_deg]
              properties:
                name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
                dims: {enum: [2, 3]}
                ranges_m: {type: array, minItems: 2, items: {type: number, exclusiveMinimum: 0}}
                bearing_factors: {type: array, minItems: 2, items: {type: number}}
                bearing_offsets_deg: {type: array, minItems: 2, items: {type: number}}
          efficient_angle_range_deg: {$ref: "#/properties/studies/$defs/xy"}
          max_ratio: {type: number, minimum: 1}
      paper_comparison:
        type: object
        additionalProperties: false
        required: [ci_level, ks_fit_max, mean_offset_tolerance_m, bias_tolerance_m,
                   fraction_tolerance, angle_tolerance_deg, distance_tolerance_m,
                   rms_rel_tolerance, independence_rel_tolerance, covariance_rel_tolerance,
                   linearity_r2_min, exponent_tolerance, covariance_diff_tolerance_m,
                   zero_error_3d_tolerance_m, field_tolerance_rel]
        properties:
          ci_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          ks_fit_max: {$ref: "#/properties/studies/$defs/pos"}
          mean_offset_tolerance_m: {$ref: "#/properties/studies/$defs/nonneg"}
          bias_tolerance_m: {$ref: "#/properties/studies/$defs/nonneg"}
          fraction_tolerance: {$ref: "#/properties/studies/$defs/nonneg"}
          angle_tolerance_deg: {$ref: "#/properties/studies/$defs/nonneg"}
          distance_tolerance_m: {$ref: "#/properties/studies/$defs/nonneg"}
          rms_rel_tolerance: {$ref: "#/properties/studies/$defs/nonneg"}
          independence_rel_tolerance: {$ref: "#/properties/studies/$defs/nonneg"}
          covariance_rel_tolerance: {$ref: "#/properties/studies/$defs/nonneg"}
          linearity_r2_min: {type: number, minimum: 0, maximum: 1}
          exponent_tolerance: {$ref: "#/properties/studies/$defs/nonneg"}
          covariance_diff_tolerance_m: {$ref: "#/properties/studies/$defs/nonneg"}
          zero_error_3d_tolerance_m: {$ref: "#/properties/studies/$defs/nonneg"}
          field_tolerance_rel: {$ref: "#/properties/studies/$defs/nonneg"}
  pose:
    type: object
    additionalProperties: false
    required: [interpolation, output_rate_hz, gps_interpolation, max_gps_age_s, default_gps_sigma_m,
               accuracy_confidence, vertical_sigma_factor, default_sigma_azimuth_deg,
               default_sigma_elevation_deg]
    properties:
      interpolation: {enum: [gps_at_orientation, orientation_at_gps]}
      output_rate_hz: {type: number, minimum: 0, maximum: 1000}
      gps_interpolation: {enum: [linear, hold]}
      max_gps_age_s: {type: number, exclusiveMinimum: 0}
      default_gps_sigma_m: {type: number, exclusiveMinimum: 0}
      accuracy_confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      vertical_sigma_factor: {type: number, exclusiveMinimum: 0}
      default_sigma_azimuth_deg: {type: number, exclusiveMinimum: 0, maximum: 180}
      default_sigma_elevation_deg: {type: number, exclusiveMinimum: 0, maximum: 90}
  pairing:
    type: object
    additionalProperties: false
    required: [tolerance_s]
    properties:
      tolerance_s: {type: number, exclusiveMinimum: 0}
  intersection:
    type: object
    additionalProperties: false
    required: [methods, positions, min_angle_deg, surveyed_sigma_m]
    properties:
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [2d, ls3d, ls3d_weighted]}
      positions:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [gps, surveyed]}
      min_angle_deg: {type: number, minimum: 0, exclusiveMaximum: 90}
      surveyed_sigma_m: {type: number, exclusiveMinimum: 0}
  metrics:
    type: object
    additionalProperties: false
    required: [cep_levels, ellipse_confidence]
    properties:
      cep_levels:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      ellipse_confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  validation:
    type: object
    additionalProperties: false
    required: [required_streams, min_samples, acc_norm_min_mps2, acc_norm_max_mps2, gyro_max_rad_s,
               mag_min_uT, mag_max_uT, lat_range_deg, lon_range_deg, alt_range_m,
               reject_null_island, ori_norm_tolerance, max_nan_fraction, gap_threshold_s,
               gps_gap_threshold_s, clock_disagreement_s, correct_power_of_two_offsets,
               power_of_two_min_exponent, foreign_time_base, max_gaps_listed, kind_overrides]
    properties:
      required_streams:
        type: object
        additionalProperties: false
        required: [field_test, magnetometer_sweep, gyro_stationary, gps_static]
        properties:
          field_test: &stream_list
            type: array
            uniqueItems: true
            items: {enum: [acc, gyr, mag, gps, ori]}
          magnetometer_sweep: *stream_list
          gyro_stationary: *stream_list
          gps_static: *stream_list
      min_samples:
        type: object
        additionalProperties: false
        required: [acc, gyr, mag, gps, ori]
        properties:
          acc: {type: integer, minimum: 1}
          gyr: {type: integer, minimum: 1}
          mag: {type: integer, minimum: 1}
          gps: {type: integer, minimum: 1}
          ori: {type: integer, minimum: 1}
      acc_norm_min_mps2: {type: number, minimum: 0}
      acc_norm_max_mps2: {type: number, exclusiveMinimum: 0}
      gyro_max_rad_s: {type: number, exclusiveMinimum: 0}
      mag_min_uT: {type: number, minimum: 0}
      mag_max_uT: {type: number, exclusiveMinimum: 0}
      lat_range_deg:
        {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: -90, maximum: 90}}
      lon_range_deg:
        {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: -180, maximum: 180}}
      alt_range_m: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
      reject_null_island: {type: boolean}
      ori_norm_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1}
      max_nan_fraction: {type: number, minimum: 0, maximum: 1}
      gap_threshold_s: {type: number, exclusiveMinimum: 0}
      gps_gap_threshold_s: {type: number, exclusiveMinimum: 0}
      clock_disagreement_s: {type: number, exclusiveMinimum: 0}
      correct_power_of_two_offsets: {type: boolean}
      power_of_two_min_exponent: {type: integer, minimum: 1, maximum: 40}
      foreign_time_base: {enum: [fail, align_start]}
      max_gaps_listed: {type: integer, minimum: 0}
      kind_overrides:
        type: object
        additionalProperties: false
        properties:
          field_test: &kind_override
            type: object
            additionalProperties: false
            properties:
              acc_norm_min_mps2: {type: number, minimum: 0}
              acc_norm_max_mps2: {type: number, exclusiveMinimum: 0}
              gyro_max_rad_s: {type: number, exclusiveMinimum: 0}
              mag_min_uT: {type: number, minimum: 0}
              mag_max_uT: {type: number, exclusiveMinimum: 0}
              max_nan_fraction: {type: number, minimum: 0, maximum: 1}
              clock_disagreement_s: {type: number, exclusiveMinimum: 0}
          magnetometer_sweep: *kind_override
          gyro_stationary: *kind_override
          gps_static: *kind_override
  calibration:
    type: object
    additionalProperties: false
    required: [resample_hz, zero_phase, lowpass, highpass_gyro, magnetometer, gyro_bias]
    properties:
      resample_hz: {type: [number, "null"], exclusiveMinimum: 0}
      zero_phase: {type: boolean}
      lowpass: &butterworth
        type: object
        additionalProperties: false
        required: [enabled, order, cutoff_hz]
        properties:
          enabled: {type: boolean}
          order: {type: integer, minimum: 1, maximum: 10}
          cutoff_hz: {type: number, exclusiveMinimum: 0}
      highpass_gyro: *butterworth
      magnetometer:
        type: object
        additionalProperties: false
        required: [reference, min_samples, min_radius_ratio]
        properties:
          reference: {enum: [mean_radius, unit]}
          min_samples: {type: integer, minimum: 9}
          min_radius_ratio: {type: number, minimum: 0, maximum: 1}
      gyro_bias:
        type: object
        additionalProperties: false
        required: [source, still_window_s, still_min_s, still_gyro_std_rad_s, still_acc_std_mps2]
        properties:
          source: {enum: [auto, calibration, still, none]}
          still_window_s: {type: number, exclusiveMinimum: 0}
          still_min_s: {type: number, minimum: 0}
          still_gyro_std_rad_s: {type: number, exclusiveMinimum: 0}
          still_acc_std_mps2: {type: number, exclusiveMinimum: 0}
  fusion:
    type: object
    additionalProperties: false
    required: [method, default_pointing_axis, declination_fallback_deg, report_ekf, smoother]
    properties:
      method: {enum: [report_ekf, smoother]}
      default_pointing_axis: {type: array, minItems: 3, maxItems: 3, items: {type: number}}
      declination_fallback_deg: {type: [number, "null"], minimum: -180, maximum: 180}
      report_ekf:
        type: object
        additionalProperties: false
        required: [noise, sigma_acc_mps2, sigma_mag_uT, sigma_gyro_rad_s,
                   nogyro_attitude_walk_rad_sqrt_s, eps_reg]
        properties:
          noise: {enum: [estimate, given]}
          sigma_acc_mps2: &sigma3 {type: array, minItems: 3, maxItems: 3, items: {type: number, exclusiveMinimum: 0}}
          sigma_mag_uT: *sigma3
          sigma_gyro_rad_s: *sigma3
          nogyro_attitude_walk_rad_sqrt_s: {type: number, exclusiveMinimum: 0}
          eps_reg: {type: number, exclusiveMinimum: 0}
      smoother:
        type: object
        additionalProperties: false
        required: [gyro_noise_rad_s_sqrt_hz, gyro_bias_rw_rad_s2_sqrt_hz, acc_noise_rad_sqrt_s,
                   acc_gate_mps2, acc_deviation_noise_rad_sqrt_s_per_mps2, heading_noise_deg_sqrt_s,
                   mag_norm_gate_uT, mag_dip_gate_deg, mag_gate_window_s, mag_norm_gate_mean_uT,
                   mag_dip_gate_mean_deg, mag_gate_mad_factor, mag_lag, mag_max_lag_s,
                   mag_tilt_coupling, mag_span_offsets, mag_span_min_s, mag_span_min_spread,
                   nogyro_attitude_walk_rad_sqrt_s, init_window_s, sigma_init_attitude_deg,
                   sigma_init_bias_rad_s, two_pass, smooth]
        properties:
          gyro_noise_rad_s_sqrt_hz: {type: number, exclusiveMinimum: 0}
          gyro_bias_rw_rad_s2_sqrt_hz: {type: number, minimum: 0}
          acc_noise_rad_sqrt_s: {type: number, exclusiveMinimum: 0}
          acc_gate_mps2: {type: number, exclusiveMinimum: 0}
          acc_deviation_noise_rad_sqrt_s_per_mps2: {type: number, minimum: 0}
          heading_noise_deg_sqrt_s: {type: number, exclusiveMinimum: 0}
          mag_norm_gate_uT: {type: number, exclusiveMinimum: 0}
          mag_dip_gate_deg: {type: number, exclusiveMinimum: 0}
          mag_gate_window_s: {type: number, minimum: 0}
          mag_norm_gate_mean_uT: {type: number, exclusiveMinimum: 0}
          mag_dip_gate_mean_deg: {type: number, exclusiveMinimum: 0}
          mag_gate_mad_factor: {type: number, minimum: 0}
          mag_lag:
            oneOf:
              - {const: auto}
              - {type: number, minimum: -1, maximum: 1}
          mag_max_lag_s: {type: number, exclusiveMinimum: 0, maximum: 1}
          mag_tilt_coupling: {type: boolean}
          mag_span_offsets: {type: boolean}
          mag_span_min_s: {type: number, exclusiveMinimum: 0}
          mag_span_min_spread: {type: number, minimum: 0, maximum: 1}
          nogyro_attitude_walk_rad_sqrt_s: {type: number, exclusiveMinimum: 0}
          init_window_s: {type: number, exclusiveMinimum: 0}
          sigma_init_attitude_deg: {type: number, exclusiveMinimum: 0}
          sigma_init_bias_rad_s: {type: number, exclusiveMinimum: 0}
          two_pass: {type: boolean}
          smooth: {type: boolean}
  benchmarks:
    type: object
    additionalProperties: false
    required: [broad_dir, methods, report_filters_variant, declination_deg, peers]
    properties:
      broad_dir: {type: string, minLength: 1}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [report_ekf, smoother]}
      report_filters_variant: {type: boolean}
      declination_deg: {type: number, minimum: -180, maximum: 180}
      peers:
        type: object
        additionalProperties: false
        required: [vqf_offline, vqf_online, imufusion]
        properties:
          vqf_offline: {type: boolean}
          vqf_online: {type: boolean}
          imufusion: {type: boolean}
