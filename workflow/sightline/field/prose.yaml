# Page prose of the field-test family (read through sightline.report.prose.prose("field", key)).
# Whole sentences; {name} placeholders are filled by the code.

metrics:
  title: "Field test {session}"
  session: "Field test <b>{session}</b>. {description}"
  notes: >-
    Standard deviations are the sample standard deviations of the included solutions north
    (lat) and east (lon) in metres; abs_error_m is the Haversine distance from the mean
    intersection to the truth. Predicted sigmas are the first-order (covariance) ones. Rows
    with positions = surveyed use the tape-measure observer positions instead of GPS: they
    isolate the orientation error.
  comparison_caption: "The report's table (2-D method, GPS positions)"
  metrics_caption: "Intersection metrics"
  metrics_subtitle: "one row per observer set, method and observer positions"
  observers_caption: "Observers"

# The quantities of the report's metrics table (Figure 6-7), the rows of comparison.csv.
comparison:
  mean_lat: "Mean latitude of intersections (deg)"
  mean_lon: "Mean longitude of intersections (deg)"
  sigma: "Standard deviation of intersection: latitude, longitude (m)"
  observer_sigma: "Standard deviation of observer {observer}: latitude, longitude (m)"
  observer_distance: >-
    Mean observer {observer} GPS location distance to truth versus actual distance (m)
  haversine: "Haversine distance from mean intersection to truth (m)"
  angle_error: "Observer {observer} angle error using mean GPS location (deg)"

summary:
  title: "Field tests: summary (Figure 6-29)"
  caption: "Field-test summary"
  notes:
    - >-
      One row per field session and intersection method, with the GPS observer positions and
      the joint observer set. sigma_lat_m / sigma_lon_m: sample standard deviation of the
      included intersections north / east (m); abs_error_m: Haversine distance from the mean
      intersection to the truth (m). surveyed_*: the same with the tape-measure observer
      positions. paper_*: the report's Figure 6-29 values (its 2-D field method) for the
      bundled tests (session.yaml paper_ref).
    - >-
      The bundled sessions are simulated from the report's geometry and error figures;
      agreement in size, not in value, is what to expect.
  failed: "Sessions that could not run: {sessions}"
  failed_session: "<b>{session}</b> (failed in {stage}): {error}"

gps_static:
  title: "GPS on a surveyed marker: {session}"
  caption: "GPS precision and bias (Figures 6-2/6-3)"
  notes: >-
    sigma: sample standard deviation of the fixes north (lat) / east (lon), m; mean_offset_m:
    Haversine distance from the mean fix to the marker, in the compass direction given.
