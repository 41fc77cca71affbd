# Sightline configuration. Every tunable of the pipeline lives here, with its unit.
# Validated against workflow/schemas/config.schema.json when the DAG is built.
# A session may override any section in its session.yaml under `params:` (same names).

paths:
  raw_dir: raw                    # folder of session folders (each with a session.yaml)
  intermediate_dir: intermediate  # stage artifacts (Parquet/JSON), per session
  reports_dir: reports            # CSV + HTML + PNG reports, index.html
  paper_values: data/paper_values.yaml  # the reference report's numbers, transcribed as data

zero_error:
  scenarios_file: data/zero_error_scenarios.yaml  # 2-D (Appendix A) and 3-D (Fig. 4-20..4-23) scenario tables
  max_error_2d_m: 1.0e-9          # acceptance bound on the 2-D zero-error intersection error, m
  max_forms_diff_m: 1.0e-9        # acceptance bound on |law-of-sines - linear-solve| 2-D solution, m

studies:                          # Monte Carlo studies of report Chapter 5 (+ CRLB / efficiency)
  chunks: 1                       # jobs each Monte Carlo study's draws are split into (whole blocks; results identical for any count), count
  mc2d_static:                    # Section 5.1.1, Figures 5-1..5-9
    seed: 5011                    # numpy Generator seed (fixed before any result was seen)
    iterations: 25000             # Monte Carlo draws per scenario
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    target_m: [200.0, 200.0]      # true target (east, north), m
    observer_a_m: [100.0, 200.0]  # observer A position, m
    heading_a_deg: 90.0           # A's heading, deg clockwise from +y (north)
    observer_b_m: [450.0, 450.0]  # observer B position, m
    heading_b_deg: -135.0         # B's heading, deg clockwise from +y
    observer_b_90deg_m: [200.0, 450.0]  # B's position in the 90-degree variant (Fig. 5-9), m
    heading_b_90deg_deg: 180.0    # B's heading in the 90-degree variant, deg clockwise from +y
    sigma_position_m: 2.5         # observer position noise per axis, m
    sigma_heading_deg: 1.0        # heading noise, deg
    histogram_bins: 80            # bins of the histograms, count
  mc2d_distance:                  # Section 5.1.2, Figures 5-10..5-16
    seed: 5012                    # numpy Generator seed
    iterations: 25000             # draws per (run, distance)
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    target_m: [200.0, 200.0]      # true target, m
    observer_b_m: [450.0, 450.0]  # observer B (fixed), m
    heading_a_deg: 90.0           # A's heading, deg clockwise from +y
    heading_b_deg: 225.0          # B's heading, deg clockwise from +y
    distance_start_m: 100.0       # first x-distance of A from the target, m
    distance_stop_m: 900.0        # last x-distance, m (inclusive)
    distance_step_m: 20.0         # step, m
    runs:                         # Figure 5-12: [sigma_position_m (m), sigma_heading_deg (deg)]
      - [2.5, 0.0]
      - [2.5, 0.5]
      - [2.5, 0.7]
      - [2.5, 1.0]
      - [2.5, 1.2]
      - [2.5, 1.5]
      - [2.5, 2.0]
      - [0.001, 0.0]
      - [0.001, 1.0]
      - [0.001, 1.2]
      - [0.001, 1.5]
      - [0.001, 2.0]
    figure_5_13_run: 4            # run drawn alone in Figure 5-13 (2.5 m, 1 deg), 1-based
  angle_sweep_2d:                 # Section 5.1.3, Appendix C, Figures 5-17..5-22
    seed: 5013                    # numpy Generator seed
    iterations: 25000             # draws per (distance, angle, variant)
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    target_m: [200.0, 200.0]      # true target, m
    observer_a_bearing_deg: 270.0 # direction of A seen from the target (B is rotated by the angle), deg
    angle_start_deg: 20.0         # first angle between observers, deg
    angle_stop_deg: 160.0         # last angle, deg (inclusive)
    angle_step_deg: 5.0           # step, deg
    distance_start_m: 25.0        # first observer-target distance, m
    distance_stop_m: 350.0        # last distance, m (inclusive)
    distance_step_m: 25.0         # step, m
    sigma_position_m: 2.5         # position noise per axis, m
    sigma_heading_deg: 1.0        # heading noise, deg
  covariance_mapping:             # Section 5.1.4, Figures 5-23/5-24 (uses the angle sweep's cloud)
    exclude_distances_m: [25.0]   # distances the report leaves out of its quoted range, m
  mc3d_static:                    # Section 5.2.1, Figure 5-25
    seed: 5021                    # numpy Generator seed
    iterations: 25000             # draws per scenario
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    sigma_position_m: [2.5, 2.5, 5.0]  # position noise (x, y, z), m
    sigma_yaw_deg: 2.5            # yaw (azimuth) noise, deg
    sigma_pitch_deg: 2.5          # pitch (elevation) noise, deg
    scenarios:                    # A, B: [x_m, y_m, z_m, yaw_deg (clockwise from +y), pitch_deg]
      - {name: "1", A: [0.0, 0.0, 0.0, 45.0, 0.0], B: [100.0, 0.0, 0.0, -45.0, 0.0]}
      - {name: "2", A: [10.0, 10.0, 10.0, 30.0, 0.0], B: [100.0, 10.0, 10.0, 0.0, 0.0]}
      - {name: "3", A: [10.0, 10.0, 10.0, 60.0, 0.0], B: [100.0, 10.0, 10.0, 0.0, 0.0]}
      - {name: "4", A: [0.0, 0.0, 0.0, 45.0, 0.0], B: [100.0, 0.0, 20.0, -45.0, 0.0]}
  mc3d_noise_sweep:               # Section 5.2.2, Figures 5-43..5-54 (only A noisy)
    seed: 5022                    # numpy Generator seed
    iterations: 25000             # draws per noise level
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    observer_a: [0.0, 0.0, 0.0, 45.0, 0.0]    # [x_m, y_m, z_m, yaw_deg, pitch_deg]
    observer_b: [100.0, 0.0, 0.0, -45.0, 0.0] # [x_m, y_m, z_m, yaw_deg, pitch_deg]
    level_start: 0.0              # first noise level (m for positions, deg for angles)
    level_stop: 10.0              # last noise level (inclusive)
    level_step: 0.1               # step
    sweeps: [xy_position_m, z_position_m, yaw_deg, pitch_deg]  # inputs of A swept one at a time
  mc3d_moving:                    # Section 5.2.3, Figures 5-55..5-62
    seed: 5023                    # numpy Generator seed
    iterations: 25000             # draws per (radius, angle, variant)
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    target_m: [200.0, 200.0, 0.0] # true target, m
    centre_bearing_deg: 270.0     # observers sit symmetric about this direction from the target, deg
    radius_start_m: 50.0          # first circle radius, m
    radius_stop_m: 350.0          # last radius, m (inclusive)
    radius_step_m: 50.0           # step, m
    angle_start_deg: 20.0         # first angle between observers, deg
    angle_stop_deg: 160.0         # last angle, deg (inclusive)
    angle_step_deg: 1.0           # step, deg
    sigma_position_m: [2.5, 2.5, 5.0]  # position noise (x, y, z), m
    sigma_yaw_deg: 1.0            # yaw noise, deg
    sigma_pitch_deg: 1.0          # pitch noise, deg
  efficiency:                     # beyond the report: weighted LS against the Cramer-Rao bound
    seed: 5031                    # numpy Generator seed
    iterations: 25000             # draws per configuration
    block_draws: 1000             # draws per random block (block b seeded SeedSequence(seed).spawn(n_blocks)[b]); like the seed it defines the draws, count
    target_m: [0.0, 0.0, 30.0]    # true target, m (3-D layouts; 2-D layouts use east/north)
    sigma_position_m: 2.5         # position noise per axis, m
    sigma_angle_deg: 1.0          # bearing (and elevation) noise, deg
    angles_deg: [20.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 160.0]  # angle between observers A and B, deg
    layouts:                      # observer j sits at ranges_m[j] from the target, bearing factor_j * angle + offset_j
      - {name: 2d_two_equal, dims: 2, ranges_m: [200.0, 200.0], bearing_factors: [0.0, 1.0], bearing_offsets_deg: [0.0, 0.0]}
      - {name: 2d_three_unequal, dims: 2, ranges_m: [100.0, 400.0, 250.0], bearing_factors: [0.0, 1.0, 0.5], bearing_offsets_deg: [0.0, 0.0, 180.0]}
      - {name: 3d_two_unequal, dims: 3, ranges_m: [100.0, 400.0], bearing_factors: [0.0, 1.0], bearing_offsets_deg: [0.0, 0.0]}
      - {name: 3d_three_unequal, dims: 3, ranges_m: [100.0, 400.0, 250.0], bearing_factors: [0.0, 1.0, 0.5], bearing_offsets_deg: [0.0, 0.0, 180.0]}
    efficient_angle_range_deg: [30.0, 150.0]  # angles over which the weighted RMSE must be within max_ratio of the bound, deg
    max_ratio: 1.03               # acceptance: rmse_weighted / crlb, dimensionless
  paper_comparison:               # reports/paper_comparison.{csv,html}
    ci_level: 0.95                # Monte Carlo interval level, probability
    ks_fit_max: 0.01              # KS distance below which a fitted distribution "fits", dimensionless
    mean_offset_tolerance_m: 0.5  # "centred on the truth": |mean - truth|, m
    bias_tolerance_m: 0.5         # position-error bias values, m
    fraction_tolerance: 0.01      # shares and relative increases (absolute), fraction
    angle_tolerance_deg: 5.0      # optimum angles, deg
    distance_tolerance_m: 25.0    # crossing distances, m
    rms_rel_tolerance: 0.02       # 3-D RMS values (beyond the Monte Carlo interval), fraction
    independence_rel_tolerance: 0.02  # "independent of distance": max relative spread over distances, fraction
    covariance_rel_tolerance: 0.05    # "closed form fairly accurate": max |MC - first order| / first order, fraction
    linearity_r2_min: 0.999       # "grows linearly": minimum R^2 of a straight-line fit, dimensionless
    exponent_tolerance: 0.3       # power-law exponent of "linear" growth (1 +- this), dimensionless
    covariance_diff_tolerance_m: 0.5  # covariance mapping differences, m
    zero_error_3d_tolerance_m: 0.01   # 3-D zero-error points vs the printed (4-decimal) values, m
    field_tolerance_rel: 0.5      # Chapter 6 values (simulated stand-in recordings), fraction

