# Default error magnitudes of the field-test simulator (sightline.simulate).
# A scenario overrides any key: session-wide under `phone:`, per recording in the recording's
# own sections (same names). Sources: the reference report (Section 2.2 Figure 2-17, Section 4.1
# Figures 4-1..4-4, Section 6.2 Figures 6-2/6-3) and data/paper_values.yaml; where the report
# gives no number the value is marked "assumed" with the reason.

phone:
  seed: 2018                      # seed of the phone's own turn-on biases (one Galaxy J7 for every test)

accelerometer:
  rate_hz: 100.0                  # sampling rate, Hz (Galaxy J7-like; must exceed 50 Hz for the 25 Hz low-pass)
  noise_density_mg_rthz: 1.225    # white noise density, mg/sqrt(Hz); Fig. 2-17 range 0.25-2.2, midpoint
  bias_sigma_mg: 19.8             # per-axis turn-on bias of the phone, mg (1 sigma); Fig. 2-17 14.3-25.3, midpoint
  bias_change_sigma_mg: 1.0       # per-recording change of that bias, mg (assumed)
  resolution_mps2: 0.009576807    # output step, m/s^2 (12-bit, +-2 g: 9.80665/1024; Samsung-like)

gyroscope:
  rate_hz: 100.0                  # sampling rate, Hz
  noise_density_dph_rthz: 126.0   # white noise density, deg/h/sqrt(Hz); Fig. 2-17 range 36-216, midpoint
  bias_sigma_dps: 0.3             # per-axis turn-on bias of the phone, deg/s (assumed: Fig. 4-9's values are not in the text)
  bias_instability_dph: 27.9      # per-recording bias change, deg/h (1 sigma); Fig. 2-17 in-run bias 21.96-33.84, midpoint
  earth_rate: true                # add the Earth's rotation (7.29e-5 rad/s) to the body rate
  resolution_rad_s: 0.00026632    # output step, rad/s (16-bit at +-500 deg/s)

magnetometer:
  rate_hz: 100.0                  # sampling rate, Hz
  hard_iron_uT: [31.4669, 12.3527, -43.1674]   # the phone's offset, uT, device axes: mean of the clean sweep, Fig. 4-2
  soft_iron: [[1.0, 0.0, 0.0], [0.0, 0.9844, 0.0], [0.0, 0.0, 0.9871]]  # 3x3 scale matrix: ratios of the clean sweep's ranges, Fig. 4-2
  hard_iron_change_sigma_uT: 0.5  # per-recording change of the offset, uT (assumed)
  noise_uT: 0.4                   # white noise per axis, uT (assumed: Fig. 2-17 gives none for the magnetometer)
  disturbance_sigma_uT: 0.3       # slowly varying local field anomaly per ENU axis, uT (assumed)
  disturbance_tau_s: 30.0         # its correlation time, s (assumed)
  resolution_uT: 0.15             # output step, uT (AK8963 16-bit, the Galaxy S4 part of Fig. 2-17)
  interference: none              # none | speaker: an audio speaker held near the phone (Section 4.1)
  speaker_hard_iron_uT: [17.3791, 12.3527, -43.1674]  # total offset with the speaker: mean of Fig. 4-4
  speaker_range_ratio: [1.8458, 1.7382, 1.2466]     # Fig. 4-4 range / Fig. 4-2 range per axis (190.125/103.005, ...)
  speaker_coupling: [0.15, 0.10, -0.08]             # off-diagonal xy, xz, yz of the speaker's soft iron (assumed; the "egg" of Fig. 4-3)

