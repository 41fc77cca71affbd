# Page prose of the studies family (reports/simulations/*.html, reports/validation/*.html):
# page titles, table captions, notes and figure titles, in whole sentences, one key per study.
# Placeholders {name} are filled by sightline.report.prose.prose (str.format); the values are
# named in the code that picks the key (sightline.studies.pages, sightline.studies.figures).

mc2d_static:
  title: 2-D static scenario Monte Carlo (report Section 5.1.1)
  table: Intersection cloud statistics
  notes:
    - >-
      {iterations} draws, seed {seed}; position noise {sigma_position_m} m per axis, heading
      noise {sigma_heading_deg} deg (0 in the zero-orientation variants). sigma: standard
      deviation about the cloud mean (report's definition); sigma_m = sqrt(sigma_x^2 +
      sigma_y^2); mean_radial_m: the report's 'RMS error' d of Eq. 5-1, averaged. *_se_m: Monte
      Carlo standard errors. ks_*: Kolmogorov-Smirnov distance to the fitted Gaussian /
      Rayleigh distribution.
    - >-
      sigma_predicted_m: first-order (Jacobian) propagation; crlb_rmse_m: Cramer-Rao bound
      (identical for two observers in 2-D: the intersection is efficient to first order).
  figures:
    cloud: "Static scenario: intersection cloud (Fig. 5-4)"
    x_hist: Intersection x (Fig. 5-5)
    y_hist: Intersection y (Fig. 5-6)
    radial_hist: Radial error, static scenario (Fig. 5-7)
    radial_zero_orientation: Radial error, no orientation error (Fig. 5-8)
    radial_zero_orientation_90deg: >-
      Radial error, no orientation error, 90 deg between observers (Fig. 5-9)

mc2d_distance:
  title: 2-D varying distance Monte Carlo (report Section 5.1.2)
  tables:
    runs: Runs of Figure 5-12 (selected distances; all in mc2d_distance.csv)
    bias: Position-error bias (all in mc2d_distance_bias.csv)
  notes:
    - >-
      bias_m = mean radial error of a run with position noise minus that of the run with ~0
      position noise and the same heading noise; the two runs share their draws (common random
      numbers), so bias_se_m is the SE of a paired difference.
  figures:
    first: Distance vs mean radial error (Fig. 5-13)
    all: Distance vs mean radial error, all runs (Fig. 5-14)
    bias: Mean radial error position bias (Fig. 5-15)
    share: Position bias share of the mean radial error (Fig. 5-16)

angle_sweep_2d:
  title: 2-D distance and angle sweep (report Section 5.1.3, Appendix C)
  table: Selected rows (all in angle_sweep_2d.csv)
  notes:
    - >-
      mean_radial_m is the report's 'mean RMS error' (mean of Eq. 5-1). Dashed lines: the mean
      radial error of a Gaussian estimator at the Cramer-Rao bound. n_excluded: solutions
      behind an observer or from parallel lines, left out of the statistics.
  figures:
    angle_axis: angle between observers, deg
    both: Mean radial error, both (Fig. 5-19)
    position_only: Mean radial error, position only (Fig. 5-20)
    orientation_only: Mean radial error, orientation only (Fig. 5-21)
    compare: Only position error (bold) and only orientation error (Fig. 5-22)
    overlay: position error only

covariance_mapping:
  title: Covariance mapping (report Section 5.1.4)
  tables:
    two_d: 2-D, selected rows (all in covariance_mapping.csv)
    three_d: 3-D static scenarios (moving grid in covariance_mapping_3d.csv)
  notes:
    - >-
      2-D: diff_m = sigma_mc - sigma_predicted ranges from {in_range_min:.4f} to
      {in_range_max:.4f} m over the distances the report quotes (excluding
      {exclude_distances_m} m); over all: {all_min:.4f} .. {all_max:.4f} m.
    - >-
      sigma = sqrt(sigma_x^2 + sigma_y^2 [+ sigma_z^2]) of the cloud; the prediction is J S J^T
      with the analytic Jacobian (sightline.uncertainty).
  figures:
    predicted: Expected (first-order) sigma (Fig. 5-23)
    diff: Actual - expected sigma (Fig. 5-24)
    three_d: "3-D: (Monte Carlo - first-order) / first-order sigma"

mc3d_static:
  title: 3-D static scenarios (report Section 5.2.1)
  table: Per-axis RMS about the zero-error point
  notes:
    - >-
      {iterations} draws, seed {seed}; position noise {sigma_position_m} m, yaw and pitch noise
      {sigma_yaw_deg} / {sigma_pitch_deg} deg on both observers, as the report states.
      rel_diff_*: reproduced / report - 1. The first-order prediction (sigma_*_predicted_m)
      agrees with the Monte Carlo within ~3 %, so the differences to the report in scenarios 2
      and 3 are not Monte Carlo noise (see the README results section).
  figure: "3-D static scenario {name}: error PDFs (cf. Figs 5-29/5-30)"