pose:                             # per observer: GPS track joined with the orientation stream
  interpolation: gps_at_orientation  # epochs: gps_at_orientation (orientation time line, GPS interpolated) | orientation_at_gps (one per GPS fix, orientation slerped)
  output_rate_hz: 10.0            # gps_at_orientation: epoch rate, Hz (0 = every orientation sample)
  gps_interpolation: linear       # gps_at_orientation: linear (between fixes, in ENU) | hold (latest fix)
  max_gps_age_s: 5.0              # epochs farther than this from a GPS fix are dropped, s
  default_gps_sigma_m: 2.5        # horizontal GPS sigma per axis for fixes without an accuracy, m
  accuracy_confidence: 0.68       # probability of a fix's accuracy circle (Android: 68 %), fraction
  vertical_sigma_factor: 1.5      # vertical GPS sigma / horizontal GPS sigma, dimensionless
  default_sigma_azimuth_deg: 2.2  # pointing azimuth sigma where the fusion gives none (vqf_offline, vqf), deg: hand-held, the median over the 13 phone training trials with aiming samples of the per-sample back-camera azimuth error about the trial mean (vqf_offline; reports/benchmarks/phone.csv aim_azimuth_std_deg; the smoother: 1.6)
  default_sigma_elevation_deg: 1.7  # pointing elevation sigma where the fusion gives none, deg: the median back-camera elevation RMS error of vqf_offline on the same trials (aim_elevation_rmse_deg)

