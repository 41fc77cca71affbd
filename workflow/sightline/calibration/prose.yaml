# Prose of the calibration reports (reports/calibration/<cal>/*.html), read by
# sightline.report.prose.prose("calibration", key, ...).

session: "session {session}"

magnetometer:
  page:
    title: "Magnetometer calibration: {session}"
    table: Per-axis mean and range (uT)
    method: >-
      Ellipsoid fit of the sweep (centre, radii, eigenvectors): hard-iron offset = centre
      (report Eq. 4-1), soft-iron correction W = V diag(r_ref / r) V^T with r_ref the
      geometric-mean radius; m_cal = W (m - offset). Rows as the report's Figures 4-2/4-4
      (uncalibrated), 4-6 (offset removed) and 4-8 (fully calibrated).
    # {offset}, {radii}: rounded to 3 decimals; the rest: fields of mag_calibration.json
    fit: >-
      Offset {offset} uT; radii {radii} uT; RMS residual of |m_cal| {rms_residual_uT:.3f} uT
      over {n_samples} samples.

gyroscope:
  # gyro_bias.json "span_note": where the bias was estimated
  span_note:
    still: longest still span of the log
    whole: no still span passed the thresholds; the whole log is used
  page:
    title: "Gyroscope calibration: {session}"
    table: Gyroscope bias
    # {start}, {end}: the span (s); the rest: fields of gyro_bias.json
    note: >-
      Bias = mean rate over {start:.2f}-{end:.2f} s ({span_note}); drift = integral of the
      rate over the whole {duration_s:.1f} s log, before and after removing the bias (report
      Figures 4-9..4-12).
