# An example plan (docs/planning.md): the USGS marker on Wachusett Mountain as the target,
# observer A fixed 30 m north of it (where the report's A stood, looking south), observer B
# free anywhere 15 to 80 m from the target. `make` writes reports/plans/wachusett_plan/.
description: >
  Where should B stand? Target the Wachusett USGS marker, A fixed 30 m north of it, B free on a
  ring of 15 to 80 m; two phones held up by hand, magnetometer calibrated, one minute of aiming.
target:
  point: {lat: 42.4890544777778, lon: -71.8867415611111, alt_m: 612.5}
fixed_observers:
  A: {lat: 42.4893290, lon: -71.8867415611111}
free_observers:
  count: 1
  names: [B]
  region:
    ring: {min_range_m: 15, max_range_m: 80}
  resolution_m: 1
conditions:
  magnetometer_calibrated: true
  duration_s: 60
  holding: hand_held
  method: 2d
  positions: gps