pairing:                          # per session: which epochs of the observers belong together
  tolerance_s: 0.1                # largest gap between matched epochs (session.yaml pairing_tolerance_s overrides), s

intersection:                     # per session: lines of sight -> target estimates
  methods: [2d, ls3d, ls3d_weighted]  # 2d (report's law of sines), ls3d (3-D least squares), ls3d_weighted (inverse-variance weights)
  positions: [gps, surveyed]      # observer positions: gps (poses) and/or surveyed (tape measure, needs target + surveyed)
  min_angle_deg: 10.0             # lines closer to parallel than this are flagged near_parallel and excluded, deg
  surveyed_sigma_m: 0.1           # standard deviation of a surveyed (tape-measure) position per axis, m

metrics:                          # per session and summary: error statistics and figures
  cep_levels: [0.5, 0.95]         # CEP probabilities (columns cep50_m, cep95_m), fraction
  ellipse_confidence: 0.95        # probability inside the error ellipses drawn in the figures, fraction
  uncertainty:                    # errors that do not average out over a session: the 95 % ellipse of the mean estimate (docs/field_tests.md)
    gps_bias_sigma_m: 2.9         # slow GPS offset of each observer per horizontal axis, not divided by the fixes (report Figs. 6-2/6-3: mean offset 3.6 m = sigma sqrt(pi/2)), m
    heading_bias_sigma_deg: 1.42  # heading bias of a hand-held phone left after magnetometer calibration, deg: fitted (with k below) on the 13 phone training trials with aiming samples, mean back-camera azimuth error per trial, widened for 13 trials (scripts/fit_heading_prior.py); leave-one-trial-out its 95 % interval holds 12 of 13 trials (docs/fusion.md "The heading prior"); was 1.5 (0.5 uT residual on a 20 uT horizontal field)
    heading_bias_per_disturbance: 0.070  # growth of that prior with the magnetic disturbance the fusion saw, sqrt(sigma^2 + (this s)^2), s the heading-error scale of the field norm and dip against the WMM (sightline.fusion.disturbance; about 1-4 deg outdoors, 6-11 in the benchmark room, 80-125 near its magnets); fitted with the line above, deg/deg
    heading_bias_uncalibrated_sigma_deg: 20.0  # the same without a magnetometer calibration session (hard iron of tens of uT), deg
    max_batches: 20               # batches of epochs the scatter of the mean (batch means) starts from; halved while the batch means are serially correlated, count
    min_batches: 5                # fewest batches the halving stops at (k = 4 would need the 2-D quantile 57 instead of 6.0), count
    batch_test_level: 0.10        # one-sided level of the test for positive lag-1 correlation of the batch means (a missed correlation costs coverage, a needless merge only width), fraction

