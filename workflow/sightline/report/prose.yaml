# Page prose of the report family, in whole sentences (see sightline.report.prose).
#
# paper_comparison: the wording of every row of reports/paper_comparison.csv, one key per
# study (the frame the row is computed from) and per row: `quantity` (what is compared) and
# `note` (the criterion of a finding, or what the number means). Placeholders {name} are
# filled with the values named by sightline.report.paper_comparison.

paper_comparison:
  page:
    title: "Reproduction of the reference report: comparison"
    summary_table: "Summary by section"
    table: "Paper comparison"
    notes:
      - "{n_rows} rows: {n_agree} agree, {n_differ} differ. A numeric row agrees when the
        report's value lies within the reproduced value's Monte Carlo 95% interval widened by
        the tolerance; a finding (empty paper_value) agrees when the criterion in its note
        holds."
      - "Chapter 6 rows compare against SIMULATED stand-in recordings, not the report's field
        data."
      - "Differences and their likely reasons are discussed in the README, section 'Results
        and departures from the report'."

  # notes shared by the findings of one kind
  criteria:
    linear: "criterion: R^2 >= {r2min}"
    near_zero: "criterion: ~0"

  zero_error_2d:
    error:
      quantity: "2-D zero-error intersection error, scenario {scenario}"
      note: "report: at most {reported:g} m over all scenarios; criterion: <= tolerance"

  zero_error_3d:
    point:
      quantity: "3-D zero-error LS point, scenario {scenario}: distance to the report's
        printed point"
      note: "report ({paper_x}, {paper_y}, {paper_z}); reproduced ({x:.4f}, {y:.4f},
        {z:.4f})"

  mc2d_static:
    sigma:
      quantity: "standard deviation of the intersection cloud, {label}"
      note: "agrees when the report's value lies in the Monte Carlo 95% interval; first-order
        prediction {pred:.4f} m"
    centred:
      quantity: "intersection cloud centred on the truth ({axis} mean)"
      note: "the report: 'both distributions were centred on the truth value'"
    gaussian:
      quantity: "{axis} of the cloud is Gaussian (KS distance to the fitted normal)"
      note: "criterion: KS distance <= {ks}"
    not_rayleigh:
      quantity: "radial error of the static scenario does not follow a Rayleigh distribution
        (Fig. 5-7)"
      note: "criterion: KS distance to the Rayleigh fit > {ks}"
    rayleigh_closer:
      quantity: "Rayleigh fit closer without orientation error (Fig. 5-8)"
      note: "criterion: KS distance {v1:.4f} below the static scenario's {v0:.4f}"
    rayleigh_90deg:
      quantity: "Rayleigh fits at 90 deg without orientation error (Fig. 5-9)"
      note: "criterion: KS distance <= {ks}"

  mc2d_distance:
    bias_no_orientation:
      quantity: "position-error bias without orientation error ('around 5 m'), mean over
        distances"
      note: "bias of the mean radial error (Eq. 5-1); measured on the RMS radial error instead
        it is {rms_bias:.3f} m"
    bias_constant:
      quantity: "position-error bias without orientation error constant over distance (max -
        min)"
      note: "criterion: spread <= tolerance"
    bias_1deg:
      quantity: "position-error bias, heading sigma 1 deg, at the {where} of the sweep
        ({distance:g} m)"
      note: "our value: paired difference of mean radial errors (common random numbers); the
        report's is a difference of two independent runs, whose Monte Carlo SE ({se_rep:.3f}
        m) sets the tolerance (z * SE)"
    share_1deg:
      quantity: "position-error share of the mean radial error, heading sigma 1 deg, at
        {distance:g} m"
      note: ""
    bias_ordering:
      quantity: "the larger the heading sigma, the smaller the position-error bias (share of
        distances where it holds)"
      note: "criterion: ordering holds at >= 90% of the distances"
    share_converges:
      quantity: "differences of the bias share between heading sigmas shrink with distance
        (spread at the end / start)"
      note: "criterion: ratio < 1"
    grows:
      quantity: "mean radial error grows with distance when there is orientation error (min
        over runs of end / start)"
      note: "criterion: > 1"

  angle_sweep_2d:
    optimum:
      quantity: "optimum angle between observers ({extreme} over distances)"
      note: "angle of the minimum mean radial error per distance"
    increase_lowest:
      quantity: "increase of the mean radial error at {low:g}/{high:g} deg over 90 deg
        (lowest line)"
      note: "over all distances and both angles"
    increase_highest:
      quantity: "increase of the mean radial error at {low:g}/{high:g} deg over 90 deg
        (highest line)"
      note: "over all distances and both angles"
    independent:
      quantity: "mean radial error with only position error independent of distance (max
        relative spread, 30-150 deg)"
      note: "criterion: spread <= tolerance"
    total_doubles:
      quantity: "distance at which the total mean radial error is double the position-only
        one (90 deg)"
      note: "linear interpolation between swept distances"
    orientation_equals_position:
      quantity: "distance at which the orientation-only mean radial error equals the
        position-only one (90 deg)"
      note: "the report's Discussion says 250 m; that is where the total doubles (row above),
        the orientation-only and position-only errors are equal much closer"
    acute_spike:
      quantity: "orientation-only error spikes at acute angles at the smallest distance
        ({nearest:g} m vs {next:g} m, {angle:g} deg)"
      note: "criterion: ratio > 1 (a spike makes the nearest line exceed the next);
        orientation-only errors scale with distance here"
    u_shape:
      quantity: "U-shaped error against the angle: the extremes exceed the minimum (smallest
        ratio over distances)"
      note: "criterion: > 1"

  covariance_mapping:
    smallest:
      quantity: "covariance mapping: smallest difference actual - expected"
      note: "actual (Monte Carlo) minus expected (first-order) sigma, distances the report
        quotes"
    largest:
      quantity: "covariance mapping: largest difference actual - expected"
      note: "actual (Monte Carlo) minus expected (first-order) sigma, distances the report
        quotes; the report's MC fell below its closed form, ours lies above the first-order
        value (nonlinearity), and far less"
    first_order_accurate:
      quantity: "closed-form (first-order) covariance fairly accurate: max |actual -
        expected| / expected"
      note: "criterion: <= tolerance"
    obtuse:
      quantity: "largest differences at very obtuse angles (angle of the largest
        |difference|)"
      note: "criterion: >= 120 deg"

  mc3d_static:
    rms:
      quantity: &rms_quantity "scenario {name}: RMS error along {axis}"
      note: "reproduced / report = {ratio:.3f}; first-order {pred:.4f} m"
    # scenarios 2 and 3, where the Monte Carlo falls below the report's values
    rms_below_report:
      quantity: *rms_quantity
      note: "reproduced / report = {ratio:.3f}; first-order {pred:.4f} m; computed as stated
        the Monte Carlo falls 5-10% below the report; see the README results section for the
        likely reason"
    similar_axes:
      quantity: "scenario 1: similar RMS along x, y and z (max / min)"
      note: "criterion: < 1.1"
    scenario_4_like_1:
      quantity: "scenario 4 almost identical to scenario 1 (max relative difference of the
        axis RMS)"
      note: "criterion: < tolerance"
    scenario_2_y:
      quantity: "scenario 2: much larger spread along y than x and z (y / max(x, z))"
      note: "criterion: > 2"
    scenario_3_y:
      quantity: "scenario 3 (60 deg): y spread smaller than scenario 2 (30 deg) (ratio)"
      note: "criterion: < 1"

  mc3d_noise_sweep:
    xy_linear:
      quantity: "xy position noise: x and y RMS grow linearly (R^2 of a line)"
    xy_z_constant:
      quantity: "xy position noise: z RMS constant (max z RMS)"
    z_linear:
      quantity: "z position noise: z RMS grows linearly (R^2)"
    z_slope:
      quantity: "z position noise: slope of z RMS smaller than the xy test's (slope ratio)"
      note: "criterion: < 1 (z slope {z_slope:.3f}, xy slope {xy_slope:.3f}; the LS point
        takes the midpoint in z)"
    z_xy_constant:
      quantity: "z position noise: x and y RMS constant (max)"
    yaw_linear:
      quantity: "yaw noise: x and y RMS grow linearly (R^2)"
    yaw_z_constant:
      quantity: "yaw noise: z RMS constant (max z RMS)"
    pitch_linear:
      quantity: "pitch noise: z RMS grows linearly (R^2)"
    pitch_slower:
      quantity: "pitch noise: x and y RMS grow more slowly than z (x / z at the largest
        level)"
      note: "criterion: < 1"
    pitch_exponent:
      quantity: "pitch noise: x and y RMS grow linearly past ~4 deg (power-law exponent, 4-10
        deg)"
      note: "criterion: exponent within 1 +- tolerance; the horizontal error under pitch
        noise is a second-order effect (grows about quadratically)"

  mc3d_moving:
    optimum:
      quantity: "optimum intersection angle ({extreme} over radii)"
      note: "angle of the minimum mean radial error per radius"
    independent:
      quantity: "location-only error independent of distance (max relative spread, 30-150
        deg)"
      note: "criterion: spread <= tolerance"
    orientation_dominates:
      quantity: "distance beyond which orientation error dominates (location-only share of
        the total = 50%, 90 deg)"
      note: "linear interpolation between radii; NaN: no crossing inside the swept radii"
    orientation_grows:
      quantity: "orientation-only error grows with distance (largest / smallest radius, 90
        deg)"
      note: "criterion: > 1"
    orientation_below:
      quantity: "orientation-only curves lie below the full-error curves (min difference)"
      note: "criterion: > 0"

  field_summary:
    measure:
      quantity: "{session} ({paper_ref}), method {method}: {measure}"
      note: "comparison against SIMULATED stand-in recordings (the report's recordings are not
        public)"
    measures:
      sigma_lat_m: "sigma latitude"
      sigma_lon_m: "sigma longitude"
      abs_error_m: "absolute (Haversine) error"

# The provenance footer of every page (sightline.report.footer): what the result was made
# from and how to audit it. HTML; the values are escaped.
footer:
  text: "<b>Made from</b> {sources}. <b>Config sections</b> (as each session saw them):
    {sections}. sightline {version}, code digest <code>{code}</code> ({modules} modules of
    {stages} stages). <b>Audit it:</b> <code>sightline audit {path}</code> rehashes every
    file down to the logs and compares each stage's parameters and code with today's;
    <code>sightline audit --rebuild {path}</code> makes it again from the logs and compares."
  source: "<code>{path}</code> <code>{digest}</code>"
  section: "<code>{section}</code> <code>{digest}</code>"
  section_views: "<code>{section}</code> {views}"
  section_view: "<code>{digest}</code> ({sessions})"
  many: "{n} source files (raw logs, session.yaml and data files, listed below)"
  details: "<details><summary>The {n} source files and their SHA-256 (first 12 digits)</summary><ul>{items}</ul></details>"
  none: "nothing"
