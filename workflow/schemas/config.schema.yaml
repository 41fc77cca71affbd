# GENERATED from workflow/sightline/settings/ by `sightline config-schema --write`: do not
# edit. Declare a parameter as a field of its section's dataclass there, give its value in
# config/config.yaml, then regenerate this file.
$schema: https://json-schema.org/draft/2020-12/schema
title: config/config.yaml
description: Every tunable of the Sightline pipeline. Each section is owned by one stage family.
type: object
additionalProperties: false
required:
- paths
- zero_error
- studies
- pose
- pairing
- intersection
- metrics
- validation
- calibration
- fusion
- benchmarks
properties:
  paths:
    description: Folders and data files the pipeline reads and writes.
    type: object
    additionalProperties: false
    required:
    - raw_dir
    - intermediate_dir
    - reports_dir
    - paper_values
    properties:
      raw_dir:
        description: folder of session folders (each with a session.yaml) (path)
        type: string
        minLength: 1
      intermediate_dir:
        description: stage artifacts (Parquet/JSON), per session (path)
        type: string
        minLength: 1
      reports_dir:
        description: CSV + HTML + PNG reports, index.html (path)
        type: string
        minLength: 1
      paper_values:
        description: the reference report's numbers, transcribed as data (path)
        type: string
        minLength: 1
  zero_error:
    description: Zero-error validation (report Sections 4.2, 4.3, Appendices A, B).
    type: object
    additionalProperties: false
    required:
    - scenarios_file
    - max_error_2d_m
    - max_forms_diff_m
    properties:
      scenarios_file:
        description: 2-D (Appendix A) and 3-D (Fig. 4-20..4-23) scenario tables (path)
        type: string
        minLength: 1
      max_error_2d_m:
        description: acceptance bound on the 2-D zero-error intersection error (m)
        type: number
        exclusiveMinimum: 0
      max_forms_diff_m:
        description: acceptance bound on |law-of-sines - linear-solve| 2-D solution (m)
        type: number
        exclusiveMinimum: 0
  studies:
    description: Monte Carlo studies of report Chapter 5 (+ CRLB / efficiency).
    type: object
    additionalProperties: false
    required:
    - mc2d_static
    - mc2d_distance
    - angle_sweep_2d
    - covariance_mapping
    - mc3d_static
    - mc3d_noise_sweep
    - mc3d_moving
    - efficiency
    - paper_comparison
    properties:
      mc2d_static:
        description: Section 5.1.1, Figures 5-1..5-9
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - target_m
        - observer_a_m
        - heading_a_deg
        - observer_b_m
        - heading_b_deg
        - observer_b_90deg_m
        - heading_b_90deg_deg
        - sigma_position_m
        - sigma_heading_deg
        - histogram_bins
        properties:
          seed:
            description: numpy Generator seed (fixed before any result was seen) (-)
            type: integer
            minimum: 0
          iterations:
            description: Monte Carlo draws per scenario (count)
            type: integer
            minimum: 10
          target_m:
            description: true target (east, north) (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          observer_a_m:
            description: observer A position (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          heading_a_deg:
            description: A's heading, clockwise from +y (north) (deg)
            type: number
          observer_b_m:
            description: observer B position (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          heading_b_deg:
            description: B's heading, clockwise from +y (deg)
            type: number
          observer_b_90deg_m:
            description: B's position in the 90-degree variant (Fig. 5-9) (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          heading_b_90deg_deg:
            description: B's heading in the 90-degree variant, clockwise from +y (deg)
            type: number
          sigma_position_m:
            description: observer position noise per axis (m)
            type: number
            minimum: 0
          sigma_heading_deg:
            description: heading noise (deg)
            type: number
            minimum: 0
          histogram_bins:
            description: bins of the histograms (count)
            type: integer
            minimum: 5
            maximum: 1000
      mc2d_distance:
        description: Section 5.1.2, Figures 5-10..5-16
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - target_m
        - observer_b_m
        - heading_a_deg
        - heading_b_deg
        - distance_start_m
        - distance_stop_m
        - distance_step_m
        - runs
        - figure_5_13_run
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per (run, distance) (count)
            type: integer
            minimum: 10
          target_m:
            description: true target (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          observer_b_m:
            description: observer B (fixed) (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          heading_a_deg:
            description: A's heading, clockwise from +y (deg)
            type: number
          heading_b_deg:
            description: B's heading, clockwise from +y (deg)
            type: number
          distance_start_m:
            description: first x-distance of A from the target (m)
            type: number
            exclusiveMinimum: 0
          distance_stop_m:
            description: last x-distance (inclusive) (m)
            type: number
            exclusiveMinimum: 0
          distance_step_m:
            description: step (m)
            type: number
            exclusiveMinimum: 0
          runs:
            description: 'Figure 5-12 runs: [sigma_position_m, sigma_heading_deg] (m, deg)'
            type: array
            items:
              type: array
              items:
                type: number
                minimum: 0
              minItems: 2
              maxItems: 2
            minItems: 1
          figure_5_13_run:
            description: run drawn alone in Figure 5-13 (2.5 m, 1 deg), 1-based (-)
            type: integer
            minimum: 1
      angle_sweep_2d:
        description: Section 5.1.3, Appendix C, Figures 5-17..5-22
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - target_m
        - observer_a_bearing_deg
        - angle_start_deg
        - angle_stop_deg
        - angle_step_deg
        - distance_start_m
        - distance_stop_m
        - distance_step_m
        - sigma_position_m
        - sigma_heading_deg
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per (distance, angle, variant) (count)
            type: integer
            minimum: 10
          target_m:
            description: true target (m)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          observer_a_bearing_deg:
            description: direction of A seen from the target (B is rotated by the angle) (deg)
            type: number
          angle_start_deg:
            description: first angle between observers (deg)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 180
          angle_stop_deg:
            description: last angle (inclusive) (deg)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 180
          angle_step_deg:
            description: step (deg)
            type: number
            exclusiveMinimum: 0
          distance_start_m:
            description: first observer-target distance (m)
            type: number
            exclusiveMinimum: 0
          distance_stop_m:
            description: last distance (inclusive) (m)
            type: number
            exclusiveMinimum: 0
          distance_step_m:
            description: step (m)
            type: number
            exclusiveMinimum: 0
          sigma_position_m:
            description: position noise per axis (m)
            type: number
            minimum: 0
          sigma_heading_deg:
            description: heading noise (deg)
            type: number
            minimum: 0
      covariance_mapping:
        description: Section 5.1.4, Figures 5-23/5-24 (uses the angle sweep's cloud)
        type: object
        additionalProperties: false
        required:
        - exclude_distances_m
        properties:
          exclude_distances_m:
            description: distances the report leaves out of its quoted range (m)
            type: array
            items:
              type: number
      mc3d_static:
        description: Section 5.2.1, Figure 5-25
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - sigma_position_m
        - sigma_yaw_deg
        - sigma_pitch_deg
        - scenarios
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per scenario (count)
            type: integer
            minimum: 10
          sigma_position_m:
            description: position noise (x, y, z) (m)
            type: array
            items:
              type: number
              minimum: 0
            minItems: 3
            maxItems: 3
          sigma_yaw_deg:
            description: yaw (azimuth) noise (deg)
            type: number
            minimum: 0
          sigma_pitch_deg:
            description: pitch (elevation) noise (deg)
            type: number
            minimum: 0
          scenarios:
            description: 'scenarios: A, B as [x_m, y_m, z_m, yaw_deg (clockwise from +y), pitch_deg] (-)'
            type: array
            items:
              type: object
              additionalProperties: false
              required:
              - name
              - A
              - B
              properties:
                name:
                  description: scenario name (-)
                  type: string
                  minLength: 1
                A:
                  description: 'observer A: x, y, z, yaw, pitch (m, deg)'
                  type: array
                  items:
                    type: number
                  minItems: 5
                  maxItems: 5
                B:
                  description: 'observer B: x, y, z, yaw, pitch (m, deg)'
                  type: array
                  items:
                    type: number
                  minItems: 5
                  maxItems: 5
            minItems: 1
      mc3d_noise_sweep:
        description: Section 5.2.2, Figures 5-43..5-54 (only A noisy)
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - observer_a
        - observer_b
        - level_start
        - level_stop
        - level_step
        - sweeps
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per noise level (count)
            type: integer
            minimum: 10
          observer_a:
            description: '[x, y, z, yaw, pitch] (m, deg)'
            type: array
            items:
              type: number
            minItems: 5
            maxItems: 5
          observer_b:
            description: '[x, y, z, yaw, pitch] (m, deg)'
            type: array
            items:
              type: number
            minItems: 5
            maxItems: 5
          level_start:
            description: first noise level (m for positions, deg for angles) (m or deg)
            type: number
            minimum: 0
          level_stop:
            description: last noise level (inclusive) (m or deg)
            type: number
            minimum: 0
          level_step:
            description: step (m or deg)
            type: number
            exclusiveMinimum: 0
          sweeps:
            description: inputs of A swept one at a time (-)
            type: array
            items:
              enum:
              - xy_position_m
              - z_position_m
              - yaw_deg
              - pitch_deg
            minItems: 1
            uniqueItems: true
      mc3d_moving:
        description: Section 5.2.3, Figures 5-55..5-62
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - target_m
        - centre_bearing_deg
        - radius_start_m
        - radius_stop_m
        - radius_step_m
        - angle_start_deg
        - angle_stop_deg
        - angle_step_deg
        - sigma_position_m
        - sigma_yaw_deg
        - sigma_pitch_deg
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per (radius, angle, variant) (count)
            type: integer
            minimum: 10
          target_m:
            description: true target (m)
            type: array
            items:
              type: number
            minItems: 3
            maxItems: 3
          centre_bearing_deg:
            description: observers sit symmetric about this direction from the target (deg)
            type: number
          radius_start_m:
            description: first circle radius (m)
            type: number
            exclusiveMinimum: 0
          radius_stop_m:
            description: last radius (inclusive) (m)
            type: number
            exclusiveMinimum: 0
          radius_step_m:
            description: step (m)
            type: number
            exclusiveMinimum: 0
          angle_start_deg:
            description: first angle between observers (deg)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 180
          angle_stop_deg:
            description: last angle (inclusive) (deg)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 180
          angle_step_deg:
            description: step (deg)
            type: number
            exclusiveMinimum: 0
          sigma_position_m:
            description: position noise (x, y, z) (m)
            type: array
            items:
              type: number
              minimum: 0
            minItems: 3
            maxItems: 3
          sigma_yaw_deg:
            description: yaw noise (deg)
            type: number
            minimum: 0
          sigma_pitch_deg:
            description: pitch noise (deg)
            type: number
            minimum: 0
      efficiency:
        description: 'beyond the report: weighted LS against the Cramer-Rao bound'
        type: object
        additionalProperties: false
        required:
        - seed
        - iterations
        - target_m
        - sigma_position_m
        - sigma_angle_deg
        - angles_deg
        - layouts
        - efficient_angle_range_deg
        - max_ratio
        properties:
          seed:
            description: numpy Generator seed (-)
            type: integer
            minimum: 0
          iterations:
            description: draws per configuration (count)
            type: integer
            minimum: 10
          target_m:
            description: true target (3-D layouts; 2-D layouts use east/north) (m)
            type: array
            items:
              type: number
            minItems: 3
            maxItems: 3
          sigma_position_m:
            description: position noise per axis (m)
            type: number
            minimum: 0
          sigma_angle_deg:
            description: bearing (and elevation) noise (deg)
            type: number
            minimum: 0
          angles_deg:
            description: angle between observers A and B (deg)
            type: array
            items:
              type: number
              exclusiveMinimum: 0
              exclusiveMaximum: 180
            minItems: 1
          layouts:
            description: observer j sits at ranges_m[j] from the target, bearing factor_j * angle + offset_j
              (-)
            type: array
            items:
              type: object
              additionalProperties: false
              required:
              - name
              - dims
              - ranges_m
              - bearing_factors
              - bearing_offsets_deg
              properties:
                name:
                  description: layout name (-)
                  type: string
                  pattern: ^[A-Za-z0-9_]+$
                dims:
                  description: 2 (east, north) or 3 (with height) (-)
                  enum:
                  - 2
                  - 3
                ranges_m:
                  description: range of each observer from the target (m)
                  type: array
                  items:
                    type: number
                    exclusiveMinimum: 0
                  minItems: 2
                bearing_factors:
                  description: observer j's bearing = factor_j * angle + offset_j (-)
                  type: array
                  items:
                    type: number
                  minItems: 2
                bearing_offsets_deg:
                  description: offset_j of observer j's bearing (deg)
                  type: array
                  items:
                    type: number
                  minItems: 2
            minItems: 1
          efficient_angle_range_deg:
            description: angles over which the weighted RMSE must be within max_ratio (deg)
            type: array
            items:
              type: number
            minItems: 2
            maxItems: 2
          max_ratio:
            description: 'acceptance: rmse_weighted / crlb (-)'
            type: number
            minimum: 1
      paper_comparison:
        description: reports/paper_comparison.{csv,html}
        type: object
        additionalProperties: false
        required:
        - ci_level
        - ks_fit_max
        - mean_offset_tolerance_m
        - bias_tolerance_m
        - fraction_tolerance
        - angle_tolerance_deg
        - distance_tolerance_m
        - rms_rel_tolerance
        - independence_rel_tolerance
        - covariance_rel_tolerance
        - linearity_r2_min
        - exponent_tolerance
        - covariance_diff_tolerance_m
        - zero_error_3d_tolerance_m
        - field_tolerance_rel
        properties:
          ci_level:
            description: Monte Carlo interval level (probability)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
          ks_fit_max:
            description: KS distance below which a fitted distribution 'fits' (-)
            type: number
            exclusiveMinimum: 0
          mean_offset_tolerance_m:
            description: '''centred on the truth'': |mean - truth| (m)'
            type: number
            minimum: 0
          bias_tolerance_m:
            description: position-error bias values (m)
            type: number
            minimum: 0
          fraction_tolerance:
            description: shares and relative increases (absolute) (fraction)
            type: number
            minimum: 0
          angle_tolerance_deg:
            description: optimum angles (deg)
            type: number
            minimum: 0
          distance_tolerance_m:
            description: crossing distances (m)
            type: number
            minimum: 0
          rms_rel_tolerance:
            description: 3-D RMS values (beyond the Monte Carlo interval) (fraction)
            type: number
            minimum: 0
          independence_rel_tolerance:
            description: '''independent of distance'': max relative spread over distances (fraction)'
            type: number
            minimum: 0
          covariance_rel_tolerance:
            description: '''closed form fairly accurate'': max |MC - first order| / first order (fraction)'
            type: number
            minimum: 0
          linearity_r2_min:
            description: '''grows linearly'': minimum R^2 of a straight-line fit (-)'
            type: number
            minimum: 0
            maximum: 1
          exponent_tolerance:
            description: power-law exponent of 'linear' growth (1 +- this) (-)
            type: number
            minimum: 0
          covariance_diff_tolerance_m:
            description: covariance mapping differences (m)
            type: number
            minimum: 0
          zero_error_3d_tolerance_m:
            description: 3-D zero-error points vs the printed (4-decimal) values (m)
            type: number
            minimum: 0
          field_tolerance_rel:
            description: Chapter 6 values (simulated stand-in recordings) (fraction)
            type: number
            minimum: 0
  pose:
    description: 'Per observer: GPS track joined with the orientation stream.'
    type: object
    additionalProperties: false
    required:
    - interpolation
    - output_rate_hz
    - gps_interpolation
    - max_gps_age_s
    - default_gps_sigma_m
    - accuracy_confidence
    - vertical_sigma_factor
    - default_sigma_azimuth_deg
    - default_sigma_elevation_deg
    properties:
      interpolation:
        description: 'epochs: gps_at_orientation (orientation time line, GPS interpolated) | orientation_at_gps
          (one per GPS fix, orientation slerped) (-)'
        enum:
        - gps_at_orientation
        - orientation_at_gps
      output_rate_hz:
        description: 'gps_at_orientation: epoch rate (0 = every orientation sample) (Hz)'
        type: number
        minimum: 0
        maximum: 1000
      gps_interpolation:
        description: 'gps_at_orientation: linear (between fixes, in ENU) | hold (latest fix) (-)'
        enum:
        - linear
        - hold
      max_gps_age_s:
        description: epochs farther than this from a GPS fix are dropped (s)
        type: number
        exclusiveMinimum: 0
      default_gps_sigma_m:
        description: horizontal GPS sigma per axis for fixes without an accuracy (m)
        type: number
        exclusiveMinimum: 0
      accuracy_confidence:
        description: 'probability of a fix''s accuracy circle (Android: 68 %) (fraction)'
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
      vertical_sigma_factor:
        description: vertical GPS sigma / horizontal GPS sigma (-)
        type: number
        exclusiveMinimum: 0
      default_sigma_azimuth_deg:
        description: pointing azimuth sigma where the fusion gives none (vqf methods; hand-held, measured
          on the phone benchmark) (deg)
        type: number
        exclusiveMinimum: 0
        maximum: 180
      default_sigma_elevation_deg:
        description: pointing elevation sigma where the fusion gives none (measured on the phone benchmark)
          (deg)
        type: number
        exclusiveMinimum: 0
        maximum: 90
  pairing:
    description: 'Per session: which epochs of the observers belong together.'
    type: object
    additionalProperties: false
    required:
    - tolerance_s
    properties:
      tolerance_s:
        description: largest gap between matched epochs (session.yaml pairing_tolerance_s overrides) (s)
        type: number
        exclusiveMinimum: 0
  intersection:
    description: 'Per session: lines of sight -> target estimates.'
    type: object
    additionalProperties: false
    required:
    - methods
    - positions
    - min_angle_deg
    - surveyed_sigma_m
    properties:
      methods:
        description: 2d (report's law of sines), ls3d (3-D least squares), ls3d_weighted (inverse-variance
          weights) (-)
        type: array
        items:
          enum:
          - 2d
          - ls3d
          - ls3d_weighted
        minItems: 1
        uniqueItems: true
      positions:
        description: 'observer positions: gps (poses) and/or surveyed (tape measure, needs target + surveyed)
          (-)'
        type: array
        items:
          enum:
          - gps
          - surveyed
        minItems: 1
        uniqueItems: true
      min_angle_deg:
        description: lines closer to parallel than this are flagged near_parallel and excluded (deg)
        type: number
        minimum: 0
        exclusiveMaximum: 90
      surveyed_sigma_m:
        description: standard deviation of a surveyed (tape-measure) position per axis (m)
        type: number
        exclusiveMinimum: 0
  metrics:
    description: 'Per session and summary: error statistics and figures.'
    type: object
    additionalProperties: false
    required:
    - uncertainty
    - cep_levels
    - ellipse_confidence
    properties:
      uncertainty:
        description: Errors that do not average out over a session (95 % ellipse of the mean).
        type: object
        additionalProperties: false
        required:
        - gps_bias_sigma_m
        - heading_bias_sigma_deg
        - heading_bias_per_disturbance
        - heading_bias_uncalibrated_sigma_deg
        - max_batches
        - min_batches
        - batch_test_level
        properties:
          gps_bias_sigma_m:
            description: 'slow GPS offset of each observer per horizontal axis, not divided by the fixes
              (report Figs. 6-2/6-3: mean offset 3.6 m = sigma sqrt(pi/2)) (m)'
            type: number
            exclusiveMinimum: 0
          heading_bias_sigma_deg:
            description: heading bias of a hand-held phone left after magnetometer calibration (fitted
              on the phone training trials, scripts/fit_heading_prior.py) (deg)
            type: number
            exclusiveMinimum: 0
            maximum: 90
          heading_bias_per_disturbance:
            description: 'growth of that prior with the recording''s magnetic disturbance: sqrt(sigma^2
              + (this s)^2), s the heading-error scale of the field''s norm and dip against the model
              (deg/deg)'
            type: number
            minimum: 0
          heading_bias_uncalibrated_sigma_deg:
            description: the same without a magnetometer calibration session (hard iron of tens of uT)
              (deg)
            type: number
            exclusiveMinimum: 0
            maximum: 90
          max_batches:
            description: batches of epochs the scatter of the mean (batch means) starts from; halved while
              the batch means are serially correlated (count)
            type: integer
            minimum: 3
          min_batches:
            description: fewest batches the halving stops at (k = 4 would need the 2-D quantile 57 instead
              of 6.0) (count)
            type: integer
            minimum: 3
          batch_test_level:
            description: one-sided level of the test for positive lag-1 correlation of the batch means
              (a missed correlation costs coverage, a needless merge only width) (fraction)
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
      cep_levels:
        description: CEP probabilities (columns cep50_m, cep95_m) (fraction)
        type: array
        items:
          type: number
          exclusiveMinimum: 0
          exclusiveMaximum: 1
        minItems: 1
        uniqueItems: true
      ellipse_confidence:
        description: probability inside the error ellipses drawn in the figures (fraction)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
  validation:
    description: 'Ingest + validate stages: what a usable log is.'
    type: object
    additionalProperties: false
    required:
    - required_streams
    - min_samples
    - acc_norm_min_mps2
    - acc_norm_max_mps2
    - gyro_max_rad_s
    - mag_min_uT
    - mag_max_uT
    - lat_range_deg
    - lon_range_deg
    - alt_range_m
    - reject_null_island
    - reject_gps_outliers
    - gps_outlier_spread_k
    - gps_outlier_floor_m
    - gps_max_speed_mps
    - gps_jitter_factor
    - gps_default_accuracy_m
    - ori_norm_tolerance
    - max_nan_fraction
    - gap_threshold_s
    - gps_gap_threshold_s
    - clock_disagreement_s
    - correct_power_of_two_offsets
    - power_of_two_min_exponent
    - foreign_time_base
    - max_gaps_listed
    - kind_overrides
    properties:
      required_streams:
        description: streams each session kind needs; gyr optional for field tests
        type: object
        additionalProperties: false
        required:
        - field_test
        - magnetometer_sweep
        - gyro_stationary
        - gps_static
        properties:
          field_test:
            description: streams a field_test session needs (-)
            type: array
            items:
              enum:
              - acc
              - gyr
              - mag
              - gps
              - ori
            uniqueItems: true
          magnetometer_sweep:
            description: streams a magnetometer_sweep session needs (-)
            type: array
            items:
              enum:
              - acc
              - gyr
              - mag
              - gps
              - ori
            uniqueItems: true
          gyro_stationary:
            description: streams a gyro_stationary session needs (-)
            type: array
            items:
              enum:
              - acc
              - gyr
              - mag
              - gps
              - ori
            uniqueItems: true
          gps_static:
            description: streams a gps_static session needs (-)
            type: array
            items:
              enum:
              - acc
              - gyr
              - mag
              - gps
              - ori
            uniqueItems: true
      min_samples:
        description: fewest finite samples of a required stream inside window_s
        type: object
        additionalProperties: false
        required:
        - acc
        - gyr
        - mag
        - gps
        - ori
        properties:
          acc:
            description: fewest finite accelerometer samples inside window_s (count)
            type: integer
            minimum: 1
          gyr:
            description: fewest finite gyroscope samples inside window_s (count)
            type: integer
            minimum: 1
          mag:
            description: fewest finite magnetometer samples inside window_s (count)
            type: integer
            minimum: 1
          gps:
            description: fewest finite GPS samples inside window_s (count)
            type: integer
            minimum: 1
          ori:
            description: fewest finite rotation-vector samples inside window_s (count)
            type: integer
            minimum: 1
      acc_norm_min_mps2:
        description: accelerometer |a| below this is rejected (free fall / dead sensor) (m/s^2)
        type: number
        minimum: 0
      acc_norm_max_mps2:
        description: '|a| above this (beyond an 8 g full scale) is rejected (m/s^2)'
        type: number
        exclusiveMinimum: 0
      gyro_max_rad_s:
        description: gyroscope |w| above this (2000 deg/s full scale) is rejected (rad/s)
        type: number
        exclusiveMinimum: 0
      mag_min_uT:
        description: magnetometer |m| below this is rejected (uT)
        type: number
        minimum: 0
      mag_max_uT:
        description: '|m| above this is rejected (Earth 25..65 uT plus hard iron) (uT)'
        type: number
        exclusiveMinimum: 0
      lat_range_deg:
        description: accepted GPS latitudes (deg)
        type: array
        items:
          type: number
          minimum: -90
          maximum: 90
        minItems: 2
        maxItems: 2
      lon_range_deg:
        description: accepted GPS longitudes (deg)
        type: array
        items:
          type: number
          minimum: -180
          maximum: 180
        minItems: 2
        maxItems: 2
      alt_range_m:
        description: accepted GPS altitudes (NaN altitude is kept) (m)
        type: array
        items:
          type: number
        minItems: 2
        maxItems: 2
      reject_null_island:
        description: drop fixes at exactly lat = lon = 0 (a receiver's 'no fix') (bool)
        type: boolean
      reject_gps_outliers:
        description: drop GPS fixes far from the others or implying an impossible speed (bool)
        type: boolean
      gps_outlier_spread_k:
        description: a fix farther from the median position than k robust spreads (MAD) is an outlier
          (-)
        type: number
        exclusiveMinimum: 0
      gps_outlier_floor_m:
        description: '... unless it is within this distance of the median position (m)'
        type: number
        exclusiveMinimum: 0
      gps_max_speed_mps:
        description: a fix implying a faster move from the previous accepted fix is an outlier (a brisk
          walk; the GPS jitter allowance comes on top) (m/s)
        type: number
        minimum: 0
      gps_jitter_factor:
        description: 'jitter allowance of the speed check: this many times the two fixes'' accuracy radii
          combined in quadrature (-)'
        type: number
        minimum: 0
      gps_default_accuracy_m:
        description: accuracy radius (68 %) assumed for fixes that report none (m)
        type: number
        exclusiveMinimum: 0
      ori_norm_tolerance:
        description: rotation-vector quaternion rejected when | |q| - 1 | exceeds this (-)
        type: number
        exclusiveMinimum: 0
        maximum: 1
      max_nan_fraction:
        description: a required stream with a larger fraction of NaN rows is not usable (fraction)
        type: number
        minimum: 0
        maximum: 1
      gap_threshold_s:
        description: 'inertial streams: a step between samples longer than this is a gap (s)'
        type: number
        exclusiveMinimum: 0
      gps_gap_threshold_s:
        description: 'GPS: a step between fixes longer than this is a gap (s)'
        type: number
        exclusiveMinimum: 0
      clock_disagreement_s:
        description: streams whose first/last stamps differ by more than this disagree (s)
        type: number
        exclusiveMinimum: 0
      correct_power_of_two_offsets:
        description: shift a stream offset by exactly 2^k s (within the above) back (bool)
        type: boolean
      power_of_two_min_exponent:
        description: smallest k of an offset 2^k s that is corrected (2^10 s = 17 min) (exponent)
        type: integer
        minimum: 1
        maximum: 40
      foreign_time_base:
        description: 'a stream on Unix time in a boot-time log (or reverse): fail | align_start (-)'
        enum:
        - fail
        - align_start
      max_gaps_listed:
        description: longest gaps listed per stream in validation.json (count)
        type: integer
        minimum: 0
      kind_overrides:
        description: per session kind, limits replacing the ones above (same keys, units)
        type: object
        additionalProperties: false
        properties:
          field_test:
            description: limits for field tests
            type: object
            additionalProperties: false
            properties:
              acc_norm_min_mps2:
                description: accelerometer |a| below this is rejected (m/s^2)
                type: number
                minimum: 0
              acc_norm_max_mps2:
                description: '|a| above this is rejected (m/s^2)'
                type: number
                exclusiveMinimum: 0
              gyro_max_rad_s:
                description: gyroscope |w| above this is rejected (rad/s)
                type: number
                exclusiveMinimum: 0
              mag_min_uT:
                description: magnetometer |m| below this is rejected (uT)
                type: number
                minimum: 0
              mag_max_uT:
                description: '|m| above this is rejected (uT)'
                type: number
                exclusiveMinimum: 0
              max_nan_fraction:
                description: largest NaN fraction of a required stream (fraction)
                type: number
                minimum: 0
                maximum: 1
              clock_disagreement_s:
                description: streams whose first/last stamps differ more disagree (s)
                type: number
                exclusiveMinimum: 0
              gps_outlier_floor_m:
                description: a GPS fix this far from the robust centre is always kept (m)
                type: number
                exclusiveMinimum: 0
              gps_max_speed_mps:
                description: fastest credible observer speed between fixes (m/s)
                type: number
                minimum: 0
          magnetometer_sweep:
            description: raw sweep readings include the hard-iron offset, which can nearly cancel the
              Earth's field, so only near-zero readings (a dead sensor) are rejected
            type: object
            additionalProperties: false
            properties:
              acc_norm_min_mps2:
                description: accelerometer |a| below this is rejected (m/s^2)
                type: number
                minimum: 0
              acc_norm_max_mps2:
                description: '|a| above this is rejected (m/s^2)'
                type: number
                exclusiveMinimum: 0
              gyro_max_rad_s:
                description: gyroscope |w| above this is rejected (rad/s)
                type: number
                exclusiveMinimum: 0
              mag_min_uT:
                description: magnetometer |m| below this is rejected (uT)
                type: number
                minimum: 0
              mag_max_uT:
                description: '|m| above this is rejected (uT)'
                type: number
                exclusiveMinimum: 0
              max_nan_fraction:
                description: largest NaN fraction of a required stream (fraction)
                type: number
                minimum: 0
                maximum: 1
              clock_disagreement_s:
                description: streams whose first/last stamps differ more disagree (s)
                type: number
                exclusiveMinimum: 0
              gps_outlier_floor_m:
                description: a GPS fix this far from the robust centre is always kept (m)
                type: number
                exclusiveMinimum: 0
              gps_max_speed_mps:
                description: fastest credible observer speed between fixes (m/s)
                type: number
                minimum: 0
          gyro_stationary:
            description: limits for stationary gyroscope logs
            type: object
            additionalProperties: false
            properties:
              acc_norm_min_mps2:
                description: accelerometer |a| below this is rejected (m/s^2)
                type: number
                minimum: 0
              acc_norm_max_mps2:
                description: '|a| above this is rejected (m/s^2)'
                type: number
                exclusiveMinimum: 0
              gyro_max_rad_s:
                description: gyroscope |w| above this is rejected (rad/s)
                type: number
                exclusiveMinimum: 0
              mag_min_uT:
                description: magnetometer |m| below this is rejected (uT)
                type: number
                minimum: 0
              mag_max_uT:
                description: '|m| above this is rejected (uT)'
                type: number
                exclusiveMinimum: 0
              max_nan_fraction:
                description: largest NaN fraction of a required stream (fraction)
                type: number
                minimum: 0
                maximum: 1
              clock_disagreement_s:
                description: streams whose first/last stamps differ more disagree (s)
                type: number
                exclusiveMinimum: 0
              gps_outlier_floor_m:
                description: a GPS fix this far from the robust centre is always kept (m)
                type: number
                exclusiveMinimum: 0
              gps_max_speed_mps:
                description: fastest credible observer speed between fixes (m/s)
                type: number
                minimum: 0
          gps_static:
            description: 'the phone lies still on the marker: a move faster than a slow drift (beyond
              the jitter allowance) is an outlier'
            type: object
            additionalProperties: false
            properties:
              acc_norm_min_mps2:
                description: accelerometer |a| below this is rejected (m/s^2)
                type: number
                minimum: 0
              acc_norm_max_mps2:
                description: '|a| above this is rejected (m/s^2)'
                type: number
                exclusiveMinimum: 0
              gyro_max_rad_s:
                description: gyroscope |w| above this is rejected (rad/s)
                type: number
                exclusiveMinimum: 0
              mag_min_uT:
                description: magnetometer |m| below this is rejected (uT)
                type: number
                minimum: 0
              mag_max_uT:
                description: '|m| above this is rejected (uT)'
                type: number
                exclusiveMinimum: 0
              max_nan_fraction:
                description: largest NaN fraction of a required stream (fraction)
                type: number
                minimum: 0
                maximum: 1
              clock_disagreement_s:
                description: streams whose first/last stamps differ more disagree (s)
                type: number
                exclusiveMinimum: 0
              gps_outlier_floor_m:
                description: a GPS fix this far from the robust centre is always kept (m)
                type: number
                exclusiveMinimum: 0
              gps_max_speed_mps:
                description: fastest credible observer speed between fixes (m/s)
                type: number
                minimum: 0
  calibration:
    description: 'Calibrate stage (report Section 4.1): per observer of every field test, and the calibration
      sessions.'
    type: object
    additionalProperties: false
    required:
    - resample_hz
    - zero_phase
    - lowpass
    - highpass_gyro
    - magnetometer
    - gyro_bias
    properties:
      resample_hz:
        description: rate of the common acc/gyr/mag time grid; null = the accelerometer's median rate
          (Hz)
        type:
        - number
        - 'null'
        exclusiveMinimum: 0
      zero_phase:
        description: Butterworth filters forward-backward (true, zero phase) or causal (false) (bool)
        type: boolean
      lowpass:
        description: 'accelerometer + magnetometer low-pass (report: 4th order, 25 Hz)'
        type: object
        additionalProperties: false
        required:
        - enabled
        - order
        - cutoff_hz
        properties:
          enabled:
            description: apply it (bool)
            type: boolean
          order:
            description: Butterworth order (count)
            type: integer
            minimum: 1
            maximum: 10
          cutoff_hz:
            description: cut-off frequency (must be below half the grid rate) (Hz)
            type: number
            exclusiveMinimum: 0
      highpass_gyro:
        description: 'gyroscope high-pass (report: 4th order, 0.001 Hz); off: it removes real slow rotation'
        type: object
        additionalProperties: false
        required:
        - enabled
        - order
        - cutoff_hz
        properties:
          enabled:
            description: apply it (bool)
            type: boolean
          order:
            description: Butterworth order (count)
            type: integer
            minimum: 1
            maximum: 10
          cutoff_hz:
            description: cut-off frequency (must be below half the grid rate) (Hz)
            type: number
            exclusiveMinimum: 0
      magnetometer:
        description: hard/soft-iron calibration of magnetometer_sweep sessions
        type: object
        additionalProperties: false
        required:
        - reference
        - min_samples
        - min_radius_ratio
        properties:
          reference:
            description: 'corrected field strength: mean_radius (geometric mean of the radii) | unit (-)'
            enum:
            - mean_radius
            - unit
          min_samples:
            description: fewest sweep samples accepted (count)
            type: integer
            minimum: 9
          min_radius_ratio:
            description: smallest / largest ellipsoid radius accepted (sweep coverage) (fraction)
            type: number
            minimum: 0
            maximum: 1
      gyro_bias:
        description: gyroscope bias subtracted before fusion
        type: object
        additionalProperties: false
        required:
        - source
        - still_window_s
        - still_min_s
        - still_gyro_std_rad_s
        - still_acc_std_mps2
        properties:
          source:
            description: auto (gyro_stationary session named in session.yaml, else a still span of the
              log) | calibration | still | none (-)
            enum:
            - auto
            - calibration
            - still
            - none
          still_window_s:
            description: moving window of the still-span detector (s)
            type: number
            exclusiveMinimum: 0
          still_min_s:
            description: shortest still span used (s)
            type: number
            minimum: 0
          still_gyro_std_rad_s:
            description: 'still: every gyroscope axis'' moving std below this (rad/s)'
            type: number
            exclusiveMinimum: 0
          still_acc_std_mps2:
            description: 'still: moving std of |a| below this (m/s^2)'
            type: number
            exclusiveMinimum: 0
  fusion:
    description: 'Fuse stage: orientation per sample (quaternion device->ENU, true north) and pointing
      angles.'
    type: object
    additionalProperties: false
    required:
    - method
    - default_pointing_axis
    - declination_fallback_deg
    - report_ekf
    - smoother
    - vqf
    properties:
      method:
        description: 'report_ekf (report Section 4.1, Eq. 4-2..4-22) | smoother (error-state KF + RTS)
          | vqf_offline | vqf (VQF''s offline / real-time estimator, no covariance: the pointing sigmas
          are pose.default_sigma_*) (-)'
        enum:
        - report_ekf
        - smoother
        - vqf_offline
        - vqf
      default_pointing_axis:
        description: device-frame pointing axis when session.yaml gives none (unit vector)
        type: array
        items:
          type: number
        minItems: 3
        maxItems: 3
      declination_fallback_deg:
        description: declination when session.yaml has none and WMM cannot be used (no GPS or no date);
          null = error (deg east)
        type:
        - number
        - 'null'
        minimum: -180
        maximum: 180
      report_ekf:
        description: the report's EKF
        type: object
        additionalProperties: false
        required:
        - noise
        - sigma_acc_mps2
        - sigma_mag_uT
        - sigma_gyro_rad_s
        - nogyro_attitude_walk_rad_sqrt_s
        - eps_reg
        properties:
          noise:
            description: estimate (variances over the log's still span, else the values below) | given
              (-)
            enum:
            - estimate
            - given
          sigma_acc_mps2:
            description: accelerometer noise std per axis (Eq. 4-12) (m/s^2)
            type: array
            items:
              type: number
              exclusiveMinimum: 0
            minItems: 3
            maxItems: 3
          sigma_mag_uT:
            description: magnetometer noise std per axis (Eq. 4-12) (uT)
            type: array
            items:
              type: number
              exclusiveMinimum: 0
            minItems: 3
            maxItems: 3
          sigma_gyro_rad_s:
            description: gyroscope noise std per axis (Eq. 4-12) (rad/s)
            type: array
            items:
              type: number
              exclusiveMinimum: 0
            minItems: 3
            maxItems: 3
          nogyro_attitude_walk_rad_sqrt_s:
            description: 'no gyroscope: attitude random-walk density (rad/sqrt(s))'
            type: number
            exclusiveMinimum: 0
          eps_reg:
            description: regularisation added to P^- + R before solving (it is singular along q) (-)
            type: number
            exclusiveMinimum: 0
      smoother:
        description: error-state Kalman filter with gyro-bias states, forward + RTS backward
        type: object
        additionalProperties: false
        required:
        - node_rate_hz
        - gyro_noise_rad_s_sqrt_hz
        - gyro_bias_rw_rad_s2_sqrt_hz
        - acc_lp_tau_s
        - acc_lp_rebias_deg_s
        - acc_noise_rad_sqrt_s
        - acc_deviation_noise_rad_sqrt_s_per_mps2
        - acc_deviation_window_s
        - acc_gate_mps2
        - heading_noise_deg_sqrt_s
        - mag_gate_window_s
        - mag_norm_gate_uT
        - mag_dip_gate_deg
        - mag_gate_mad_factor
        - mag_gate_max_factor
        - mag_soft_gate
        - mag_lag
        - mag_max_lag_s
        - mag_tilt_coupling
        - mag_span_offsets
        - mag_span_min_s
        - mag_span_min_spread
        - rest_detection
        - rest_window_s
        - rest_gyro_deg_s
        - rest_acc_mps2
        - rest_max_rate_deg_s
        - rest_min_s
        - rest_bias_noise_deg_s_sqrt_s
        - nogyro_attitude_walk_rad_sqrt_s
        - init_window_s
        - sigma_init_attitude_deg
        - sigma_init_bias_rad_s
        - smooth
        properties:
          node_rate_hz:
            description: 'rate of the covariance and measurement updates; the gyroscope is integrated
              at the full rate between them (0: every sample) (Hz)'
            type: number
            minimum: 0
          gyro_noise_rad_s_sqrt_hz:
            description: angle random walk of the gyroscope (rad/s/sqrt(Hz))
            type: number
            exclusiveMinimum: 0
          gyro_bias_rw_rad_s2_sqrt_hz:
            description: gyroscope-bias random walk (rad/s^2/sqrt(Hz))
            type: number
            minimum: 0
          acc_lp_tau_s:
            description: 'gravity: time constant of the low-pass in the gyroscope''s frame that averages
              linear acceleration out (0: the accelerometer''s own direction) (s)'
            type: number
            minimum: 0
          acc_lp_rebias_deg_s:
            description: 'gravity: smooth again without the estimated gyroscope bias (and re-run) when
              its mean exceeds this on an axis (an uncalibrated gyroscope); 0: never (deg/s)'
            type: number
            minimum: 0
          acc_noise_rad_sqrt_s:
            description: gravity-direction noise density (rad*sqrt(s))
            type: number
            exclusiveMinimum: 0
          acc_deviation_noise_rad_sqrt_s_per_mps2:
            description: extra gravity-direction noise density per m/s^2 of the moving RMS of |a| - g
              (rad*sqrt(s)/(m/s^2))
            type: number
            minimum: 0
          acc_deviation_window_s:
            description: window of the moving RMS of |a| - g (s)
            type: number
            exclusiveMinimum: 0
          acc_gate_mps2:
            description: skip the accelerometer where that moving RMS exceeds this (m/s^2)
            type: number
            exclusiveMinimum: 0
          heading_noise_deg_sqrt_s:
            description: magnetometer-heading noise density (deg*sqrt(s))
            type: number
            exclusiveMinimum: 0
          mag_gate_window_s:
            description: averaging window of the magnetic-disturbance test (s)
            type: number
            exclusiveMinimum: 0
          mag_norm_gate_uT:
            description: disturbance gate on the window mean of |m| - the recording's most common |m|
              (uT)
            type: number
            exclusiveMinimum: 0
          mag_dip_gate_deg:
            description: '... and on the window mean of the dip (against the smoothed gravity) - its most
              common value (deg)'
            type: number
            exclusiveMinimum: 0
          mag_gate_mad_factor:
            description: '... gates widened to this many robust sigmas of the window means (noisy sensors)
              (count)'
            type: number
            minimum: 0
          mag_gate_max_factor:
            description: '... but never beyond this many times the gates (count)'
            type: number
            minimum: 1
          mag_soft_gate:
            description: inside the gates the heading noise grows with the deviations (bool)
            type: boolean
          mag_lag:
            description: 'magnetometer delay behind the gyroscope: auto (estimated from the data) or a
              number (s)'
            oneOf:
            - enum:
              - auto
            - type: number
            minimum: -1
            maximum: 1
          mag_max_lag_s:
            description: search range of the automatic delay (s)
            type: number
            exclusiveMinimum: 0
            maximum: 1
          mag_tilt_coupling:
            description: full heading linearisation (the magnetometer also informs tilt) (bool)
            type: boolean
          mag_span_offsets:
            description: re-admit disturbed spans explained by a constant device-frame offset (attached
              magnet) (bool)
            type: boolean
          mag_span_min_s:
            description: '... spans at least this long (s)'
            type: number
            exclusiveMinimum: 0
          mag_span_min_spread:
            description: '... with field directions spread at least this much (1 - mean resultant length)
              (-)'
            type: number
            minimum: 0
            maximum: 1
          rest_detection:
            description: at rest the moving-mean gyroscope observes its bias (bool)
            type: boolean
          rest_window_s:
            description: 'rest: moving window (s)'
            type: number
            exclusiveMinimum: 0
          rest_gyro_deg_s:
            description: 'rest: RMS deviation of the gyroscope from its moving mean below this (deg/s)'
            type: number
            exclusiveMinimum: 0
          rest_acc_mps2:
            description: 'rest: RMS deviation of the accelerometer from its moving mean below this (m/s^2)'
            type: number
            exclusiveMinimum: 0
          rest_max_rate_deg_s:
            description: 'rest: every axis of the moving-mean gyroscope below this (deg/s)'
            type: number
            exclusiveMinimum: 0
          rest_min_s:
            description: 'rest: shortest span (s)'
            type: number
            minimum: 0
          rest_bias_noise_deg_s_sqrt_s:
            description: 'rest: noise density of the bias observation (deg/s*sqrt(s))'
            type: number
            exclusiveMinimum: 0
          nogyro_attitude_walk_rad_sqrt_s:
            description: 'no gyroscope: attitude random-walk density (rad/sqrt(s))'
            type: number
            exclusiveMinimum: 0
          init_window_s:
            description: initial attitude from the mean gravity / field of this first span (s)
            type: number
            exclusiveMinimum: 0
          sigma_init_attitude_deg:
            description: initial attitude std (deg)
            type: number
            exclusiveMinimum: 0
          sigma_init_bias_rad_s:
            description: initial gyro-bias std (rad/s)
            type: number
            exclusiveMinimum: 0
          smooth:
            description: 'run the RTS backward pass (false: forward filter only) (bool)'
            type: boolean
      vqf:
        description: VQF (vqf package), for methods vqf_offline and vqf
        type: object
        additionalProperties: false
        required:
        - tau_acc_s
        - tau_mag_s
        - mag_dist_rejection
        - rest_bias_estimation
        - motion_bias_estimation
        properties:
          tau_acc_s:
            description: time constant of the inclination correction (s)
            type: number
            exclusiveMinimum: 0
          tau_mag_s:
            description: time constant of the heading correction (s)
            type: number
            exclusiveMinimum: 0
          mag_dist_rejection:
            description: magnetic disturbance rejection (bool)
            type: boolean
          rest_bias_estimation:
            description: gyroscope bias estimation at rest (bool)
            type: boolean
          motion_bias_estimation:
            description: gyroscope bias estimation in motion (bool)
            type: boolean
  benchmarks:
    description: 'The fusion benchmarks (BROAD, real smartphones with optical truth): reports/benchmarks/.'
    type: object
    additionalProperties: false
    required:
    - broad_dir
    - phone_dir
    - pointing_axis
    - aim_max_elevation_deg
    - methods
    - report_filters_variant
    - declination_deg
    - peers
    properties:
      broad_dir:
        description: folder whose *.mat BROAD trials are scored (path)
        type: string
        minLength: 1
      phone_dir:
        description: 'smartphone attitude benchmark in the upstream layout (Michel et al. 2017): every
          listed trial with its files is scored; no such folder: no phone benchmark (path)'
        type: string
        minLength: 1
      pointing_axis:
        description: device axis of the aiming columns (back camera) (unit vector)
        type: array
        items:
          type: number
        minItems: 3
        maxItems: 3
      aim_max_elevation_deg:
        description: 'aiming columns: samples whose true axis is within this of horizontal (deg)'
        type: number
        exclusiveMinimum: 0
        maximum: 90
      methods:
        description: our methods scored, on the calibrate stage's output (-)
        type: array
        items:
          enum:
          - report_ekf
          - smoother
          - vqf_offline
          - vqf
        minItems: 1
        uniqueItems: true
      report_filters_variant:
        description: also score report_ekf on the report's full pre-filtering (gyro high-pass on) (bool)
        type: boolean
      declination_deg:
        description: BROAD's ENU frame is aligned with the local magnetic field (deg)
        type: number
        minimum: -180
        maximum: 180
      peers:
        description: peer libraries scored on the raw streams when installed
        type: object
        additionalProperties: false
        required:
        - vqf_offline
        - vqf_online
        - imufusion
        - phone_own
        properties:
          vqf_offline:
            description: score VQF's offline filter (bool)
            type: boolean
          vqf_online:
            description: score VQF's online filter (bool)
            type: boolean
          imufusion:
            description: score imufusion's AHRS (bool)
            type: boolean
          phone_own:
            description: 'smartphone benchmark: score the phone''s own orientation (as logged) (bool)'
            type: boolean