validation:                       # ingest + validate stages: what a usable log is (README "Validation")
  required_streams:               # streams each session kind needs (acc, gyr, mag, gps, ori); gyr optional for field tests
    field_test: [acc, mag, gps]     # streams a field test needs, -
    magnetometer_sweep: [mag]       # streams a magnetometer sweep needs, -
    gyro_stationary: [gyr]          # streams a stationary gyroscope log needs, -
    gps_static: [gps]               # streams a GPS-on-a-marker log needs, -
  min_samples:                    # fewest finite samples of a required stream inside window_s, count
    acc: 50                         # accelerometer, count
    gyr: 50                         # gyroscope, count
    mag: 50                         # magnetometer, count
    gps: 1                          # GPS fixes, count
    ori: 1                          # rotation-vector samples, count
  acc_norm_min_mps2: 1.0          # accelerometer |a| below this is rejected (free fall / dead sensor), m/s^2
  acc_norm_max_mps2: 80.0         # |a| above this (beyond an 8 g full scale) is rejected, m/s^2
  gyro_max_rad_s: 35.0            # gyroscope |w| above this (2000 deg/s full scale) is rejected, rad/s
  mag_min_uT: 10.0                # magnetometer |m| below this is rejected, microtesla
  mag_max_uT: 200.0               # |m| above this is rejected (Earth 25..65 uT plus hard iron), microtesla
  lat_range_deg: [-90.0, 90.0]    # accepted GPS latitudes, degrees
  lon_range_deg: [-180.0, 180.0]  # accepted GPS longitudes, degrees
  alt_range_m: [-500.0, 9000.0]   # accepted GPS altitudes (NaN altitude is kept), metres
  reject_null_island: true        # drop fixes at exactly lat = lon = 0 (a receiver's "no fix"), bool
  reject_gps_outliers: true       # drop GPS fixes far from the others or implying an impossible speed (docs/validation.md), bool
  gps_outlier_spread_k: 5.0       # a fix farther from the median fix than k robust spreads (per-axis 1.4826 MAD) is an outlier, dimensionless
  gps_outlier_floor_m: 50.0       # ... unless it is within this distance of the median fix, metres
  gps_max_speed_mps: 3.0          # a fix implying a faster move from the previous accepted fix is an outlier (a brisk walk), m/s
  gps_jitter_factor: 3.0          # speed check allowance: this many times the two fixes' accuracy radii in quadrature, dimensionless
  gps_default_accuracy_m: 7.5     # accuracy radius (68 %) assumed for fixes that report none (Sensor Fusion logs), metres
  ori_norm_tolerance: 0.05        # rotation-vector quaternion rejected when | |q| - 1 | exceeds this, dimensionless
  max_nan_fraction: 0.5           # a required stream with a larger fraction of NaN rows is not usable, fraction
  gap_threshold_s: 0.5            # inertial streams: a step between samples longer than this is a gap, s
  gps_gap_threshold_s: 5.0        # GPS: a step between fixes longer than this is a gap, s
  clock_disagreement_s: 2.0       # streams whose first/last stamps differ by more than this disagree, s
  correct_power_of_two_offsets: true   # shift a stream offset by exactly 2^k s (within the above) back, bool
  power_of_two_min_exponent: 10   # smallest k of an offset 2^k s that is corrected (2^10 s = 17 min), exponent
  foreign_time_base: fail         # a stream on Unix time in a boot-time log (or reverse): fail | align_start
  max_gaps_listed: 20             # longest gaps listed per stream in validation.json, count
  kind_overrides:                 # per session kind, limits replacing the ones above (same keys and units)
    magnetometer_sweep:           # raw sweep readings include the hard-iron offset, which can nearly cancel the Earth's field
      mag_min_uT: 1.0             # so only near-zero readings (a dead sensor) are rejected, microtesla
    gps_static:                   # the phone lies still on the marker
      gps_max_speed_mps: 0.5      # a move faster than a slow drift (beyond the jitter allowance) is an outlier, m/s