mc3d_noise_sweep:
  title: 3-D noise-input sweeps (report Section 5.2.2)
  table: Selected levels (all in mc3d_noise_sweep.csv)
  notes:
    - >-
      Only observer A is noisy; B is exact. The bound then credits B with infinite precision
      (an estimator that trusts B completely is exact along B's perpendicular plane), so it
      sits far below the unweighted least squares wherever B alone fixes an axis.
  figures:
    xy_position_m:
      title: Monte Carlo RMS, X Y noise (Fig. 5-48)
      axis: observer A x and y position noise sigma, m
    z_position_m:
      title: Monte Carlo RMS, Z noise (Fig. 5-50)
      axis: observer A z position noise sigma, m
    yaw_deg:
      title: Monte Carlo RMS, Yaw noise (Fig. 5-52)
      axis: observer A yaw noise sigma, deg
    pitch_deg:
      title: Monte Carlo RMS, Pitch noise (Fig. 5-54)
      axis: observer A pitch noise sigma, deg

mc3d_moving:
  title: 3-D moving observers (report Section 5.2.3)
  table: Selected angles (all in mc3d_moving.csv)
  notes:
    - >-
      Observers on circles of radius {radius_start_m:g}..{radius_stop_m:g} m about the target,
      symmetric about bearing {centre_bearing_deg:g} deg, angle between them
      {angle_start_deg:g}..{angle_stop_deg:g} deg in {angle_step_deg:g} deg steps; {iterations}
      draws each.
  figures:
    angle_axis: angle between observers (intersection angle), deg
    both: 3-D moving observers, both (Fig. 5-59)
    location_only: 3-D moving observers, location only (Fig. 5-60)
    orientation_only: 3-D moving observers, orientation only (Fig. 5-61)
    compare: Location-error lower bound (bold) on the full error (Fig. 5-62)
    overlay: location error only

efficiency:
  title: "Efficiency: weighted least squares against the Cramer-Rao bound"
  table: Efficiency per configuration
  notes:
    - >-
      Weighted RMSE / bound over {lo:g}-{hi:g} deg: {weighted_min:.4f} .. {weighted_max:.4f}
      (acceptance <= {max_ratio}); unweighted: {unweighted_min:.4f} .. {unweighted_max:.4f}.
      {n_meeting} of {n_in_range} configurations meet the acceptance.
    - >-
      Two observers in 2-D: the intersection is exactly determined, weights change nothing, and
      it is already efficient. Ratios slightly below 1 are Monte Carlo noise (see *_se_m) and
      second-order effects; the bound holds for unbiased estimators.
    - >-
      Layouts: {layout_names}; position noise {sigma_position_m} m per axis, angle noise
      {sigma_angle_deg} deg (azimuth and elevation); {iterations} draws, seed {seed}.

zero_error_2d:
  title: 2-D zero-error validation
  table: 2-D zero-error validation (report Section 4.2, Appendix A)
  subtitle: target ({x:g} m, {y:g} m)
  notes:
    - >-
      <b>{verdict}</b>: largest error with the angles derived from the positions and the target
      (Eq. 4-23 with atan2, Eq. 4-24): {max_error:.3e} m (bound {max_error_2d_m:g} m); largest
      distance between the law-of-sines (Eq. 2-1..2-15) and the linear-solve solutions:
      {max_forms:.3e} m (bound {max_forms_diff_m:g} m).
    - >-
      With the angles as printed in Appendix A (4 decimals) the error is {printed_min:.1e} to
      {printed_max:.1e} m ({n_exact} scenario(s) with exact inputs: 0): the rounding of the
      printed inputs, not the algorithm. The report states errors of at most {reported} m,
      which its printed inputs cannot reproduce.
    - >-
      Angles: theta counter-clockwise from +x (Appendix A); the CSV also carries the heading
      from +y (Eq. 4-24). status: 'ok', or which observer the solution lies behind.
  scenario: "Scenario {scenario}: {note}"
  not_reported: n/a

zero_error_3d:
  title: 3-D zero-error validation
  table: 3-D zero-error validation (report Section 4.3, Appendix B)
  subtitle: least-squares intersection vs the report's MATLAB values
  notes:
    - >-
      <b>{verdict}</b>: {matches} of {n} least-squares points (Eq. 2-16..2-32, Moore-Penrose
      pseudo-inverse) equal the report's MATLAB values to the decimals printed; largest
      coordinate difference {max_abs:.2e} m (the printed values are rounded to 0-4 decimals).
    - >-
      Line of sight u = (cos p sin yaw, cos p cos yaw, sin p): yaw clockwise from +y (+x = 90
      deg), pitch up. dist_to_A_m / dist_to_B_m: perpendicular distance from the point to each
      line; equal for two lines, as the report checks (Section 4.3); zero where the lines truly
      intersect (scenarios {meeting}). condition_r: condition number of R (Eq. 2-25).