gps:
  rate_hz: 1.0                    # fix rate, Hz
  first_fix_s: 1.2                # time of the first fix after the log starts, s (warm receiver, Section 6.2)
  bias_sigma_m: [2.9, 2.9, 5.0]   # constant offset per recording, E/N/U 1 sigma, m: E|offset| = 3.6 m, the mean of Figs. 6-2 (2.9 m) and 6-3 (4.4 m); U assumed
  bias_enu_m: null                # explicit offset [E, N, U], m (overrides the random draw)
  sigma_range_m: [0.26, 1.1]      # per-axis (E, N) sigma of one recording drawn uniformly in this range, m (Figs. 6-2, 6-3)
  sigma_enu_m: null               # explicit per-axis sigma [E, N, U], m (overrides the draw)
  vertical_sigma_factor: 2.0      # U sigma / mean horizontal sigma (assumed)
  wander_tau_s: 30.0              # correlation time of the slowly varying part, s (assumed)
  white_fraction: 0.3             # share of the variance that is white (fix to fix), the rest wanders
  hold_prob: 0.15                 # probability a fix repeats the previous position exactly (stationary receivers do)

handheld:                         # a user holding the phone up to aim it
  sway_sigma_deg: 0.7             # slow aiming wander per axis, deg (issue: tremor ~0.5-1 deg)
  sway_cutoff_hz: 0.6             # its bandwidth, Hz
  tremor_sigma_deg: 0.05          # physiological tremor per axis, deg
  tremor_band_hz: [8.0, 12.0]     # its band, Hz
  roll_sigma_deg: 3.0             # constant roll of the held phone about its pointing axis, deg
  position_sway_m: 0.01           # hand/body sway per axis, m
  position_cutoff_hz: 0.5         # its bandwidth, Hz
  height_m: 1.45                  # phone height above the ground, m (eye level of a standing user)
  raise_s: 3.0                    # time to raise the phone into the aim at the start (and lower it at the end), s

tripod:                           # phone clamped on a 5-ft tripod
  jitter_sigma_deg: 0.03          # residual angular jitter per axis (wind, clamp), deg (issue: sub-0.1 deg)
  jitter_cutoff_hz: 1.0           # its bandwidth, Hz
  mount_tilt_sigma_deg: 0.3       # levelling / roll error of the mount, deg
  height_m: 1.524                 # phone height above the ground, m (5 ft, Section 6.1)
  touch_s: 1.5                    # the user touches the phone to start/stop logging: disturbed span at each end, s
  touch_sigma_deg: 0.5            # size of that disturbance, deg

walk:                             # observer A of the dynamic test (Section 6.3)
  speed_mps: 0.6                  # walking speed ("moving slowly"), m/s (assumed)
  turn_fraction: 0.75             # A walks this fraction of the way toward B's position, then back (assumed)
  pause_s: 4.0                    # standing still at the start, at the turn and at the end, s
  step_hz: 1.8                    # step frequency, Hz
  bounce_m: 0.025                 # vertical bounce amplitude, m
  lateral_m: 0.015                # lateral sway amplitude (at half the step frequency), m
  step_tilt_deg: 0.8              # phone tilt oscillation with each step, deg
  sway_sigma_deg: 1.5             # aiming wander while walking, deg

log:                              # Sensor Fusion app log realism (formats.md section 1)
  time_base: boot                 # boot (ms since boot) | unix (ms since 1970; GPS-only logs)
  start_utc: "2018-08-20T14:00:00Z"  # wall-clock start of a unix-time log
  boot_age_range_s: [3600.0, 200000.0]  # uptime of the phone at the start of the log, drawn uniformly, s
  jitter_ms: 0.6                  # sample interval jitter (1 sigma), ms
  drop_prob: 0.003                # probability a sample is missing (interval doubles)
  nan_fraction: 0.02              # fraction of IMU samples logged as NaN (Section 4.1: ~2%)
  nan_burst_mean: 3.0             # mean length of a NaN burst, samples
  dup_stamp_prob: 0.002           # probability an IMU sample repeats the previous stamp of its tag
  dup_line_prob: 0.0005           # probability a line is written twice (exact duplicate)
  latency_ms: {ACC: [1.0, 6.0], GYR: [1.0, 6.0], MAG: [1.0, 12.0], GPS: [20.0, 250.0]}  # delivery delay range per tag (reorders lines across tags), ms
  truncate_last_line: false       # cut the last line short (an app killed mid-write)
  acc_clock_offset_ms: 0          # add to every ACC stamp (fault injection: e.g. 131072000 = 2^17 s)