limits:                           # what one session's input may cost (docs/reliability.md "Limits"); over a limit, the session fails alone
  log_max_bytes: 2000000000       # largest content of one log file after gzip decompression, checked while streaming, bytes
  line_max_bytes: 4096            # longest line of a log, checked while streaming before any reader sees it, bytes
  stage_timeout_min: 15.0         # wall-clock limit of a stage reading a session's raw input (ingest, validate; run in a child process), min
  stage_memory_max_mb: 8000.0     # resident-memory limit of such a stage, watched in its child process (a valid 2 GB log needs about 6 GB), MB
  session_yaml_max_bytes: 1000000 # largest session.yaml read (when the workflow is planned), bytes
  observers_max_count: 16         # most observers of one field test (each is a chain of jobs to plan), count

calibration:                      # calibrate stage (report Section 4.1): per observer of every field test, and the calibration sessions
  resample_hz: null               # rate of the common acc/gyr/mag time grid, Hz; null = the accelerometer's median rate
  zero_phase: true                # Butterworth filters forward-backward (true, zero phase) or causal (false), bool
  lowpass:                        # accelerometer + magnetometer low-pass (report: 4th order, 25 Hz)
    enabled: true                 # apply it, bool
    order: 4                      # Butterworth order, count
    cutoff_hz: 25.0               # cut-off frequency, Hz (must be below half the grid rate)
  highpass_gyro:                  # gyroscope high-pass (report: 4th order, 0.001 Hz); off: it removes real slow rotation (README "Fusion")
    enabled: false                # apply it, bool
    order: 4                      # Butterworth order, count
    cutoff_hz: 0.001              # cut-off frequency, Hz
  magnetometer:                   # hard/soft-iron calibration of magnetometer_sweep sessions (ellipsoid fit)
    reference: mean_radius        # corrected field strength: mean_radius (geometric mean of the radii) | unit, -
    min_samples: 100              # fewest sweep samples accepted, count
    min_radius_ratio: 0.2         # smallest / largest ellipsoid radius accepted (sweep coverage), fraction
  gyro_bias:                      # gyroscope bias subtracted before fusion
    source: auto                  # auto (gyro_stationary session named in session.yaml, else a still span of the log) | calibration | still | none
    still_window_s: 1.0           # moving window of the still-span detector, s
    still_min_s: 2.0              # shortest still span used, s
    still_gyro_std_rad_s: 0.02    # still: every gyroscope axis' moving std below this, rad/s
    still_acc_std_mps2: 0.1       # still: moving std of |a| below this, m/s^2

fusion:                           # fuse stage: orientation per sample (quaternion device->ENU, true north) and pointing angles
  method: smoother                # report_ekf (report Section 4.1, Eq. 4-2..4-22) | smoother (error-state KF + RTS) | vqf_offline | vqf (VQF offline / real-time; no covariance: pointing sigmas from pose.default_sigma_*); default: the best under leave-one-trial-out on both benchmarks
  default_pointing_axis: [0.0, 0.0, -1.0]  # device-frame pointing axis when session.yaml gives none (back camera), unit vector
  declination_fallback_deg: null  # declination when session.yaml has none and WMM cannot be used (no GPS or no date), deg east; null = error
  report_ekf:                     # the report's EKF
    noise: estimate               # estimate (variances over the log's still span, else the values below) | given
    sigma_acc_mps2: [0.05, 0.05, 0.05]     # accelerometer noise std per axis (Eq. 4-12), m/s^2
    sigma_mag_uT: [0.5, 0.5, 0.5]          # magnetometer noise std per axis (Eq. 4-12), uT
    sigma_gyro_rad_s: [0.005, 0.005, 0.005]  # gyroscope noise std per axis (Eq. 4-12), rad/s
    nogyro_attitude_walk_rad_sqrt_s: 0.05  # no gyroscope: attitude random-walk density, rad/sqrt(s)
    eps_reg: 1.0e-12              # regularisation added to P^- + R before solving (it is singular along q), -
  smoother:                       # error-state Kalman filter with gyro-bias states, forward + RTS backward (docs/fusion.md)
    # How these values were chosen: by hand while the method was developed on the 28 training trials of both
    # benchmarks (12 BROAD, 16 phones); a seeded random search of 160 other settings of the 13 noise, gate and rest
    # keys (scripts/tune_fusion.py, reports/benchmarks/tuning/) found none better. Leave-one-trial-out over the 28:
    # phones 3.89 deg mean total RMSE (VQF offline 5.19), BROAD 1.47 (VQF offline 1.61): docs/fusion.md "Tuning".
    node_rate_hz: 50.0                     # rate of the covariance and measurement updates; the gyroscope is integrated at the full rate between them (0: every sample), Hz
    gyro_noise_rad_s_sqrt_hz: 0.002        # angle random walk of the gyroscope, rad/s/sqrt(Hz)
    gyro_bias_rw_rad_s2_sqrt_hz: 1.0e-5    # gyroscope-bias random walk, rad/s^2/sqrt(Hz)
    acc_lp_tau_s: 3.0                      # gravity: time constant of the low-pass in the gyroscope's frame that averages linear acceleration out (0: the accelerometer's own direction), s
    acc_lp_rebias_deg_s: 1.0               # gravity: smooth again without the estimated gyro bias (and filter again) when its mean exceeds this on an axis (an uncalibrated gyroscope; the phones' 0.2-0.5 deg/s left after calibration gain nothing from it); 0 = never, deg/s
    acc_noise_rad_sqrt_s: 0.012            # gravity-direction noise density, rad*sqrt(s) (time constant = this / gyro noise, s)
    acc_deviation_noise_rad_sqrt_s_per_mps2: 0.0  # extra gravity-direction noise density per m/s^2 of the moving RMS of |a| - g, rad*sqrt(s)/(m/s^2)
    acc_deviation_window_s: 1.0            # window of the moving RMS of |a| - g, s
    acc_gate_mps2: 20.0                    # skip the accelerometer where that moving RMS exceeds this, m/s^2
    heading_noise_deg_sqrt_s: 2.4          # magnetometer-heading noise density, deg*sqrt(s)
    mag_gate_window_s: 1.0                 # averaging window of the magnetic-disturbance test, s
    mag_norm_gate_uT: 2.5                  # disturbance gate on the window mean of |m| - the recording's most common |m|, uT
    mag_dip_gate_deg: 4.0                  # ... and on the window mean of the dip (against the smoothed gravity) - its most common value, deg
    mag_gate_mad_factor: 5.0               # ... gates widened to this many robust sigmas of the window means (noisy sensors), count
    mag_gate_max_factor: 2.0               # ... but never beyond this many times the gates, count
    mag_soft_gate: true                    # inside the gates the heading noise grows with the deviations, bool
    mag_lag: auto                          # magnetometer delay behind the gyroscope: auto (estimated from the data) or a number, s
    mag_max_lag_s: 0.05                    # search range of the automatic delay, s
    mag_tilt_coupling: true                # full heading linearisation (the magnetometer also informs tilt), bool
    mag_span_offsets: true                 # re-admit disturbed spans explained by a constant device-frame offset (attached magnet), bool
    mag_span_min_s: 3.0                    # ... spans at least this long, s
    mag_span_min_spread: 0.02              # ... with field directions spread at least this much (1 - mean resultant length), -
    rest_detection: true                   # at rest the moving-mean gyroscope observes its bias, bool
    rest_window_s: 1.0                     # rest: moving window, s
    rest_gyro_deg_s: 2.0                   # rest: RMS deviation of the gyroscope from its moving mean below this, deg/s
    rest_acc_mps2: 0.5                     # rest: RMS deviation of the accelerometer from its moving mean below this, m/s^2
    rest_max_rate_deg_s: 2.0               # rest: every axis of the moving-mean gyroscope below this, deg/s
    rest_min_s: 1.5                        # rest: shortest span, s
    rest_bias_noise_deg_s_sqrt_s: 0.1      # rest: noise density of the bias observation, deg/s*sqrt(s)
    nogyro_attitude_walk_rad_sqrt_s: 0.05  # no gyroscope: attitude random-walk density, rad/sqrt(s)
    init_window_s: 0.5                     # initial attitude from the mean gravity / field of this first span, s
    sigma_init_attitude_deg: 10.0          # initial attitude std, deg
    sigma_init_bias_rad_s: 0.02            # initial gyro-bias std, rad/s
    smooth: true                           # run the RTS backward pass (false: forward filter only), bool
  vqf:                            # VQF (Laidig & Seel 2023, vqf package) for methods vqf_offline and vqf: its published defaults, not tuned
    tau_acc_s: 3.0                         # time constant of the inclination correction, s
    tau_mag_s: 9.0                         # time constant of the heading correction, s
    mag_dist_rejection: true               # magnetic disturbance rejection, bool
    rest_bias_estimation: true             # gyroscope bias estimation at rest, bool
    motion_bias_estimation: true           # gyroscope bias estimation in motion, bool

benchmarks:                       # reports/benchmarks/{broad,phone}.{csv,html,png} (docs/fusion.md)
  broad_dir: tests/data/broad     # folder whose *.mat BROAD trials are scored (the two shipped ones; ../shared/data/broad holds the 12 training trials)
  phone_dir: ../shared/data/phone_attitude  # smartphone benchmark in the upstream layout (Michel et al. 2017; 16 training trials there); no such folder: no phone benchmark, path
  pointing_axis: [0.0, 0.0, -1.0] # device axis of the aiming columns (back camera), unit vector
  aim_max_elevation_deg: 60.0     # aiming columns: samples whose true axis is within this of horizontal, deg
  methods: [report_ekf, smoother] # our methods scored, on the calibrate stage's output
  report_filters_variant: true    # also score report_ekf on the report's full pre-filtering (gyro high-pass on), bool
  declination_deg: 0.0            # BROAD's ENU frame is aligned with the local magnetic field, deg
  peers:                          # peer libraries scored on the raw streams when installed, bool each
    vqf_offline: true               # VQF offline filter, bool
    vqf_online: true                # VQF online filter, bool
    imufusion: true                 # imufusion AHRS, bool
    phone_own: true                 # smartphone benchmark: the phone's own orientation as logged, bool

planning:                         # plans of field tests: raw/<name>/plan.yaml -> reports/plans/<name>/ (docs/planning.md)
  scatter:                        # expected epoch scatter of the heading about a session's mean, per plan conditions.holding
    hand_held:                    # measured: scripts/fit_plan_scatter.py on the smartphone benchmark's undisturbed hand-held aiming trials (AR, Phoning; 3 trials), back-camera azimuth error less the trial mean, fusion.method smoother; median over trials
      sigma_deg: 0.69             # standard deviation of the heading noise (trials 0.66, 0.69, 0.97), deg
      correlation_s: 4.3          # integrated correlation time, var(mean over T) = sigma^2 2 tau / T, by 20 s batch means (trials 1.2, 4.3, 4.8), s
    tripod:                       # NOT measured (the benchmark has no tripod trial; the bundled tripod tests are simulated): assumed, a third of the hand-held noise with the same correlation
      sigma_deg: 0.23             # standard deviation of the heading noise, deg
      correlation_s: 4.3          # integrated correlation time, s
  resolution_m: 10.0              # grid spacing of the search when the plan gives none, m
  refine_cells: 5                 # the best cells of the grid refined, each on a grid 10 times finer over its neighbours, count
  best_placements: 3              # placements listed in the table (the best, then the next distinct ones), count
  max_grid_points: 1000000        # largest search grid (a plan asking for more fails, naming resolution_m), count
  min_range_m: 2.0                # candidate placements closer to the target than this are left out, m
  area_samples: 9                 # target points of an area the search scores each placement on (its worst); the table reports the worst and median over 20 times as many, count
  duration_s: 60.0                # recording length when the plan's conditions give none, s
  contour_levels_m: [2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 50.0, 75.0, 100.0, 150.0, 200.0]  # predicted 95 % semi-major axes drawn as contours (those inside the map's range), m
